"""Declare a node's parameters with descriptions and ranges, and hand them to the ffr checks.

Each node declares every key its section of a scenario file may hold (the keys that
``ffr.scenario.parameters`` and ``ffr.scenario.factory`` accept, plus the node's own topic and
command-line keys) with a ``ParameterDescriptor`` that says what the key is and what values are
allowed. Values are declared with dynamic typing so that ``3`` and ``3.0`` are both accepted as
the batch runner accepts them; the values then go through the same checking code as in the
batch runner, which names the parameter, its value and what is allowed when it refuses one.
A key in the parameter file that no declaration covers is refused too (a typo must not fall back
to a default silently).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.parameter import Parameter

from ffr.scenario.parameters import ROS_NODE_KEYS

if TYPE_CHECKING:
    from collections.abc import Iterable

    from rclpy.node import Node


class NodeParameterError(ValueError):
    """A node parameter is not allowed; the message names it, its value and what is allowed."""


@dataclass(frozen=True)
class ParameterSpec:
    """One declared parameter.

    Attributes:
        name: parameter name (as in the scenario file).
        description: what it is, with its unit.
        allowed: the values allowed, as a person reads them (ParameterDescriptor
            ``additional_constraints``).
        default: value used when neither the file nor the command line sets it; None means
            "unset": the ffr library's own default applies.
    """

    name: str
    description: str
    allowed: str
    default: Any = None


def topic_spec(name: str, default: str, what: str) -> ParameterSpec:
    """Spec of a ``*_topic`` parameter (an alternative to `-r` remapping)."""
    return ParameterSpec(name, f'topic name of {what}', 'a ROS topic name (non-empty, no spaces)', default)


def _plain(value: Any) -> Any:
    """A parameter value as plain Python (arrays as lists) for the ffr checks."""
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, 'tolist'):
        return value.tolist()
    return value


def declare(node: Node, specs: Iterable[ParameterSpec]) -> dict[str, Any]:
    """Declare `specs` on `node`; return name -> value of every parameter that is set.

    Raises:
        NodeParameterError: the parameter file or command line sets a name that is not declared.
    """
    specs = list(specs)
    values: dict[str, Any] = {}
    for spec in specs:
        descriptor = ParameterDescriptor(
            name=spec.name, description=spec.description, additional_constraints=spec.allowed,
            dynamic_typing=True)
        parameter = node.declare_parameter(spec.name, spec.default, descriptor)
        if parameter.type_ != Parameter.Type.NOT_SET:
            values[spec.name] = _plain(parameter.value)
    declared = {spec.name for spec in specs} | {'use_sim_time'}
    # rclpy keeps the file and command-line values of undeclared names here and ignores them.
    unknown = sorted(set(node._parameter_overrides) - declared)
    if unknown:
        raise NodeParameterError(
            f'{node.get_name()} has unknown parameter(s) {", ".join(unknown)}; allowed: '
            f'{", ".join(sorted(declared))}')
    return values


def check_choice(node_name: str, values: dict[str, Any], key: str, allowed: tuple[str, ...]) -> str:
    """The string value of `key`, which must be one of `allowed`."""
    value = values.get(key)
    if not isinstance(value, str) or value not in allowed:
        raise NodeParameterError(f'{node_name}.{key} = {value!r} is not allowed; allowed: {", ".join(allowed)}')
    return value


def check_number(node_name: str, values: dict[str, Any], key: str, low: float, high: float = float('inf'),
                 strict_low: bool = True) -> float:
    """The float value of `key`, a finite number in (low, high] (or [low, high])."""
    value = values.get(key)
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    ok = ok and value == value and abs(value) != float('inf')
    ok = ok and (value > low if strict_low else value >= low) and value <= high
    if not ok:
        bound = f'{">" if strict_low else ">="} {low:g}' + (f' and <= {high:g}' if high != float('inf') else '')
        raise NodeParameterError(f'{node_name}.{key} = {value!r} is not allowed; allowed: a number {bound}')
    return float(value)


def check_integer(node_name: str, values: dict[str, Any], key: str, low: int, high: int | None = None) -> int:
    """The integer value of `key`, in [low, high]."""
    value = values.get(key)
    ok = isinstance(value, int) and not isinstance(value, bool) and value >= low and (high is None or value <= high)
    if not ok:
        bound = f'an integer in [{low}, {high}]' if high is not None else f'an integer >= {low}'
        raise NodeParameterError(f'{node_name}.{key} = {value!r} is not allowed; allowed: {bound}')
    return int(value)


def check_topic(node_name: str, values: dict[str, Any], key: str) -> str:
    """The topic name of `key` (non-empty, no spaces)."""
    value = values.get(key)
    if not isinstance(value, str) or not value or any(c.isspace() for c in value):
        raise NodeParameterError(
            f'{node_name}.{key} = {value!r} is not allowed; allowed: a ROS topic name (non-empty, no spaces)')
    return value


def log_configuration(node: Node, values: dict[str, Any], specs: Iterable[ParameterSpec]) -> None:
    """Log every declared parameter: its value, or that the library default applies."""
    lines = []
    for spec in specs:
        if spec.name in values:
            lines.append(f'  {spec.name} = {values[spec.name]!r}')
        else:
            lines.append(f'  {spec.name}: library default')
    node.get_logger().info('configuration:\n' + '\n'.join(lines))


# Descriptions of the guidance and controller keys that ffr.scenario.factory reads.
GUIDANCE_SPECS: tuple[ParameterSpec, ...] = (
    ParameterSpec('profile', 'guidance profile', 'synchronisation, detumbling, detumbling_reorientation, reorientation'),
    ParameterSpec('target_inertia', 'principal inertia of the tumbling target, kg m^2 (Eq. 17 default)',
                  '3 positive numbers or a diagonal 3x3 matrix as 9 numbers, triangle inequality'),
    ParameterSpec('target_rates_deg_s', 'initial body rates of the target, deg/s', '3 finite numbers'),
    ParameterSpec('initial_attitude_q', 'initial reference attitude quaternion (x, y, z, w)', '4 numbers, non-zero'),
    ParameterSpec('initial_pseudo_angles_deg', 'initial reference pseudo Euler angles, deg', '3 finite numbers'),
    ParameterSpec('commanded_pseudo_angles_deg', 'commanded pseudo Euler angles of a reorientation, deg',
                  '3 finite numbers (required for the reorientation profiles)'),
    ParameterSpec('angle_reference', 'detumbling angle reference', 'hold, none'),
    ParameterSpec('phase_rate_threshold_deg_s', 'rate below which a detumbling phase ends, deg/s', 'a number > 0'),
    ParameterSpec('propagation_rtol', 'relative tolerance of the target propagation', 'a number in (0, 1e-3)'),
    ParameterSpec('propagation_atol', 'absolute tolerance of the target propagation', 'a number in (0, 1e-3)'),
)

_GAIN = '3 positive numbers'
CONTROLLER_SPECS: tuple[ParameterSpec, ...] = (
    ParameterSpec('strategy', 'control strategy', 'rate_then_full_state, full_state, rate_only'),
    ParameterSpec('law', 'full-state control law', 'pd, ndi, indi'),
    ParameterSpec('gain_preset', 'vehicle design point of the gains', 'chaser, stack'),
    ParameterSpec('model_inertia', "controller's model inertia, kg m^2",
                  '3 positive numbers or a symmetric positive-definite 3x3 matrix as 9 numbers'),
    ParameterSpec('bandwidth_rad_s', 'full-state loop natural frequency, rad/s', 'a number > 0'),
    ParameterSpec('rate_bandwidth_rad_s', 'rate loop bandwidth, rad/s', 'a number > 0'),
    ParameterSpec('damping_ratio', 'full-state loop damping ratio', 'a number > 0'),
    ParameterSpec('pd_kp', 'PD proportional gains, N m/rad (Eq. 27)', _GAIN),
    ParameterSpec('pd_kd', 'PD derivative gains, N m s/rad (Eq. 27)', _GAIN),
    ParameterSpec('ndi_kp', 'NDI proportional gains, 1/s^2 (Eq. 28)', _GAIN),
    ParameterSpec('ndi_kd', 'NDI derivative gains, 1/s (Eq. 28)', _GAIN),
    ParameterSpec('indi_kp', 'INDI outer-loop gains, 1/s (Eqs. 33-34)', _GAIN),
    ParameterSpec('indi_kd', 'INDI inner-loop gains, 1/s (Eq. 35)', _GAIN),
    ParameterSpec('rate_kr', 'rate-damping gains, N m s/rad', _GAIN),
    ParameterSpec('pd_feedforward', 'PD reference feedforward', 'none, reference'),
    ParameterSpec('reference_feedforward', 'NDI/INDI reference feedforward', 'true, false'),
    ParameterSpec('switch_metric', 'rate-error size used by the mode switch', 'max_abs, norm'),
    ParameterSpec('switch_threshold_deg_s', 'rate error below which full-state control starts, deg/s', 'a number > 0'),
    ParameterSpec('return_threshold_deg_s', 'rate error above which rate control returns, deg/s',
                  'a number > switch_threshold_deg_s'),
    ParameterSpec('torque_limit_nm', 'actuator torque limit per body axis, N m', 'a number > 0 or 3 (inf allowed)'),
    ParameterSpec('control_rate_hz', 'control rate, Hz', 'a number > 0 whose period is a whole number of plant steps'),
)

# The sensor model's keys (ffr.scenario.factory.SENSOR_KEYS), read by the plant node: the plant
# emulates the sensors and publishes the measured state.
SENSOR_SPECS: tuple[ParameterSpec, ...] = (
    ParameterSpec('sensor_rate_noise_std_deg_s', 'rate sensor white noise, deg/s', 'a number >= 0'),
    ParameterSpec('sensor_angle_noise_std_deg', 'angle sensor white noise, deg', 'a number >= 0'),
    ParameterSpec('sensor_accel_noise_std_deg_s2', 'angular acceleration noise, deg/s^2', 'a number >= 0'),
    ParameterSpec('sensor_rate_bias_deg_s', 'rate sensor bias, deg/s', 'a number or 3'),
    ParameterSpec('sensor_angle_bias_deg', 'angle sensor bias, deg', 'a number or 3'),
    ParameterSpec('sensor_delay_ticks', 'sensor delay, whole control ticks', 'an integer >= 0'),
    ParameterSpec('sensor_seed', 'seed of the sensor noise generator', 'an integer >= 0'),
)

QOS_DEPTH_SPEC = ParameterSpec(
    'qos_depth', 'keep-last depth of every publisher and subscription of the node', 'an integer >= 1', 1000)


def library_section(values: dict[str, Any], node_only: Iterable[ParameterSpec] = ()) -> dict[str, Any]:
    """The declared values that ``ffr``'s builders read: without topic names, the ROS-only keys
    (``ffr.scenario.parameters.ROS_NODE_KEYS``), ``wait_for_subscribers`` and the node's own keys
    `node_only`."""
    own = {spec.name for spec in node_only} | {'wait_for_subscribers'}
    return {key: value for key, value in values.items()
            if not key.endswith('_topic') and key not in ROS_NODE_KEYS and key not in own}
