"""Scenario parameter files: read, check and turn into a plant plus a control system.

A scenario is one ROS 2 parameter file (``node_name: {ros__parameters: {...}}``) with the
sections of the three nodes: ``ffr_plant_node``, ``guidance_node`` and ``controller_node``. The
batch runner and the ROS nodes read the same file. The guidance and controller sections are
checked by ``ffr.scenario.factory``; this module checks the plant section (model, hub,
integrator, run length, success criterion, the sensor model the plant emulates, and the
timing/ROS keys the plant node reads) and builds the plant.

Every bad value raises ``ScenarioError`` (a ``ParameterError``) whose message names the
parameter, its value and what is allowed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ffr.loop.closed_loop import SettlingCriterion
from ffr.scenario.factory import SENSOR_KEYS, ControlSystem, ParameterError, build_control_system, build_sensor
from ffr.plant.interface import Plant
from ffr.errors import ScenarioError

PLANT_NODE = "ffr_plant_node"
GUIDANCE_NODE = "guidance_node"
CONTROLLER_NODE = "controller_node"
NODES = (PLANT_NODE, GUIDANCE_NODE, CONTROLLER_NODE)

MODELS = ("chaser", "stack")
PLANT_KINDS = ("flexible", "rigid")
HUB_MODELS = ("rigid", "lumped")
INERTIA_OPTIONS = ("consistent", "lumped")
TIMING_MODES = ("lockstep", "realtime")
FAULT_POLICIES = ("hold_last", "zero_torque", "stop")

#: Keys any node may carry for its ROS plumbing (besides ``*_topic`` names).
ROS_NODE_KEYS = frozenset({"use_sim_time", "qos_depth"})

PLANT_KEYS = frozenset({
    "model", "plant", "hub_model", "inertia", "panel_elements", "envisat_elements", "young_modulus",
    "chaser_panel_mass_kg", "envisat_panel_mass_kg", "panel_modes", "initial_rates_deg_s",
    "dt", "rho_inf", "newton_tol", "newton_max_iter", "jacobian_every", "duration_s",
    "control_rate_hz", "torque_safety_limit_nm", "divergence_rate_limit_deg_s",
    "settle_rate_tol_deg_s", "settle_angle_tol_deg", "settle_hold_s",
    "mode", "lockstep_timeout_s", "fault_policy", "domain_id", "record_bag", "bag_dir",
}) | SENSOR_KEYS | ROS_NODE_KEYS



@dataclass(frozen=True)
class PlantConfig:
    """The checked ``ffr_plant_node`` section (SI units unless the name says otherwise).

    Attributes:
        model: ``chaser`` (Eq. 18) or ``stack`` (Eq. 20).
        plant: ``flexible`` (multibody, panels) or ``rigid`` (one body with the flexible
            model's total inertia).
        hub_model: ``rigid`` (hub inertia completes Eq. 18/20) or ``lumped`` (Eqs. 21-23).
        inertia: beam mass matrix, ``consistent`` or ``lumped``.
        panel_elements: beam elements of the chaser panel.
        envisat_elements: beam elements of Envisat's panel (stack only).
        young_modulus: panel Young's modulus, Pa (None: Table 1 value for the chaser,
            1.71e11 for the stack).
        initial_rates_deg_s: initial body rates, deg/s.
        duration_s: run length, s.
        torque_safety_limit_nm: per-axis clip the plant applies to any torque it receives.
        divergence_rate_limit_deg_s: a hub rate above this on any axis stops the run as diverged.
        criterion: when the run counts as settled.
        ros: the timing and ROS keys the plant node reads (kept as given after checking).
    """

    model: str = "chaser"
    plant: str = "flexible"
    hub_model: str = "rigid"
    inertia: str = "consistent"
    panel_elements: int = 1
    envisat_elements: int = 5
    young_modulus: float | None = None
    chaser_panel_mass_kg: float = 25.0
    envisat_panel_mass_kg: float = 338.0
    panel_modes: int = 0
    initial_rates_deg_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    dt: float = 1e-3
    rho_inf: float = 0.9
    newton_tol: float = 1e-8
    newton_max_iter: int = 25
    jacobian_every: int = 20
    duration_s: float = 120.0
    torque_safety_limit_nm: float = 1000.0
    divergence_rate_limit_deg_s: float = 60.0
    criterion: SettlingCriterion = field(default_factory=SettlingCriterion)
    ros: dict[str, Any] = field(default_factory=dict)


@dataclass
class Scenario:
    """Everything one closed-loop run needs, built from a parameter file's sections."""

    parameters: dict[str, dict[str, Any]]
    plant_config: PlantConfig
    control: ControlSystem


def _section(parameters: dict[str, Any], node: str) -> dict[str, Any]:
    raw = parameters.get(node)
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        raise ScenarioError(f"{node} = {raw!r} is not allowed; allowed: a mapping with a ros__parameters mapping")
    if "ros__parameters" in raw:
        extra = sorted(set(raw) - {"ros__parameters"})
        if extra:
            raise ScenarioError(f"{node} has key(s) {', '.join(extra)} beside ros__parameters; allowed: ros__parameters only")
        inner = raw["ros__parameters"]
        if inner is None:
            return {}
        if not isinstance(inner, dict):
            raise ScenarioError(f"{node}.ros__parameters = {inner!r} is not allowed; allowed: a mapping of parameter names to values")
        return dict(inner)
    return dict(raw)


def normalise_parameters(parameters: Any) -> dict[str, dict[str, Any]]:
    """Node name -> bare parameter dict, for the three nodes; unknown node names are refused."""
    if not isinstance(parameters, dict):
        raise ScenarioError(f"parameter file content = {parameters!r} is not allowed; allowed: a mapping of node names ({', '.join(NODES)})")
    unknown = sorted(str(k) for k in parameters if k not in NODES)
    if unknown:
        raise ScenarioError(f"node section(s) {', '.join(unknown)} are not allowed; allowed: {', '.join(NODES)}")
    return {node: _section(parameters, node) for node in NODES}


def load_parameter_file(path: str | Path) -> dict[str, dict[str, Any]]:
    """Read a ROS 2 parameter file and return node name -> bare parameter dict."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ScenarioError(f"parameter file {str(path)!r} cannot be read: {exc.strerror}") from None
    try:
        content = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ScenarioError(f"parameter file {str(path)!r} is not valid YAML: {exc}") from None
    return normalise_parameters(content)


def _name(key: str) -> str:
    return f"{PLANT_NODE}.{key}"


def _refuse(key: str, value: Any, allowed: str) -> ScenarioError:
    return ScenarioError(f"{_name(key)} = {value!r} is not allowed; allowed: {allowed}")


def _choice(p: dict[str, Any], key: str, default: str, allowed: tuple[str, ...]) -> str:
    value = p.get(key, default)
    if not isinstance(value, str) or value not in allowed:
        raise _refuse(key, value, ", ".join(allowed))
    return value


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and bool(np.isfinite(value))


def _number(p: dict[str, Any], key: str, default: float, low: float = -np.inf, high: float = np.inf,
            strict_low: bool = True) -> float:
    value = p.get(key, default)
    ok = _is_number(value) and (value > low if strict_low else value >= low) and value <= high
    if not ok:
        lower = f"{'>' if strict_low else '>='} {low:g}" if np.isfinite(low) else ""
        upper = f"<= {high:g}" if np.isfinite(high) else ""
        raise _refuse(key, value, "a number " + " and ".join(s for s in (lower, upper) if s))
    return float(value)


def _integer(p: dict[str, Any], key: str, default: int, low: int, high: int | None = None) -> int:
    value = p.get(key, default)
    ok = isinstance(value, int) and not isinstance(value, bool) and value >= low and (high is None or value <= high)
    if not ok:
        bound = f"an integer in [{low}, {high}]" if high is not None else f"an integer >= {low}"
        raise _refuse(key, value, bound)
    return int(value)


def parse_plant_section(plant: dict[str, Any], controller: dict[str, Any] | None = None) -> PlantConfig:
    """Check the ``ffr_plant_node`` section and return it as a ``PlantConfig``.

    ``controller`` (the ``controller_node`` section) is used only to check that a
    ``control_rate_hz`` given in the plant section agrees with the controller's. The
    ``sensor_*`` keys are checked with ``ffr.scenario.factory.build_sensor`` (the sensor model
    itself is built by ``build_sensor`` from this section, by the batch runner and the plant node).
    """
    p = dict(plant or {})
    controller = controller or {}
    topic_keys = {k for k in p if isinstance(k, str) and k.endswith("_topic")}
    unknown = sorted(str(k) for k in set(p) - PLANT_KEYS - topic_keys)
    if unknown:
        raise ScenarioError(
            f"{PLANT_NODE} has unknown parameter(s) {', '.join(unknown)}; allowed: "
            f"{', '.join(sorted(PLANT_KEYS))} and names ending in _topic"
        )
    for key in sorted(topic_keys):
        value = p[key]
        if not isinstance(value, str) or not value or any(c.isspace() for c in value):
            raise _refuse(key, value, "a ROS topic name (non-empty, no spaces)")

    model = _choice(p, "model", "chaser", MODELS)
    if model == "chaser" and "envisat_elements" in p:
        raise _refuse("envisat_elements", p["envisat_elements"], "only with model: stack")
    if model == "chaser" and "envisat_panel_mass_kg" in p:
        raise _refuse("envisat_panel_mass_kg", p["envisat_panel_mass_kg"], "only with model: stack")
    panel_elements = _integer(p, "panel_elements", 1, 1, 50)
    young = p.get("young_modulus")
    if young is not None:
        young = _number(p, "young_modulus", 0.0, 0.0)
    elif model == "chaser" and panel_elements not in (1, 3, 5):
        raise _refuse("panel_elements", panel_elements, "1, 3 or 5 (Table 1) unless young_modulus is given")

    rates = p.get("initial_rates_deg_s", [0.0, 0.0, 0.0])
    if not (isinstance(rates, (list, tuple)) and len(rates) == 3 and all(_is_number(v) for v in rates)):
        raise _refuse("initial_rates_deg_s", rates, "a list of 3 finite numbers (deg/s)")

    control_rate = p.get("control_rate_hz")
    if control_rate is not None:
        other = controller.get("control_rate_hz", 100.0)
        if not _is_number(control_rate) or float(control_rate) != float(other):
            raise _refuse("control_rate_hz", control_rate,
                          f"the controller_node.control_rate_hz value ({other!r}); the plant holds each torque for one control period")

    ros: dict[str, Any] = {key: p[key] for key in sorted(topic_keys)}
    ros["mode"] = _choice(p, "mode", "lockstep", TIMING_MODES)
    ros["lockstep_timeout_s"] = _number(p, "lockstep_timeout_s", 5.0, 0.0)
    ros["fault_policy"] = _choice(p, "fault_policy", "stop", FAULT_POLICIES)
    ros["domain_id"] = _integer(p, "domain_id", 0, 0, 232)
    ros["qos_depth"] = _integer(p, "qos_depth", 10, 1)
    for key, default in (("record_bag", True), ("use_sim_time", False)):
        value = p.get(key, default)
        if not isinstance(value, bool):
            raise _refuse(key, value, "true or false")
        ros[key] = value
    bag_dir = p.get("bag_dir", "")
    if not isinstance(bag_dir, str):
        raise _refuse("bag_dir", bag_dir, "a directory path (string; empty: next to the run output)")
    ros["bag_dir"] = bag_dir

    try:
        build_sensor({key: p[key] for key in SENSOR_KEYS if key in p})
    except ParameterError as error:
        raise ScenarioError(str(error)) from None

    dt = _number(p, "dt", 1e-3, 0.0, 0.1)
    criterion = SettlingCriterion(
        rate_tol_deg_s=_number(p, "settle_rate_tol_deg_s", 0.01, 0.0),
        angle_tol_deg=_number(p, "settle_angle_tol_deg", 0.1, 0.0),
        hold_s=_number(p, "settle_hold_s", 60.0, 0.0),
    )
    return PlantConfig(
        model=model,
        plant=_choice(p, "plant", "flexible", PLANT_KINDS),
        hub_model=_choice(p, "hub_model", "rigid", HUB_MODELS),
        inertia=_choice(p, "inertia", "consistent", INERTIA_OPTIONS),
        panel_elements=panel_elements,
        envisat_elements=_integer(p, "envisat_elements", 5, 1, 50),
        young_modulus=young,
        chaser_panel_mass_kg=_number(p, "chaser_panel_mass_kg", 25.0, 0.0),
        envisat_panel_mass_kg=_number(p, "envisat_panel_mass_kg", 338.0, 0.0),
        panel_modes=_integer(p, "panel_modes", 0, 0, 20),
        initial_rates_deg_s=tuple(float(v) for v in rates),
        dt=dt,
        rho_inf=_number(p, "rho_inf", 0.9, 0.0, 1.0, strict_low=False),
        newton_tol=_number(p, "newton_tol", 1e-8, 0.0, 1e-3),
        newton_max_iter=_integer(p, "newton_max_iter", 25, 1),
        jacobian_every=_integer(p, "jacobian_every", 20, 1),
        duration_s=_number(p, "duration_s", 120.0, 0.0),
        torque_safety_limit_nm=_number(p, "torque_safety_limit_nm", 1000.0, 0.0),
        divergence_rate_limit_deg_s=_number(p, "divergence_rate_limit_deg_s", 60.0, 0.0),
        criterion=criterion,
        ros=ros,
    )


def satellite_spec(config: PlantConfig):
    """The ``ffr.models.satellites.SatelliteSpec`` of the configured chaser or stack."""
    from ffr.models.satellites import chaser_spec, stack_spec

    if config.model == "chaser":
        return chaser_spec(
            elements=config.panel_elements, hub_model=config.hub_model, inertia=config.inertia,
            omega0_deg_s=config.initial_rates_deg_s, E=config.young_modulus,
            panel_mass=config.chaser_panel_mass_kg, modes=config.panel_modes,
        )
    return stack_spec(
        hub_model=config.hub_model, inertia=config.inertia, omega0_deg_s=config.initial_rates_deg_s,
        envisat_elements=config.envisat_elements, chaser_elements=config.panel_elements,
        E=1.71e11 if config.young_modulus is None else config.young_modulus,
        envisat_panel_mass=config.envisat_panel_mass_kg, chaser_panel_mass=config.chaser_panel_mass_kg,
        modes=config.panel_modes,
    )


def integrator_settings(config: PlantConfig):
    """``ffr.engine.simulation.IntegratorSettings`` from the plant section."""
    from ffr.engine.simulation import IntegratorSettings

    return IntegratorSettings(dt=config.dt, rho_inf=config.rho_inf, tol=config.newton_tol,
                              max_iter=config.newton_max_iter, jacobian_every=config.jacobian_every)


def build_plant(config: PlantConfig) -> tuple[Plant, dict[str, Any]]:
    """The plant of ``config`` and the model's inertia report.

    ``plant: flexible`` gives a ``FlexiblePlant``. ``plant: rigid`` gives a ``RigidPlant`` whose
    inertia tensor is the flexible model's total inertia about the hub (from its mass matrix,
    so the comparison isolates the panels' elastic motion), started at the same rates. The
    report is ``ffr.models.satellites.build(spec).report`` (required vs real inertia).
    """
    from ffr.plant.flexible import FlexiblePlant
    from ffr.plant.rigid import RigidPlant
    from ffr.models.satellites import build, model_inertia

    spec = satellite_spec(config)
    omega0 = np.deg2rad(np.asarray(config.initial_rates_deg_s, dtype=float))
    if config.plant == "flexible":
        plant = FlexiblePlant(spec, integrator_settings(config))
        report = dict(plant.model.report)
    else:
        model = build(spec)
        report = dict(model.report)
        inertia = model_inertia(model.system)
        report["rigid_plant_inertia_kg_m2"] = inertia.tolist()
        plant = RigidPlant(inertia, step=config.dt, omega0_BN_B=omega0)
    report["plant"] = config.plant
    report["model"] = config.model
    return plant, report


def ros_extra_keys(parameters: dict[str, dict[str, Any]]) -> set[str]:
    """Keys of the guidance and controller sections that only their ROS nodes read (topics, QoS)."""
    extra: set[str] = set(ROS_NODE_KEYS)
    for node in (GUIDANCE_NODE, CONTROLLER_NODE):
        for key, value in parameters.get(node, {}).items():
            if isinstance(key, str) and key.endswith("_topic"):
                if not isinstance(value, str) or not value or any(c.isspace() for c in value):
                    raise ScenarioError(f"{node}.{key} = {value!r} is not allowed; allowed: a ROS topic name (non-empty, no spaces)")
                extra.add(key)
    return extra


def build_scenario(parameters: dict[str, Any]) -> Scenario:
    """Check every section of a parameter file (node name -> section) and build the control system.

    The plant itself is built separately (``build_plant``), because building it is the slow
    part and a ROS node may want to check a file before it starts.
    """
    sections = normalise_parameters(parameters)
    config = parse_plant_section(sections[PLANT_NODE], sections[CONTROLLER_NODE])
    control = build_control_system(
        {PLANT_NODE: sections[PLANT_NODE], GUIDANCE_NODE: sections[GUIDANCE_NODE],
         CONTROLLER_NODE: sections[CONTROLLER_NODE]},
        plant_step=config.dt, extra_allowed=ros_extra_keys(sections),
    )
    ratio = config.duration_s / control.control_dt
    if abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise ScenarioError(
            f"{_name('duration_s')} = {config.duration_s!r} is not allowed; allowed: a whole number of "
            f"control periods of {control.control_dt:g} s"
        )
    return Scenario(parameters=sections, plant_config=config, control=control)
