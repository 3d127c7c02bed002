"""One schema for every key: files are read as ROS reads them, and every reader applies the same rules.

Each case of the architecture issue's list of disagreements is here; each failed before the
schema (the comment says how), and each must be refused, or accepted, the same way by every reader.
"""
from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest

from ffr.errors import ModelFileError, ParameterError, ScenarioError
from ffr.gnc.guidance import PROFILES
from ffr.gnc.mode_switch import RATE_ERROR_METRICS
from ffr.models.model_file import load_model
from ffr.schema import model as model_schema
from ffr.schema import scenario as scenario_schema
from ffr.schema.reference import markdown
from ffr.schema.yaml_files import parse_yaml_text
from ffr.scenario.parameters import build_scenario, load_parameter_file
from ffr.engine.simulation import IntegratorSettings

ROOT = Path(__file__).resolve().parents[1]
PY = ROOT / ".venv" / "bin" / "python"


def _scenario(tmp_path: Path, plant: str = "", guidance: str = "", controller: str = "") -> Path:
    def block(name: str, body: str) -> str:
        lines = "".join(f"    {line}\n" for line in body.strip().splitlines()) if body.strip() else "    {}\n"
        return f"{name}:\n  ros__parameters:\n{lines}"
    text = block("ffr_plant_node", plant) + block("guidance_node", guidance) + block("controller_node", controller)
    path = tmp_path / "scenario.yaml"
    path.write_text(text.replace("ros__parameters:\n    {}", "ros__parameters: {}"))
    return path


def _build(path: Path):
    return build_scenario(load_parameter_file(path))


def test_exponent_numbers_are_floats(tmp_path):
    """`dt: 1e-3` is a double for ROS's parser; PyYAML made it the string '1e-3', refused before."""
    scenario = _build(_scenario(tmp_path, "dt: 1e-3\nduration_s: 1.2e2\nyoung_modulus: 7e10"))
    assert scenario.plant_config.dt == 1e-3
    assert scenario.plant_config.duration_s == 120.0
    assert scenario.plant_config.young_modulus == 7e10


@pytest.mark.parametrize("text, allowed", [("3.9", "an integer in [1, 50]"), ("3.0", "write 3")])
def test_integer_keys_refuse_decimals(tmp_path, text, allowed):
    """`panel_elements: 3.9` became 3 elements silently; an integer key takes integers only."""
    with pytest.raises(ScenarioError, match=rf"ffr_plant_node.panel_elements = {text} is not allowed; allowed: .*{re.escape(allowed)}"):
        _build(_scenario(tmp_path, f"panel_elements: {text}\nyoung_modulus: 7e10"))


def test_booleans_are_true_or_false(tmp_path):
    """ROS reads `yes` as a boolean, YAML 1.1 too; the schema asks for `true`/`false` only."""
    with pytest.raises(ScenarioError, match="ffr_plant_node.record_bag = 'yes' is not allowed; allowed: true or false"):
        _build(_scenario(tmp_path, "record_bag: yes"))
    assert _build(_scenario(tmp_path, "record_bag: false")).plant_config.ros["record_bag"] is False


@pytest.mark.parametrize("domain, ok", [(0, True), (101, True), (102, False), (150, False), (232, False), (-1, False)])
def test_domain_id_has_one_range_in_files_and_scripts(tmp_path, domain, ok):
    """The file check allowed up to 232, ros_env.sh up to 101; both now take the schema's range."""
    path = _scenario(tmp_path, f"domain_id: {domain}")
    if ok:
        assert _build(path).plant_config.ros["domain_id"] == domain
    else:
        with pytest.raises(ScenarioError, match=f"domain_id = {domain} is not allowed; allowed: an integer in \\[0, 101\\]"):
            _build(path)
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    shell = subprocess.run(["bash", "-c", f'source "{ROOT}/scripts/ros_env.sh" {domain} && echo "$ROS_DOMAIN_ID"'],
                           capture_output=True, text=True, env=env, timeout=60)
    assert (shell.returncode == 0) == ok, shell.stderr
    if ok:
        assert shell.stdout.strip() == str(domain)
    else:
        assert "an integer in [0, 101]" in shell.stderr


def test_qos_depth_has_one_default(tmp_path):
    """qos_depth defaulted to 10 in the file check and 1000 in the nodes; the schema says 1000."""
    assert _build(_scenario(tmp_path)).plant_config.ros["qos_depth"] == 1000
    for section in scenario_schema.SECTIONS.values():
        assert section["qos_depth"].default == 1000


def test_duplicate_keys_are_refused(tmp_path):
    """PyYAML kept the last of two equal keys silently."""
    path = tmp_path / "dup.yaml"
    path.write_text("ffr_plant_node:\n  ros__parameters:\n    dt: 0.001\n    dt: 0.002\n")
    with pytest.raises(ScenarioError, match="found the key 'dt' twice"):
        load_parameter_file(path)


def test_mixed_integer_and_decimal_lists_are_refused_as_ros_refuses_them(tmp_path):
    """ROS's parser stops on `[0, 0, 3.5]` ('Sequence should be of same type'); say so at the check."""
    with pytest.raises(ScenarioError, match="mixes integers and decimals"):
        load_parameter_file(_scenario(tmp_path, "initial_rates_deg_s: [0, 0, 3.5]"))


@pytest.mark.parametrize("content, fragment", [
    (b"\x7fELF\x02\x01\x01\x00\x00\x00", "binary file (a NUL byte at offset 7)"),
    ("ffr_plant_node:\n  ros__parameters:\n    bag_dir: caf\u00e9\n".encode("latin-1"), "not UTF-8 text (byte 0xe9"),
])
def test_binary_and_non_utf8_files_are_refused(tmp_path, content, fragment):
    """A binary file passed the check and crashed later."""
    path = tmp_path / "scenario.yaml"
    path.write_bytes(content)
    with pytest.raises(ScenarioError, match=fragment.replace("(", r"\(").replace(")", r"\)")):
        load_parameter_file(path)
    with pytest.raises(ModelFileError, match=fragment.replace("(", r"\(").replace(")", r"\)")):
        load_model(path)


@pytest.mark.parametrize("section, text, fragment", [
    ("plant", "duration_s: 1e9", "ffr_plant_node.duration_s = 1000000000.0 is not allowed; allowed: a number in (0, 86400] s"),
    ("plant", "panel_elements: 100000\nyoung_modulus: 7e10", "ffr_plant_node.panel_elements = 100000"),
    ("plant", "young_modulus: 1e300", "ffr_plant_node.young_modulus = 1e+300"),
    ("plant", "dt: 1e-9", "ffr_plant_node.dt = 1e-09"),
    ("plant", "sensor_delay_ticks: 100000000", "ffr_plant_node.sensor_delay_ticks = 100000000"),
    ("guidance", "target_rates_deg_s: [1e300, 0.0, 0.0]", "guidance_node.target_rates_deg_s = [1e+300, 0.0, 0.0]"),
    ("controller", "control_rate_hz: 1e6", "controller_node.control_rate_hz = 1000000.0"),
    ("controller", "bandwidth_rad_s: 1e300", "controller_node.bandwidth_rad_s = 1e+300"),
])
def test_values_outside_sensible_ranges_are_refused_at_the_start(tmp_path, section, text, fragment):
    """Each of these passed the check and then hung, ran out of memory or crashed with a traceback."""
    path = _scenario(tmp_path, **{section: text})
    with pytest.raises(ParameterError) as info:
        _build(path)
    assert fragment in str(info.value) and "allowed:" in str(info.value)


def test_beam_element_counts_are_bounded_by_memory(tmp_path):
    """100 000 beam elements in a model file passed and then ran out of memory building the chain."""
    path = tmp_path / "long.yaml"
    path.write_text(
        "sections: {s: {shape: circle, radius: 0.01, E: 2.0e11, rho: 7800.0}}\n"
        "nodes: [{name: a, position: [0.0, 0.0, 0.0]}, {name: b, position: [1.0, 0.0, 0.0]}]\n"
        "bodies: [{name: c, type: beam_chain, nodes: [a, b], section: s, elements: 100000}]\n")
    with pytest.raises(ModelFileError, match=r"bodies\[0\].elements = 100000 is not allowed; allowed: an integer in \[1, 1000\]"):
        load_model(path)


def test_docs_key_reference_is_generated_from_the_schema():
    """docs/parameters.md is the schema's markdown; regenerate it with `make docs`."""
    assert (ROOT / "docs" / "parameters.md").read_text() == markdown(), \
        "docs/parameters.md is stale: run `make docs` (python -m ffr.schema markdown > docs/parameters.md)"


def test_schema_choices_are_the_library_constants():
    """The schema repeats a few names the library defines (it must import no numpy); they agree."""
    assert scenario_schema.PROFILES == PROFILES
    assert scenario_schema.RATE_ERROR_METRICS == RATE_ERROR_METRICS
    assert set(model_schema.INTEGRATOR.names) == {f for f in IntegratorSettings.__dataclass_fields__}


def test_every_key_documents_itself():
    """Every key has a description, and a range where it is a number (no unbounded numeric key
    unless it is a vector whose check is done by its builder: quaternions, angles, inertias)."""
    for section in list(scenario_schema.SECTIONS.values()) + list(model_schema.SECTIONS):
        for key in section.keys:
            assert key.description, f"{section.name}.{key.name} has no description"
            if key.kind in ("float", "int"):
                assert key.range_text(), f"{section.name}.{key.name} has no range"


def test_check_value_cli_reads_values_as_files_do():
    """`python -m ffr.schema check-value` (used by the run scripts) reads and checks one value."""
    ok = subprocess.run([str(PY), "-m", "ffr.schema", "check-value", "ffr_plant_node.dt", "1e-3"],
                        capture_output=True, text=True, timeout=60)
    assert ok.returncode == 0 and ok.stdout.strip() == "0.001"
    bad = subprocess.run([str(PY), "-m", "ffr.schema", "check-value", "ffr_plant_node.nonsense", "1"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "has no key 'nonsense'" in bad.stderr


def test_ros_like_scalars():
    """Plain scalars typed as rcl_yaml_param_parser types them; quoted ones stay strings."""
    got = parse_yaml_text("a: 1e-3\nb: 3\nc: yes\nd: true\ne: '1e-3'\nf: .inf\ng: 0x10\nh: 2001-12-14\n")
    assert got == {"a": 1e-3, "b": 3, "c": "yes", "d": True, "e": "1e-3", "f": float("inf"), "g": 16,
                   "h": "2001-12-14"}
    assert type(got["b"]) is int and type(got["a"]) is float


def test_satellite_template_refuses_decimal_element_counts(tmp_path):
    """`panel_elements: 3.9` in a `template: satellite` model file was cut to 3 elements by int()."""
    path = tmp_path / "sat.yaml"
    path.write_text("template: satellite\nmodel: chaser\npanel_elements: 3.9\nyoung_modulus: 7.0e10\n")
    with pytest.raises(ModelFileError, match=r"panel_elements = 3.9 is not allowed; allowed: an integer in \[1, 50\]"):
        load_model(path)
    path.write_text("template: satellite\nmodel: chaser\npanel_elements: 3\nyoung_modulus: 7.0e10\n")
    assert load_model(path).info["hub_node"] == 0


def _run_support(*args: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
    return subprocess.run([str(PY), "-m", "ffr_bag.run_support", *args], capture_output=True, text=True,
                          timeout=120, env=env, cwd="/")


def test_unwritable_bag_dir_is_refused_by_the_run_check(tmp_path):
    """An unwritable bag_dir passed the check and the run failed 30 s later in the recorder."""
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    path = _scenario(tmp_path, f"bag_dir: {blocker}/bags")
    out = _run_support("check", str(path))
    assert out.returncode == 2
    assert f"ffr_plant_node.bag_dir = '{blocker}/bags' is not allowed; allowed: a folder this user can create" in out.stderr
    good = _scenario(tmp_path, f"bag_dir: {tmp_path}/bags")
    assert _run_support("check", str(good)).returncode == 0


def test_run_overrides_keep_numbers_numbers(tmp_path):
    """run_scenario.sh --duration rewrote the file with PyYAML, which quoted `1e-3` as a string."""
    path = _scenario(tmp_path, "dt: 1e-3\nduration_s: 2.0")
    copy = tmp_path / "run.yaml"
    done = _run_support("start", str(path), str(copy), "--out", str(tmp_path / "out"), "--name", "run",
                        "--duration", "3")
    assert done.returncode == 0, done.stderr
    assert f"BAG={tmp_path / 'out' / 'bag'}" in done.stdout  # the default bag folder, named for the script
    scenario = _build(copy)
    assert scenario.plant_config.dt == 1e-3 and scenario.plant_config.duration_s == 3.0
