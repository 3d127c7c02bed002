"""One key of a scenario or model file: its type, unit, range, default and description.

A :class:`Key` both describes a key (for the docs' reference table and for the ROS nodes'
``ParameterDescriptor``) and checks a value of it. Values arrive as the YAML loader of
``ffr.schema.yaml_files`` produced them, which types scalars the way ROS 2's parameter parser
does: ``1e-3`` is a float, ``3`` an int, ``true``/``false`` booleans, anything quoted a string.

Checking rules, the same for every reader (batch runner, CLI, ROS nodes, run scripts):

1. ``float`` keys take ints and floats (``3`` becomes ``3.0``), finite unless the key allows
   infinity, inside the key's range; never booleans.
2. ``int`` keys take integers only: ``3.9`` and ``3.0`` are refused, so a value is never rounded
   or cut behind the user's back.
3. ``bool`` keys take ``true`` or ``false`` only.
4. ``choice`` keys take one of the listed strings.
5. ``vector`` keys take a list of one of the allowed lengths (or one number where the key
   allows a scalar), each element checked as a ``float`` key with the key's range.
6. ``str`` keys take a string (``topic`` keys: non-empty, no white space).

A refused value raises :class:`ffr.errors.ParameterError` with the message
``<where> = <value> is not allowed; allowed: <what>``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ffr.errors import ParameterError

KINDS = ("float", "int", "bool", "choice", "vector", "str", "topic", "path")


def _fmt(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if x == int(x) and abs(x) < 1e6:
        return str(int(x))
    return f"{x:g}"


@dataclass(frozen=True)
class Key:
    """One key: what it is, what values it takes, and why those.

    Attributes:
        name: the key as written in the file.
        kind: one of ``KINDS``.
        description: what the key sets, in a few words.
        unit: SI unit (or the unit the name states, ``deg/s``); empty for pure numbers.
        default: the value used when the key is absent; ``None``: no default (see
            ``default_note``), or required where ``required`` is set.
        low, high: inclusive range of a number (or of each element of a vector).
        low_open, high_open: the bound itself is excluded.
        choices: the allowed strings of a ``choice`` key.
        lengths: the allowed list lengths of a ``vector`` key.
        scalar_ok: a ``vector`` key that also takes one number (the same value on every axis).
        allow_inf: a float (or vector element) may be ``.inf``.
        required: the key must be present.
        why: the reason for the range, where it is not obvious (memory, physics, ROS).
        default_note: what applies when there is no fixed default.
        node_only: the key is read by the ROS node only (command line or node plumbing).
    """

    name: str
    kind: str
    description: str
    unit: str = ""
    default: Any = None
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] = ()
    lengths: tuple[int, ...] = ()
    scalar_ok: bool = False
    allow_inf: bool = False
    required: bool = False
    why: str = ""
    default_note: str = ""
    node_only: bool = False

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"key {self.name}: kind {self.kind!r} is not one of {KINDS}")
        if self.kind == "choice" and not self.choices:
            raise ValueError(f"key {self.name}: a choice key needs choices")
        if self.kind == "vector" and not self.lengths:
            raise ValueError(f"key {self.name}: a vector key needs lengths")

    # -- what is allowed, as a person reads it ---------------------------------------------
    def range_text(self) -> str:
        """The numeric range, e.g. ``> 0 and <= 0.1`` or ``in [1, 50]``; empty if unbounded."""
        lo, hi = self.low, self.high
        if math.isinf(lo) and math.isinf(hi):
            return ""
        if math.isinf(hi):
            return f"{'>' if self.low_open else '>='} {_fmt(lo)}"
        if math.isinf(lo):
            return f"{'<' if self.high_open else '<='} {_fmt(hi)}"
        return f"in {'(' if self.low_open else '['}{_fmt(lo)}, {_fmt(hi)}{')' if self.high_open else ']'}"

    def allowed(self) -> str:
        """What values the key takes, in the words of the error messages and the docs."""
        rng = self.range_text()
        unit = f" {self.unit}" if self.unit and self.kind in ("float", "int", "vector") else ""
        if self.kind == "float":
            text = f"a number {rng}".rstrip() if rng else "a finite number"
            return text + unit + (" (.inf allowed)" if self.allow_inf else "")
        if self.kind == "int":
            return (f"an integer {rng}" if rng else "an integer") + unit
        if self.kind == "bool":
            return "true or false"
        if self.kind == "choice":
            return ", ".join(self.choices)
        if self.kind == "vector":
            n = self.lengths
            step = n[1] - n[0] if len(n) > 3 else 0
            if step > 0 and all(b - a == step for a, b in zip(n, n[1:])):
                sizes = f"{n[0]} to {n[-1]} (in groups of {step})"
            else:
                sizes = " or ".join(str(v) for v in n)
            text = f"a list of {sizes} numbers" + (f" {rng}" if rng else "")
            if self.scalar_ok:
                text = "a number or " + text
            return text + unit + (" (.inf allowed)" if self.allow_inf else "")
        if self.kind == "topic":
            return "a ROS topic name (non-empty, no spaces)"
        if self.kind == "path":
            return "a file or folder path (a string)"
        return "a string"

    # -- checking ---------------------------------------------------------------------------
    def refuse(self, where: str, value: Any, allowed: str | None = None) -> ParameterError:
        """The error for `value` at `where` (``section.key`` or ``file: key path``)."""
        return ParameterError(f"{where} = {value!r} is not allowed; allowed: {allowed or self.allowed()}")

    def _in_range(self, x: float) -> bool:
        if math.isnan(x):
            return False
        if math.isinf(x) and not self.allow_inf:
            return False
        lo_ok = x > self.low if self.low_open else x >= self.low
        hi_ok = x < self.high if self.high_open else x <= self.high
        return lo_ok and hi_ok

    def _float(self, value: Any) -> float | None:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            # numpy scalars (ROS hands arrays to the nodes) pass through float()
            if type(value).__module__ == "numpy" and hasattr(value, "dtype") and value.dtype.kind in "iuf":
                value = value.item()
            else:
                return None
        x = float(value)
        return x if self._in_range(x) else None

    def check(self, value: Any, where: str | None = None) -> Any:
        """`value` checked and in its Python form (floats as float, vectors as lists of float).

        Raises:
            ParameterError: naming `where` (default: the key's name), the value and what is allowed.
        """
        where = where or self.name
        kind = self.kind
        if kind == "float":
            x = self._float(value)
            if x is None:
                raise self.refuse(where, value)
            return x
        if kind == "int":
            ok = isinstance(value, int) and not isinstance(value, bool)
            if not ok and type(value).__module__ == "numpy" and getattr(value, "dtype", None) is not None \
                    and value.dtype.kind in "iu":
                value, ok = int(value), True
            if not ok:
                hint = ""
                if isinstance(value, float) and math.isfinite(value):
                    hint = f" ({value!r} is not a whole number)" if value != int(value) \
                        else f" (write {int(value)}, not {value!r})"
                raise self.refuse(where, value, self.allowed() + hint)
            if not self._in_range(float(value)):
                raise self.refuse(where, value)
            return int(value)
        if kind == "bool":
            if not isinstance(value, bool):
                raise self.refuse(where, value)
            return value
        if kind == "choice":
            if not isinstance(value, str) or value not in self.choices:
                raise self.refuse(where, value)
            return value
        if kind == "vector":
            if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
                value = value.tolist()
            if not isinstance(value, (list, tuple)):
                if self.scalar_ok:
                    x = self._float(value)
                    if x is not None:
                        return x
                raise self.refuse(where, value)
            if len(value) not in self.lengths:
                raise self.refuse(where, value)
            out = []
            for item in value:
                x = self._float(item)
                if x is None:
                    raise self.refuse(where, value)
                out.append(x)
            return out
        if kind in ("str", "path"):
            if not isinstance(value, str):
                raise self.refuse(where, value)
            return value
        # topic
        if not isinstance(value, str) or not value or any(c.isspace() for c in value):
            raise self.refuse(where, value)
        return value


@dataclass(frozen=True)
class Section:
    """The keys of one mapping (a node's ``ros__parameters``, or a mapping of a model file).

    Attributes:
        name: the section's name in messages (``ffr_plant_node``, ``sections.<name>``).
        keys: the keys, in the order the docs list them.
        topic_keys: any key ending in ``_topic`` is also allowed (a topic name).
        description: one line for the docs.
    """

    name: str
    keys: tuple[Key, ...]
    topic_keys: bool = False
    description: str = ""

    def __post_init__(self) -> None:
        names = [k.name for k in self.keys]
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise ValueError(f"section {self.name}: keys {dup} are declared twice")

    @property
    def by_name(self) -> dict[str, Key]:
        return {k.name: k for k in self.keys}

    def __getitem__(self, name: str) -> Key:
        return self.by_name[name]

    def __contains__(self, name: object) -> bool:
        return name in self.by_name

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(k.name for k in self.keys)

    def file_keys(self) -> tuple[Key, ...]:
        """The keys a scenario file may set (without the node-only ones)."""
        return tuple(k for k in self.keys if not k.node_only)

    def unknown(self, values: dict[str, Any], extra: set[str] | frozenset[str] = frozenset(),
                include_node_only: bool = False) -> list[str]:
        """The keys of `values` that the section does not have (sorted)."""
        known = {k.name for k in self.keys if include_node_only or not k.node_only} | set(extra)
        out = []
        for key in values:
            if key in known:
                continue
            if self.topic_keys and isinstance(key, str) and key.endswith("_topic"):
                continue
            out.append(str(key))
        return sorted(out)

    def check(self, values: dict[str, Any] | None, extra: set[str] | frozenset[str] = frozenset(),
              include_node_only: bool = False) -> dict[str, Any]:
        """Every key of `values` checked (unknown keys refused); absent keys are left absent.

        Raises:
            ParameterError: the first unknown key (all of them listed) or the first bad value.
        """
        values = dict(values or {})
        unknown = self.unknown(values, extra, include_node_only)
        if unknown:
            allowed = [k.name for k in self.keys if include_node_only or not k.node_only] + sorted(extra)
            if self.topic_keys:
                allowed.append("names ending in _topic")
            raise ParameterError(
                f"{self.name} has unknown parameter(s) {', '.join(unknown)}; allowed: {', '.join(allowed)}")
        out: dict[str, Any] = {}
        table = self.by_name
        for key, value in values.items():
            if key in table:
                out[key] = table[key].check(value, f"{self.name}.{key}")
            elif self.topic_keys and isinstance(key, str) and key.endswith("_topic"):
                out[key] = Key(key, "topic", "topic name").check(value, f"{self.name}.{key}")
            else:
                out[key] = value
        return out

    def value(self, checked: dict[str, Any], name: str, default: Any = None) -> Any:
        """`checked[name]`, else the key's own default, else `default` (a derived default)."""
        if name in checked:
            return checked[name]
        key = self.by_name[name]
        return key.default if key.default is not None else default
