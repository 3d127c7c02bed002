"""The layering of the ROS 2 packages, read from their source, and what their package.xml declares.

``ffr_ros`` holds what every node shares, ``ffr_bag`` the recorder, replay and bag reading, and
each node package its node. The rules, checked on every import of every module (module level,
inside functions, under ``TYPE_CHECKING``), found with ``ast`` without importing anything:

- no node package imports another node package (importing the controller must not load the plant
  and, through it, the multibody engine);
- ``ffr_ros`` imports no node package and not ``ffr_bag``; ``ffr_bag`` imports no node package;
- no import cycle among the modules of these packages;
- every project ROS package a package imports (``ffr_ros``, ``ffr_bag``, ``ffr_msgs``) is an
  ``exec_depend`` of its ``package.xml``, and so is the rosdep key of every other ROS or system
  Python package it imports (what ``rosdep install`` would otherwise leave out).

Each violation is reported with the importing module (and line) and the imported one. The
checks are plain functions; the tests at the end feed them made-up violations, so a check that
stopped finding anything would fail too.
"""
from __future__ import annotations

import ast
import re
import subprocess
import sys
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from support.import_graph import cycles  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
SHARED = 'ffr_ros'
BAGS = 'ffr_bag'
NODE_PACKAGES = ('ffr_plant_node', 'guidance_node', 'controller_node')
PYTHON_PACKAGES = (SHARED, BAGS, *NODE_PACKAGES)
# The project's ROS packages a Python module can import: the ament_python ones and the messages.
PROJECT_ROS_PACKAGES = (*PYTHON_PACKAGES, 'ffr_msgs')

# Other imported top-level names and the exec_depend (rosdep key) each needs.
ROSDEP_KEYS = {
    'rclpy': 'rclpy',
    'builtin_interfaces': 'builtin_interfaces',
    'rcl_interfaces': 'rcl_interfaces',
    'std_msgs': 'std_msgs',
    'geometry_msgs': 'geometry_msgs',
    'sensor_msgs': 'sensor_msgs',
    'rosgraph_msgs': 'rosgraph_msgs',
    'diagnostic_msgs': 'diagnostic_msgs',
    'visualization_msgs': 'visualization_msgs',
    'numpy': 'python3-numpy',
    'yaml': 'python3-yaml',
}
# Imported names with no rosdep key, installed with pip beside the ROS packages (each package.xml
# says so in a comment): the project's own library and the bag library.
PIP_ONLY = {'ffr', 'rosbags'}


@dataclass(frozen=True)
class Import:
    """One import statement's target: `module` (line `line`) imports `target` (dotted, absolute)."""

    module: str
    target: str
    line: int

    def __str__(self) -> str:
        return f'{self.module} (line {self.line}) imports {self.target}'


def top(name: str) -> str:
    return name.split('.', 1)[0]


def package_modules(package_dir: Path) -> dict[str, Path]:
    """Dotted name -> file of every module of the Python package(s) in an ament_python package."""
    modules = {}
    for path in sorted(package_dir.rglob('*.py')):
        relative = path.relative_to(package_dir)
        if relative.parts[0] in ('test', 'build', 'install') or relative.name == 'setup.py':
            continue
        parts = list(relative.with_suffix('').parts)
        if parts[-1] == '__init__':
            parts.pop()
        modules['.'.join(parts)] = path
    return modules


def imports_of(module: str, source: str, is_package: bool = False,
               known_modules: frozenset[str] | set[str] = frozenset()) -> list[Import]:
    """Every import in `source` (the module `module`), at any depth of the syntax tree.

    ``from X import a`` names the module ``X.a`` when that is one of `known_modules`, else ``X``.
    Relative imports are resolved against the module's package.
    """
    found = []
    package = module if is_package else module.rpartition('.')[0]
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [Import(module, alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split('.')
                base = '.'.join(parts[:len(parts) - (node.level - 1)] + ([node.module] if node.module else []))
            else:
                base = node.module or ''
            for alias in node.names:
                submodule = f'{base}.{alias.name}'
                found.append(Import(module, submodule if submodule in known_modules else base, node.lineno))
    return list(dict.fromkeys(found))  # `from X import a, b` names X once


def project_imports() -> tuple[dict[str, Path], list[Import]]:
    """The modules of every project Python package and all their imports."""
    modules: dict[str, Path] = {}
    for package in PYTHON_PACKAGES:
        modules.update(package_modules(REPO / package))
    known = set(modules)
    imports = []
    for name, path in modules.items():
        imports += imports_of(name, path.read_text(), path.name == '__init__.py', known)
    return modules, imports


def layering_violations(imports: list[Import]) -> list[str]:
    """Imports that break the package layering (see the module docstring)."""
    violations = []
    for imp in imports:
        source, target = top(imp.module), top(imp.target)
        if source == target:
            continue
        if source in NODE_PACKAGES and target in NODE_PACKAGES:
            violations.append(f'node package {source} imports node package {target}: {imp}')
        elif source == SHARED and target in (*NODE_PACKAGES, BAGS):
            violations.append(f'{SHARED} imports {target}: {imp}')
        elif source == BAGS and target in NODE_PACKAGES:
            violations.append(f'{BAGS} imports node package {target}: {imp}')
    return violations


def import_cycles(imports: list[Import], modules: set[str]) -> list[str]:
    """One message per import cycle among `modules` (Tarjan's strongly connected components)."""
    edges: dict[str, dict[str, Import]] = {m: {} for m in modules}
    for imp in imports:
        if imp.module in modules and imp.target in modules:
            edges[imp.module].setdefault(imp.target, imp)
    graph = {m: set(targets) for m, targets in edges.items()}
    components = cycles(graph) + [[v] for v in sorted(modules) if v in edges[v]]
    messages = []
    for component in components:
        inside = [str(edges[a][b]) for a in component for b in component if b in edges[a]]
        messages.append(f'import cycle among {", ".join(component)}: ' + '; '.join(inside))
    return messages


def exec_depends(package_xml: Path) -> set[str]:
    """The run-time dependencies a package.xml declares (exec_depend and depend)."""
    root = ElementTree.parse(package_xml).getroot()
    return {element.text.strip() for tag in ('exec_depend', 'depend') for element in root.iter(tag)}


def undeclared_project_packages(package: str, imports: list[Import], declared: set[str]) -> list[str]:
    """Imports by `package` of another project ROS package that `declared` lacks."""
    return [f'{package}/package.xml has no <exec_depend>{top(imp.target)}</exec_depend>, but {imp}'
            for imp in imports
            if top(imp.module) == package and top(imp.target) in PROJECT_ROS_PACKAGES
            and top(imp.target) != package and top(imp.target) not in declared]


def undeclared_other_packages(package: str, imports: list[Import], declared: set[str]) -> list[str]:
    """Imports by `package` of a ROS or system package whose rosdep key `declared` lacks, or of
    a package this test does not know (then say where it belongs: ROSDEP_KEYS or PIP_ONLY)."""
    problems = []
    for imp in imports:
        name = top(imp.target)
        if (top(imp.module) != package or name in PROJECT_ROS_PACKAGES or name in PIP_ONLY
                or name in sys.stdlib_module_names):
            continue
        key = ROSDEP_KEYS.get(name)
        if key is None:
            problems.append(f'{imp}: {name} is neither in ROSDEP_KEYS nor in PIP_ONLY of this test')
        elif key not in declared:
            problems.append(f'{package}/package.xml has no <exec_depend>{key}</exec_depend>, but {imp}')
    return problems


@pytest.fixture(scope='module')
def project():
    return project_imports()


def test_every_package_has_the_files_of_an_ament_python_package():
    for package in PYTHON_PACKAGES:
        root = REPO / package
        for name in ('setup.py', 'setup.cfg', 'package.xml', f'resource/{package}', f'{package}/__init__.py'):
            assert (root / name).is_file(), f'{package}: {name} is missing'
        xml = ElementTree.parse(root / 'package.xml').getroot()
        assert xml.findtext('name') == package
        assert xml.findtext('export/build_type') == 'ament_python', package
        assert f"package_name = '{package}'" in (root / 'setup.py').read_text()
        assert f'$base/lib/{package}' in (root / 'setup.cfg').read_text()


def test_the_venv_rule_installs_every_ament_python_package():
    """mk/ros.mk installs every top-level ament_python package (its stamp depends on their files)."""
    found = {path.parent.name for path in REPO.glob('*/package.xml')
             if ElementTree.parse(path).getroot().findtext('export/build_type') == 'ament_python'}
    assert found == set(PYTHON_PACKAGES)
    match = re.search(r'^ROS_PY_PACKAGES := (.+)$', (REPO / 'mk' / 'ros.mk').read_text(), re.MULTILINE)
    assert match, 'mk/ros.mk: no ROS_PY_PACKAGES line'
    assert set(match.group(1).split()) == found


def test_the_walk_finds_the_modules_and_their_imports(project):
    modules, imports = project
    assert {'ffr_ros.wire', 'ffr_ros.topics', 'ffr_bag.recorder', 'ffr_plant_node.plant_node',
            'guidance_node.guidance_node', 'controller_node.controller_node'} <= set(modules)
    assert 'ffr_bag.recorder' in {i.target for i in imports if i.module == 'ffr_bag.replay'}
    # wire imports its message classes inside functions; convert its types under TYPE_CHECKING.
    assert 'ffr_msgs.msg' in {i.target for i in imports if i.module == 'ffr_ros.wire'}
    assert 'ffr_ros.wire' in {i.target for i in imports if i.module == 'ffr_ros.convert'}


def test_no_package_imports_across_the_layering(project):
    _, imports = project
    violations = layering_violations(imports)
    assert not violations, '\n'.join(violations)


def test_no_import_cycle_among_the_modules(project):
    modules, imports = project
    cycles = import_cycles(imports, set(modules))
    assert not cycles, '\n'.join(cycles)


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_package_xml_declares_every_project_package_it_imports(project, package):
    _, imports = project
    missing = undeclared_project_packages(package, imports, exec_depends(REPO / package / 'package.xml'))
    assert not missing, '\n'.join(missing)


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_package_xml_declares_every_ros_and_system_package_it_imports(project, package):
    _, imports = project
    missing = undeclared_other_packages(package, imports, exec_depends(REPO / package / 'package.xml'))
    assert not missing, '\n'.join(missing)


def test_importing_guidance_and_controller_loads_no_plant_node_and_no_bag_code(tmp_path):
    """What the source says holds at run time too (nothing imports the plant behind our back).

    Run outside the repository: from its root, a package's source folder shadows the installed
    package (see test_reference_preview._node_class).
    """
    code = ('import sys, guidance_node.guidance_node, controller_node.controller_node, ffr_ros.processes; '
            "print(sorted({m.split('.')[0] for m in sys.modules if m.startswith(('ffr_', 'guidance', 'controller'))}))")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=120, check=True,
                         cwd=tmp_path)
    assert out.stdout.strip() == str(sorted(['controller_node', 'ffr_msgs', 'ffr_ros', 'guidance_node']))


# -- the checks themselves find violations -----------------------------------------------------

def test_the_walk_sees_function_level_type_checking_and_relative_imports():
    source = '\n'.join([
        'from __future__ import annotations',
        'from typing import TYPE_CHECKING',
        'from . import wire',
        'if TYPE_CHECKING:',
        '    from ffr_bag.bag_io import BagMessage',
        'def f():',
        '    import ffr_plant_node.plant_node',
        '    from .stamps import NS_PER_S',
    ])
    found = imports_of('ffr_ros.convert', source, known_modules={'ffr_ros.wire'})
    assert {(i.target, i.line) for i in found} >= {
        ('ffr_ros.wire', 3), ('ffr_bag.bag_io', 5), ('ffr_plant_node.plant_node', 7), ('ffr_ros.stamps', 8)}


@pytest.mark.parametrize('module, target, words', [
    ('controller_node.controller_node', 'ffr_plant_node.wire', 'node package controller_node imports node package ffr_plant_node'),
    ('guidance_node.guidance_node', 'controller_node', 'node package guidance_node imports node package controller_node'),
    ('ffr_ros.responder_main', 'ffr_plant_node.plant_node', 'ffr_ros imports ffr_plant_node'),
    ('ffr_ros.convert', 'ffr_bag.bag_io', 'ffr_ros imports ffr_bag'),
    ('ffr_bag.run_support', 'ffr_plant_node.plant_node', 'ffr_bag imports node package ffr_plant_node'),
])
def test_a_layering_violation_names_both_modules(module, target, words):
    violations = layering_violations([Import(module, target, 12)])
    assert violations == [f'{words}: {module} (line 12) imports {target}']


def test_allowed_imports_are_no_violation():
    allowed = [Import('controller_node.controller_node', 'ffr_ros.wire', 1),
               Import('ffr_bag.replay', 'ffr_ros.qos', 1), Import('ffr_plant_node.plant_node', 'ffr_ros', 1),
               Import('ffr_ros.convert', 'ffr_msgs.msg', 1), Import('ffr_ros.qos', 'ffr_ros.stamps', 1)]
    assert layering_violations(allowed) == []


def test_an_import_cycle_is_found_and_named():
    modules = {'ffr_ros.a', 'ffr_ros.b', 'ffr_ros.c', 'ffr_ros.d'}
    imports = [Import('ffr_ros.a', 'ffr_ros.b', 3), Import('ffr_ros.b', 'ffr_ros.c', 4),
               Import('ffr_ros.c', 'ffr_ros.a', 5), Import('ffr_ros.d', 'ffr_ros.a', 6),
               Import('ffr_ros.d', 'ffr_ros.d', 7)]
    cycles = import_cycles(imports, modules)
    assert len(cycles) == 2
    assert 'ffr_ros.a, ffr_ros.b, ffr_ros.c' in cycles[0] or 'ffr_ros.a, ffr_ros.b, ffr_ros.c' in cycles[1]
    assert any('ffr_ros.c (line 5) imports ffr_ros.a' in c for c in cycles)
    assert any('ffr_ros.d (line 7) imports ffr_ros.d' in c for c in cycles)
    assert import_cycles(imports[:2] + imports[3:4], modules) == []


def test_an_undeclared_dependency_is_named():
    imports = [Import('guidance_node.guidance_node', 'ffr_ros.wire', 33),
               Import('guidance_node.guidance_node', 'ffr_msgs.msg', 31),
               Import('guidance_node.guidance_node', 'numpy', 20),
               Import('guidance_node.guidance_node', 'scipy.linalg', 21),
               Import('guidance_node.guidance_node', 'json', 22)]
    declared = {'rclpy', 'ffr_msgs'}
    assert undeclared_project_packages('guidance_node', imports, declared) == [
        'guidance_node/package.xml has no <exec_depend>ffr_ros</exec_depend>, '
        'but guidance_node.guidance_node (line 33) imports ffr_ros.wire']
    assert undeclared_other_packages('guidance_node', imports, declared) == [
        'guidance_node/package.xml has no <exec_depend>python3-numpy</exec_depend>, '
        'but guidance_node.guidance_node (line 20) imports numpy',
        'guidance_node.guidance_node (line 21) imports scipy.linalg: scipy is neither in ROSDEP_KEYS '
        'nor in PIP_ONLY of this test']
    assert undeclared_project_packages('guidance_node', imports, declared | {'ffr_ros'}) == []
