"""Model files: the built-in models load with the right structure and numbers, bad files fail with
messages that name the key path, and the loader wires loads, joints and initial velocities so that
the physics they imply holds."""
from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

import ffr
from ffr.models import satellites
from ffr.models.model_file import (ModelFileError, available_models, load_model, merge_overrides, models_dir,
                            parse_number)
from ffr.engine.multibody import MultibodySystem
from ffr.engine.trajectory import run_recorded

# Physics tolerances: at most ten times the error measured when they were set (noted beside each),
# or, where that error is round-off, a stated number of eps times the quantity's scale.
EPS = float(np.finfo(float).eps)
MY_MODELS = ("spherical_beam", "spin_up_beam", "cantilever", "rigid_body")


def _write(tmp_path: Path, spec: dict | str, name: str = "model.yaml") -> Path:
    p = tmp_path / name
    p.write_text(spec if isinstance(spec, str) else yaml.safe_dump(spec, sort_keys=False))
    return p


def _base_spec() -> dict:
    """A small valid model: a clamped two-element beam with a tip mass and a tip load."""
    return {
        "name": "base",
        "integrator": {"dt": 1.0e-3},
        "sections": {"steel": {"shape": "square", "side": 0.01, "E": 2.1e11, "rho": 7850.0}},
        "nodes": [{"name": "root", "position": [0.0, 0.0, 0.0]},
                  {"name": "tip", "position": [1.0, 0.0, 0.0]}],
        "bodies": [{"name": "beam", "nodes": ["root", "tip"], "section": "steel",
                    "elements_per_segment": 2}],
        "masses": [{"node": "tip", "mass": 0.5}],
        "constraints": [{"node": "root", "fix": "all"}],
        "loads": [{"node": "tip", "force": [0.0, 0.0, 1.0],
                   "function": {"kind": "pulse", "amplitude": 1.0, "t0": 0.0, "duration": 0.01}}],
    }


def _rigid_mass(body) -> float:
    """u^T M u for a unit rigid translation along x: the body's total mass."""
    u = np.zeros(body.M.shape[0])
    u[0:6 * len(body.nodes):6] = 1.0
    return float(u @ body.M @ u)


# -- built-in models --------------------------------------------------------------------------
def test_models_dir_is_the_package_data_directory():
    """Built-in names resolve in ffr/models/builtin, shipped with the package."""
    assert models_dir() == Path(ffr.__file__).resolve().parent / "models" / "builtin"
    assert set(MY_MODELS) <= set(available_models())


@pytest.mark.parametrize("name", MY_MODELS)
def test_builtin_model_loads_and_compiles(name):
    """Each built-in model builds, compiles and starts a simulation (mass matrix regular)."""
    m = load_model(name)
    assert m.name == name
    assert m.source_path == models_dir() / f"{name}.yaml"
    assert m.t_end > 0 and m.settings.dt > 0
    assert 0 <= m.track_node < len(m.system.nodes)
    sim = m.simulation()
    assert np.isfinite(sim.initial_total)


def test_spin_up_chain_structure():
    """beam_chain with 10 elements: 2 + 9 nodes equally spaced on the 10 m line, 10 two-node bodies
    in order from the hub, the hub's rotation prescribed about z (positions and mass measured exact
    to round-off: 0 and 0.7 eps; bounds 10 eps of the 10 m length and 10 eps)."""
    m = load_model("spin_up_beam")
    sys_ = m.system
    names = [n.name for n in sys_.nodes]
    assert len(names) == 11
    assert names[2:] == [f"beam_{k}" for k in range(1, 10)]
    for k in range(1, 10):
        np.testing.assert_allclose(sys_.nodes[names.index(f"beam_{k}")].position, [k, 0.0, 0.0],
                                   rtol=0, atol=10 * EPS * 10.0)
    assert [b.name for b in sys_.bodies] == [f"beam_{k}" for k in range(1, 11)]
    chain = [names.index("hub")] + [names.index(f"beam_{k}") for k in range(1, 10)] + [names.index("tip")]
    for k, b in enumerate(sys_.bodies):
        assert b.nodes == [chain[k], chain[k + 1]]
    (p,) = sys_.prescribed
    assert p.node == names.index("hub") and p.kind == "rotation"
    np.testing.assert_allclose(p.axis, [0.0, 0.0, 1.0])
    # Kane data: rho A = 1.2 kg/m over 10 m; each body carries 1 m of it (round-off)
    total = sum(_rigid_mass(b) for b in sys_.bodies)
    assert total == pytest.approx(12.0, rel=10 * EPS)


def test_spherical_beam_numbers_are_the_si_reading_of_cardona():
    """Mass rho A L = 7.8e9 * 9e-6 * 0.14142 = 9928 kg (mm-t-s reading, docs/references.md), to 5e-5:
    the length is 100 sqrt 2 mm, printed as 141.42, whose 5 digits round by up to 3.5e-5 (measured
    9.6e-6, the same for the tip distance)."""
    m = load_model("spherical_beam")
    (body,) = m.system.bodies
    assert len(body.nodes) == 3
    assert _rigid_mass(body) == pytest.approx(7.8e9 * 9e-6 * 0.14142, rel=5e-5)
    tip = m.system.nodes[2].position
    assert np.linalg.norm(tip) == pytest.approx(0.14142, rel=5e-5)
    assert tip[2] == 0.0  # horizontal beam, the assumed benchmark geometry


def test_spherical_beam_torque_phase_follows_the_torque():
    """During the torque phase the inertial angular momentum about the fixed joint grows as
    H_z = 0.2 N m * t whatever the beam does elastically (the joint reaction has no moment about
    the joint): 3e-9 relative (integrator accuracy at dt = 1e-3; measured 3.6e-10). The tip sweeps
    like the rigid rod, angle = M t^2 / (2 J), J = m L^2 / 3, on which the suddenly applied root
    torque superposes a bending oscillation of amplitude of order M L / (10 EI) ~ 2e-4 rad; at
    t = 10 s (swept 0.151 rad; measured 1.8e-4 rad = 1.2e-3 off) the bound 0.5 % = 7.6e-4 rad
    leaves a factor ~4 over it."""
    m = load_model("spherical_beam")
    sim = m.simulation()
    sim.step(10000)
    H = sim.angular_momentum(np.zeros(3))
    assert H[2] == pytest.approx(0.2 * sim.t, rel=3e-9)
    mass, L = 7.8e9 * 9e-6 * 0.14142, 0.14142
    swept = math.atan2(sim.x[2, 1], sim.x[2, 0]) - math.pi / 4
    assert swept == pytest.approx(0.2 * sim.t ** 2 / (2 * mass * L ** 2 / 3), rel=5e-3)


def test_rigid_body_trajectory_conserves_momentum_with_scalar_last_quaternions():
    """Torque-free body: the inertial angular momentum R J R^T omega (R from the recorded
    scalar-last quaternions, omega the recorded inertial rate) is constant to 2e-9 relative
    (integration error over 0.2 s, measured 2.6e-10), which also pins the quaternion convention
    (node to inertial). Sampling: 0.2 s every 10 steps gives 21 samples, t = 0 and the end
    included. The recorded body rates equal R^T omega to round-off (measured 2 eps, bound 10 eps)."""
    from scipy.spatial.transform import Rotation

    m = load_model("rigid_body")
    J = np.array([[2.0, 0.1, 0.0], [0.1, 3.0, -0.2], [0.0, -0.2, 4.0]])
    sim = m.simulation()
    run = run_recorded(sim, 0.2, record_every=10, progress=False)
    a, summary = run.recorder.arrays(), run.summary
    assert a["t"].shape == (21,) and a["t"][0] == 0.0 and a["t"][-1] == pytest.approx(0.2)
    assert summary.steps == 200
    H = []
    for q, v in zip(a["quaternions"][:, 0], a["velocities"][:, 0]):
        R = Rotation.from_quat(q).as_matrix()
        H.append(R @ J @ R.T @ v[3:])
    H = np.array(H)
    assert np.max(np.abs(H - H[0])) < 2e-9 * np.linalg.norm(H[0])
    # the body rates are the inertial rate in node axes
    R_end = Rotation.from_quat(a["quaternions"][-1, 0]).as_matrix()
    np.testing.assert_allclose(a["track_body_rates"][-1], R_end.T @ a["velocities"][-1, 0, 3:], rtol=0,
                               atol=10 * EPS)


# -- loader behaviour -------------------------------------------------------------------------
def test_yaml_11_exponent_strings_are_read_as_numbers(tmp_path):
    """`E: 2e11` is a str in YAML 1.1; the loader converts it where a number is expected."""
    text = yaml.safe_dump(_base_spec(), sort_keys=False).replace("210000000000.0", "2e11")
    assert "E: 2e11" in text
    assert isinstance(yaml.safe_load(text)["sections"]["steel"]["E"], str)
    m = load_model(_write(tmp_path, text))
    assert all(s.E == 2e11 for s in m.system.bodies[0].mesh.sections)


@pytest.mark.parametrize("text,value", [("1e-3", 1e-3), ("2.0e3", 2e3), ("3E+2", 300.0), (".5", 0.5),
                                        ("5.", 5.0), ("7", 7.0)])
def test_numbers_are_read_as_ros_reads_them(tmp_path, text, value):
    """A plain scalar that ROS's parameter parser reads as a number is one in a model file too
    (PyYAML alone reads 1e-3 as a string)."""
    spec = _base_spec()
    spec["t_end"] = 1.25
    text_file = yaml.safe_dump(spec, sort_keys=False).replace("t_end: 1.25", f"t_end: {text}")
    assert load_model(_write(tmp_path, text_file)).t_end == value


@pytest.mark.parametrize("value", ["1e3", "2.0e11", "1_000", True, None, [1.0]])
def test_parse_number_takes_only_numbers(value):
    """Quoted numbers are strings (as in ROS parameter files) and never numbers here."""
    assert parse_number(value) is None


def test_overrides_merge_nested_and_dotted_keys():
    """Overrides replace leaves and keep sibling keys; a dotted key is a nested key."""
    spec = {"integrator": {"dt": 1e-3, "tol": 1e-10}, "inertia": "consistent"}
    out = merge_overrides(spec, {"integrator": {"dt": 5e-4}, "inertia": "lumped"})
    assert out == {"integrator": {"dt": 5e-4, "tol": 1e-10}, "inertia": "lumped"}
    assert merge_overrides(spec, {"integrator.max_iter": 5})["integrator"] == {
        "dt": 1e-3, "tol": 1e-10, "max_iter": 5}
    assert spec["integrator"]["dt"] == 1e-3  # the input is not modified


def test_load_model_applies_overrides():
    m = load_model("cantilever", {"integrator": {"dt": 5e-4}, "inertia": "lumped"})
    assert m.settings.dt == 5e-4
    assert m.system.inertia == "lumped" and m.system.bodies[0].inertia == "lumped"


def test_initial_rigid_rotation_then_node_velocity(tmp_path):
    """rigid_rotation gives v = omega x r on every node; a later `velocities` entry replaces only
    the keys it gives."""
    spec = _base_spec()
    spec["constraints"] = []
    spec["initial"] = {"rigid_rotation": {"omega": [0.0, 0.0, 2.0]},
                       "velocities": [{"node": "tip", "angular_velocity": [0.0, 0.0, 3.0]}]}
    m = load_model(_write(tmp_path, spec))
    v = m.system.initial_velocity
    np.testing.assert_allclose(v[0], [0, 0, 0, 0, 0, 2.0])
    np.testing.assert_allclose(v[1], [0, 2.0, 0, 0, 0, 3.0])


def test_unknown_model_name_lists_the_builtin_models():
    with pytest.raises(ModelFileError) as e:
        load_model("no_such_model")
    msg = str(e.value)
    assert "'no_such_model'" in msg and "cantilever" in msg and "spin_up_beam" in msg


def test_duplicate_keys_are_errors(tmp_path):
    text = yaml.safe_dump(_base_spec(), sort_keys=False) + "name: again\n"
    with pytest.raises(ModelFileError, match="found the key 'name' twice"):
        load_model(_write(tmp_path, text))


def _mutate(path: str, value):
    """A function that sets spec[path] = value, path like 'bodies.0.section' (None deletes)."""
    def apply(spec):
        keys = [int(k) if k.isdigit() else k for k in path.split(".")]
        target = spec
        for k in keys[:-1]:
            target = target[k]
        if value is _DELETE:
            del target[keys[-1]]
        else:
            target[keys[-1]] = value
        return spec
    return apply


_DELETE = object()

BAD_INPUTS = [
    # (mutation, key path in the message, other fragments the message must contain)
    (_mutate("bodys", []), "bodys", ["unknown key", "allowed keys", "bodies"]),
    (_mutate("bodies.0.sectoin", "steel"), "bodies[0].sectoin", ["unknown key", "'section'"]),
    (_mutate("bodies.0.section", "stel"), "bodies[0].section", ["'stel'", "['steel']"]),
    (_mutate("bodies.0.nodes", ["root", "X"]), "bodies[0].nodes[1]", ["'X'", "'root'", "'tip'"]),
    (_mutate("bodies.0.type", "shell"), "bodies[0].type", ["'shell'", "beam_chain"]),
    (_mutate("bodies.0.elements_per_segment", 0), "bodies[0].elements_per_segment", ["an integer in [1, 1000]"]),
    (_mutate("bodies.0.modes", 1.5), "bodies[0].modes", ["an integer in [0, 200]", "not a whole number)"]),
    (_mutate("masses.0.mass", -1.0), "masses[0].mass", ["-1.0", ">= 0"]),
    (_mutate("masses.0.mass", [0.1, -0.2, 0.1]), "masses[0].mass", [">= 0"]),
    (_mutate("masses.0.node", "middle"), "masses[0].node", ["'middle'", "known nodes"]),
    (_mutate("nodes.0.position", "origin"), "nodes[0].position", ["'origin'", "a list of 3 numbers"]),
    (_mutate("nodes.1.position", [1.0, "far", 0.0]), "nodes[1].position", ["'far'", "a list of 3 numbers"]),
    (_mutate("nodes.1.name", "root"), "nodes[1]", ["'root'", "twice"]),
    (_mutate("nodes.1.rotation", [[1, 0, 0], [0, 2, 0], [0, 0, 1]]), "nodes[1].rotation",
     ["proper rotation"]),
    (_mutate("sections.steel.E", -2.1e11), "sections.steel.E", ["a number in [100000, 1e+15] Pa"]),
    (_mutate("sections.steel.E", 1e300), "sections.steel.E", ["a number in [100000, 1e+15] Pa"]),
    (_mutate("sections.steel.poisson", 0.6), "sections.steel.poisson", ["(-1, 0.5)"]),
    (_mutate("sections.steel.shape", "hexagon"), "sections.steel.shape", ["'hexagon'", "circle"]),
    (_mutate("sections.steel.side", _DELETE), "sections.steel", ["missing required key 'side'"]),
    (_mutate("loads.0.function.kind", "ramp"), "loads[0].function.kind", ["'ramp'", "pulse", "smooth_ramp"]),
    (_mutate("loads.0.function.amp", 2.0), "loads[0].function.amp", ["unknown key", "'amplitude'"]),
    (_mutate("loads.0.function.duration", 0.0), "loads[0].function", ["duration"]),
    (_mutate("loads.0.frame", "body"), "loads[0].frame", ["'body'", "'inertial'", "'node'"]),
    (_mutate("loads.0.window", [2.0, 1.0]), "loads[0].window", ["end > start"]),
    (_mutate("constraints.0.fix", "everything"), "constraints[0].fix", ["'everything'", "translation"]),
    (_mutate("constraints.0.fix", ["x", "q"]), "constraints[0].fix[1]", ["'q'", "'rz'"]),
    (_mutate("inertia", "exact"), "inertia", ["'exact'", "'lumped'"]),
    (_mutate("integrator.dt", -1e-3), "integrator.dt", ["a number in [1e-07, 1] s"]),
    (_mutate("integrator.rho_inf", 2.0), "integrator.rho_inf", ["a number in [0, 1]"]),
    (_mutate("integrator.step", 1e-3), "integrator.step", ["unknown key", "'dt'"]),
    (_mutate("t_end", "long"), "t_end", ["'long'", "a number in (0, 86400] s"]),
    (_mutate("outputs", {"track_node": "nowhere"}), "outputs.track_node", ["'nowhere'"]),
    (_mutate("joints", [{"type": "spherical", "nodes": ["root", "tip"]}]), "joints[0]",
     ["same position"]),
    (_mutate("joints", [{"type": "rigid", "nodes": ["root", "tip"]}]), "joints[0].type",
     ["one node listed by both bodies"]),
    (_mutate("prescribed", [{"node": "root"}]), "prescribed[0]", ["exactly one of"]),
    (_mutate("prescribed", [{"node": "tip", "translation": {"component": "w", "function": 1.0}}]),
     "prescribed[0].translation.component", ["'w'"]),
    (_mutate("bodies", [{"name": "c", "type": "beam_chain", "nodes": ["root", "tip"], "section": "steel",
                         "elements": 0}]), "bodies[0].elements", ["an integer in [1, 1000]"]),
    (_mutate("bodies", [{"name": "c", "type": "beam_chain", "nodes": ["root", "tip"], "section": "steel",
                         "elements": 100000}]), "bodies[0].elements", ["an integer in [1, 1000]"]),
    (_mutate("template", "rocket"), "template", ["'rocket'", "satellite"]),
    (_mutate("masses.0.node", True), "masses[0].node", ["YAML boolean", "quote"]),
    (_mutate("nodes.1.name", False), "nodes[1].name", ["YAML boolean", "quote"]),
]


@pytest.mark.parametrize("mutation,key_path,fragments", BAD_INPUTS,
                         ids=[b[1] + "-" + str(i) for i, b in enumerate(BAD_INPUTS)])
def test_bad_input_names_file_and_key_path(tmp_path, mutation, key_path, fragments):
    """Every bad key or value gives ModelFileError '<file>: <key path>: <problem>' (structure) or
    '<file>: <key path> = <value> is not allowed; allowed: ...' (a value the schema refuses)."""
    path = _write(tmp_path, mutation(copy.deepcopy(_base_spec())))
    with pytest.raises(ModelFileError) as e:
        load_model(path)
    msg = str(e.value)
    assert msg.startswith((f"{path.resolve()}: {key_path}: ", f"{path.resolve()}: {key_path} = ")), msg
    for f in fragments:
        assert f in msg, msg


def test_not_a_mapping_and_bad_yaml(tmp_path):
    with pytest.raises(ModelFileError, match="top level must be a mapping"):
        load_model(_write(tmp_path, "- 1\n- 2\n"))
    with pytest.raises(ModelFileError, match="not valid YAML"):
        load_model(_write(tmp_path, "nodes: [1, 2\n"))


# -- templates --------------------------------------------------------------------------------
def test_template_is_dispatched_to_satellite_models(tmp_path, monkeypatch):
    """`template: satellite` calls ffr.models.satellites.build_from_spec with the whole mapping
    (overrides applied); the loader reads integrator, t_end and outputs itself."""
    seen = {}

    def build_from_spec(spec):
        seen.update(spec)
        s = MultibodySystem()
        s.add_node("hub", [0.0, 0.0, 0.0])
        s.add_node("tip", [1.0, 0.0, 0.0])
        return s, {"hub_node": 0, "report": {"J": np.eye(3)}}

    monkeypatch.setattr(satellites, "build_from_spec", build_from_spec)
    spec = {"template": "satellite", "name": "sat", "integrator": {"dt": 2e-3}, "t_end": 30.0,
            "panels": {"elements": 1}, "outputs": {"track_node": "tip"}}
    m = load_model(_write(tmp_path, spec), {"panels": {"elements": 3}})
    assert seen["panels"] == {"elements": 3} and seen["template"] == "satellite"
    assert m.name == "sat" and m.settings.dt == 2e-3 and m.t_end == 30.0
    assert m.track_node == 1 and m.info["hub_node"] == 0
