"""Read a multibody model from a YAML file and build it with the `MultibodySystem` builder.

The file format is documented in ``params/models/README.md``. Every problem in a file raises
:class:`ModelFileError` whose message names the file, the key path (``bodies[1].section``), the
bad value and what is allowed, so a user can fix the file without reading this code.

A file whose top level has ``template: satellite`` is handed to
``ffr.models.satellites.build_from_spec``; this module still reads the keys every model shares
(name, description, integrator, t_end, outputs).
"""
from __future__ import annotations

import copy
import dataclasses
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np


from ffr.engine.beam_element import BeamSection, SectionError
from ffr.engine.multibody import INERTIA_OPTIONS, ModelError, MultibodySystem
from ffr.geometry.rotations import rotation_about
from ffr.engine.simulation import IntegratorSettings, Simulation, rigid_velocity
from ffr.engine.time_functions import KINDS, TimeFunction, TimeFunctionError
from ffr.errors import ModelFileError, ParameterError
from ffr.schema import model as model_schema
from ffr.schema.keys import Section
from ffr.schema.yaml_files import load_yaml_file
from ffr.models import satellites

__all__ = [
    "ModelFileError",
    "LoadedModel",
    "load_model",
    "models_dir",
    "available_models",
    "resolve_model_path",
    "parse_number",
]

TEMPLATES = ("satellite",)
BODY_TYPES = ("beam", "beam_chain")
SECTION_SHAPES = ("circle", "square", "properties")
FIX_WORDS = ("all", "translation", "rotation")
FIX_COMPONENTS = ("x", "y", "z", "rx", "ry", "rz")
JOINT_TYPES = ("spherical",)
LOAD_FRAMES = ("inertial", "node")
DEFAULT_T_END = 10.0



@dataclass
class LoadedModel:
    """A model read from a file: the builder, integrator settings and what to report."""

    system: MultibodySystem
    settings: IntegratorSettings
    t_end: float
    track_node: int
    name: str
    source_path: Path
    description: str = ""
    info: dict = field(default_factory=dict)

    def simulation(self) -> Simulation:
        """Compile the system and start a simulation at its initial state."""
        return Simulation(self.system.compile(), self.settings, track_node=self.track_node)


# -- locating files ---------------------------------------------------------------------------
def models_dir() -> Path:
    """The directory of the built-in models: ``ffr/models/builtin``, shipped as package data, so
    an installed package (editable or not) finds them without the repository."""
    return Path(__file__).resolve().parent / "builtin"


def available_models() -> list[str]:
    """Names of the built-in models (file stems in :func:`models_dir`)."""
    d = models_dir()
    return sorted(p.stem for p in d.glob("*.yaml")) if d.is_dir() else []


def resolve_model_path(name_or_path: str | Path) -> Path:
    """A path to an existing file, or a built-in model name resolved in :func:`models_dir`."""
    p = Path(name_or_path)
    if p.is_file():
        return p.resolve()
    text = str(name_or_path)
    looks_like_path = p.suffix in (".yaml", ".yml") or "/" in text or "\\" in text
    if not looks_like_path:
        candidate = models_dir() / f"{text}.yaml"
        if candidate.is_file():
            return candidate
    raise ModelFileError(
        f"model {text!r} is neither an existing file nor a built-in model; "
        f"built-in models: {available_models()} (in {models_dir()})")


# -- YAML reading -----------------------------------------------------------------------------
def read_yaml(path: Path) -> dict:
    """The top-level mapping of a model file, read as ROS reads parameter files
    (``ffr.schema.yaml_files``: numbers like ``2.0e11`` are floats; a key given twice, a binary
    or non-UTF-8 file is refused)."""
    data = load_yaml_file(path, ModelFileError, "model file")
    if not isinstance(data, dict):
        raise ModelFileError(f"{path}: the top level must be a mapping of keys, got {type(data).__name__}")
    return data


def merge_overrides(spec: dict, overrides: dict | None) -> dict:
    """Deep copy of `spec` with `overrides` merged in: mappings merge key by key, anything else
    replaces; a dotted key ``"integrator.dt"`` is the nested key ``integrator: {dt: ...}``."""
    out = copy.deepcopy(spec)
    for key, value in (overrides or {}).items():
        parts = str(key).split(".")
        target = out
        for p in parts[:-1]:
            if not isinstance(target.get(p), dict):
                target[p] = {}
            target = target[p]
        last = parts[-1]
        if isinstance(value, dict) and isinstance(target.get(last), dict):
            target[last] = merge_overrides(target[last], value)
        else:
            target[last] = copy.deepcopy(value)
    return out


# -- value checking ---------------------------------------------------------------------------
def parse_number(value: Any) -> float | None:
    """A float from a YAML number (int or float, as the loader typed it); None for anything else
    (booleans and strings included: a quoted number is a string in ROS's parameter files too)."""
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float, np.integer, np.floating)):
        return float(value)
    return None


class _Reader:
    """Checks values of one file and raises ModelFileError with the file and key path."""

    def __init__(self, source: Path) -> None:
        self.source = source

    def fail(self, path: str, problem: str) -> ModelFileError:
        return ModelFileError(f"{self.source}: {path}: {problem}")

    def mapping(self, value: Any, path: str, allowed: tuple[str, ...] | Section,
                required: tuple[str, ...] | None = None) -> dict:
        """`value` as a mapping whose keys are `allowed` (a schema Section: its keys and, unless
        `required` is given, its required keys)."""
        if isinstance(allowed, Section):
            if required is None:
                required = model_schema.required(allowed)
            allowed = allowed.names
        required = required or ()
        if not isinstance(value, dict):
            raise self.fail(path, f"must be a mapping with keys from {list(allowed)}, got {value!r}")
        unknown = [k for k in value if k not in allowed]
        if unknown:
            raise self.fail(f"{path}.{unknown[0]}" if path else str(unknown[0]),
                            f"unknown key {unknown[0]!r}; allowed keys: {list(allowed)}")
        missing = [k for k in required if k not in value]
        if missing:
            raise self.fail(path or "(top level)", f"missing required key {missing[0]!r}; "
                                                   f"required keys: {list(required)}")
        return value

    def key(self, section: Section, name: str, value: Any, path: str) -> Any:
        """`value` of the schema key `section[name]` checked (type and range), at `path`."""
        try:
            return section[name].check(value, path)
        except ParameterError as error:
            raise ModelFileError(f"{self.source}: {error}") from None

    def sequence(self, value: Any, path: str) -> list:
        if value is None:
            return []
        if not isinstance(value, list):
            raise self.fail(path, f"must be a list, got {value!r}")
        return value

    def number(self, value: Any, path: str, *, minimum: float | None = None,
               strictly_positive: bool = False, allow_inf: bool = False) -> float:
        x = parse_number(value)
        if x is None or math.isnan(x):
            raise self.fail(path, f"{value!r} is not a number")
        if math.isinf(x) and not allow_inf:
            raise self.fail(path, f"{value!r} must be finite")
        if strictly_positive and not x > 0:
            raise self.fail(path, f"{value!r} must be > 0")
        if minimum is not None and x < minimum:
            raise self.fail(path, f"{value!r} must be >= {minimum}")
        return x

    def integer(self, value: Any, path: str, minimum: int = 0) -> int:
        x = parse_number(value)
        if x is None or not math.isfinite(x) or x != int(x):
            raise self.fail(path, f"{value!r} is not an integer")
        if x < minimum:
            raise self.fail(path, f"{value!r} must be an integer >= {minimum}")
        return int(x)

    def string(self, value: Any, path: str) -> str:
        if isinstance(value, bool):
            raise self.fail(path, f"{value!r} is a YAML boolean (yes/no/on/off are booleans in YAML 1.1): "
                                  "quote it to make it a name")
        if not isinstance(value, str) or not value:
            raise self.fail(path, f"{value!r} must be a non-empty string")
        return value

    def choice(self, value: Any, path: str, allowed: tuple[str, ...]) -> str:
        if value not in allowed:
            raise self.fail(path, f"{value!r} is not allowed; allowed values: {list(allowed)}")
        return value

    def boolean(self, value: Any, path: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(path, f"{value!r} must be true or false")
        return value

    def vector(self, value: Any, path: str, n: int = 3, *, nonzero: bool = False) -> np.ndarray:
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise self.fail(path, f"{value!r} must be a list of {n} numbers")
        v = np.array([self.number(c, f"{path}[{i}]") for i, c in enumerate(value)])
        if nonzero and not np.any(v):
            raise self.fail(path, f"{value!r} must not be the zero vector")
        return v

    def matrix3(self, value: Any, path: str) -> np.ndarray:
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            raise self.fail(path, f"{value!r} must be a 3x3 matrix (a list of 3 rows of 3 numbers)")
        return np.array([self.vector(row, f"{path}[{i}]") for i, row in enumerate(value)])


# -- the builder ------------------------------------------------------------------------------
class _ModelBuilder:
    """Maps the checked YAML spec onto `MultibodySystem` calls."""

    def __init__(self, spec: dict, source: Path) -> None:
        self.spec = spec
        self.r = _Reader(source)
        self.sections: dict[str, BeamSection] = {}
        self.system: MultibodySystem | None = None
        # node name -> (master node name, its position): a node rigidly linked to another
        self.linked: dict[str, tuple[str, np.ndarray]] = {}

    # helpers that turn builder errors into file errors at the item's key path
    def _call(self, path: str, fn, *args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except ModelFileError:
            raise
        except (ModelError, SectionError, TimeFunctionError, ValueError) as exc:
            raise self.r.fail(path, str(exc)) from None

    def node(self, value: Any, path: str) -> int:
        """Index of a node named in the file."""
        known = [n.name for n in self.system.nodes]
        if isinstance(value, bool):
            raise self.r.fail(path, f"{value!r} is a YAML boolean (yes/no/on/off are booleans in YAML "
                                    f"1.1): quote the node name; known nodes: {known}")
        if value in self.linked:
            master = self.linked[value][0]
            raise self.r.fail(path, f"node {value!r} is rigidly linked to {master!r} (links): only a beam may end "
                                    f"there; put masses, loads and constraints on {master!r} (a rigid body takes "
                                    "an offset)")
        if value not in known:
            raise self.r.fail(path, f"node {value!r} is not defined under 'nodes'; known nodes: {known}")
        return known.index(value)

    def function(self, value: Any, path: str) -> TimeFunction:
        """A time function: a number (constant) or {kind: ..., <parameters>}."""
        if parse_number(value) is not None:
            return TimeFunction.constant(self.r.number(value, path))
        if not isinstance(value, dict):
            raise self.r.fail(path, f"{value!r} must be a number or a mapping {{kind: ..., ...}} with "
                                    f"kind one of {sorted(KINDS)}")
        if "kind" not in value:
            raise self.r.fail(path, f"missing key 'kind'; allowed kinds: {sorted(KINDS)}")
        kind = self.r.choice(value["kind"], f"{path}.kind", tuple(sorted(KINDS)))
        names = KINDS[kind][1]
        self.r.mapping(value, path, ("kind",) + names)
        params = {k: self.r.number(v, f"{path}.{k}") for k, v in value.items() if k != "kind"}
        return self._call(path, TimeFunction, kind, params)

    # top level
    def build(self) -> tuple[MultibodySystem, IntegratorSettings, float, int]:
        r, spec = self.r, self.spec
        r.mapping(spec, "", model_schema.TOP_LEVEL, ())
        if "template" in spec:
            raise r.fail("template", f"{spec['template']!r} is not allowed; allowed values: {list(TEMPLATES)}")
        inertia = r.choice(spec.get("inertia", "consistent"), "inertia", INERTIA_OPTIONS)
        self.system = MultibodySystem(inertia=inertia)
        for key in ("name", "description"):
            if key in spec:
                r.string(spec[key], key)
        settings = read_settings(r, spec)
        t_end = read_t_end(r, spec)
        self._sections(spec.get("sections"))
        self._links(spec.get("links"))
        self._nodes(spec.get("nodes"))
        self._bodies(spec.get("bodies"))
        self._masses(spec.get("masses"))
        self._joints(spec.get("joints"))
        self._constraints(spec.get("constraints"))
        self._prescribed(spec.get("prescribed"))
        self._loads(spec.get("loads"))
        self._initial(spec.get("initial"))
        track = read_track_node(r, spec, self.system, default=self._default_track_node())
        return self.system, settings, t_end, track

    def _default_track_node(self) -> int:
        """The first node whose rotation is not fully fixed or prescribed, else node 0."""
        sys = self.system
        prescribed_rot = {p.node for p in sys.prescribed if p.kind == "rotation"}
        for i in range(len(sys.nodes)):
            if i in prescribed_rot:
                continue
            if not all((i, c) in sys.fixed for c in range(3, 6)):
                return i
        return 0

    def _sections(self, value: Any) -> None:
        if value is None:
            return
        if not isinstance(value, dict):
            raise self.r.fail("sections", f"must be a mapping of section name -> properties, got {value!r}")
        for name, sec in value.items():
            path = f"sections.{name}"
            if not isinstance(sec, dict):
                raise self.r.fail(path, f"must be a mapping of section properties, got {sec!r}")
            shape = self.r.choice(sec.get("shape", "properties"), f"{path}.shape", SECTION_SHAPES)
            self.sections[str(name)] = self._section(sec, path, shape)

    def _section(self, sec: dict, path: str, shape: str) -> BeamSection:
        r = self.r
        if shape == "circle":
            schema = model_schema.SECTION_CIRCLE
            r.mapping(sec, path, schema)
            geometry = {"radius": r.key(schema, "radius", sec["radius"], f"{path}.radius")}
            build = BeamSection.solid_circle
        elif shape == "square":
            schema = model_schema.SECTION_SQUARE
            r.mapping(sec, path, schema)
            geometry = {"side": r.key(schema, "side", sec["side"], f"{path}.side")}
            build = BeamSection.solid_square
        else:
            schema = model_schema.SECTION_PROPERTIES
            r.mapping(sec, path, schema)
            geometry = {k: r.key(schema, k, sec[k], f"{path}.{k}")
                        for k in ("A", "Iy", "Iz", "J", "shear_area_y", "shear_area_z") if k in sec}
            build = BeamSection.from_properties
        material = {
            "E": r.key(schema, "E", sec["E"], f"{path}.E"),
            "rho": r.key(schema, "rho", sec["rho"], f"{path}.rho"),
            "poisson": r.key(schema, "poisson", sec.get("poisson", schema["poisson"].default), f"{path}.poisson"),
        }
        if "timoshenko" in sec:
            material["timoshenko"] = r.key(schema, "timoshenko", sec["timoshenko"], f"{path}.timoshenko")
        for key in ("shear_coefficient", "J"):
            if key in sec and shape != "properties":
                material[key] = r.key(schema, key, sec[key], f"{path}.{key}")
        return self._call(path, build, **geometry, **material)

    def _links(self, value: Any) -> None:
        """Read `links` (follower -> master names); positions are filled in by _nodes."""
        self._link_to: dict[str, str] = {}
        for i, item in enumerate(self.r.sequence(value, "links")):
            path = f"links[{i}]"
            self.r.mapping(item, path, model_schema.LINK)
            follower = self.r.string(item["node"], f"{path}.node")
            master = self.r.string(item["to"], f"{path}.to")
            if follower == master or follower in self._link_to:
                raise self.r.fail(path, f"{follower!r} is linked twice or to itself")
            self._link_to[follower] = master

    def _nodes(self, value: Any) -> None:
        items = self.r.sequence(value, "nodes")
        if not items:
            raise self.r.fail("nodes", "the model needs at least one node")
        followers: dict[str, tuple[str, np.ndarray]] = {}
        for i, item in enumerate(items):
            path = f"nodes[{i}]"
            self.r.mapping(item, path, model_schema.NODE)
            name = self.r.string(item["name"], f"{path}.name")
            pos = np.array(self.r.key(model_schema.NODE, "position", item["position"], f"{path}.position"))
            rot = self._rotation(item["rotation"], f"{path}.rotation") if "rotation" in item else None
            if name in self._link_to:
                # a linked node has no coordinates of its own: it is a point of its master
                followers[name] = (path, pos)
                continue
            self._call(path, self.system.add_node, name, pos, rot)
        known = [n.name for n in self.system.nodes]
        for follower, master in self._link_to.items():
            if follower not in followers:
                raise self.r.fail("links", f"linked node {follower!r} is not defined under 'nodes'")
            if master not in known:
                raise self.r.fail("links", f"{follower!r} is linked to {master!r}, which is not a node with "
                                           f"coordinates of its own; known nodes: {known}")
            self.linked[follower] = (master, followers[follower][1])

    def _beam_point(self, value: Any, path: str) -> tuple[int, np.ndarray | None]:
        """A beam's end: (node index, offset from it) for a linked node, (index, None) otherwise."""
        if isinstance(value, str) and value in self.linked:
            master, position = self.linked[value]
            m = self.node(master, path)
            return m, position - self.system.nodes[m].position
        return self.node(value, path), None

    def _rotation(self, value: Any, path: str) -> np.ndarray:
        if isinstance(value, dict):
            self.r.mapping(value, path, ("axis", "angle"), ("axis", "angle"))
            axis = self.r.vector(value["axis"], f"{path}.axis", nonzero=True)
            return rotation_about(axis, self.r.number(value["angle"], f"{path}.angle"))
        R = self.r.matrix3(value, path)
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
            raise self.r.fail(path, f"{value!r} is not a proper rotation matrix (R^T R = I, det R = +1)")
        return R

    def _section_ref(self, value: Any, path: str) -> BeamSection:
        if value not in self.sections:
            raise self.r.fail(path, f"{value!r} is not a section defined under 'sections'; "
                                    f"defined sections: {sorted(self.sections)}")
        return self.sections[value]

    def _bodies(self, value: Any) -> None:
        for i, item in enumerate(self.r.sequence(value, "bodies")):
            path = f"bodies[{i}]"
            if not isinstance(item, dict):
                raise self.r.fail(path, f"must be a mapping, got {item!r}")
            kind = self.r.choice(item.get("type", "beam"), f"{path}.type", BODY_TYPES)
            if kind == "beam":
                self._beam(item, path)
            else:
                self._beam_chain(item, path)

    def _beam_options(self, item: dict, path: str) -> dict:
        r = self.r
        opts: dict[str, Any] = {}
        if "elements_per_segment" in item:
            opts["elements_per_segment"] = r.key(model_schema.BEAM, "elements_per_segment",
                                                 item["elements_per_segment"], f"{path}.elements_per_segment")
        if "modes" in item:
            opts["n_modes"] = r.key(model_schema.BEAM, "modes", item["modes"], f"{path}.modes")
        if "up" in item:
            opts["up"] = r.vector(item["up"], f"{path}.up", nonzero=True)
        if "damping" in item:
            d = r.mapping(item["damping"], f"{path}.damping", model_schema.DAMPING)
            opts["damping"] = tuple(r.key(model_schema.DAMPING, k, d.get(k, 0.0), f"{path}.damping.{k}")
                                    for k in ("alpha", "beta"))
        if "modal_damping" in item:
            opts["modal_damping"] = r.key(model_schema.BEAM, "modal_damping", item["modal_damping"],
                                          f"{path}.modal_damping")
        if "inertia" in item:
            opts["inertia"] = r.choice(item["inertia"], f"{path}.inertia", INERTIA_OPTIONS)
        if "rotary_inertia" in item:
            opts["rotary_inertia"] = r.key(model_schema.BEAM, "rotary_inertia", item["rotary_inertia"],
                                           f"{path}.rotary_inertia")
        return opts

    def _beam(self, item: dict, path: str) -> None:
        r = self.r
        r.mapping(item, path, model_schema.BEAM)
        name = r.string(item["name"], f"{path}.name")
        nodes = r.sequence(item["nodes"], f"{path}.nodes")
        if len(nodes) < 2:
            raise r.fail(f"{path}.nodes", f"{nodes!r} must list at least 2 nodes")
        points = [self._beam_point(n, f"{path}.nodes[{j}]") for j, n in enumerate(nodes)]
        idx = [k for k, _ in points]
        if len(set(idx)) != len(idx):
            raise r.fail(f"{path}.nodes", f"{nodes!r} lists a node twice (a linked node counts as its master)")
        section = self._section_ref(item["section"], f"{path}.section")
        opts = self._beam_options(item, path)
        offsets = {j: d for j, (_, d) in enumerate(points) if d is not None}
        if offsets:
            opts["offsets"] = offsets
        if "frame" in item:
            opts["frame"] = self._frame(item["frame"], f"{path}.frame", nodes, idx)
        self._call(path, self.system.add_beam_body, name, idx, section, **opts)

    def _frame(self, value: Any, path: str, names: list, idx: list[int]) -> int:
        """The floating-frame node: a position in the body's node list or one of its node names."""
        if isinstance(value, str) and value in names:
            return names.index(value)
        if isinstance(value, int) and not isinstance(value, bool) and 0 <= value < len(idx):
            return value
        raise self.r.fail(path, f"{value!r} must be a position 0..{len(idx) - 1} in the body's node list "
                                f"or one of its nodes {names}")

    def _beam_chain(self, item: dict, path: str) -> None:
        """N two-node beam bodies from nodes[0] to nodes[1], with new nodes <name>_1..<name>_{N-1}."""
        r = self.r
        r.mapping(item, path, model_schema.BEAM_CHAIN)
        name = r.string(item["name"], f"{path}.name")
        nodes = r.sequence(item["nodes"], f"{path}.nodes")
        if len(nodes) != 2:
            raise r.fail(f"{path}.nodes", f"{nodes!r} must list exactly 2 nodes (root and tip of the chain)")
        (a, da), (b, db) = (self._beam_point(n, f"{path}.nodes[{j}]") for j, n in enumerate(nodes))
        if a == b:
            raise r.fail(f"{path}.nodes", f"{nodes!r}: root and tip must be different nodes")
        n_el = r.key(model_schema.BEAM_CHAIN, "elements", item["elements"], f"{path}.elements")
        section = self._section_ref(item["section"], f"{path}.section")
        opts = self._beam_options(item, path)
        sys = self.system
        xa = sys.nodes[a].position + (da if da is not None else 0.0)
        xb = sys.nodes[b].position + (db if db is not None else 0.0)
        if np.linalg.norm(xb - xa) == 0.0:
            raise r.fail(f"{path}.nodes", f"{nodes!r}: root and tip are at the same position")
        chain = [a]
        for k in range(1, n_el):
            # interior nodes take the root node's orientation
            chain.append(self._call(path, sys.add_node, f"{name}_{k}", xa + (xb - xa) * k / n_el,
                                    sys.nodes[a].rotation.copy()))
        chain.append(b)
        for k in range(n_el):
            ends = {}
            if k == 0 and da is not None:
                ends[0] = da
            if k == n_el - 1 and db is not None:
                ends[1] = db
            self._call(path, sys.add_beam_body, f"{name}_{k + 1}", [chain[k], chain[k + 1]], section,
                       **opts, **({"offsets": ends} if ends else {}))

    def _masses(self, value: Any) -> None:
        r = self.r
        for i, item in enumerate(r.sequence(value, "masses")):
            path = f"masses[{i}]"
            r.mapping(item, path, model_schema.MASS)
            node = self.node(item["node"], f"{path}.node")
            label = r.string(item["name"], f"{path}.name") if "name" in item else ""
            raw = item["mass"]
            if "inertia" in item:
                mass = r.key(model_schema.MASS, "mass", raw, f"{path}.mass")
                if isinstance(mass, list):
                    raise r.fail(f"{path}.mass", f"{raw!r}: a rigid body (with inertia) has one mass")
                J = item["inertia"]
                if isinstance(J, list) and len(J) == 3 and all(not isinstance(c, list) for c in J):
                    J = np.diag(r.vector(J, f"{path}.inertia"))
                else:
                    J = r.matrix3(J, f"{path}.inertia")
                if not np.allclose(J, J.T) or np.any(np.linalg.eigvalsh(J) < -1e-12):
                    raise r.fail(f"{path}.inertia", f"{item['inertia']!r} must be a symmetric positive "
                                                    "semi-definite inertia tensor")
                offset = r.key(model_schema.MASS, "offset", item.get("offset", [0.0, 0.0, 0.0]), f"{path}.offset")
                self._call(path, self.system.add_rigid_body, node, mass, J, name=label, offset=offset)
            else:
                if "offset" in item:
                    raise r.fail(f"{path}.offset", f"{item['offset']!r}: an offset needs a rigid body (give its "
                                                   "inertia about the centre of mass); a point mass sits on its node")
                if isinstance(raw, list):
                    m = r.vector(raw, f"{path}.mass")
                    if np.any(m < 0):
                        raise r.fail(f"{path}.mass", f"{raw!r}: every per-axis mass must be >= 0")
                else:
                    m = r.number(raw, f"{path}.mass", minimum=0.0)
                self._call(path, self.system.add_point_mass, node, m, name=label)

    def _joints(self, value: Any) -> None:
        r = self.r
        for i, item in enumerate(r.sequence(value, "joints")):
            path = f"joints[{i}]"
            r.mapping(item, path, model_schema.JOINT)
            if item["type"] == "rigid":
                raise r.fail(f"{path}.type", "'rigid' is not a joint type here: a rigid joint is one node "
                                             f"listed by both bodies; allowed values: {list(JOINT_TYPES)}")
            r.choice(item["type"], f"{path}.type", JOINT_TYPES)
            nodes = r.sequence(item["nodes"], f"{path}.nodes")
            if len(nodes) != 2:
                raise r.fail(f"{path}.nodes", f"{nodes!r} must list exactly 2 nodes [master, follower]")
            master, follower = (self.node(n, f"{path}.nodes[{j}]") for j, n in enumerate(nodes))
            self._call(path, self.system.share_position, follower, master)

    def _constraints(self, value: Any) -> None:
        r = self.r
        for i, item in enumerate(r.sequence(value, "constraints")):
            path = f"constraints[{i}]"
            r.mapping(item, path, model_schema.CONSTRAINT)
            node = self.node(item["node"], f"{path}.node")
            fix = item["fix"]
            if isinstance(fix, list):
                if not fix:
                    raise r.fail(f"{path}.fix", f"an empty list fixes nothing; use components from "
                                                f"{list(FIX_COMPONENTS)}")
                for j, c in enumerate(fix):
                    r.choice(c, f"{path}.fix[{j}]", FIX_COMPONENTS)
            else:
                if fix not in FIX_WORDS:
                    raise r.fail(f"{path}.fix", f"{fix!r} is not allowed; allowed: {list(FIX_WORDS)} or a "
                                                f"list of components from {list(FIX_COMPONENTS)}")
            self._call(path, self.system.fix, node, fix)

    def _prescribed(self, value: Any) -> None:
        r = self.r
        for i, item in enumerate(r.sequence(value, "prescribed")):
            path = f"prescribed[{i}]"
            r.mapping(item, path, model_schema.PRESCRIBED)
            node = self.node(item["node"], f"{path}.node")
            which = [k for k in ("rotation", "translation") if k in item]
            if len(which) != 1:
                raise r.fail(path, "needs exactly one of 'rotation' or 'translation'")
            sub = f"{path}.{which[0]}"
            if which[0] == "rotation":
                spec = r.mapping(item["rotation"], sub, ("axis", "function"), ("axis", "function"))
                axis = r.vector(spec["axis"], f"{sub}.axis", nonzero=True)
                fn = self.function(spec["function"], f"{sub}.function")
                self._call(path, self.system.prescribe_rotation, node, axis, fn)
            else:
                spec = r.mapping(item["translation"], sub, ("component", "function"),
                                 ("component", "function"))
                comp = r.choice(spec["component"], f"{sub}.component", ("x", "y", "z"))
                fn = self.function(spec["function"], f"{sub}.function")
                self._call(path, self.system.prescribe_translation, node, comp, fn)

    def _loads(self, value: Any) -> None:
        r = self.r
        for i, item in enumerate(r.sequence(value, "loads")):
            path = f"loads[{i}]"
            r.mapping(item, path, model_schema.LOAD)
            node = self.node(item["node"], f"{path}.node")
            if "force" not in item and "torque" not in item:
                raise r.fail(path, "needs 'force' and/or 'torque'")
            force = r.vector(item.get("force", [0.0, 0.0, 0.0]), f"{path}.force")
            torque = r.vector(item.get("torque", [0.0, 0.0, 0.0]), f"{path}.torque")
            frame = r.choice(item.get("frame", "inertial"), f"{path}.frame", LOAD_FRAMES)
            fn = self.function(item.get("function", 1.0), f"{path}.function")
            window = (-math.inf, math.inf)
            if "window" in item:
                w = item["window"]
                if not isinstance(w, list) or len(w) != 2:
                    raise r.fail(f"{path}.window", f"{w!r} must be [start, end] in seconds (.inf allowed)")
                window = tuple(r.number(v, f"{path}.window[{j}]", allow_inf=True) for j, v in enumerate(w))
                if not window[1] > window[0]:
                    raise r.fail(f"{path}.window", f"{w!r} needs end > start")
            label = r.string(item["name"], f"{path}.name") if "name" in item else ""
            self._call(path, self.system.add_load, node, force, torque, frame, fn, window, name=label)

    def _initial(self, value: Any) -> None:
        r = self.r
        if value is None:
            return
        r.mapping(value, "initial", model_schema.INITIAL)
        if "rigid_rotation" in value:
            path = "initial.rigid_rotation"
            rr = r.mapping(value["rigid_rotation"], path, model_schema.RIGID_ROTATION)
            omega = r.vector(rr["omega"], f"{path}.omega")
            about = r.vector(rr.get("about", [0.0, 0.0, 0.0]), f"{path}.about")
            vel = r.vector(rr.get("velocity", [0.0, 0.0, 0.0]), f"{path}.velocity")
            self._call(path, rigid_velocity, self.system, omega, about, vel)
        for i, item in enumerate(r.sequence(value.get("velocities"), "initial.velocities")):
            path = f"initial.velocities[{i}]"
            r.mapping(item, path, model_schema.NODE_VELOCITY)
            node = self.node(item["node"], f"{path}.node")
            v0, w0 = self.system.initial_velocity.get(node, np.zeros(6))[:3], \
                self.system.initial_velocity.get(node, np.zeros(6))[3:]
            vel = r.vector(item["velocity"], f"{path}.velocity") if "velocity" in item else v0
            om = r.vector(item["angular_velocity"], f"{path}.angular_velocity") \
                if "angular_velocity" in item else w0
            self._call(path, self.system.set_initial_velocity, node, vel, om)


# -- keys shared by every model file ----------------------------------------------------------
def read_settings(r: _Reader, spec: dict) -> IntegratorSettings:
    """IntegratorSettings from the optional `integrator` mapping (defaults for missing keys).

    The keys and their ranges are ``ffr.schema.model.INTEGRATOR``'s (a test checks that they are
    the fields of `IntegratorSettings`).
    """
    if "integrator" not in spec:
        return IntegratorSettings()
    schema = model_schema.INTEGRATOR
    it = r.mapping(spec["integrator"], "integrator", schema)
    kwargs: dict[str, Any] = {key: r.key(schema, key, value, f"integrator.{key}") for key, value in it.items()}
    try:
        return IntegratorSettings(**kwargs)
    except (ModelError, ValueError) as exc:
        raise r.fail("integrator", str(exc)) from None


def read_t_end(r: _Reader, spec: dict) -> float:
    return r.key(model_schema.TOP_LEVEL, "t_end", spec.get("t_end", DEFAULT_T_END), "t_end")


def read_track_node(r: _Reader, spec: dict, system: MultibodySystem, default: int) -> int:
    if "outputs" not in spec:
        return default
    out = r.mapping(spec["outputs"], "outputs", model_schema.OUTPUTS)
    if "track_node" not in out:
        return default
    value = out["track_node"]
    known = [n.name for n in system.nodes]
    if value not in known:
        raise r.fail("outputs.track_node", f"node {value!r} is not in the model; known nodes: {known}")
    return known.index(value)


# -- templates --------------------------------------------------------------------------------
def _info_dict(info: Any) -> dict:
    """A free-form dict from whatever a template returns as its model information."""
    if info is None:
        return {}
    if isinstance(info, dict):
        return dict(info)
    if dataclasses.is_dataclass(info):
        return {f.name: getattr(info, f.name) for f in dataclasses.fields(info)
                if not isinstance(getattr(info, f.name), MultibodySystem)}
    if hasattr(info, "as_dict"):
        return dict(info.as_dict())
    return dict(vars(info)) if hasattr(info, "__dict__") else {"info": info}


def _build_template(spec: dict, r: _Reader) -> tuple[MultibodySystem, IntegratorSettings, float, int, dict]:
    template = r.choice(spec["template"], "template", TEMPLATES)
    for key in ("name", "description"):
        if key in spec:
            r.string(spec[key], key)
    settings = read_settings(r, spec)
    t_end = read_t_end(r, spec)
    template_spec = copy.deepcopy(spec)
    try:
        system, info = satellites.build_from_spec(template_spec)
    except ModelFileError:
        raise
    except (ModelError, SectionError, TimeFunctionError, ValueError, KeyError, TypeError) as exc:
        raise r.fail(f"template {template}", str(exc)) from None
    info_d = _info_dict(info)
    default = 0
    for key in ("track_node", "hub_node"):
        if isinstance(info_d.get(key), (int, np.integer)):
            default = int(info_d[key])
            break
    track = read_track_node(r, spec, system, default)
    return system, settings, t_end, track, info_d


# -- public entry point -----------------------------------------------------------------------
def load_model(name_or_path: str | Path, overrides: dict | None = None) -> LoadedModel:
    """Read a model file (or a built-in model name) and build it.

    Args:
        name_or_path: a path to a YAML model file, or the name of a built-in model (a file in ``models_dir()``).
        overrides: values merged into the file's top-level mapping before it is read, e.g.
            ``{"integrator": {"dt": 5e-4}, "inertia": "lumped"}`` or ``{"integrator.dt": 5e-4}``.

    Returns:
        The built model with its integrator settings, end time and tracked node.

    Raises:
        ModelFileError: the file is missing or any key or value in it is wrong; the message names
            the file, the key path, the value and what is allowed.
    """
    path = resolve_model_path(name_or_path)
    spec = merge_overrides(read_yaml(path), overrides)
    r = _Reader(path)
    if "template" in spec:
        system, settings, t_end, track, info = _build_template(spec, r)
    else:
        system, settings, t_end, track = _ModelBuilder(spec, path).build()
        info = {}
    name = spec.get("name", path.stem)
    return LoadedModel(system=system, settings=settings, t_end=t_end, track_node=track, name=str(name),
                       source_path=path, description=str(spec.get("description", "")), info=info)
