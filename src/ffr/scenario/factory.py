"""Build guidance, control law, saturation and sensor model from plain parameter dictionaries.

The dictionaries are the ``guidance_node`` and ``controller_node`` sections of a ROS 2
parameter file (either bare or wrapped in ``ros__parameters``), and for the sensor model the
``ffr_plant_node`` section (the plant emulates the sensors, so the ROS plant node publishes the
measured state and the batch loop measures where the plant would); the batch runner and the ROS
nodes build the same objects from the same file. Every value is checked: a bad one raises
``ParameterError`` naming the parameter, its value and what is allowed, and so does a key
that no component reads (a typo must not silently fall back to a default).

Every key's type, unit, range and default is in ``ffr.schema.scenario``; this module adds the
rules that tie keys together (the preset's derived defaults, the keys ``gain_preset: model``
requires, hysteresis, a required reorientation or slew command, a positive-definite inertia).

Units follow the parameter names: ``_deg``, ``_deg_s``, ``_deg_s2`` for angles and rates as a
person writes them; gains, inertias, torques and times in SI.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterable

import numpy as np

from ffr.loop.closed_loop import AttitudeController
from ffr.gnc.gain_design import GAIN_KEYS, GAIN_PRESETS, J_CHASER, J_STACK, GainPreset, design_gains, design_inertia
from ffr.gnc.guidance import (
    J_TARGET_ENVISAT,
    Guidance,
    DetumblingGuidance,
    DetumblingReorientationGuidance,
    ReorientationGuidance,
    SynchronisationGuidance,
)
from ffr.gnc.hold import HoldGuidance
from ffr.gnc.rate_track import RateProfile, RateTrackGuidance
from ffr.gnc.slew import SlewGuidance
from ffr.gnc.laws.indi import INDIController
from ffr.gnc.mode_switch import ModeSwitchController
from ffr.gnc.laws.ndi import NDIController
from ffr.gnc.laws.pd import PDController, model_inertia_matrix
from ffr.gnc.laws.rate import RateController
from ffr.gnc.saturation import Saturation
from ffr.plant.sensors import SensorModel
from ffr.errors import ControlLawError, ParameterError
from ffr.schema.keys import Section
from ffr.schema.scenario import (
    CONTROLLER_SECTION,
    GUIDANCE_SECTION,
    MAX_DURATION_S,
    MAX_RATE_DEG_S,
    PLANT_SECTION,
    SECTIONS,
    SENSOR_KEY_NAMES,
)

LAWS = CONTROLLER_SECTION["law"].choices
STRATEGIES = CONTROLLER_SECTION["strategy"].choices
#: The section whose ``sensor_*`` keys configure the sensor model (the plant emulates the sensors).
SENSOR_SECTION = PLANT_SECTION.name
SENSOR_KEYS = SENSOR_KEY_NAMES
#: ``gain_preset: model``: the gains are designed from the plant model's inertia (see ``build_controller``).
MODEL_PRESET = "model"
#: The keys ``gain_preset: model`` needs (the thresholds only with the switching strategy).
MODEL_DESIGN_KEYS = ("bandwidth_rad_s", "damping_ratio", "rate_bandwidth_rad_s")
MODEL_THRESHOLD_KEYS = ("switch_threshold_deg_s", "return_threshold_deg_s")


class _Reader:
    """One node section checked against its schema: every key at construction, typed access after.

    Unknown keys (other than `extra_allowed`, the keys only the ROS nodes read) and bad values are
    refused at once by ``Section.check``; ``get`` then returns a key's value, its schema default,
    or the derived default the builder gives.
    """

    def __init__(self, section: Section, params: dict[str, Any] | None, extra_allowed: Iterable[str] = (),
                 only: Iterable[str] | None = None) -> None:
        if params is None:
            params = {}
        if not isinstance(params, dict):
            raise ParameterError(f"{section.name} must be a mapping of parameter names to values; got {params!r}")
        if set(params) == {"ros__parameters"}:
            params = params["ros__parameters"] or {}
        if only is not None:
            # a builder that reads a few keys of a section whose other keys another builder checks
            keep = set(only)
            params = {k: v for k, v in params.items() if k in keep}
            extra_allowed = ()
        self.section = section
        self.values = section.check(params, extra=set(extra_allowed) | {"use_sim_time"}, include_node_only=only is not None)

    def has(self, key: str) -> bool:
        return key in self.values

    def get(self, key: str, default: Any = None) -> Any:
        """The checked value of `key`, else its schema default, else `default`."""
        return self.section.value(self.values, key, default)

    def array(self, key: str, default: Any = None) -> np.ndarray:
        return np.asarray(self.get(key, default), dtype=float).copy()

    def inertia(self, key: str, default: Any) -> np.ndarray:
        return inertia_tensor(self.get(key, default), f"{self.section.name}.{key}")

    def required(self, key: str, why: str) -> Any:
        """The checked value of `key`; a missing one is refused naming it, `why` and what is allowed."""
        if not self.has(key):
            item = self.section[key]
            raise ParameterError(f"{self.section.name}.{key} is required {why}; allowed: {item.allowed()}")
        return self.get(key)


def inertia_tensor(value: Any, where: str) -> np.ndarray:
    """(3, 3) inertia from 3 moments (diagonal), 9 numbers (row major) or a 3x3 array, kg m^2.

    Raises:
        ParameterError: naming `where` unless the tensor is finite, symmetric and positive definite.
    """
    arr = np.asarray(value, dtype=float)
    try:
        # the laws' own check (3 moments or a symmetric positive-definite 3x3), in the file's words
        return model_inertia_matrix(arr.reshape(3, 3) if arr.size == 9 else arr, where).copy()
    except ControlLawError:
        shown = value.tolist() if hasattr(value, "tolist") else value
        raise ParameterError(
            f"{where} = {shown!r} is not allowed; allowed: 3 positive principal moments or a symmetric "
            "positive-definite 3x3 matrix (9 numbers, row major), kg m^2"
        ) from None


def refuse_sensor_keys(params: dict[str, Any] | None, section: str = "controller_node") -> None:
    """Refuse ``sensor_*`` keys in a section other than the plant's, saying where they belong now.

    The sensor model was configured in the ``controller_node`` section before it moved to the
    plant; a file written for that layout must fail loudly rather than run with ideal sensors.

    Raises:
        ParameterError: naming the first such key (and listing all of them) and ``ffr_plant_node``.
    """
    if not isinstance(params, dict):
        return
    if set(params) == {"ros__parameters"}:
        params = params["ros__parameters"] or {}
    moved = sorted(str(k) for k in params if isinstance(k, str) and k in SENSOR_KEYS)
    if moved:
        key = moved[0]
        others = f" (also {', '.join(moved[1:])})" if len(moved) > 1 else ""
        raise ParameterError(
            f"{section}.{key} = {params[key]!r} is not allowed in {section}{others}: the sensor model belongs to "
            f"the plant now (it publishes the measured state); allowed: the same key in the {SENSOR_SECTION} section"
        )


def build_guidance(params: dict[str, Any] | None, extra_allowed: Iterable[str] = ()) -> Guidance:
    """Guidance profile from the ``guidance_node`` parameters.

    Keys: profile (synchronisation | detumbling | detumbling_reorientation | reorientation | hold |
    slew | rate_track), target_inertia (3 or 9, kg m^2, Eq. 17 default), target_rates_deg_s (3,
    default 3.5 on every axis), initial_attitude_q (x, y, z, w), initial_pseudo_angles_deg (3),
    commanded_pseudo_angles_deg (3, required for the reorientation profiles), angle_reference
    (hold | none, detumbling), phase_rate_threshold_deg_s (> 0), propagation_rtol,
    propagation_atol; slew_target_q (x, y, z, w), slew_rate_limit_deg_s and
    slew_accel_limit_deg_s2 (all three required for slew); rate_profile_deg_s (breakpoints
    [t, wx, wy, wz] flattened, required for rate_track). Only synchronisation uses a target (and
    so Envisat's inertia by default); the other profiles work for any vehicle.
    """
    r = _Reader(GUIDANCE_SECTION, params, extra_allowed)
    profile = r.get("profile")
    q0 = r.array("initial_attitude_q")
    if np.linalg.norm(q0) < 1e-6:
        raise ParameterError(f"guidance_node.initial_attitude_q = {q0.tolist()!r} is not allowed; allowed: a non-zero quaternion (x, y, z, w)")
    theta0 = np.deg2rad(r.array("initial_pseudo_angles_deg"))
    threshold = np.deg2rad(r.get("phase_rate_threshold_deg_s"))
    if profile == "synchronisation":
        inertia = r.array("target_inertia", J_TARGET_ENVISAT.tolist())
        matrix = np.diag(inertia) if inertia.shape == (3,) else inertia.reshape(3, 3)
        if np.max(np.abs(matrix - np.diag(np.diag(matrix)))) > 0.0 or np.any(np.diag(matrix) <= 0.0):
            raise ParameterError(
                f"guidance_node.target_inertia = {inertia.tolist()!r} is not allowed; allowed: positive principal "
                "moments (a diagonal inertia: the target is propagated in its principal axes), kg m^2"
            )
        j1, j2, j3 = np.diag(matrix)
        if j1 > j2 + j3 or j2 > j1 + j3 or j3 > j1 + j2:
            raise ParameterError(
                f"guidance_node.target_inertia = {inertia.tolist()!r} is not allowed; allowed: moments that "
                "satisfy the triangle inequality (each <= sum of the other two)"
            )
        rates = np.deg2rad(r.array("target_rates_deg_s"))
        rtol = r.get("propagation_rtol")
        atol = r.get("propagation_atol")
        if rtol >= 1e-3 or atol >= 1e-3:
            raise ParameterError(
                f"guidance_node.propagation_rtol/atol = {rtol!r}/{atol!r} is not allowed; allowed: values in (0, 1e-3)"
            )
        return SynchronisationGuidance(rates, np.diag(matrix), q0, theta0, rtol, atol)
    if profile == "detumbling":
        return DetumblingGuidance(r.get("angle_reference"), threshold)
    if profile == "hold":
        return HoldGuidance(q0, theta0)
    if profile == "slew":
        why = "for profile 'slew'"
        target = np.asarray(r.required("slew_target_q", why), dtype=float)
        if np.linalg.norm(target) < 1e-6:
            raise ParameterError(f"guidance_node.slew_target_q = {target.tolist()!r} is not allowed; allowed: a "
                                 "non-zero quaternion (x, y, z, w)")
        rate_limit = np.deg2rad(r.required("slew_rate_limit_deg_s", why))
        accel_limit = np.deg2rad(r.required("slew_accel_limit_deg_s2", why))
        return SlewGuidance(target, rate_limit, accel_limit, q0, theta0)
    if profile == "rate_track":
        return RateTrackGuidance(_rate_profile(r.required("rate_profile_deg_s", "for profile 'rate_track'")), q0, theta0)
    if not r.has("commanded_pseudo_angles_deg"):
        raise ParameterError(f"guidance_node.commanded_pseudo_angles_deg is required for profile {profile!r}; allowed: 3 numbers (deg)")
    command = np.deg2rad(r.array("commanded_pseudo_angles_deg"))
    if profile == "reorientation":
        return ReorientationGuidance(command, q0, theta0)
    return DetumblingReorientationGuidance(command, q0, theta0, threshold, r.get("reorientation_origin"))


def _rate_profile(flat: list[float]) -> RateProfile:
    """The ``rate_profile_deg_s`` breakpoints (t s, wx, wy, wz deg/s, flattened) as a ``RateProfile``.

    Raises:
        ParameterError: unless the first time is 0, the times increase strictly up to
            ``MAX_DURATION_S`` and every rate is within +/-``MAX_RATE_DEG_S``.
    """
    rows = np.asarray(flat, dtype=float).reshape(-1, 4)
    times, rates = rows[:, 0], rows[:, 1:]
    where = f"guidance_node.rate_profile_deg_s = {list(flat)!r} is not allowed; allowed: "
    if times[0] != 0.0 or np.any(np.diff(times) <= 0.0) or times[-1] > MAX_DURATION_S:
        raise ParameterError(where + f"breakpoint times (every 4th number, s) starting at 0 and increasing strictly, "
                                     f"at most {MAX_DURATION_S:g} s; got times {times.tolist()!r}")
    if np.any(np.abs(rates) > MAX_RATE_DEG_S):
        raise ParameterError(where + f"rates within +/-{MAX_RATE_DEG_S:g} deg/s")
    return RateProfile(times, np.deg2rad(rates))


def build_controller(params: dict[str, Any] | None, extra_allowed: Iterable[str] = (),
                     model_inertia: np.ndarray | None = None) -> AttitudeController:
    """Control law (with its mode switch) from the ``controller_node`` parameters.

    Keys: strategy (rate_then_full_state | full_state | rate_only | momentum_braking), law (pd | ndi | indi),
    gain_preset (chaser | stack | model), model_inertia (3 or 9, kg m^2), bandwidth_rad_s,
    rate_bandwidth_rad_s, damping_ratio, pd_kp, pd_kd, ndi_kp, ndi_kd, indi_kp, indi_kd, rate_kr
    (3 each, overriding the designed gains), pd_feedforward (none | reference),
    reference_feedforward (bool, NDI/INDI), switch_metric (max_abs | norm),
    switch_threshold_deg_s, return_threshold_deg_s. Saturation and rate keys are read by
    ``build_saturation`` and ``control_period``. ``sensor_*`` keys are refused with a message
    that they belong in the ``ffr_plant_node`` section (``refuse_sensor_keys``).

    ``model_inertia`` (3x3 or 3, kg m^2) is the plant model's inertia about the hub, passed by
    the caller; it is read with ``gain_preset: model`` only (see ``controller_design``).
    """
    return controller_design(params, extra_allowed, model_inertia)[0]


def _vehicle_design(r: _Reader, strategy: str, model_inertia: np.ndarray | None) -> tuple[np.ndarray, GainPreset]:
    """The laws' inertia tensor and the design point (bandwidths, damping, thresholds) of the section."""
    name = r.get("gain_preset")
    if name != MODEL_PRESET:
        preset = GAIN_PRESETS[name]
        inertia = r.inertia("model_inertia", preset.inertia.tolist())
        return inertia, GainPreset(
            inertia=inertia, bandwidth=r.get("bandwidth_rad_s", preset.bandwidth),
            rate_bandwidth=r.get("rate_bandwidth_rad_s", preset.rate_bandwidth),
            damping=r.get("damping_ratio", preset.damping),
            switch_threshold_deg_s=r.get("switch_threshold_deg_s", preset.switch_threshold_deg_s),
            return_threshold_deg_s=r.get("return_threshold_deg_s", preset.return_threshold_deg_s),
        )
    if r.has("model_inertia"):
        inertia = r.inertia("model_inertia", None)
    elif model_inertia is not None:
        inertia = inertia_tensor(model_inertia, "model_inertia (the plant model's inertia about the hub)")
    else:
        raise ParameterError(
            "controller_node.gain_preset = 'model' needs the model's inertia: it comes from the plant model (the "
            "caller passes its inertia about the hub, build_control_system(..., model_inertia=J)) or from "
            "controller_node.model_inertia; neither was given; allowed: controller_node.model_inertia as 3 principal "
            "moments or 9 numbers (row major), kg m^2, or gain_preset chaser or stack"
        )
    why = "with gain_preset 'model'"
    values = {key: r.required(key, why) for key in MODEL_DESIGN_KEYS}
    if strategy == "rate_then_full_state":
        values["switch_threshold_deg_s"] = r.required("switch_threshold_deg_s", why + " and strategy 'rate_then_full_state'")
        if r.get("mode_switch") == "with_return":
            values["return_threshold_deg_s"] = r.required(
                "return_threshold_deg_s", why + ", strategy 'rate_then_full_state' and mode_switch 'with_return'")
        else:
            # the one-way switch never returns: a threshold, if given, is checked and otherwise unused
            values["return_threshold_deg_s"] = r.get("return_threshold_deg_s", 2.0 * values["switch_threshold_deg_s"])
    else:
        # No mode switch happens: the thresholds, if given, are checked and otherwise unused.
        values["switch_threshold_deg_s"] = r.get("switch_threshold_deg_s", 1.0)
        values["return_threshold_deg_s"] = r.get("return_threshold_deg_s", 2.0 * values["switch_threshold_deg_s"])
    return inertia, GainPreset(
        inertia=inertia, bandwidth=values["bandwidth_rad_s"], rate_bandwidth=values["rate_bandwidth_rad_s"],
        damping=values["damping_ratio"], switch_threshold_deg_s=values["switch_threshold_deg_s"],
        return_threshold_deg_s=values["return_threshold_deg_s"],
    )


def controller_design(params: dict[str, Any] | None, extra_allowed: Iterable[str] = (),
                      model_inertia: np.ndarray | None = None) -> tuple[AttitudeController, dict[str, list[float]]]:
    """The controller of ``build_controller`` and the gains it actually uses.

    The design point is the ``gain_preset``:

    * ``chaser`` / ``stack``: the paper's inertia (Eq. 18 / 20) and bandwidths; each of
      ``model_inertia``, ``bandwidth_rad_s``, ``rate_bandwidth_rad_s``, ``damping_ratio`` and the
      thresholds in the file replaces the preset's value; the ``model_inertia`` argument is not
      used (a preset run does not change with the plant model).
    * ``model``: the inertia is ``controller_node.model_inertia`` when the file gives it, else the
      ``model_inertia`` argument (the plant model's inertia about the hub); without either the
      build is refused saying so. ``bandwidth_rad_s``, ``damping_ratio`` and
      ``rate_bandwidth_rad_s`` are required, and with strategy ``rate_then_full_state`` also
      ``switch_threshold_deg_s`` and ``return_threshold_deg_s`` (no rule derives a threshold from
      the vehicle: it depends on the reference, see docs/control.md).

    The gains are ``design_gains`` of the design point, on the diagonal of the inertia tensor in
    body axes (``ffr.gnc.gain_design.design_inertia``); an explicit ``pd_kp`` ... ``rate_kr``
    replaces the designed vector. The laws themselves use the full tensor.

    Returns:
        (controller, gains): gains maps each gain key of the laws the controller runs
        (``rate_kr`` unless the strategy is ``full_state``; the full-state law's two keys unless it
        is ``rate_only``) to its 3 values after overrides, plus ``model_inertia_kg_m2`` (the 9
        numbers of the tensor the laws use, row major), ``design_inertia_kg_m2`` (its diagonal,
        the design's), ``bandwidth_rad_s``, ``damping_ratio``, ``rate_bandwidth_rad_s`` (one
        number each) and, with strategy ``rate_then_full_state``, ``switch_threshold_deg_s`` and
        ``return_threshold_deg_s``.
    """
    refuse_sensor_keys(params)
    r = _Reader(CONTROLLER_SECTION, params, extra_allowed)
    strategy = r.get("strategy")
    law_name = r.get("law")
    if strategy == "momentum_braking":
        return _momentum_braking(r, model_inertia)
    inertia, point = _vehicle_design(r, strategy, model_inertia)
    gains = design_gains(inertia, point.bandwidth, point.damping, point.rate_bandwidth)
    for key in GAIN_KEYS:
        gains[key] = r.array(key, gains[key].tolist())
    used: list[str] = []
    if strategy != "full_state":
        used.append("rate_kr")
    if strategy != "rate_only":
        used += [f"{law_name}_kp", f"{law_name}_kd"]
    record: dict[str, list[float]] = {key: gains[key].tolist() for key in used}
    record["model_inertia_kg_m2"] = inertia.reshape(9).tolist()
    record["design_inertia_kg_m2"] = design_inertia(inertia).tolist()
    record["bandwidth_rad_s"] = [float(point.bandwidth)]
    record["damping_ratio"] = [float(point.damping)]
    record["rate_bandwidth_rad_s"] = [float(point.rate_bandwidth)]

    form = r.get("attitude_error")
    rate_law = RateController(gains["rate_kr"], form)
    if strategy == "rate_only":
        return rate_law, record
    if law_name == "pd":
        law = PDController(gains["pd_kp"], gains["pd_kd"], r.get("pd_feedforward"), inertia, form)
    elif law_name == "ndi":
        law = NDIController(gains["ndi_kp"], gains["ndi_kd"], inertia, r.get("reference_feedforward"), form)
    else:
        law = INDIController(gains["indi_kp"], gains["indi_kd"], inertia, r.get("reference_feedforward"), form)
    switch, back = point.switch_threshold_deg_s, point.return_threshold_deg_s
    one_way = r.get("mode_switch") == "one_way"
    if not one_way and back <= switch:
        raise ParameterError(
            f"controller_node.return_threshold_deg_s = {back!r} is not allowed; allowed: a rate above "
            f"switch_threshold_deg_s = {switch!r} (hysteresis)"
        )
    if strategy == "rate_then_full_state":
        record["switch_threshold_deg_s"] = [float(switch)]
        if not one_way:
            record["return_threshold_deg_s"] = [float(back)]
    controller = ModeSwitchController(
        rate_law, law, np.deg2rad(switch), None if one_way else np.deg2rad(back), r.get("switch_metric"),
        full_state_from_start=(strategy == "full_state"), one_way=one_way, attitude_error=form,
    )
    return controller, record


def _momentum_braking(r: _Reader, model_inertia: np.ndarray | None) -> tuple[AttitudeController, dict[str, list[float]]]:
    """Strategy ``momentum_braking`` (``ffr.gnc.laws.momentum_braking``): its inertia is the preset's, or with
    ``gain_preset: model`` the file's ``model_inertia`` or the plant model's; its design is the panel's."""
    from ffr.gnc.laws.momentum_braking import design_momentum_braking

    preset = r.get("gain_preset")
    if preset != MODEL_PRESET:
        inertia = r.inertia("model_inertia", GAIN_PRESETS[preset].inertia.tolist())
    elif r.has("model_inertia"):
        inertia = r.inertia("model_inertia", None)
    elif model_inertia is not None:
        inertia = inertia_tensor(model_inertia, "model_inertia (the plant model's inertia about the hub)")
    else:
        raise ParameterError(
            "controller_node.gain_preset = 'model' needs the model's inertia (the plant model's, passed by the caller, "
            "or controller_node.model_inertia); neither was given; allowed: controller_node.model_inertia as 3 "
            "principal moments or 9 numbers (row major), kg m^2, or gain_preset stack")
    return design_momentum_braking(
        inertia, preset, r.array("torque_limit_nm"), 1.0 / r.get("control_rate_hz"),
        r.get("panel_frequency_hz"), r.get("panel_clamped_frequency_hz"),
        r.get("rate_bandwidth_rad_s") if r.has("rate_bandwidth_rad_s") else None, r.get("momentum_steering"))


def build_saturation(params: dict[str, Any] | None) -> Saturation:
    """Per-axis torque limit from ``controller_node.torque_limit_nm`` (number or 3, > 0, default 50)."""
    r = _Reader(CONTROLLER_SECTION, params, only=("torque_limit_nm",))
    limit = r.array("torque_limit_nm")
    return Saturation(limit)


def build_sensor(params: dict[str, Any] | None) -> SensorModel:
    """Sensor model from the ``ffr_plant_node.sensor_*`` keys (all zero or absent: ideal sensors).

    ``params`` is the plant section; its other keys are checked by
    ``ffr.scenario.parameters.parse_plant_section``, not here.
    """
    r = _Reader(PLANT_SECTION, params, only=SENSOR_KEYS)
    return SensorModel(
        rate_noise_std=np.deg2rad(r.get("sensor_rate_noise_std_deg_s")),
        angle_noise_std=np.deg2rad(r.get("sensor_angle_noise_std_deg")),
        accel_noise_std=np.deg2rad(r.get("sensor_accel_noise_std_deg_s2")),
        rate_bias=np.deg2rad(r.array("sensor_rate_bias_deg_s")),
        angle_bias=np.deg2rad(r.array("sensor_angle_bias_deg")),
        delay_ticks=r.get("sensor_delay_ticks"),
        seed=r.get("sensor_seed"),
    )


def control_period(params: dict[str, Any] | None, plant_step: float = 1e-3,
                   section: str = "controller_node") -> float:
    """Control period (s) from ``control_rate_hz`` of `section` (default 100 Hz).

    Raises:
        ParameterError: if the rate is not positive or the period is not a whole number of plant
            steps of ``plant_step`` seconds (the zero-order hold spans whole plant steps); the
            message names ``section.control_rate_hz``.
    """
    r = _Reader(SECTIONS[section], params, only=("control_rate_hz",))
    rate = r.get("control_rate_hz", 100.0)
    period = 1.0 / rate
    ratio = period / plant_step
    if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise ParameterError(
            f"{section}.control_rate_hz = {rate!r} is not allowed; allowed: a rate whose period is a "
            f"whole number of plant steps of {plant_step:g} s (e.g. 100.0, 50.0, 10.0)"
        )
    return period


@dataclass
class ControlSystem:
    """Everything the closed loop needs besides the plant."""

    guidance: Guidance
    controller: AttitudeController
    saturation: Saturation
    sensor: SensorModel
    control_dt: float
    #: The gains actually used, per law key, with the inertia and bandwidths of the design
    #: (``controller_design``), for the run summaries.
    gains: dict[str, list[float]] = field(default_factory=dict)


def build_control_system(
    parameters: dict[str, Any], plant_step: float = 1e-3, extra_allowed: Iterable[str] = (),
    model_inertia: np.ndarray | None = None,
) -> ControlSystem:
    """All four components and the control period from a parameter file's node sections.

    ``parameters`` maps node names to their sections: ``guidance_node``, ``controller_node``,
    and ``ffr_plant_node`` for the sensor model (only its ``sensor_*`` keys are read here; the
    rest of it is ``ffr.scenario.parameters``'s to check). Each section may be bare or
    ``{ros__parameters: ...}``. A ``sensor_*`` key in the controller section is refused.
    ``extra_allowed`` names keys that the ROS nodes themselves read (topic names, QoS, ...) and
    that the unknown-key check must therefore accept in either section. ``model_inertia`` is the
    plant model's 3x3 inertia about the hub, used by ``gain_preset: model`` unless the controller
    section gives its own (``controller_design``); ``gains`` records the gains actually used.
    """
    if not isinstance(parameters, dict):
        raise ParameterError(f"parameters must map node names to sections; got {parameters!r}")
    guidance_params = parameters.get("guidance_node")
    controller_params = parameters.get("controller_node")
    sensor_params = parameters.get(SENSOR_SECTION)
    guidance = build_guidance(guidance_params, extra_allowed)
    controller, gains = controller_design(controller_params, extra_allowed, model_inertia)
    return ControlSystem(
        guidance=guidance,
        controller=controller,
        saturation=build_saturation(controller_params),
        sensor=build_sensor(sensor_params),
        control_dt=control_period(controller_params, plant_step),
        gains=gains,
    )
