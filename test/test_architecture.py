"""The layout keeps its promises: no import cycle, and the controller does not load the engine.

The import graph is read from the source (``support/import_graph.py``: module-level and
function-level imports alike), so a cycle hidden in a lazy import fails here too.
"""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from support.import_graph import cycles, import_graph  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PY = ROOT / ".venv" / "bin" / "python"
ROS_PACKAGES = [p.parent.name for p in sorted(ROOT.glob("*/package.xml")) if (p.parent / "setup.py").is_file()]


def test_no_import_cycle_in_the_library():
    graph = import_graph(ROOT / "src", ["ffr"])
    assert len(graph) > 40
    assert cycles(graph) == []


def test_no_import_cycle_in_the_ros_packages():
    graph: dict[str, set[str]] = {}
    for package in ROS_PACKAGES:
        graph.update(import_graph(ROOT / package, [package]))
    assert cycles(graph) == []


def test_cycle_detector_finds_a_cycle(tmp_path):
    """Negative control: two modules importing each other inside functions are a cycle."""
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("def f():\n    from pkg import b\n")
    (pkg / "b.py").write_text("from .a import f\n")
    assert cycles(import_graph(tmp_path, ["pkg"])) == [["pkg.a", "pkg.b"]]


def test_schema_imports_nothing_heavy():
    """The schema is read by the nodes and the shell scripts: plain Python, no numpy."""
    code = ("import sys, json; import ffr.schema.scenario, ffr.schema.model, ffr.schema.yaml_files; "
            "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in ('numpy', 'scipy', 'numba'))))")
    out = subprocess.run([str(PY), "-c", code], capture_output=True, text=True, timeout=120, cwd="/")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []


def test_controller_node_imports_no_engine_module():
    """Importing the controller node must not load the multibody engine, the models or numba."""
    code = ("import sys, json; import controller_node.controller_node; "
            "print(json.dumps(sorted(m for m in sys.modules if m.startswith(('ffr.engine', 'ffr.models', "
            "'ffr.plant.flexible', 'ffr.plant.rigid', 'ffr_plant_node', 'numba')) or m == 'numba')))")
    out = subprocess.run([str(PY), "-c", code], capture_output=True, text=True, timeout=120, cwd="/")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []


def test_installed_package_ships_the_builtin_models(tmp_path):
    """A non-editable install (here into a target folder, ahead of the editable source on the path)
    lists and simulates the built-in models from its package data alone."""
    site = tmp_path / "site"
    # a copy of the package sources, so the build folder never lands in the repository
    project = tmp_path / "project"
    shutil.copytree(ROOT / "src", project / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    shutil.copy(ROOT / "pyproject.toml", project / "pyproject.toml")
    build = subprocess.run([str(PY), "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                            "--target", str(site), str(project)], capture_output=True, text=True, timeout=600)
    assert build.returncode == 0, build.stderr[-2000:]
    # The kernels run as plain Python here: numba compiling them anew for this install took 60 s
    # (160 s on the loaded machine) and proves nothing about package data; every other test runs
    # them compiled.
    env = {"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "NUMBA_DISABLE_JIT": "1"}
    code = ("import sys, ffr; from ffr.cli import main; print(ffr.__file__); "
            "sys.exit(main(['list']) or main(['simulate', 'rigid_body', '--t-end', '0.05', '--out', 'out']))")
    run = subprocess.run([str(PY), "-c", code], capture_output=True, text=True, timeout=600, cwd=tmp_path, env=env)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.splitlines()[0].startswith(str(site))
    for name in ("cantilever", "chaser", "stack", "rigid_body"):
        assert name in run.stdout
    assert (tmp_path / "out" / "trajectory.npz").is_file()
