"""Declare a node's parameters from the schema, and hand them to the ffr checks.

Each node declares every key of its section (``ffr.schema.scenario``: the keys a scenario file may
hold, plus the node-only keys the run scripts set on its command line) and its topic keys, with a
``ParameterDescriptor`` generated from the schema: the description with its unit, what values are
allowed, and the numeric range where the key has one (so ``ros2 param describe`` shows them). Values are declared with dynamic typing so that ``3`` and ``3.0`` are both accepted as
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

from rclpy.exceptions import InvalidParameterValueException
from rcl_interfaces.msg import FloatingPointRange, IntegerRange

from ffr.errors import ParameterError
from ffr.schema.keys import Key, Section
from ffr.schema.scenario import CONTROLLER_SECTION, GUIDANCE_SECTION, PLANT_SECTION, QOS_DEPTH, SENSOR_KEY_NAMES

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
    key: Key | None = None


def key_spec(key: Key, with_default: bool | None = None) -> ParameterSpec:
    """The declaration of a schema key: description with unit, allowed values, range.

    `with_default`: declare the schema default (the node reads the value itself); the default,
    None, does so for node-only keys and leaves file keys unset, so the library's default (which
    may be derived, e.g. from a gain preset) applies.
    """
    if with_default is None:
        with_default = key.node_only
    unit = f' [{key.unit}]' if key.unit else ''
    default = key.default if with_default else None
    return ParameterSpec(key.name, key.description + unit, key.allowed(), default, key)


def section_specs(section: Section, node_only: bool | None = False,
                  names: Iterable[str] | None = None) -> tuple[ParameterSpec, ...]:
    """Declarations of `section`'s keys (``node_only``: False the file keys, True the node-only
    ones, None both), or of the keys `names` only; ``use_sim_time`` is rclpy's own."""
    keep = set(names) if names is not None else None
    out = []
    for key in section.keys:
        if key.name == 'use_sim_time' or (keep is not None and key.name not in keep):
            continue
        if keep is None and node_only is not None and key.node_only != node_only:
            continue
        out.append(key_spec(key, True if key.name == 'qos_depth' else None))
    return tuple(out)


def _descriptor(spec: ParameterSpec) -> ParameterDescriptor:
    descriptor = ParameterDescriptor(name=spec.name, description=spec.description,
                                     additional_constraints=spec.allowed, dynamic_typing=True)
    key = spec.key
    finite = key is not None and abs(key.low) != float('inf') and abs(key.high) != float('inf')
    if finite and key.kind == 'float':
        descriptor.floating_point_range = [FloatingPointRange(
            from_value=float(key.low), to_value=float(key.high), step=0.0)]
    elif finite and key.kind == 'int':
        descriptor.integer_range = [IntegerRange(from_value=int(key.low), to_value=int(key.high), step=1)]
    return descriptor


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
        try:
            parameter = node.declare_parameter(spec.name, spec.default, _descriptor(spec))
        except InvalidParameterValueException:
            # rclpy refused a value outside the descriptor's range: say it the schema's way
            given = node._parameter_overrides[spec.name].value
            raise NodeParameterError(
                f'{node.get_name()}.{spec.name} = {_plain(given)!r} is not allowed; allowed: {spec.allowed}') from None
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


def check(node_name: str, values: dict[str, Any], key: Key) -> Any:
    """The value of the schema `key` in `values` (its default when absent), checked by the schema."""
    try:
        return key.check(values.get(key.name, key.default), f'{node_name}.{key.name}')
    except ParameterError as error:
        raise NodeParameterError(str(error)) from None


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


# The declarations of the keys that ffr.scenario.factory reads, generated from the schema.
GUIDANCE_SPECS = section_specs(GUIDANCE_SECTION)
CONTROLLER_SPECS = section_specs(CONTROLLER_SECTION)
#: The sensor model's keys, read by the plant node: the plant emulates the sensors.
SENSOR_SPECS = section_specs(PLANT_SECTION, names=sorted(SENSOR_KEY_NAMES))
QOS_DEPTH_SPEC = key_spec(QOS_DEPTH, with_default=True)
ROS_NODE_KEYS = frozenset({'use_sim_time', 'qos_depth'})


def library_section(values: dict[str, Any], node_only: Iterable[ParameterSpec] = ()) -> dict[str, Any]:
    """The declared values that ``ffr``'s builders read: without topic names, the ROS-only keys
    (``ROS_NODE_KEYS``), ``wait_for_subscribers`` and the node's own keys `node_only`."""
    own = {spec.name for spec in node_only} | {'wait_for_subscribers'}
    return {key: value for key, value in values.items()
            if not key.endswith('_topic') and key not in ROS_NODE_KEYS and key not in own}
