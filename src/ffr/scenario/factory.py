"""Build guidance, control law, saturation and sensor model from plain parameter dictionaries.

The dictionaries are the ``guidance_node`` and ``controller_node`` sections of a ROS 2
parameter file (either bare or wrapped in ``ros__parameters``), and for the sensor model the
``ffr_plant_node`` section (the plant emulates the sensors, so the ROS plant node publishes the
measured state and the batch loop measures where the plant would); the batch runner and the ROS
nodes build the same objects from the same file. Every value is checked: a bad one raises
``ParameterError`` naming the parameter, its value and what is allowed, and so does a key
that no component reads (a typo must not silently fall back to a default).

Units follow the parameter names: ``_deg``, ``_deg_s``, ``_deg_s2`` for angles and rates as a
person writes them; gains, inertias, torques and times in SI.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable

import numpy as np

from ffr.loop.closed_loop import AttitudeController
from ffr.gnc.guidance import (
    J_TARGET_ENVISAT,
    Guidance,
    PROFILES,
    DetumblingGuidance,
    DetumblingReorientationGuidance,
    ReorientationGuidance,
    SynchronisationGuidance,
)
from ffr.gnc.laws.indi import INDIController
from ffr.gnc.mode_switch import RATE_ERROR_METRICS, ModeSwitchController
from ffr.gnc.laws.ndi import NDIController
from ffr.gnc.laws.pd import PDController
from ffr.gnc.laws.rate import RateController
from ffr.gnc.saturation import Saturation
from ffr.plant.sensors import SensorModel
from ffr.errors import ParameterError

J_CHASER = np.array([1521.0, 1322.0, 560.0])      # kg m^2, Eq. (18)
J_STACK = np.array([130521.0, 27282.0, 134251.0])  # kg m^2, Eq. (20)

LAWS = ("pd", "ndi", "indi")
STRATEGIES = ("rate_then_full_state", "full_state", "rate_only")
ALWAYS_ALLOWED = frozenset({"use_sim_time"})
#: The section whose ``sensor_*`` keys configure the sensor model (the plant emulates the sensors).
SENSOR_SECTION = "ffr_plant_node"
SATURATION_KEYS = frozenset({"torque_limit_nm"})
SENSOR_KEYS = frozenset({
    "sensor_rate_noise_std_deg_s", "sensor_angle_noise_std_deg", "sensor_accel_noise_std_deg_s2",
    "sensor_rate_bias_deg_s", "sensor_angle_bias_deg", "sensor_delay_ticks", "sensor_seed",
})
TIMING_KEYS = frozenset({"control_rate_hz"})
GUIDANCE_KEYS = frozenset({
    "profile", "target_inertia", "target_rates_deg_s", "initial_attitude_q", "initial_pseudo_angles_deg",
    "commanded_pseudo_angles_deg", "angle_reference", "phase_rate_threshold_deg_s",
    "propagation_rtol", "propagation_atol",
})
CONTROLLER_KEYS = frozenset({
    "strategy", "law", "gain_preset", "model_inertia", "bandwidth_rad_s", "rate_bandwidth_rad_s",
    "damping_ratio", "pd_kp", "pd_kd", "ndi_kp", "ndi_kd", "indi_kp", "indi_kd", "rate_kr",
    "pd_feedforward", "reference_feedforward", "switch_metric", "switch_threshold_deg_s",
    "return_threshold_deg_s",
}) | SATURATION_KEYS | TIMING_KEYS



@dataclass(frozen=True)
class GainPreset:
    """Design point for one vehicle: model inertia and loop bandwidths (see docs/control.md).

    Attributes:
        inertia: principal moments, kg m^2.
        bandwidth: full-state natural frequency omega_n, rad/s.
        rate_bandwidth: rate-loop bandwidth omega_r (K_r = J omega_r), rad/s.
        damping: damping ratio zeta of the full-state loop.
        switch_threshold_deg_s, return_threshold_deg_s: mode-switch thresholds.
    """

    inertia: np.ndarray
    bandwidth: float
    rate_bandwidth: float
    damping: float
    switch_threshold_deg_s: float
    return_threshold_deg_s: float


# The chaser panel bends at about 0.5 Hz (3.1 rad/s), the stack's first panel mode at >= 0.05 Hz
# (0.31 rad/s): both presets put the loops a decade below their vehicle's first bending mode.
GAIN_PRESETS: dict[str, GainPreset] = {
    "chaser": GainPreset(J_CHASER, bandwidth=0.3, rate_bandwidth=0.3, damping=0.9,
                         switch_threshold_deg_s=2.0, return_threshold_deg_s=4.0),
    "stack": GainPreset(J_STACK, bandwidth=0.03, rate_bandwidth=0.03, damping=0.9,
                        switch_threshold_deg_s=0.2, return_threshold_deg_s=0.4),
}


def design_gains(inertia: np.ndarray, bandwidth: float, damping: float, rate_bandwidth: float) -> dict[str, np.ndarray]:
    """Per-axis gains placing every law's closed-loop poles at omega_n, zeta on each principal axis.

    With J the principal moments (a diagonal inertia) and the rigid-body model:

    * PD (Eq. 27): K_p = J omega_n^2 (N m/rad), K_d = 2 zeta omega_n J (N m s/rad);
    * NDI (Eq. 28): K_p = omega_n^2 (1/s^2), K_d = 2 zeta omega_n (1/s);
    * INDI (Eqs. 33-35): K_d = 2 zeta omega_n (inner, 1/s), K_p = omega_n / (2 zeta) (outer,
      1/s), so K_d K_p = omega_n^2; the inner loop is 4 zeta^2 times faster than the outer;
    * rate (P): K_r = J omega_r (N m s/rad), a first-order rate loop of bandwidth omega_r.
    """
    j = np.diag(inertia) if np.ndim(inertia) == 2 else np.asarray(inertia, dtype=float)
    wn, zeta, wr = float(bandwidth), float(damping), float(rate_bandwidth)
    return {
        "pd_kp": j * wn**2,
        "pd_kd": 2.0 * zeta * wn * j,
        "ndi_kp": np.full(3, wn**2),
        "ndi_kd": np.full(3, 2.0 * zeta * wn),
        "indi_kp": np.full(3, wn / (2.0 * zeta)),
        "indi_kd": np.full(3, 2.0 * zeta * wn),
        "rate_kr": j * wr,
    }


class _Reader:
    """Typed, checked access to one node's parameters; remembers which keys were read."""

    def __init__(self, section: str, params: dict[str, Any] | None, known: Iterable[str], extra_allowed: Iterable[str] = ()) -> None:
        if params is None:
            params = {}
        if not isinstance(params, dict):
            raise ParameterError(f"{section} must be a mapping of parameter names to values; got {params!r}")
        if set(params) == {"ros__parameters"}:
            params = params["ros__parameters"] or {}
        self.section = section
        self.params = params
        self.used: set[str] = set()
        self.known = set(known) | set(ALWAYS_ALLOWED) | set(extra_allowed)

    def _name(self, key: str) -> str:
        return f"{self.section}.{key}"

    def has(self, key: str) -> bool:
        self.used.add(key)
        return key in self.params

    def raw(self, key: str, default: Any) -> Any:
        self.used.add(key)
        return self.params.get(key, default)

    def choice(self, key: str, default: str, allowed: Iterable[str]) -> str:
        allowed = tuple(allowed)
        value = self.raw(key, default)
        if not isinstance(value, str) or value not in allowed:
            raise ParameterError(f"{self._name(key)} = {value!r} is not allowed; allowed: {', '.join(allowed)}")
        return value

    def boolean(self, key: str, default: bool) -> bool:
        value = self.raw(key, default)
        if not isinstance(value, bool):
            raise ParameterError(f"{self._name(key)} = {value!r} is not allowed; allowed: true or false")
        return value

    def integer(self, key: str, default: int, minimum: int = 0) -> int:
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
            raise ParameterError(f"{self._name(key)} = {value!r} is not allowed; allowed: an integer >= {minimum}")
        return int(value)

    def number(self, key: str, default: float | None, minimum: float = -np.inf, strict_minimum: bool = False) -> float:
        value = self.raw(key, default)
        ok = isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool)
        ok = ok and np.isfinite(value) and (value > minimum if strict_minimum else value >= minimum)
        if not ok:
            bound = f"{'>' if strict_minimum else '>='} {minimum:g}" if np.isfinite(minimum) else "finite"
            raise ParameterError(f"{self._name(key)} = {value!r} is not allowed; allowed: a number {bound}")
        return float(value)

    def vector(self, key: str, default: Any, lengths: tuple[int, ...] = (3,), positive: bool = False,
               allow_scalar: bool = False, allow_inf: bool = False) -> np.ndarray:
        value = self.raw(key, default)
        what = " or ".join(f"a list of {n}" for n in lengths)
        if allow_scalar:
            what = f"a number or {what}"
        what += " positive numbers" if positive else " numbers"
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"{self._name(key)} = {value!r} is not allowed; allowed: {what}") from None
        if isinstance(value, (str, bool)) or (arr.ndim == 0 and not allow_scalar) or (arr.ndim > 0 and arr.shape not in [(n,) for n in lengths]):
            raise ParameterError(f"{self._name(key)} = {value!r} is not allowed; allowed: {what}")
        finite = np.all(~np.isnan(arr)) if allow_inf else np.all(np.isfinite(arr))
        if not finite or (positive and np.any(arr <= 0.0)):
            raise ParameterError(f"{self._name(key)} = {value!r} is not allowed; allowed: {what}")
        return arr.copy()

    def inertia(self, key: str, default: Any) -> np.ndarray:
        arr = self.vector(key, default, lengths=(3, 9))
        matrix = np.diag(arr) if arr.shape == (3,) else arr.reshape(3, 3)
        if np.max(np.abs(matrix - matrix.T)) > 1e-9 * np.max(np.abs(matrix)) or np.min(np.linalg.eigvalsh(matrix)) <= 0.0:
            raise ParameterError(
                f"{self._name(key)} = {self.params.get(key)!r} is not allowed; allowed: 3 positive principal "
                "moments or a symmetric positive-definite 3x3 matrix (9 numbers, row major), kg m^2"
            )
        return matrix

    def reject_unknown(self) -> None:
        unknown = sorted(set(self.params) - self.known)
        if unknown:
            raise ParameterError(
                f"{self.section} has unknown parameter(s) {', '.join(unknown)}; allowed: {', '.join(sorted(self.known))}"
            )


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

    Keys: profile (synchronisation | detumbling | detumbling_reorientation | reorientation),
    target_inertia (3 or 9, kg m^2, Eq. 17 default), target_rates_deg_s (3, default 3.5 on every
    axis), initial_attitude_q (x, y, z, w), initial_pseudo_angles_deg (3),
    commanded_pseudo_angles_deg (3, required for the reorientation profiles), angle_reference
    (hold | none, detumbling), phase_rate_threshold_deg_s (> 0), propagation_rtol,
    propagation_atol.
    """
    r = _Reader("guidance_node", params, GUIDANCE_KEYS, extra_allowed)
    profile = r.choice("profile", "synchronisation", PROFILES)
    q0 = r.vector("initial_attitude_q", [0.0, 0.0, 0.0, 1.0], lengths=(4,))
    if np.linalg.norm(q0) < 1e-6:
        raise ParameterError(f"guidance_node.initial_attitude_q = {q0.tolist()!r} is not allowed; allowed: a non-zero quaternion (x, y, z, w)")
    theta0 = np.deg2rad(r.vector("initial_pseudo_angles_deg", [0.0, 0.0, 0.0]))
    threshold = np.deg2rad(r.number("phase_rate_threshold_deg_s", GAIN_PRESETS["chaser"].switch_threshold_deg_s, 0.0, strict_minimum=True))
    if profile == "synchronisation":
        inertia = r.vector("target_inertia", J_TARGET_ENVISAT.tolist(), lengths=(3, 9), positive=False)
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
        rates = np.deg2rad(r.vector("target_rates_deg_s", [3.5, 3.5, 3.5]))
        rtol = r.number("propagation_rtol", 1e-12, 0.0, strict_minimum=True)
        atol = r.number("propagation_atol", 1e-14, 0.0, strict_minimum=True)
        if rtol >= 1e-3 or atol >= 1e-3:
            raise ParameterError(
                f"guidance_node.propagation_rtol/atol = {rtol!r}/{atol!r} is not allowed; allowed: values in (0, 1e-3)"
            )
        guidance = SynchronisationGuidance(rates, np.diag(matrix), q0, theta0, rtol, atol)
    elif profile == "detumbling":
        mode = r.choice("angle_reference", "hold", ("hold", "none"))
        guidance = DetumblingGuidance(mode, threshold)
    else:
        if not r.has("commanded_pseudo_angles_deg"):
            raise ParameterError(f"guidance_node.commanded_pseudo_angles_deg is required for profile {profile!r}; allowed: 3 numbers (deg)")
        command = np.deg2rad(r.vector("commanded_pseudo_angles_deg", None))
        if profile == "reorientation":
            guidance = ReorientationGuidance(command, q0, theta0)
        else:
            guidance = DetumblingReorientationGuidance(command, q0, theta0, threshold)
    r.reject_unknown()
    return guidance


def build_controller(params: dict[str, Any] | None, extra_allowed: Iterable[str] = ()) -> AttitudeController:
    """Control law (with its mode switch) from the ``controller_node`` parameters.

    Keys: strategy (rate_then_full_state | full_state | rate_only), law (pd | ndi | indi),
    gain_preset (chaser | stack), model_inertia (3 or 9, kg m^2), bandwidth_rad_s,
    rate_bandwidth_rad_s, damping_ratio, pd_kp, pd_kd, ndi_kp, ndi_kd, indi_kp, indi_kd, rate_kr
    (3 each, overriding the designed gains), pd_feedforward (none | reference),
    reference_feedforward (bool, NDI/INDI), switch_metric (max_abs | norm),
    switch_threshold_deg_s, return_threshold_deg_s. Saturation and rate keys are read by
    ``build_saturation`` and ``control_period``. ``sensor_*`` keys are refused with a message
    that they belong in the ``ffr_plant_node`` section (``refuse_sensor_keys``).
    """
    refuse_sensor_keys(params)
    r = _Reader("controller_node", params, CONTROLLER_KEYS, extra_allowed)
    strategy = r.choice("strategy", "rate_then_full_state", STRATEGIES)
    law_name = r.choice("law", "indi", LAWS)
    preset = GAIN_PRESETS[r.choice("gain_preset", "chaser", tuple(GAIN_PRESETS))]
    inertia = r.inertia("model_inertia", preset.inertia.tolist())
    bandwidth = r.number("bandwidth_rad_s", preset.bandwidth, 0.0, strict_minimum=True)
    rate_bandwidth = r.number("rate_bandwidth_rad_s", preset.rate_bandwidth, 0.0, strict_minimum=True)
    damping = r.number("damping_ratio", preset.damping, 0.0, strict_minimum=True)
    gains = design_gains(inertia, bandwidth, damping, rate_bandwidth)
    for key in list(gains):
        gains[key] = r.vector(key, gains[key].tolist(), positive=True)
    rate_law = RateController(gains["rate_kr"])
    if strategy == "rate_only":
        r.reject_unknown()
        return rate_law
    if law_name == "pd":
        feedforward = r.choice("pd_feedforward", "reference", ("none", "reference"))
        law = PDController(gains["pd_kp"], gains["pd_kd"], feedforward, inertia)
    elif law_name == "ndi":
        law = NDIController(gains["ndi_kp"], gains["ndi_kd"], inertia, r.boolean("reference_feedforward", True))
    else:
        law = INDIController(gains["indi_kp"], gains["indi_kd"], inertia, r.boolean("reference_feedforward", True))
    metric = r.choice("switch_metric", "max_abs", RATE_ERROR_METRICS)
    switch = r.number("switch_threshold_deg_s", preset.switch_threshold_deg_s, 0.0, strict_minimum=True)
    back = r.number("return_threshold_deg_s", preset.return_threshold_deg_s, 0.0, strict_minimum=True)
    if back <= switch:
        raise ParameterError(
            f"controller_node.return_threshold_deg_s = {back!r} is not allowed; allowed: a rate above "
            f"switch_threshold_deg_s = {switch!r} (hysteresis)"
        )
    r.reject_unknown()
    return ModeSwitchController(
        rate_law, law, np.deg2rad(switch), np.deg2rad(back), metric, full_state_from_start=(strategy == "full_state"),
    )


def build_saturation(params: dict[str, Any] | None) -> Saturation:
    """Per-axis torque limit from ``controller_node.torque_limit_nm`` (number or 3, > 0, default 50)."""
    r = _Reader("controller_node", params, CONTROLLER_KEYS)
    limit = r.vector("torque_limit_nm", 50.0, positive=True, allow_scalar=True, allow_inf=True)
    return Saturation(limit)


def build_sensor(params: dict[str, Any] | None) -> SensorModel:
    """Sensor model from the ``ffr_plant_node.sensor_*`` keys (all zero or absent: ideal sensors).

    ``params`` is the plant section; its other keys are checked by
    ``ffr.scenario.parameters.parse_plant_section``, not here.
    """
    r = _Reader(SENSOR_SECTION, params, SENSOR_KEYS)
    return SensorModel(
        rate_noise_std=np.deg2rad(r.number("sensor_rate_noise_std_deg_s", 0.0, 0.0)),
        angle_noise_std=np.deg2rad(r.number("sensor_angle_noise_std_deg", 0.0, 0.0)),
        accel_noise_std=np.deg2rad(r.number("sensor_accel_noise_std_deg_s2", 0.0, 0.0)),
        rate_bias=np.deg2rad(r.vector("sensor_rate_bias_deg_s", 0.0, allow_scalar=True)),
        angle_bias=np.deg2rad(r.vector("sensor_angle_bias_deg", 0.0, allow_scalar=True)),
        delay_ticks=r.integer("sensor_delay_ticks", 0, 0),
        seed=r.integer("sensor_seed", 0, 0),
    )


def control_period(params: dict[str, Any] | None, plant_step: float = 1e-3,
                   section: str = "controller_node") -> float:
    """Control period (s) from ``control_rate_hz`` of `section` (default 100 Hz).

    Raises:
        ParameterError: if the rate is not positive or the period is not a whole number of plant
            steps of ``plant_step`` seconds (the zero-order hold spans whole plant steps); the
            message names ``section.control_rate_hz``.
    """
    r = _Reader(section, params, CONTROLLER_KEYS)
    rate = r.number("control_rate_hz", 100.0, 0.0, strict_minimum=True)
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


def build_control_system(
    parameters: dict[str, Any], plant_step: float = 1e-3, extra_allowed: Iterable[str] = (),
) -> ControlSystem:
    """All four components and the control period from a parameter file's node sections.

    ``parameters`` maps node names to their sections: ``guidance_node``, ``controller_node``,
    and ``ffr_plant_node`` for the sensor model (only its ``sensor_*`` keys are read here; the
    rest of it is ``ffr.scenario.parameters``'s to check). Each section may be bare or
    ``{ros__parameters: ...}``. A ``sensor_*`` key in the controller section is refused.
    ``extra_allowed`` names keys that the ROS nodes themselves read (topic names, QoS, ...) and
    that the unknown-key check must therefore accept in either section.
    """
    if not isinstance(parameters, dict):
        raise ParameterError(f"parameters must map node names to sections; got {parameters!r}")
    guidance_params = parameters.get("guidance_node")
    controller_params = parameters.get("controller_node")
    sensor_params = parameters.get(SENSOR_SECTION)
    return ControlSystem(
        guidance=build_guidance(guidance_params, extra_allowed),
        controller=build_controller(controller_params, extra_allowed),
        saturation=build_saturation(controller_params),
        sensor=build_sensor(sensor_params),
        control_dt=control_period(controller_params, plant_step),
    )
