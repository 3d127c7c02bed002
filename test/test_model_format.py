"""What a model file can express beyond beams on nodes: a rigid body with its centre of mass off
the node, rotary inertia on beams, a Timoshenko shear coefficient and a given torsion constant.

Each is checked against a hand computation or a conservation law, from a model file written here.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from ffr.engine.simulation import IntegratorSettings, Simulation
from ffr.errors import ModelFileError
from ffr.models.mass_properties import mass_properties
from ffr.models.model_file import load_model

E, NU, RHO = 7.0e10, 0.3, 2700.0
G = E / (2.0 * (1.0 + NU))


def _load(tmp_path, spec: dict, overrides=None):
    path = tmp_path / "model.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return load_model(path, overrides)


def _offset_body(c, w0, m=10.0, J=(3.0, 2.0, 1.0)) -> dict:
    return {"nodes": [{"name": "b", "position": [0.0, 0.0, 0.0]}],
            "masses": [{"node": "b", "mass": m, "inertia": list(J), "offset": [float(v) for v in c]}],
            "initial": {"velocities": [{"node": "b", "velocity": (-np.cross(w0, c)).tolist(),
                                        "angular_velocity": [float(v) for v in w0]}]}}


def test_rigid_body_offset_mass_properties(tmp_path):
    """The centre of mass is the node plus the offset; the inertia about it is the one given."""
    c = np.array([0.4, -0.2, 0.3])
    model = _load(tmp_path, _offset_body(c, np.zeros(3)))
    props = mass_properties(model.system)
    assert props["mass_kg"] == pytest.approx(10.0, rel=1e-15)
    assert np.allclose(props["centre_of_mass_m"], c, rtol=0, atol=1e-15)
    assert np.allclose(props["inertia_about_centre_of_mass_kg_m2"], np.diag([3.0, 2.0, 1.0]), rtol=0, atol=1e-14)


@pytest.mark.parametrize("dt", [2e-3, 1e-3])
def test_free_rigid_body_with_offset_conserves_momentum_at_second_order(tmp_path, dt):
    """A free body spinning about a point off its centre of mass keeps its centre of mass at rest
    and its angular momentum: the errors after 5 s are the integrator's, second order in dt
    (measured 5.3e-7 m and 9.4e-7 at 1 ms, 4.0 times more at 2 ms); bounds 3x those."""
    c = np.array([0.4, -0.2, 0.3])
    w0 = np.array([0.5, 1.0, -0.3])
    m, Jc = 10.0, np.diag([3.0, 2.0, 1.0])
    model = _load(tmp_path, _offset_body(c, w0))
    sim = Simulation(model.system.compile(), IntegratorSettings(dt=dt, rho_inf=1.0, tol=1e-13))

    def com_and_momentum():
        R = sim.R[0]
        v, w = sim.node_velocity(0)
        com = sim.x[0] + R @ c
        vcom = v + np.cross(w, R @ c)
        return com, m * np.cross(com, vcom) + R @ Jc @ R.T @ w

    com0, L0 = com_and_momentum()
    sim.step(int(round(5.0 / dt)))
    com1, L1 = com_and_momentum()
    scale = (dt / 1e-3) ** 2
    assert np.max(np.abs(com1 - com0)) < 3 * 5.3e-7 * scale
    assert np.max(np.abs(L1 - L0)) < 3 * 9.4e-7 * scale
    assert np.max(np.abs(com1 - com0)) > 0.1 * 5.3e-7 * scale  # not trivially at rest


def test_offset_needs_a_rigid_body(tmp_path):
    spec = {"nodes": [{"name": "b", "position": [0.0, 0.0, 0.0]}],
            "masses": [{"node": "b", "mass": 1.0, "offset": [0.1, 0.0, 0.0]}]}
    with pytest.raises(ModelFileError, match=r"masses\[0\].offset: .*needs a rigid body"):
        _load(tmp_path, spec)


def _rod(section: dict, body: dict | None = None, length=2.0) -> dict:
    return {"sections": {"s": section},
            "nodes": [{"name": "root", "position": [0.0, 0.0, 0.0]}, {"name": "tip", "position": [length, 0.0, 0.0]}],
            "bodies": [{"name": "rod", "type": "beam", "nodes": ["root", "tip"], "section": "s",
                        "elements_per_segment": 8, **(body or {})}],
            "constraints": [{"node": "root", "fix": "all"}]}


def test_rotary_inertia_adds_rho_I_L_to_the_rigid_inertia(tmp_path):
    """With rotary_inertia the rod's inertia about an axis across it gains rho Iz L (Rayleigh beam);
    without it, it is rho A L^3 / 3 alone (to round-off)."""
    r, L = 0.05, 2.0
    section = {"shape": "circle", "radius": r, "E": E, "rho": RHO}
    area, I = math.pi * r ** 2, math.pi * r ** 4 / 4.0
    plain = mass_properties(_load(tmp_path, _rod(section, length=L)).system)["inertia_about_point_kg_m2"]
    rotary = mass_properties(_load(tmp_path, _rod(section, {"rotary_inertia": True}, length=L)).system)[
        "inertia_about_point_kg_m2"]
    assert plain[2][2] == pytest.approx(RHO * area * L ** 3 / 3.0, rel=1e-12)
    assert rotary[2][2] - plain[2][2] == pytest.approx(RHO * I * L, rel=1e-9)


def _tip_deflection(tmp_path, section: dict, force: float, length=1.0) -> float:
    spec = _rod(section, length=length)
    spec["loads"] = [{"node": "tip", "force": [0.0, force, 0.0]}]
    sim = Simulation(_load(tmp_path, spec).system.compile())
    sim.solve_static()
    return float(sim.x[1, 1])


def test_shear_coefficient_sets_the_timoshenko_shear_deflection(tmp_path):
    """Tip deflection of a short, thick cantilever: P L^3 / (3 E I) + P L / (kappa G A); the
    interdependent Timoshenko element is exact for an end load (bound 1e-6, geometric nonlinearity)."""
    a, L, P = 0.2, 1.0, 1.0e3
    kappa = 0.7
    section = {"shape": "square", "side": a, "E": E, "rho": RHO, "shear_coefficient": kappa}
    w = _tip_deflection(tmp_path, section, P, L)
    area, I = a * a, a ** 4 / 12.0
    expected = P * L ** 3 / (3.0 * E * I) + P * L / (kappa * G * area)
    assert w == pytest.approx(expected, rel=1e-6)
    euler = _tip_deflection(tmp_path, {"shape": "square", "side": a, "E": E, "rho": RHO}, P, L)
    assert euler == pytest.approx(P * L ** 3 / (3.0 * E * I), rel=1e-6)


def test_given_torsion_constant_sets_the_twist(tmp_path):
    """Twist of a rod under a tip torque: T L / (G J) with the given J (0.1406 a^4, a table's value)
    instead of the exact 0.140577 a^4 (bound 1e-9)."""
    a, L, T = 0.03, 2.0, 1.0
    for J, given in ((0.1406 * a ** 4, {"J": 0.1406 * a ** 4}), (0.140577 * a ** 4, {})):
        spec = _rod({"shape": "square", "side": a, "E": E, "rho": RHO, **given}, length=L)
        spec["loads"] = [{"node": "tip", "torque": [T, 0.0, 0.0]}]
        sim = Simulation(_load(tmp_path, spec).system.compile())
        sim.solve_static()
        twist = float(np.arccos(np.clip(sim.R[1][1, 1], -1.0, 1.0)))
        assert twist == pytest.approx(T * L / (G * J), rel=1e-4 if not given else 1e-9)


def _linked_rod(linked: bool, r=0.02, L=3.0, gap=1.0) -> dict:
    section = {"s": {"shape": "circle", "radius": r, "E": E, "rho": RHO}}
    if linked:
        nodes = [{"name": "hub", "position": [0.0, 0.0, 0.0]}, {"name": "root", "position": [0.0, gap, 0.0]},
                 {"name": "tip", "position": [0.0, gap + L, 0.0]}]
        extra = {"links": [{"node": "root", "to": "hub"}]}
    else:
        nodes = [{"name": "hub", "position": [0.0, gap, 0.0]}, {"name": "tip", "position": [0.0, gap + L, 0.0]}]
        extra = {}
    return {"sections": section, "nodes": nodes, **extra,
            "bodies": [{"name": "boom", "type": "beam", "nodes": ["root" if linked else "hub", "tip"],
                        "section": "s", "elements_per_segment": 10, "modes": 3, "up": [0.0, 0.0, 1.0]}],
            "constraints": [{"node": "hub", "fix": "all"}]}


def test_rigid_link_clamps_a_boom_at_its_offset(tmp_path):
    """A boom whose root is linked to a fixed hub 1 m away vibrates as the same boom clamped at its
    root (frequencies to 1e-9), and its inertia about the hub is lambda ((g + L)^3 - g^3) / 3 across
    (to 1e-12), the offset carried by the link, without a dummy beam."""
    from ffr.engine.simulation import linearised_frequencies_hz

    linked = _load(tmp_path, _linked_rod(True))
    plain = _load(tmp_path, _linked_rod(False))
    f_linked = linearised_frequencies_hz(Simulation(linked.system.compile()))[:6]
    f_plain = linearised_frequencies_hz(Simulation(plain.system.compile()))[:6]
    assert np.allclose(f_linked, f_plain, rtol=1e-9, atol=0)
    lam, L, g = RHO * math.pi * 0.02 ** 2, 3.0, 1.0
    J = mass_properties(linked.system)["inertia_about_point_kg_m2"]
    assert J[0][0] == pytest.approx(lam * ((g + L) ** 3 - g ** 3) / 3.0, rel=1e-12)
    assert len(linked.system.nodes) == 2  # the linked root has no coordinates of its own


def test_a_linked_node_carries_no_mass_or_load(tmp_path):
    spec = _linked_rod(True)
    spec["masses"] = [{"node": "root", "mass": 1.0}]
    with pytest.raises(ModelFileError, match=r"masses\[0\].node: node 'root' is rigidly linked to 'hub'"):
        _load(tmp_path, spec)
