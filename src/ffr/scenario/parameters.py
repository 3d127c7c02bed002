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

from ffr.loop.criteria import SettlingCriterion
from ffr.scenario.factory import SENSOR_KEYS, ControlSystem, ParameterError, build_control_system, build_sensor
from ffr.plant.interface import Plant
from ffr.errors import ModelError, ModelFileError, ScenarioError
from ffr.models.model_file import available_models, read_yaml, resolve_model_path
from ffr.schema import scenario as scenario_schema
from ffr.schema.scenario import PLANT_SECTION, TEMPLATE_OVERRIDES
from ffr.schema.yaml_files import load_yaml_file

PLANT_NODE = scenario_schema.PLANT_NODE
GUIDANCE_NODE = scenario_schema.GUIDANCE_NODE
CONTROLLER_NODE = scenario_schema.CONTROLLER_NODE
NODES = scenario_schema.NODES

MODELS = scenario_schema.MODELS
TIMING_MODES = scenario_schema.TIMING_MODES
FAULT_POLICIES = scenario_schema.FAULT_POLICIES

#: The keys a scenario file may give the plant section (node-only keys excluded).
PLANT_KEYS = frozenset(k.name for k in PLANT_SECTION.file_keys())


@dataclass(frozen=True)
class PlantConfig:
    """The checked ``ffr_plant_node`` section (SI units unless the name says otherwise).

    Attributes:
        model: a built-in model name (``chaser``, Eq. 18; ``stack``, Eq. 20; ...) or a model file.
        model_path: the model file it resolves to.
        template_kind: ``chaser`` or ``stack`` for a ``template: satellite`` model, else None.
        given_keys: the keys the section gave (a template-only key given for a model file is
            refused; defaults of template keys apply to template models only).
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
    model_path: str = ""
    template_kind: str | None = "chaser"
    given_keys: frozenset[str] = frozenset()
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
    """Read a ROS 2 parameter file and return node name -> bare parameter dict.

    The file is read as ROS 2 reads it (``ffr.schema.yaml_files``: ``1e-3`` is a float, a key
    given twice or a binary file is refused).
    """
    content = load_yaml_file(path, ScenarioError, "parameter file")
    sections = normalise_parameters(content)
    return absolute_model_path(sections, Path(path).resolve().parent)


def looks_like_path(model: str) -> bool:
    """A ``model`` value that names a file rather than a built-in model."""
    return model.endswith((".yaml", ".yml")) or "/" in model or "\\" in model


def absolute_model_path(sections: dict[str, dict[str, Any]], base_dir: Path) -> dict[str, dict[str, Any]]:
    """`sections` with a relative ``ffr_plant_node.model`` file path made absolute against
    `base_dir` (the scenario file's folder), so every reader of the file, and every copy of it,
    finds the same model file."""
    model = sections.get(PLANT_NODE, {}).get("model")
    if isinstance(model, str) and looks_like_path(model) and not Path(model).expanduser().is_absolute():
        sections[PLANT_NODE]["model"] = str((base_dir / model).resolve())
    return sections


def _name(key: str) -> str:
    return f"{PLANT_NODE}.{key}"


def parse_plant_section(plant: dict[str, Any], controller: dict[str, Any] | None = None) -> PlantConfig:
    """Check the ``ffr_plant_node`` section and return it as a ``PlantConfig``.

    ``controller`` (the ``controller_node`` section) is used only to check that a
    ``control_rate_hz`` given in the plant section agrees with the controller's. The
    ``sensor_*`` keys are checked with ``ffr.scenario.factory.build_sensor`` (the sensor model
    itself is built by ``build_sensor`` from this section, by the batch runner and the plant node).
    """
    controller = controller or {}
    try:
        checked = PLANT_SECTION.check(plant)
    except ParameterError as error:
        raise ScenarioError(str(error)) from None
    p = dict(plant or {})

    def get(key: str) -> Any:
        return PLANT_SECTION.value(checked, key)

    model = get("model")
    try:
        model_path = resolve_model_path(model)
        spec = read_yaml(model_path)
    except ModelFileError as error:
        raise ScenarioError(f"{PLANT_NODE}.model = {model!r} is not allowed; allowed: a built-in model "
                            f"({', '.join(available_models())}) or a model file ({error})") from None
    template_kind = spec.get("model", "chaser") if "template" in spec else None
    for key in sorted(TEMPLATE_OVERRIDES):
        if key in p and (template_kind is None or template_kind not in TEMPLATE_OVERRIDES[key]):
            kinds = ", ".join(TEMPLATE_OVERRIDES[key])
            raise ScenarioError(f"{PLANT_NODE}.{key} = {p[key]!r} is not allowed; allowed: only with a "
                                f"template: satellite model of kind {kinds} (model {model!r} is "
                                f"{'a ' + template_kind if template_kind else 'a model file'}); for a model "
                                "file, write the value into the file")
    panel_elements = get("panel_elements")
    young = checked.get("young_modulus")
    if young is None and template_kind == "chaser" and panel_elements not in (1, 3, 5):
        raise ScenarioError(f"{PLANT_NODE}.panel_elements = {panel_elements!r} is not allowed; allowed: "
                            "1, 3 or 5 (Table 1) unless young_modulus is given")

    control_rate = checked.get("control_rate_hz")
    if control_rate is not None:
        other = controller.get("control_rate_hz", 100.0) if isinstance(controller, dict) else 100.0
        if control_rate != other:
            raise ScenarioError(
                f"{PLANT_NODE}.control_rate_hz = {control_rate!r} is not allowed; allowed: the "
                f"controller_node.control_rate_hz value ({other!r}); the plant holds each torque for one control period")

    ros: dict[str, Any] = {key: checked[key] for key in sorted(checked) if key.endswith("_topic")}
    for key in ("mode", "lockstep_timeout_s", "fault_policy", "domain_id", "qos_depth", "record_bag",
                "use_sim_time", "bag_dir"):
        ros[key] = get(key)

    try:
        build_sensor({key: p[key] for key in SENSOR_KEYS if key in p})
    except ParameterError as error:
        raise ScenarioError(str(error)) from None

    if not (get("settle_pseudo_angles") or get("settle_attitude") or get("settle_appendages")):
        raise ScenarioError(f"{PLANT_NODE}.settle_pseudo_angles, settle_attitude and settle_appendages = false is not "
                            "allowed; allowed: at least one of them true (a run must be judged on something)")
    criterion = SettlingCriterion(
        rate_tol_deg_s=get("settle_rate_tol_deg_s"),
        angle_tol_deg=get("settle_angle_tol_deg"),
        hold_s=get("settle_hold_s"),
        judge_pseudo_angles=get("settle_pseudo_angles"),
        judge_attitude=get("settle_attitude"),
        attitude_tol_deg=get("settle_attitude_tol_deg"),
        attitude_rate_tol_deg_s=get("settle_attitude_rate_tol_deg_s"),
        judge_appendages=get("settle_appendages"),
        tip_deflection_tol_m=get("settle_tip_deflection_m"),
        elastic_energy_tol_j=get("settle_elastic_energy_j"),
    )
    return PlantConfig(
        model=model,
        model_path=str(model_path),
        template_kind=template_kind,
        given_keys=frozenset(str(k) for k in p),
        plant=get("plant"),
        hub_model=get("hub_model"),
        inertia=get("inertia"),
        panel_elements=panel_elements,
        envisat_elements=get("envisat_elements"),
        young_modulus=young,
        chaser_panel_mass_kg=get("chaser_panel_mass_kg"),
        envisat_panel_mass_kg=get("envisat_panel_mass_kg"),
        panel_modes=get("panel_modes"),
        initial_rates_deg_s=tuple(get("initial_rates_deg_s")),
        dt=get("dt"),
        rho_inf=get("rho_inf"),
        newton_tol=get("newton_tol"),
        newton_max_iter=get("newton_max_iter"),
        jacobian_every=get("jacobian_every"),
        duration_s=get("duration_s"),
        torque_safety_limit_nm=get("torque_safety_limit_nm"),
        divergence_rate_limit_deg_s=get("divergence_rate_limit_deg_s"),
        criterion=criterion,
        ros=ros,
    )


def spacecraft(config: PlantConfig):
    """The ``ffr.models.spacecraft.SpacecraftModel`` of the configured model file.

    A template model (the built-in ``chaser`` and ``stack``) takes the section's template keys
    (given or their defaults) as overrides; any other model file takes none of them.
    """
    from ffr.models.spacecraft import spacecraft_from_file

    overrides: dict[str, Any] = {}
    if config.template_kind is not None:
        overrides = {key: getattr(config, key) for key, kinds in TEMPLATE_OVERRIDES.items()
                     if config.template_kind in kinds}
    given_inertia = config.template_kind is not None or "inertia" in config.given_keys
    beam_inertia = config.inertia if given_inertia else None
    try:
        return spacecraft_from_file(config.model_path, overrides=overrides, beam_inertia=beam_inertia,
                                    initial_rates_deg_s=config.initial_rates_deg_s)
    except ModelError as error:
        raise ScenarioError(f"{PLANT_NODE}.model = {config.model!r}: {error}") from None


def integrator_settings(config: PlantConfig):
    """``ffr.engine.simulation.IntegratorSettings`` from the plant section."""
    from ffr.engine.simulation import IntegratorSettings

    return IntegratorSettings(dt=config.dt, rho_inf=config.rho_inf, tol=config.newton_tol,
                              max_iter=config.newton_max_iter, jacobian_every=config.jacobian_every)


def build_plant(config: PlantConfig) -> tuple[Plant, dict[str, Any]]:
    """The plant of ``config`` and the model's inertia report.

    ``plant: flexible`` gives a ``FlexiblePlant`` of the model file. ``plant: rigid`` gives a
    ``RigidPlant`` whose inertia tensor is the flexible model's total inertia about the hub (from
    its mass matrix, so the comparison isolates the panels' elastic motion), started at the same
    rates. The report is the model's (``ffr.models.spacecraft``: required vs real inertia for the
    satellite template, mass properties for any model).
    """
    from ffr.models.spacecraft import hub_inertia
    from ffr.plant.flexible import FlexiblePlant
    from ffr.plant.rigid import RigidPlant

    model = spacecraft(config)
    omega0 = np.deg2rad(np.asarray(config.initial_rates_deg_s, dtype=float))
    if config.plant == "flexible":
        plant = FlexiblePlant(model, integrator_settings(config))
        report = dict(plant.model.report)
    else:
        report = dict(model.report)
        inertia = hub_inertia(model.system, model.hub_node)
        report["rigid_plant_inertia_kg_m2"] = inertia.tolist()
        plant = RigidPlant(inertia, step=config.dt, omega0_BN_B=omega0)
    report["plant"] = config.plant
    report["model"] = config.model
    return plant, report


def needs_model_inertia(sections: dict[str, dict[str, Any]]) -> bool:
    """Whether the controller's gains come from the plant model's inertia (``gain_preset: model``
    without a ``model_inertia`` of its own)."""
    controller = sections.get(CONTROLLER_NODE, {})
    return controller.get("gain_preset") == "model" and "model_inertia" not in controller


def body_inertia(config: PlantConfig) -> np.ndarray:
    """The plant model's inertia about the hub in the hub's body axes at t = 0 (kg m^2, 3x3)."""
    from ffr.models.spacecraft import hub_inertia

    model = spacecraft(config)
    R0 = model.system.nodes[model.hub_node].rotation
    return R0.T @ hub_inertia(model.system, model.hub_node) @ R0


def design_inertia_source(sections: dict[str, dict[str, Any]], config: PlantConfig) -> np.ndarray | None:
    """The model inertia ``gain_preset: model`` designs with, when the file gives none (else None)."""
    return body_inertia(config) if needs_model_inertia(sections) else None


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
        plant_step=config.dt, model_inertia=design_inertia_source(sections, config),
    )
    ratio = config.duration_s / control.control_dt
    if abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise ScenarioError(
            f"{_name('duration_s')} = {config.duration_s!r} is not allowed; allowed: a whole number of "
            f"control periods of {control.control_dt:g} s"
        )
    return Scenario(parameters=sections, plant_config=config, control=control)
