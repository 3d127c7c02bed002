"""The ffr-sim command line: simulate writes consistent files, modes reproduces beam theory,
validate/run/campaign hand over to their modules, and bad input exits 2 with one clear line."""
from __future__ import annotations

import json
import math
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest
import yaml

import ffr
from ffr import cli
from ffr.models.model_file import models_dir
from ffr.validation.result import CaseResult


def _ffr_sim(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """Run the installed console script (or the module if the script is not beside python)."""
    script = Path(sys.executable).parent / "ffr-sim"
    cmd = [str(script)] if script.exists() else [sys.executable, "-m", "ffr.cli"]
    return subprocess.run(cmd + list(args), cwd=cwd, capture_output=True, text=True, timeout=300)


def test_simulate_rigid_body_writes_consistent_files(tmp_path):
    """1 s at dt = 1e-3 recorded every 10 steps: 101 samples of one node; unit quaternions;
    meta.json agrees with the arrays; a torque-free rigid body keeps its total energy to 1e-9
    relative (generalised-alpha drift measured 1.06e-10) with no Newton failure. Quaternion norms
    and the free flight x = 0.1 t hold to round-off (measured 0.5 eps and 1.8e-15 m over 1000
    steps; bounds 10 eps and 1.5e-14 m)."""
    out = tmp_path / "run"
    r = _ffr_sim("simulate", "rigid_body", "--t-end", "1", "--out", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    with np.load(out / "trajectory.npz", allow_pickle=False) as z:
        a = {k: z[k] for k in z.files}
    meta = json.loads((out / "meta.json").read_text())
    nt = 101
    assert a["t"].shape == (nt,) and a["t"][-1] == pytest.approx(1.0)
    assert a["positions"].shape == (nt, 1, 3)
    assert a["quaternions"].shape == (nt, 1, 4)
    assert a["velocities"].shape == (nt, 1, 6)
    assert a["modal_coordinates"].shape == (nt, 0)
    assert a["track_body_rates"].shape == (nt, 3) and a["track_pseudo_angles"].shape == (nt, 3)
    for key in ("kinetic", "elastic", "external_work", "dissipated", "total"):
        assert a[key].shape == (nt,)
    np.testing.assert_allclose(np.linalg.norm(a["quaternions"], axis=-1), 1.0, rtol=0,
                               atol=10 * np.finfo(float).eps)
    assert list(a["node_names"]) == ["body"] == meta["nodes"]
    # the body started with v = (0.1, 0, 0) m/s and no force acts: x = 0.1 t
    np.testing.assert_allclose(a["positions"][:, 0, 0], 0.1 * a["t"], rtol=0, atol=1.5e-14)
    assert meta["model"] == "rigid_body"
    assert meta["source"] == str(models_dir() / "rigid_body.yaml")
    assert meta["steps"] == 1000 and meta["samples"] == nt
    assert meta["settings"]["dt"] == 1e-3
    assert meta["newton"]["failures"] == 0 and meta["newton"]["mean_per_step"] >= 1
    assert meta["energy"]["drift_abs"] == pytest.approx(np.max(np.abs(a["total"] - a["total"][0])))
    assert meta["energy"]["drift_rel"] < 1e-9
    assert meta["wall_time_s"] > 0


def test_modes_cantilever_matches_euler_bernoulli(tmp_path):
    """First clamped-free bending frequency (beta_1 L = 1.875104): 20 elements with 48 Craig-Bampton
    modes are measured 5.6e-8 above it (bound 5e-5); bending in both planes gives a pair; the second
    bending frequency is measured 2.2e-6 above Euler-Bernoulli (bound 1e-3). The JSON keeps its
    keys and adds one label per frequency: the pairs are bending, one moving along y, one along z."""
    r = _ffr_sim("modes", "cantilever", "--json", "--count", "4", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    f = data["frequencies_hz"]
    assert set(data) == {"model", "frequencies_hz", "labels"}
    assert len(f) == 4 and len(data["labels"]) == 4
    assert sorted(data["labels"][:2]) == ["bending in the x-y plane of beam, moves along y",
                                          "bending in the x-z plane of beam, moves along z"]
    spec = yaml.safe_load((models_dir() / "cantilever.yaml").read_text())
    sec = spec["sections"]["steel"]
    a, E, rho = float(sec["side"]), float(sec["E"]), float(sec["rho"])
    L = float(spec["nodes"][1]["position"][0])
    f1 = 1.875104069 ** 2 * math.sqrt(E * a ** 4 / 12 / (rho * a * a * L ** 4)) / (2 * math.pi)
    assert f[0] == pytest.approx(f1, rel=5e-5)
    assert f[1] == pytest.approx(f1, rel=5e-5)
    assert f[2] == pytest.approx(f1 * (4.694091133 / 1.875104069) ** 2, rel=1e-3)


def test_bad_model_name_exits_2_with_one_line(tmp_path):
    r = _ffr_sim("modes", "no_such_model", cwd=tmp_path)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert "'no_such_model'" in lines[0] and "cantilever" in lines[0]


def test_bad_model_file_exits_2_naming_the_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("nodes:\n  - {name: a, position: [0.0, 0.0, 0.0]}\nmasses:\n  - {node: a, mass: -2.0}\n")
    r = _ffr_sim("simulate", str(bad), "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert "bad.yaml: masses[0].mass: -2.0 must be >= 0" in r.stderr
    assert not (tmp_path / "o").exists()


def test_simulate_refuses_bad_options():
    """argparse rejects a non-positive step before any model is read (exit 2)."""
    with pytest.raises(SystemExit) as e:
        cli.main(["simulate", "rigid_body", "--dt", "-1", "--out", "x"])
    assert e.value.code == 2


# -- validate ---------------------------------------------------------------------------------
def _fake_validation(monkeypatch, results):
    calls = []

    def run_suite(plots_dir, quick):
        calls.append((plots_dir, quick))
        return results

    mod = types.ModuleType("ffr.validation")
    mod.run_suite = run_suite
    monkeypatch.setitem(sys.modules, "ffr.validation", mod)
    monkeypatch.setattr(ffr, "validation", mod, raising=False)
    return calls


def test_validate_writes_json_and_fails_on_a_failed_case(tmp_path, monkeypatch, capsys):
    """The table lists every case, the JSON has the agreed keys, exit 1 when a case fails."""
    results = [
        CaseResult("cantilever", "f1 [Hz]", 8.3552, 8.3552, 1e-6, 5e-3, True),
        CaseResult("rigid_body", "energy drift", 1e-3, 0.0, 1e-3, 1e-8, False, note="relative"),
        CaseResult("kane", "bounded", float("nan"), 1.0, float("inf"), 1.0, False),
    ]
    calls = _fake_validation(monkeypatch, results)
    out = tmp_path / "v.json"
    code = cli.main(["validate", "--json", str(out), "--plots", str(tmp_path / "plots"), "--quick"])
    assert code == 1
    assert calls == [(tmp_path / "plots", True)] and (tmp_path / "plots").is_dir()
    text = capsys.readouterr().out
    assert "cantilever" in text and "rigid_body" in text and "1/3 checks passed" in text
    cases = json.loads(out.read_text())["cases"]
    assert [c["name"] for c in cases] == ["cantilever", "rigid_body", "kane"]
    assert set(cases[0]) == {"name", "quantity", "value", "reference", "error", "tolerance", "pass", "note"}
    assert cases[0]["pass"] is True and cases[1]["pass"] is False and cases[1]["note"] == "relative"
    assert cases[2]["value"] is None and cases[2]["error"] is None  # JSON has no NaN/inf


def test_validate_exits_0_when_all_pass(monkeypatch, capsys):
    _fake_validation(monkeypatch, [CaseResult("a", "q", 1.0, 1.0, 0.0, 0.1, True)])
    assert cli.main(["validate"]) == 0


@pytest.mark.parametrize("argv,module", [
    (["validate"], "ffr.validation"),
    (["run", "p.yaml", "--out", "d"], "ffr.loop.batch"),
    (["campaign", "--config", "c.yaml"], "ffr.loop.campaign"),
])
def test_missing_optional_module_exits_2(monkeypatch, capsys, argv, module):
    monkeypatch.setitem(sys.modules, module, None)
    monkeypatch.delattr(ffr, module.split(".")[1], raising=False)
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and module in err


def test_run_and_campaign_hand_over(tmp_path, monkeypatch):
    """run calls batch_runner.run_from_params(path, out_dir); campaign passes every argument on,
    options included, and returns its exit code."""
    seen = {}
    batch = types.ModuleType("ffr.loop.batch")
    batch.run_from_params = lambda path, out: seen.setdefault("run", (path, out))
    camp = types.ModuleType("ffr.loop.campaign")
    camp.main = lambda args: seen.setdefault("campaign", args) and 3
    monkeypatch.setitem(sys.modules, "ffr.loop.batch", batch)
    monkeypatch.setitem(sys.modules, "ffr.loop.campaign", camp)
    monkeypatch.setattr(ffr, "batch_runner", batch, raising=False)
    monkeypatch.setattr(ffr, "campaign", camp, raising=False)
    params = tmp_path / "p.yaml"
    params.write_text("a: 1\n")
    assert cli.main(["run", str(params), "--out", str(tmp_path / "d")]) == 0
    assert seen["run"] == (params, tmp_path / "d")
    assert cli.main(["campaign", "--grid", "g.yaml", "-n", "4"]) == 3
    assert seen["campaign"] == ["--grid", "g.yaml", "-n", "4"]
    assert cli.main(["run", str(tmp_path / "missing.yaml"), "--out", "d"]) == 2


def test_progress_bar_appears_only_for_long_projected_runs():
    """DeferredProgress opens its bar once the projected run time passes the threshold: with a
    zero threshold after the first update, never with an unreachable one."""
    import io

    from ffr.report.progress import DeferredProgress

    quiet, loud = io.StringIO(), io.StringIO()
    with DeferredProgress(100, threshold_s=1e9, probe_s=0.0, stream=quiet) as p:
        for _ in range(10):
            p.update(10)
    with DeferredProgress(100, threshold_s=0.0, probe_s=0.0, stream=loud) as p:
        for _ in range(10):
            p.update(10)
    assert quiet.getvalue() == ""
    assert "step" in loud.getvalue()
