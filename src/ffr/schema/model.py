"""Every key of a model file (``params/models/README.md`` explains the format), by mapping.

``ffr.models.model_file`` takes the allowed keys of each mapping and the rules of each number
from here; ``docs/parameters.md`` is generated from the same tables. Structural rules (a node
name must be defined, a beam lists at least two nodes, a rotation matrix is proper) stay in the
reader, next to the code that builds the model.
"""
from __future__ import annotations

import math

from ffr.schema.keys import Key, Section

#: Most beam elements in one body or chain. The Craig-Bampton reduction of a body is dense: its
#: matrices are (6 (n + 1))^2 numbers, 290 MB at 1000 elements, and every element is a node
#: whose coordinates the integrator carries at every step.
MAX_ELEMENTS = 1000
#: Most fixed-interface modes kept per superelement (each is one more coordinate per step).
MAX_MODES = 200
#: Longest t_end of a model file run (``ffr-sim simulate``): one simulated day.
MAX_T_END_S = 86400.0

_LENGTH = dict(low=0.0, high=1e4, low_open=True, unit="m",
               why="a section dimension, positive; 10 km is no spacecraft part")

TOP_LEVEL = Section("(top level)", (
    Key("name", "str", "model name (default: the file name)"),
    Key("description", "str", "one line about the model"),
    Key("template", "choice", "build the model from a template's parameters instead of the keys below",
        choices=("satellite",)),
    Key("inertia", "choice", "beam mass matrix of every body (a body may override it)", default="consistent",
        choices=("consistent", "lumped")),
    Key("integrator", "str", "integrator settings (mapping, see `integrator`)"),
    Key("t_end", "float", "default end time of `ffr-sim simulate`", "s", default=10.0, low=0.0,
        high=MAX_T_END_S, low_open=True),
    Key("sections", "str", "beam cross-sections by name (mapping, see `sections.<name>`)"),
    Key("nodes", "str", "the nodes (list, see `nodes[i]`)", required=True),
    Key("bodies", "str", "beam bodies and chains (list, see `bodies[i]`)"),
    Key("masses", "str", "point masses and rigid bodies on nodes (list, see `masses[i]`)"),
    Key("joints", "str", "spherical joints (list, see `joints[i]`)"),
    Key("links", "str", "rigid links: a node that is a point of another node (list, see `links[i]`)"),
    Key("constraints", "str", "fixed node coordinates (list, see `constraints[i]`)"),
    Key("prescribed", "str", "prescribed rotations and translations (list, see `prescribed[i]`)"),
    Key("loads", "str", "forces and torques on nodes (list, see `loads[i]`)"),
    Key("initial", "str", "initial velocities (mapping, see `initial`)"),
    Key("outputs", "str", "what `ffr-sim simulate` records (mapping, see `outputs`)"),
), description="the keys of a model file's top-level mapping")

INTEGRATOR = Section("integrator", (
    Key("dt", "float", "step", "s", default=1e-3, low=1e-7, high=1.0,
        why="below 0.1 us a second of motion takes days of wall time"),
    Key("rho_inf", "float", "generalised-alpha spectral radius at infinite frequency", default=0.9,
        low=0.0, high=1.0),
    Key("tol", "float", "Newton tolerance on the velocity correction", "m/s, rad/s", default=1e-8,
        low=0.0, high=1e-2, low_open=True),
    Key("max_iter", "int", "Newton iterations per step at most", default=25, low=1, high=1000),
    Key("jacobian_every", "int", "steps an iteration matrix is reused for", default=20, low=1, high=100000),
), description="integrator settings")

SECTION_COMMON = (
    Key("shape", "choice", "how the section is given", default="properties",
        choices=("circle", "square", "properties")),
    Key("E", "float", "Young's modulus", "Pa", required=True, low=1e5, high=1e15,
        why="from foams (1e5) to 500 times diamond (a rigid-limit study)"),
    Key("rho", "float", "density", "kg/m^3", required=True, low=0.0, high=1e10, low_open=True,
        why="osmium, the densest element, is 22 600 kg/m^3; the bound admits the SI reading of "
            "the Cardona spherical-beam benchmark (7.8e9), whose data are in a millimetre system"),
    Key("poisson", "float", "Poisson's ratio (shear modulus G = E / (2 (1 + nu)))", default=0.3,
        low=-1.0, high=0.5, low_open=True, high_open=True, why="the range of a stable isotropic material"),
    Key("timoshenko", "bool", "include shear deformation (Timoshenko beam)", default=False),
)
_SHAPED = (
    Key("shear_coefficient", "float", "Timoshenko shear coefficient kappa (shear area kappa A); implies "
        "timoshenko", low=0.0, high=2.0, low_open=True,
        default_note="Cowper's: 6 (1 + nu) / (7 + 6 nu) for a circle, 10 (1 + nu) / (12 + 11 nu) for a square",
        why="kappa of real sections lies between 0.4 and 1.2"),
    Key("J", "float", "torsion constant instead of the shape's exact one", "m^4", low=0.0, high=1e8,
        low_open=True, default_note="pi r^4 / 2 (circle), 0.140577 a^4 (square; tables round it to 0.1406)"),
)
SECTION_CIRCLE = Section("sections.<name> (shape: circle)", SECTION_COMMON + (
    Key("radius", "float", "radius of the solid circle", required=True, **_LENGTH),
) + _SHAPED, description="a solid circular section")
SECTION_SQUARE = Section("sections.<name> (shape: square)", SECTION_COMMON + (
    Key("side", "float", "side of the solid square", required=True, **_LENGTH),
) + _SHAPED, description="a solid square section")
_PROP = dict(low=0.0, high=1e8, low_open=True)
SECTION_PROPERTIES = Section("sections.<name> (shape: properties)", SECTION_COMMON + (
    Key("A", "float", "area", "m^2", required=True, **_PROP),
    Key("Iy", "float", "second moment of area about the section's y axis", "m^4", required=True, **_PROP),
    Key("Iz", "float", "second moment of area about the section's z axis", "m^4", required=True, **_PROP),
    Key("J", "float", "torsion constant", "m^4", required=True, **_PROP),
    Key("shear_area_y", "float", "shear area along y (Timoshenko)", "m^2", **_PROP),
    Key("shear_area_z", "float", "shear area along z (Timoshenko)", "m^2", **_PROP),
), description="a section given by its properties")

NODE = Section("nodes[i]", (
    Key("name", "str", "node name, referred to by bodies, masses, loads", required=True),
    Key("position", "vector", "position in the inertial frame at t = 0", "m", required=True, lengths=(3,),
        low=-1e6, high=1e6),
    Key("rotation", "str", "orientation: a 3x3 matrix (rows) or {axis, angle}; default: identity"),
), description="a node")

_BEAM_COMMON = (
    Key("name", "str", "body name", required=True),
    Key("type", "choice", "beam: one superelement through its nodes; beam_chain: n two-node bodies",
        default="beam", choices=("beam", "beam_chain")),
    Key("nodes", "str", "node names: every node of a beam, or [root, tip] of a chain", required=True),
    Key("section", "str", "name of a section under `sections`", required=True),
    Key("elements_per_segment", "int", "beam elements between two listed nodes", default=1, low=1,
        high=MAX_ELEMENTS, why="see MAX_ELEMENTS"),
    Key("modes", "int", "fixed-interface modes kept (0: the static reduction only)", default=0, low=0,
        high=MAX_MODES, why="see MAX_MODES"),
    Key("up", "vector", "a direction not along the beam that fixes the section's y axis", lengths=(3,),
        low=-1e6, high=1e6),
    Key("damping", "str", "Rayleigh damping {alpha (1/s), beta (s)}, each >= 0"),
    Key("modal_damping", "float", "damping ratio of every kept mode", default=0.0, low=0.0, high=10.0),
    Key("inertia", "choice", "this body's beam mass matrix", choices=("consistent", "lumped")),
    Key("rotary_inertia", "bool", "add the sections' bending rotary inertia rho I (consistent mass only)",
        default=False),
)
BEAM = Section("bodies[i] (type: beam)", _BEAM_COMMON + (
    Key("frame", "str", "the floating-frame node: a position in `nodes` or one of its names; default 0"),
), description="a beam superelement")
BEAM_CHAIN = Section("bodies[i] (type: beam_chain)", _BEAM_COMMON + (
    Key("elements", "int", "two-node bodies in the chain", required=True, low=1, high=MAX_ELEMENTS,
        why="see MAX_ELEMENTS"),
), description="a chain of two-node beam bodies from a root node to a tip node")
DAMPING = Section("bodies[i].damping", (
    Key("alpha", "float", "mass-proportional Rayleigh damping", "1/s", default=0.0, low=0.0, high=1e6),
    Key("beta", "float", "stiffness-proportional Rayleigh damping", "s", default=0.0, low=0.0, high=10.0),
), description="Rayleigh damping of a body")

MASS = Section("masses[i]", (
    Key("name", "str", "label"),
    Key("node", "str", "node the mass sits on", required=True),
    Key("mass", "vector", "mass, or one mass per axis without `inertia`", "kg", required=True, lengths=(3,),
        scalar_ok=True, low=0.0, high=1e9),
    Key("inertia", "vector", "inertia about the centre of mass, in the node frame: 3 principal moments or a "
        "3x3 matrix (rows)", "kg m^2", lengths=(3,), low=-1e12, high=1e12),
    Key("offset", "vector", "centre of mass offset from the node, in the node frame (rigid body only)", "m",
        lengths=(3,), default=[0.0, 0.0, 0.0], low=-1e4, high=1e4),
), description="a point mass or a rigid body on a node (a rigid body has an inertia)")
JOINT = Section("joints[i]", (
    Key("type", "choice", "joint type", required=True, choices=("spherical",)),
    Key("nodes", "str", "[master, follower]: the follower shares the master's position", required=True),
), description="a joint between two nodes")
LINK = Section("links[i]", (
    Key("node", "str", "the linked node: it has no coordinates of its own; beams may end there", required=True),
    Key("to", "str", "the node it is rigidly attached to (at their offset at t = 0)", required=True),
), description="a rigid link, e.g. an appendage root offset from the hub centre without a stiff dummy beam")
CONSTRAINT = Section("constraints[i]", (
    Key("node", "str", "node", required=True),
    Key("fix", "str", "all, translation, rotation, or a list of x, y, z, rx, ry, rz", required=True),
), description="fixed coordinates of a node")
PRESCRIBED = Section("prescribed[i]", (
    Key("node", "str", "node", required=True),
    Key("rotation", "str", "{axis, function}: rotation angle about a fixed axis, rad"),
    Key("translation", "str", "{component: x|y|z, function}: displacement, m"),
), description="a prescribed motion of a node (exactly one of rotation, translation)")
LOAD = Section("loads[i]", (
    Key("name", "str", "label"),
    Key("node", "str", "node", required=True),
    Key("force", "vector", "force", "N", lengths=(3,), default=[0.0, 0.0, 0.0], low=-1e9, high=1e9),
    Key("torque", "vector", "torque", "N m", lengths=(3,), default=[0.0, 0.0, 0.0], low=-1e9, high=1e9),
    Key("frame", "choice", "frame of force and torque", default="inertial", choices=("inertial", "node")),
    Key("function", "str", "time function scaling the load: a number or {kind, ...}", default=1.0),
    Key("window", "vector", "[start, end] of the time window", "s", lengths=(2,), low=-math.inf,
        high=math.inf, allow_inf=True),
), description="a force and/or torque on a node")
INITIAL = Section("initial", (
    Key("rigid_rotation", "str", "{omega, about, velocity}: the whole model turning rigidly"),
    Key("velocities", "str", "[{node, velocity, angular_velocity}]: node velocities"),
), description="initial velocities")
RIGID_ROTATION = Section("initial.rigid_rotation", (
    Key("omega", "vector", "angular velocity", "rad/s", required=True, lengths=(3,), low=-100.0, high=100.0,
        why="16 turns per second; faster than any spacecraft part"),
    Key("about", "vector", "point the rotation is about", "m", lengths=(3,), default=[0.0, 0.0, 0.0],
        low=-1e6, high=1e6),
    Key("velocity", "vector", "translation velocity added", "m/s", lengths=(3,), default=[0.0, 0.0, 0.0],
        low=-1e5, high=1e5),
), description="a rigid rotation of the whole model")
NODE_VELOCITY = Section("initial.velocities[i]", (
    Key("node", "str", "node", required=True),
    Key("velocity", "vector", "velocity", "m/s", lengths=(3,), low=-1e5, high=1e5),
    Key("angular_velocity", "vector", "angular velocity", "rad/s", lengths=(3,), low=-100.0, high=100.0),
), description="the initial velocity of one node")
OUTPUTS = Section("outputs", (
    Key("track_node", "str", "node whose motion `ffr-sim simulate` records (default: the first free node)"),
), description="what a run records")
SATELLITE_TEMPLATE = Section("template: satellite", (
    Key("model", "choice", "chaser (Eq. 18) or stack (Eq. 20)", default="chaser", choices=("chaser", "stack")),
    Key("hub_model", "choice", "hub inertia model", default="rigid", choices=("rigid", "lumped")),
    Key("inertia", "choice", "beam mass matrix", default="consistent", choices=("consistent", "lumped")),
    Key("panel_elements", "int", "chaser: elements of the 2.9 m panel (Table 1: 1, 3 or 5)", default=1,
        low=1, high=50),
    Key("envisat_elements", "int", "stack: elements of the 14.2 m Envisat panel", default=5, low=1, high=50),
    Key("chaser_elements", "int", "stack: elements of the chaser panel", default=1, low=1, high=50),
    Key("young_modulus", "float", "panel Young's modulus", "Pa", low=1e6, high=1e14,
        default_note="Table 1 for the chaser, 1.71e11 for the stack"),
    Key("initial_rates_deg_s", "vector", "hub rate at t = 0", "deg/s", lengths=(3,), default=[0.0, 0.0, 0.0],
        low=-180.0, high=180.0),
    Key("panel_mass", "float", "chaser panel mass", "kg", default=25.0, low=0.0, high=1e4, low_open=True),
    Key("envisat_panel_mass", "float", "Envisat panel mass", "kg", default=338.0, low=0.0, high=1e5, low_open=True),
    Key("chaser_panel_mass", "float", "stack: chaser panel mass", "kg", default=25.0, low=0.0, high=1e4,
        low_open=True),
    Key("modes", "int", "fixed-interface modes per panel element (0: one beam element per body)", default=0,
        low=0, high=20),
    Key("panel_direction", "vector", "chaser: panel axis in the hub frame", lengths=(3,), low=-1.0, high=1.0),
), description="the parameters of the satellite template (besides name, description, integrator, t_end, outputs)")

#: Keys a ``template: satellite`` file shares with every model file; the file reader reads them.
SHARED_TEMPLATE_KEYS = ("template", "name", "description", "integrator", "t_end", "outputs")

SECTIONS = (TOP_LEVEL, INTEGRATOR, SECTION_CIRCLE, SECTION_SQUARE, SECTION_PROPERTIES, NODE, BEAM, BEAM_CHAIN,
            DAMPING, MASS, JOINT, LINK, CONSTRAINT, PRESCRIBED, LOAD, INITIAL, RIGID_ROTATION, NODE_VELOCITY, OUTPUTS,
            SATELLITE_TEMPLATE)


def required(section: Section) -> tuple[str, ...]:
    """The names of the keys `section` requires."""
    return tuple(k.name for k in section.keys if k.required)
