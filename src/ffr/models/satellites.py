"""The e.deorbit models of Section III: the chaser and the docked stack, built from parameters.

Layout (physics.md section 2): no translation (orbit frozen); the hub is a point at the origin
whose position is fixed (a spherical joint to inertial space) and whose orientation is free; each
solar panel is a chain of 3D beam superelements whose root node is the hub node (rigid joint). The
control torque acts on the hub node, in the hub (body) frame.

Hub models:
- ``rigid`` (default): the hub node carries a rigid-body inertia tensor equal to the required total
  (Eq. 18 or 20) minus the panels' own inertia about the hub point, computed from the model's mass
  matrix, so the model's total inertia equals the required one on all three axes.
- ``lumped`` (paper-faithful, Eqs. 21-23): per-axis point masses on the panel node next to the
  joint, M = (I_T - I_s)/d^2 with I_s = m L^2/3 of each slender panel about its root. A point on
  the panel axis adds nothing about that axis, so that principal inertia cannot be met; the report
  shows what the model really has.

Panel beams (Section III.B): solid square section 0.03 x 0.03 m, Poisson 0.3, density = panel
mass / (length x 9e-4 m^2), Young's modulus of Table 1 (case 1: 1.71e11 Pa for 2.9 m elements).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ffr.engine.beam_element import BeamSection
from ffr.engine.multibody import MultibodySystem
from ffr.errors import ModelError, ParameterError
from ffr.schema import model as model_schema

#: Eq. (18), Eq. (20): principal inertias [kg m^2] about the hub point.
J_CHASER = (1521.0, 1322.0, 560.0)
J_STACK = (130521.0, 27282.0, 134251.0)
#: Table 1: element count -> Young's modulus [Pa] for the 2.9 m chaser panel.
TABLE1_E = {1: 1.71e11, 3: 5.64e10, 5: 3.50e10}


@dataclass
class PanelSpec:
    name: str
    direction: np.ndarray
    length: float
    mass: float
    elements: int
    E: float
    side: float = 0.03
    poisson: float = 0.3
    modes: int = 0
    damping: tuple[float, float] = (0.0, 0.0)


@dataclass
class SatelliteSpec:
    name: str
    total_inertia: np.ndarray
    panels: list[PanelSpec]
    hub_model: str = "rigid"
    lumped_panel: int = 0
    inertia: str = "consistent"
    omega0_B: np.ndarray = field(default_factory=lambda: np.zeros(3))


@dataclass
class SatelliteModel:
    """A built satellite: the system plus names the plant and the reports need."""

    system: MultibodySystem
    spec: SatelliteSpec
    hub_node: int
    panel_tip_nodes: dict[str, int]
    panel_root_directions: dict[str, np.ndarray]
    control_load: int
    report: dict


def panel_section(p: PanelSpec) -> BeamSection:
    """The panel's beam section; density spreads the panel mass over the beam volume."""
    area = p.side * p.side
    rho = p.mass / (p.length * area)
    return BeamSection.solid_square(p.side, p.E, rho, p.poisson)


def _check(spec: SatelliteSpec) -> None:
    if spec.hub_model not in ("rigid", "lumped"):
        raise ModelError(f"hub.model={spec.hub_model!r} is not one of ['rigid', 'lumped']")
    J = np.asarray(spec.total_inertia, float)
    if J.shape != (3,) or np.any(J <= 0):
        raise ModelError(f"hub.total_inertia={spec.total_inertia!r} must be three positive principal inertias")
    if not spec.panels:
        raise ModelError("panels: at least one panel is needed")
    for i, p in enumerate(spec.panels):
        for key in ("length", "mass", "E", "side"):
            v = getattr(p, key)
            if not (np.isfinite(v) and v > 0):
                raise ModelError(f"panels[{i}].{key}={v!r} must be a positive number")
        if int(p.elements) < 1:
            raise ModelError(f"panels[{i}].elements={p.elements!r} must be >= 1")
        d = np.asarray(p.direction, float)
        if d.shape != (3,) or np.linalg.norm(d) == 0:
            raise ModelError(f"panels[{i}].direction={p.direction!r} must be a non-zero 3-vector")
    if not 0 <= spec.lumped_panel < len(spec.panels):
        raise ModelError(f"hub.lumped_panel={spec.lumped_panel} is not a panel index in [0, {len(spec.panels) - 1}]")


def model_inertia(system: MultibodySystem, about=np.zeros(3)) -> np.ndarray:
    """Inertia tensor [kg m^2] the model really has about a point, from its assembled mass matrix.

    For each unit rigid rotation rate e_i, every node gets v = e_i x (x - about) and w = e_i; then
    I_ij = w_i^T M w_j (the same kinetic energy the integrator sees).
    """
    from ffr.models.mass_properties import inertia_about

    # the panels-only model has a massless hub node: only its mass matrix is assembled
    return inertia_about(system, about)


def build(spec: SatelliteSpec) -> SatelliteModel:
    """Build the satellite model of `spec` (see the module docstring)."""
    _check(spec)
    sys = MultibodySystem(inertia=spec.inertia)
    hub = sys.add_node("hub", [0.0, 0.0, 0.0])
    sys.fix(hub, "translation")
    tips: dict[str, int] = {}
    dirs: dict[str, np.ndarray] = {}
    first_nodes: dict[int, int] = {}
    for pi, p in enumerate(spec.panels):
        d = np.asarray(p.direction, float)
        d = d / np.linalg.norm(d)
        dirs[p.name] = d
        section = panel_section(p)
        # the beam's local y axis: any direction normal to the panel axis (square section: symmetric)
        up = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        prev = hub
        for e in range(int(p.elements)):
            node = sys.add_node(f"{p.name}_{e + 1}", d * p.length * (e + 1) / p.elements)
            if e == 0:
                first_nodes[pi] = node
            sys.add_beam_body(f"{p.name}_el{e + 1}", [prev, node], section, n_modes=int(p.modes),
                              up=up, damping=p.damping)
            prev = node
        tips[p.name] = prev

    J_T = np.asarray(spec.total_inertia, float)
    report: dict = {"required_inertia_kg_m2": J_T.tolist(), "hub_model": spec.hub_model,
                    "inertia_option": spec.inertia}
    panels_only = model_inertia(sys)
    report["panels_inertia_kg_m2"] = np.diag(panels_only).tolist()
    if spec.hub_model == "rigid":
        J_hub = np.diag(J_T) - panels_only
        if np.any(np.linalg.eigvalsh(J_hub) <= 0):
            raise ModelError(
                f"hub.total_inertia={J_T.tolist()} is smaller than the panels' own inertia "
                f"{np.diag(panels_only).round(1).tolist()}: the rigid hub would need negative inertia")
        sys.add_rigid_body(hub, 0.0, J_hub, name="hub_inertia")
        report["hub_inertia_kg_m2"] = J_hub.tolist()
    else:
        lp = spec.panels[spec.lumped_panel]
        node = first_nodes[spec.lumped_panel]
        dvec = sys.nodes[node].position
        dist = float(np.linalg.norm(dvec))
        # Eq. (22)-(23): slender-beam root inertia m L^2 / 3 of every panel about axes normal to it
        I_s = np.zeros((3, 3))
        for p in spec.panels:
            u = np.asarray(p.direction, float) / np.linalg.norm(p.direction)
            I_s += p.mass * p.length ** 2 / 3.0 * (np.eye(3) - np.outer(u, u))
        u = dirs[lp.name]
        masses = np.zeros(3)
        for k in range(3):
            # a mass moving along axis k at distance d on the panel axis u turns about axis l = u x e_k
            e_k = np.eye(3)[k]
            l_axis = np.cross(u, e_k)
            if np.linalg.norm(l_axis) < 1e-12:
                l_axis = e_k  # along the panel axis: the paper's formula per axis, no rotary effect
            l_axis = np.abs(l_axis) / np.linalg.norm(l_axis)
            I_req = float(l_axis @ np.diag(J_T) @ l_axis)
            I_sl = float(l_axis @ I_s @ l_axis)
            masses[k] = (I_req - I_sl) / dist ** 2
        if np.any(masses < 0):
            raise ModelError(f"lumped hub: Eq. (23) gives negative masses {masses.round(1).tolist()}")
        sys.add_point_mass(node, masses, name="hub_lumped_masses")
        report["lumped_masses_kg"] = masses.tolist()
        report["lumped_node"] = sys.nodes[node].name
        report["lumped_distance_m"] = dist
    total = model_inertia(sys)
    report["model_inertia_kg_m2"] = np.diag(total).tolist()
    report["model_inertia_error_rel"] = ((np.diag(total) - J_T) / J_T).tolist()
    report["model_mass_kg"] = float(sum(p.mass for p in spec.panels))

    control = sys.add_load(hub, torque=[0.0, 0.0, 0.0], frame="node", function=1.0, name="control_torque")
    omega_N = np.asarray(spec.omega0_B, float)  # hub frame = inertial frame at t = 0
    for i, n in enumerate(sys.nodes):
        sys.set_initial_velocity(i, np.cross(omega_N, n.position), omega_N)
    return SatelliteModel(sys, spec, hub, tips, dirs, control, report)


# A model whose inertia about an axis is below this fraction of the required one (Eq. 18 / 20)
# is not the spacecraft the gains were designed for; the lumped hub about the panel axis is.
INERTIA_WARNING_FRACTION = 0.5
#: A model file without a required inertia: a principal moment below this fraction of the largest.
SLIVER_FRACTION = 1e-3


def inertia_warnings(report: dict) -> list[str]:
    """Warnings for the axes on which a model's inertia falls far short of the required one.

    ``report`` is ``SatelliteModel.report`` (``model_inertia_kg_m2`` against
    ``required_inertia_kg_m2``, Eqs. 18 / 20). With the lumped hub (Eqs. 21-23) the point masses
    sit on the panel axis and add nothing about it: the stack's inertia about y is 0.054 kg m^2
    instead of 27282, and any controller tuned for the spacecraft drives that model unstable
    within one control period (docs/scenarios.md).
    """
    model = report.get("model_inertia_kg_m2")
    required = report.get("required_inertia_kg_m2")
    if model is None:
        return []
    if required is None:
        # any model file: nothing is required, but a principal axis with next to no inertia
        # (below SLIVER_FRACTION of the largest) leaves that axis to the control torque alone
        tensor = np.asarray(report.get("model_inertia_tensor_kg_m2", np.diag(model)), float)
        moments, axes = np.linalg.eigh(0.5 * (tensor + tensor.T))
        if moments[-1] > 0 and moments[0] < SLIVER_FRACTION * moments[-1]:
            axis = np.round(axes[:, 0], 3).tolist()
            return [f"model inertia about the principal axis {axis} is {moments[0]:.3g} kg m^2, "
                    f"{moments[0] / moments[-1]:.1e} of the largest ({moments[-1]:.6g} kg m^2): the hub has "
                    "next to no inertia about that axis, and gains designed for a solid spacecraft will not "
                    "stabilise it (docs/scenarios.md, lumped hub)"]
        return []
    warnings = []
    for axis, have, want in zip("xyz", model, required):
        if have < INERTIA_WARNING_FRACTION * want:
            warnings.append(
                f"model inertia about {axis} is {have:.3g} kg m^2 against the required {want:.6g} kg m^2 "
                f"({report.get('hub_model', '?')} hub): gains designed for the spacecraft will not stabilise this "
                "model (docs/scenarios.md, lumped hub)")
    return warnings


def chaser_spec(elements: int = 1, hub_model: str = "rigid", inertia: str = "consistent",
                omega0_deg_s=(0.0, 0.0, 0.0), E: float | None = None, panel_mass: float = 25.0,
                direction=(0.0, 1.0, 0.0), modes: int = 0) -> SatelliteSpec:
    """The chaser of Eq. (18) with its 2.9 m panel in `elements` elements (Table 1 cases)."""
    if E is None:
        if elements not in TABLE1_E:
            raise ModelError(f"chaser elements={elements}: give E explicitly (Table 1 has {sorted(TABLE1_E)})")
        E = TABLE1_E[elements]
    panel = PanelSpec("chaser_panel", np.asarray(direction, float), 2.9, panel_mass, elements, E, modes=modes)
    return SatelliteSpec("chaser", np.array(J_CHASER), [panel], hub_model, 0, inertia,
                         np.radians(np.asarray(omega0_deg_s, float)))


def stack_spec(hub_model: str = "rigid", inertia: str = "consistent", omega0_deg_s=(0.0, 0.0, 0.0),
               envisat_elements: int = 5, chaser_elements: int = 1, E: float = 1.71e11,
               envisat_panel_mass: float = 338.0, chaser_panel_mass: float = 25.0,
               modes: int = 0) -> SatelliteSpec:
    """The docked stack of Eq. (20): Envisat's 14.2 m panel along +y, the chaser's along -y."""
    panels = [PanelSpec("envisat_panel", np.array([0.0, 1.0, 0.0]), 14.2, envisat_panel_mass,
                        envisat_elements, E, modes=modes),
              PanelSpec("chaser_panel", np.array([0.0, -1.0, 0.0]), 2.9, chaser_panel_mass,
                        chaser_elements, E, modes=modes)]
    return SatelliteSpec("stack", np.array(J_STACK), panels, hub_model, 0, inertia,
                         np.radians(np.asarray(omega0_deg_s, float)))


SHARED_TEMPLATE_KEYS = model_schema.SHARED_TEMPLATE_KEYS


def build_from_spec(spec: dict) -> tuple[MultibodySystem, dict]:
    """Build a satellite from a model file with ``template: satellite``.

    The template's keys and their rules are ``ffr.schema.model.SATELLITE_TEMPLATE``'s; every
    value is checked there (``panel_elements: 3.9`` is refused, not cut to 3).
    """
    schema = model_schema.SATELLITE_TEMPLATE
    given = {k: v for k, v in spec.items() if k not in SHARED_TEMPLATE_KEYS}
    try:
        s = schema.check(given)
    except ParameterError as error:
        raise ModelError(f"satellite template: {error}") from None

    def get(key: str, default=None):
        return schema.value(s, key, default)

    kind = get("model")
    common = dict(hub_model=get("hub_model"), inertia=get("inertia"),
                  omega0_deg_s=list(get("initial_rates_deg_s")), modes=get("modes"))
    if kind == "chaser":
        sat = chaser_spec(elements=get("panel_elements"), E=s.get("young_modulus"),
                          panel_mass=get("panel_mass"),
                          direction=get("panel_direction", (0.0, 1.0, 0.0)), **common)
    else:
        sat = stack_spec(envisat_elements=get("envisat_elements"), chaser_elements=get("chaser_elements"),
                         E=get("young_modulus", 1.71e11), envisat_panel_mass=get("envisat_panel_mass"),
                         chaser_panel_mass=get("chaser_panel_mass"), **common)
    built = build(sat)
    info = dict(built.report)
    info["hub_node"] = built.hub_node
    info["track_node"] = built.hub_node
    info["panel_tip_nodes"] = {k: int(v) for k, v in built.panel_tip_nodes.items()}
    info["control_load"] = int(built.control_load)
    return built.system, info
