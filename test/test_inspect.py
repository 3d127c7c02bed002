"""ffr-sim inspect and the mode labels: beam theory on the cantilever, the stack's panel modes,
effective masses, mass properties, mode-shape plots, and quiet pipes."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.integrate import trapezoid

from ffr import cli
from ffr.engine.modal_analysis import analyse_modes, node_masses
from ffr.engine.simulation import linearised_frequencies_hz
from ffr.models.model_file import available_models, load_model, models_dir
from ffr.models.inspect import build_report, model_mass_properties
from ffr.models.satellites import J_STACK

BETA_L = (1.875104069, 4.694091133, 7.854757438, 10.99554073, 14.13716839, 17.27875953)


def _cantilever(elements: int = 20):
    """The built-in cantilever with its beam meshed in `elements` elements (other keys as in the file)."""
    spec = yaml.safe_load((models_dir() / "cantilever.yaml").read_text())
    body = dict(spec["bodies"][0], elements_per_segment=elements)
    return load_model("cantilever", {"bodies": [body]}), spec


def _beam_theory(spec: dict) -> dict:
    sec = spec["sections"]["steel"]
    a, E, rho, nu = float(sec["side"]), float(sec["E"]), float(sec["rho"]), float(sec["poisson"])
    L = float(spec["nodes"][1]["position"][0])
    G, J, Ip = E / (2 * (1 + nu)), 0.140577 * a ** 4, a ** 4 / 6
    bending = [b ** 2 * math.sqrt(E * a ** 4 / 12 / (rho * a * a * L ** 4)) / (2 * math.pi) for b in BETA_L]
    torsion = [(2 * k - 1) / (4 * L) * math.sqrt(G * J / (rho * Ip)) for k in (1, 2)]
    axial = [(2 * k - 1) / (4 * L) * math.sqrt(E / rho) for k in (1, 2)]
    return {"bending": bending, "torsion": torsion, "axial": axial, "L": L}


def test_cantilever_20_elements_labels_and_frequencies_match_beam_theory():
    """Every mode of the 20-element cantilever below 2.5 kHz has the kind beam theory gives it
    (ten bending pairs, torsion at 736.5 and 2209 Hz, axial at 1293 Hz: 23 modes), and the
    frequencies are within 0.5 % of Euler-Bernoulli bending 1-6, torsion
    (2k-1)/(4L) sqrt(GJ/(rho Ip)) and axial (2k-1)/(4L) sqrt(E/rho), k = 1, 2. Measured: bending
    5.6e-8 .. 3.9e-4, torsion 3.0e-4 / 2.7e-3, axial 4.2e-4 / 3.9e-3; the a-priori error of linear
    torsion/axial elements with consistent mass is ((2k-1) pi / 2n)^2 / 24 = 2.6e-4 / 2.3e-3 at
    n = 20, the Craig-Bampton truncation (48 modes) adds the rest. Each bending pair of the square
    section is one mode moving along y (the x-y plane) and one along z (x-z), the beam lying along x."""
    model, spec = _cantilever(20)
    ref = _beam_theory(spec)
    a = analyse_modes(model.simulation())
    f = a.frequencies_hz
    below = f < 2500.0
    kinds = [lab.kind for lab, keep in zip(a.labels, below) if keep]
    assert len(kinds) == 23
    assert kinds.count("bending") == 20 and kinds.count("torsion") == 2 and kinds.count("axial") == 1
    bend = [i for i in range(len(f)) if a.labels[i].kind == "bending"]
    for n, fb in enumerate(ref["bending"]):
        pair = bend[2 * n:2 * n + 2]
        assert f[pair] == pytest.approx([fb, fb], rel=5e-3)
        assert sorted(a.labels[i].plane for i in pair) == ["x-y", "x-z"]
        for i in pair:
            lab = a.labels[i]
            moves = "y" if lab.plane == "x-y" else "z"
            assert lab.text == f"bending in the x-{moves} plane of beam, moves along {moves}"
            assert lab.appendage == "beam" and lab.appendage_share == pytest.approx(1.0, abs=1e-12)
            assert lab.parts["bending_xy"] + lab.parts["bending_xz"] > 1 - 1e-9
    for kind in ("torsion", "axial"):
        idx = [i for i in range(len(f)) if a.labels[i].kind == kind][:2]
        assert f[idx] == pytest.approx(ref[kind], rel=5e-3)
        word = "about" if kind == "torsion" else "along"
        assert all(a.labels[i].text == f"{kind} of beam, {word} x" for i in idx)
        assert all(a.labels[i].parts[kind] > 1 - 1e-9 for i in idx)


def test_builtin_cantilever_keeps_enough_modes_for_torsion_and_axial():
    """The built-in file as it is (20 elements, 48 Craig-Bampton modes): first torsion and first
    axial frequency within 0.5 % of beam theory (measured 3.0e-4 and 4.2e-4; with the former
    8 modes both were 10 % high, the Rayleigh quotient sqrt(3) / (pi / 2) of a linear shape)."""
    model = load_model("cantilever")
    spec = yaml.safe_load((models_dir() / "cantilever.yaml").read_text())
    ref = _beam_theory(spec)
    a = analyse_modes(model.simulation())
    for kind in ("torsion", "axial"):
        i = next(i for i, lab in enumerate(a.labels) if lab.kind == kind)
        assert a.frequencies_hz[i] == pytest.approx(ref[kind][0], rel=5e-3)


def _clamped_free_effective_mass(beta_l: float, n: int = 20001) -> float:
    """(int phi)^2 / (L int phi^2) of the Euler-Bernoulli clamped-free mode (L = 1)."""
    x = np.linspace(0.0, 1.0, n)
    b = beta_l
    sigma = (math.cosh(b) + math.cos(b)) / (math.sinh(b) + math.sin(b))
    phi = np.cosh(b * x) - np.cos(b * x) - sigma * (np.sinh(b * x) - np.sin(b * x))
    return float(trapezoid(phi, x) ** 2 / trapezoid(phi ** 2, x))


def test_cantilever_effective_masses_match_beam_theory():
    """Effective mass fractions of the clamped cantilever (base excitation at the root): first
    bending mode (int phi)^2 / (L int phi^2) = 0.6131, second 0.1883, along the direction it moves;
    first axial and first torsion 8/pi^2 = 0.8106 (a sine quarter wave). Tolerance 1e-4 absolute,
    ten times the largest error measured (bending 4e-9 / 2.3e-8, axial -4.6e-6, torsion 6.3e-6:
    the Craig-Bampton truncation of the quarter waves). The fractions of all modes in each
    direction add up to at most 1 (the root's share never moves; measured 0.94-0.98)."""
    model, _ = _cantilever(20)
    a = analyse_modes(model.simulation())
    eff = a.effective_mass
    assert _clamped_free_effective_mass(BETA_L[0]) == pytest.approx(0.6131, abs=1e-4)
    for n in (0, 1):
        m_ref = _clamped_free_effective_mass(BETA_L[n])
        for i in (2 * n, 2 * n + 1):
            k = 1 if a.labels[i].plane == "x-y" else 2
            assert eff[i, k] == pytest.approx(m_ref, abs=1e-4)
            assert eff[i, 0] < 1e-12 and eff[i, 3 - k] < 1e-12
    for kind, col in (("axial", 0), ("torsion", 3)):
        i = next(i for i, lab in enumerate(a.labels) if lab.kind == kind)
        assert eff[i, col] == pytest.approx(8 / math.pi ** 2, abs=1e-4)
    total = np.nansum(eff, axis=0) + a.effective_mass_rigid
    assert np.all(total <= 1 + 1e-9) and np.all(total > 0.9)
    assert np.all(eff >= 0)


def test_stack_first_modes_are_envisat_panel_bending():
    """The stack's first two modes, near 0.067 Hz (docs/engine.md: 0.0668; the Envisat panel
    clamped at the root is 0.0611 Hz, the free hub raises it), are bending of the Envisat panel
    (along y) with all of the strain energy in it: first the x-y plane (moving along x, the hub
    turning about z, the larger inertia 134251 kg m^2, so closer to the clamped root and lower),
    then the y-z plane (along z, about x, 130521 kg m^2). Frequencies within 1 % of 0.067 Hz."""
    a = analyse_modes(load_model("stack").simulation(), count=4)
    assert a.rigid_count == 3
    assert a.frequencies_hz[:2] == pytest.approx([0.067, 0.067], rel=1e-2)
    first, second = a.labels[:2]
    assert first.kind == second.kind == "bending"
    assert first.appendage == second.appendage == "envisat_panel"
    assert first.appendage_share > 0.99 and second.appendage_share > 0.99
    assert (first.plane, second.plane) == ("x-y", "y-z")
    assert first.text == "bending in the x-y plane of envisat_panel, moves along x"
    assert second.text == "bending in the y-z plane of envisat_panel, moves along z"


@pytest.mark.parametrize("name", ["cantilever", "stack", "chaser", "spherical_beam", "slider_crank"])
def test_element_strain_energies_add_up_to_the_modal_energy(name):
    """The split is exact: the strain energies of the beam elements of every mode add up to
    omega^2 / 2 of the mass-normalised mode (1/2 phi^T K phi). Tolerance 1e-7 relative: the
    eigenvalue round-off, eps x lambda_max / lambda, is up to 1e-8 for the stack's 0.067 Hz mode
    (measured <= 8e-10). The same eigenproblem as linearised_frequencies_hz: the same frequencies
    to 1e-8 relative (eigenvalues with and without vectors, the same round-off bound; measured
    <= 3.7e-10)."""
    sim = load_model(name).simulation()
    a = analyse_modes(sim)
    np.testing.assert_allclose(a.energy_check, 1.0, rtol=0, atol=1e-7)
    np.testing.assert_allclose(a.frequencies_hz, linearised_frequencies_hz(sim, 1e-6), rtol=1e-8)


@pytest.mark.parametrize("name", available_models())
def test_effective_masses_are_fractions_that_sum_to_at_most_one(name):
    """For every built-in model and direction: each fraction is >= 0 and all modes together
    (elastic and rigid-body) carry at most 1 (Bessel's inequality; the remainder is the mass
    on constrained coordinates, a Schur complement of M), to 1e-9 of round-off. A direction the
    model is free to move in is carried by its rigid-body modes alone: 1 to 1e-9."""
    sim = load_model(name).simulation()
    a = analyse_modes(sim)
    eff = np.nan_to_num(a.effective_mass)
    assert np.all(eff >= 0)
    total = eff.sum(axis=0) + np.nan_to_num(a.effective_mass_rigid)
    assert np.all(total <= 1 + 1e-9)
    if name in ("rigid_body",):
        np.testing.assert_allclose(a.effective_mass_rigid, 1.0, atol=1e-9)
    if name in ("stack", "chaser"):
        # the hub's rotation is free: rotations belong to the three rigid-body modes
        np.testing.assert_allclose(a.effective_mass_rigid[3:], 1.0, atol=1e-9)
        assert np.all(eff[:, 3:] < 1e-9)


def test_stack_mass_properties():
    """The stack's mass properties from its mass matrix: 338 + 25 = 363 kg, centre of mass on the
    panel axis at (338 x 7.1 - 25 x 1.45) / 363 m, inertia about the hub = Eq. (20) to 1e-12
    relative (the rigid hub is built for that, satellites.py), about the centre of mass by the
    parallel-axis theorem to 1e-12; the hub-only part is the hub's rigid body (no mass) and the
    rest is the panels' inertia (hub + rest = total, exactly as built)."""
    model = load_model("stack")
    r = build_report(model, n_modes=2)
    mp, hub = r.mass, r.hub
    assert r.reference_name == "hub" and "hub node" in r.reason
    np.testing.assert_allclose(mp.mass_kg, 363.0, rtol=1e-12)
    np.testing.assert_allclose(mp.centre_of_mass_m, [0.0, (338 * 7.1 - 25 * 1.45) / 363, 0.0], rtol=1e-12,
                               atol=1e-12)
    np.testing.assert_allclose(mp.inertia_reference_kg_m2, np.diag(J_STACK), rtol=1e-12, atol=1e-9)
    c = mp.centre_of_mass_m
    parallel = mp.inertia_com_kg_m2 + 363.0 * (c @ c * np.eye(3) - np.outer(c, c))
    np.testing.assert_allclose(parallel, mp.inertia_reference_kg_m2, rtol=1e-12, atol=1e-9)
    assert hub.names == ["hub_inertia"] and np.all(hub.mass_kg == 0)
    panels = np.asarray(model.info["panels_inertia_kg_m2"])
    np.testing.assert_allclose(np.diag(mp.inertia_reference_kg_m2 - hub.inertia_kg_m2), panels, rtol=1e-9)


def test_cantilever_mass_properties():
    """The cantilever: m = rho a^2 L = 0.785 kg, centre at L/2, I about the centre of mass
    m L^2 / 12 across the beam (the cubic shape functions carry a linear velocity field exactly)
    and rho Ip L about its axis, to 1e-12 relative; the reference node is the tip
    (outputs.track_node), which carries no mass of its own."""
    model, spec = _cantilever(20)
    sim = model.simulation()
    a = analyse_modes(sim, count=0)
    mp = model_mass_properties(sim, a.matrices.M, sim.x[model.track_node])
    m, L, side = 7850.0 * 1e-4, 1.0, 0.01
    np.testing.assert_allclose(mp.mass_kg, m, rtol=1e-12)
    np.testing.assert_allclose(mp.centre_of_mass_m, [0.5, 0, 0], atol=1e-12)
    np.testing.assert_allclose(np.diag(mp.inertia_com_kg_m2),
                               [7850.0 * side ** 4 / 6 * L, m * L ** 2 / 12, m * L ** 2 / 12], rtol=1e-12)
    assert node_masses(sim, model.track_node).names == []


def test_inspect_json_and_plots(tmp_path, capsys):
    """`inspect stack --json --modes 2 --plots DIR`: the JSON has the report's parts, two
    labelled modes with six effective-mass fractions each, the rigid-mode count, and one PNG
    per mode (PNG signature, non-trivial size)."""
    rc = cli.main(["inspect", "stack", "--json", "--modes", "2", "--plots", str(tmp_path)])
    assert rc == 0
    data = json.loads(capsys.readouterr().out)
    assert data["model"] == "stack" and data["reference_node"]["name"] == "hub"
    assert data["mass_kg"] == pytest.approx(363.0)
    assert np.allclose(data["inertia_about_reference_kg_m2"], np.diag(J_STACK))
    assert data["hub_only"]["items"] == ["hub_inertia"]
    modes = data["modes"]
    assert modes["rigid_dropped"] == 3 and modes["listed"] == 2
    assert [m["kind"] for m in modes["list"]] == ["bending"] * 2
    assert all(len(m["effective_mass_fraction"]) == 6 for m in modes["list"])
    assert len(data["plots"]) == 2
    for p in data["plots"]:
        head = Path(p).read_bytes()[:8]
        assert head == b"\x89PNG\r\n\x1a\n" and Path(p).stat().st_size > 10_000


def test_inspect_text_names_the_parts(capsys):
    """The text report names the reference node and why, the mass, the hub part and the modes."""
    assert cli.main(["inspect", "stack", "--modes", "2"]) == 0
    out = capsys.readouterr().out
    assert "reference node: hub" in out and "track node" in out
    assert "total mass               363 kg" in out
    assert "hub only (on hub alone: hub_inertia)" in out
    assert "3 rigid-body mode(s)" in out and "the first 2:" in out
    assert "bending in the x-y plane of envisat_panel, moves along x" in out


def _script() -> list[str]:
    script = Path(sys.executable).parent / "ffr-sim"
    return [str(script)] if script.exists() else [sys.executable, "-m", "ffr.cli"]


@pytest.mark.parametrize("args", [["list"], ["inspect", "stack"], ["--help"]])
def test_closed_pipe_ends_quietly(args):
    """Output into a pipe whose reader has gone (the read end closed before the command writes):
    no traceback, nothing on stderr, exit code 141 (128 + SIGPIPE, as a Unix tool reports it)."""
    r, w = os.pipe()
    os.close(r)
    try:
        env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
        p = subprocess.run(_script() + args, stdout=w, stderr=subprocess.PIPE, text=True, env=env, timeout=120)
    finally:
        os.close(w)
    assert p.stderr == ""
    assert p.returncode == 141


def test_pipe_into_head_is_quiet():
    """`ffr-sim modes stack | head -1` in a real shell with PYTHONUNBUFFERED=1 (each line written at
    once, so head is gone while ffr-sim still writes: the case that printed a BrokenPipeError
    traceback): head prints the first line, stderr stays empty, ffr-sim ends with 141 (or 0 if
    its output happened to fit before head exited)."""
    cmd = " ".join(_script()) + " modes stack | head -1; echo rc=${PIPESTATUS[0]}"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    p = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, env=env, timeout=120)
    lines = p.stdout.splitlines()
    assert lines[0].startswith("stack: natural frequencies")
    assert lines[1] in ("rc=0", "rc=141")
    assert p.stderr == ""


def test_two_panel_example_free_free_modes_and_hub_part():
    """The shipped two-panel spacecraft (free-free, panels on rigid links): six rigid-body modes;
    the first two elastic modes are bending of both panels together (equal panels share each mode,
    all strain energy in the two) moving along x, the soft direction (E Iz, up = x); every free
    direction belongs to the rigid-body modes (1 to 1e-9, elastic modes 0: a free structure's
    elastic modes are mass-orthogonal to its rigid motions). The hub part is the 900 kg rigid body
    with diag(800, 700, 500) kg m^2 about the hub node, exactly as given."""
    path = Path(__file__).resolve().parents[1] / "params" / "models" / "two_panel_sat.yaml"
    r = build_report(load_model(path), n_modes=2)
    a = r.modes
    assert a.rigid_count == 6
    for lab in a.labels:
        assert lab.kind == "bending" and lab.plane == "x-y" and lab.appendage_share > 1 - 1e-9
        assert set(lab.appendage.split(" and ")) == {"panel_plus_y", "panel_minus_y"}
    np.testing.assert_allclose(a.effective_mass_rigid, 1.0, atol=1e-9)
    assert np.all(a.effective_mass < 1e-9)
    assert r.hub.names == ["hub_body"]
    np.testing.assert_allclose(r.hub.mass_kg, 900.0, rtol=1e-12)
    np.testing.assert_allclose(r.hub.inertia_kg_m2, np.diag([800.0, 700.0, 500.0]), rtol=1e-12, atol=1e-9)


def test_hub_part_with_a_centre_of_mass_offset(tmp_path):
    """A rigid body whose centre of mass is 0.2 m from its node along x, with a 1 m beam of 2 kg
    along y: the hub part's centre of mass is the node + offset, its inertia about the node is
    J_c + m (|c|^2 I - c c^T) (parallel axes), and the model's centre of mass is the mass-weighted
    mean of the hub's and the beam's (0, 0.5, 0): exact to round-off (1e-12)."""
    spec = {
        "name": "offset_hub",
        "sections": {"s": {"A": 1.0e-3, "Iy": 1.0e-8, "Iz": 1.0e-8, "J": 2.0e-8, "E": 7.0e+10, "rho": 2000.0}},
        "nodes": [{"name": "hub", "position": [0.0, 0.0, 0.0]}, {"name": "tip", "position": [0.0, 1.0, 0.0]}],
        "bodies": [{"name": "arm", "nodes": ["hub", "tip"], "section": "s", "elements_per_segment": 4, "modes": 2}],
        "masses": [{"name": "box", "node": "hub", "mass": 10.0, "inertia": [1.0, 2.0, 3.0],
                    "offset": [0.2, 0.0, 0.0]}],
        "outputs": {"track_node": "hub"},
    }
    p = tmp_path / "offset_hub.yaml"
    p.write_text(yaml.safe_dump(spec, sort_keys=False))
    r = build_report(load_model(p), n_modes=1)
    c = np.array([0.2, 0.0, 0.0])
    np.testing.assert_allclose(r.hub.centre_of_mass_m, c, atol=1e-12)
    J = np.diag([1.0, 2.0, 3.0]) + 10.0 * (c @ c * np.eye(3) - np.outer(c, c))
    np.testing.assert_allclose(r.hub.inertia_kg_m2, J, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(r.mass.mass_kg, 12.0, rtol=1e-12)
    np.testing.assert_allclose(r.mass.centre_of_mass_m, (10.0 * c + 2.0 * np.array([0.0, 0.5, 0.0])) / 12.0,
                               atol=1e-12)
