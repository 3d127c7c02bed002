"""Scalar time functions for prescribed coordinates and load histories.

A built-in function is a row of a table (kind + 6 parameters) so the compiled stepper evaluates it
without calling back into Python; a user callable is evaluated in Python once per step.

Kinds (value f, with f' and f'' available to the stepper):
- ``constant``      f = value
- ``constant_rate`` f = offset + rate * t
- ``smooth_ramp``   spin-up of Kane, Ryan & Banerjee (1987): the rate rises from 0 to ``rate`` as
  f'(t) = rate/T (t - T/(2 pi) sin(2 pi t/T)) for t < T, and stays at ``rate`` after
- ``sinusoid``      f = offset + amplitude sin(omega t + phase)
- ``smooth_step``   f rises from ``start`` to ``end`` between t0 and t1 (C1 cubic), constant outside
- ``pulse``         f = amplitude on [t0, t0 + duration), else 0; an impulse I is amplitude I/duration
- ``callable``      f = user_function(t); f' and f'' by central differences
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, NamedTuple

import numpy as np
from numba import njit
from ffr.errors import TimeFunctionError

KIND_CONSTANT = 0
KIND_CONSTANT_RATE = 1
KIND_SMOOTH_RAMP = 2
KIND_SINUSOID = 3
KIND_SMOOTH_STEP = 4
KIND_PULSE = 5
KIND_CALLABLE = -1

# Positions in the (f, f', f'') rows the compiled evaluator returns and the override arrays hold.
VALUE = 0
RATE = 1
ACCELERATION = 2

KINDS = {
    "constant": (KIND_CONSTANT, ("value",)),
    "constant_rate": (KIND_CONSTANT_RATE, ("offset", "rate")),
    "smooth_ramp": (KIND_SMOOTH_RAMP, ("offset", "rate", "ramp_time")),
    "sinusoid": (KIND_SINUSOID, ("offset", "amplitude", "omega", "phase")),
    "smooth_step": (KIND_SMOOTH_STEP, ("start", "end", "t0", "t1")),
    "pulse": (KIND_PULSE, ("amplitude", "t0", "duration")),
}



class TimeValue(NamedTuple):
    """A time function and its first two time derivatives at one instant."""

    value: float          #: f(t)
    rate: float           #: f'(t), per second
    acceleration: float   #: f''(t), per second squared


@dataclass
class TimeFunction:
    """One scalar function of time; see the module docstring for the kinds."""

    kind: str
    params: dict[str, float] = field(default_factory=dict)
    function: Callable[[float], float] | None = None

    def __post_init__(self) -> None:
        if self.kind == "callable":
            if not callable(self.function):
                raise TimeFunctionError("time function kind 'callable' needs a callable 'function'")
            return
        if self.kind not in KINDS:
            raise TimeFunctionError(
                f"time function kind {self.kind!r} is not one of {sorted(KINDS) + ['callable']}")
        names = KINDS[self.kind][1]
        unknown = set(self.params) - set(names)
        if unknown:
            raise TimeFunctionError(
                f"time function {self.kind!r} got unknown parameter(s) {sorted(unknown)}; allowed: {list(names)}")
        for name in names:
            value = self.params.get(name, 0.0)
            if not np.isfinite(float(value)):
                raise TimeFunctionError(f"time function {self.kind!r} parameter {name!r}={value!r} is not finite")
        if self.kind == "smooth_ramp" and float(self.params.get("ramp_time", 0.0)) <= 0.0:
            raise TimeFunctionError(
                f"smooth_ramp 'ramp_time'={self.params.get('ramp_time')!r} must be > 0")
        if self.kind == "smooth_step" and float(self.params.get("t1", 0.0)) <= float(self.params.get("t0", 0.0)):
            raise TimeFunctionError("smooth_step needs t1 > t0")
        if self.kind == "pulse" and float(self.params.get("duration", 0.0)) <= 0.0:
            raise TimeFunctionError(
                f"pulse 'duration'={self.params.get('duration')!r} must be > 0")

    @classmethod
    def constant(cls, value: float) -> "TimeFunction":
        return cls("constant", {"value": float(value)})

    @classmethod
    def constant_rate(cls, rate: float, offset: float = 0.0) -> "TimeFunction":
        return cls("constant_rate", {"offset": float(offset), "rate": float(rate)})

    @classmethod
    def from_spec(cls, spec: object) -> "TimeFunction":
        """Build from a number (constant), a callable, or a mapping {kind: ..., <params>}."""
        if isinstance(spec, TimeFunction):
            return spec
        if callable(spec):
            return cls("callable", function=spec)
        if isinstance(spec, (int, float)):
            return cls.constant(float(spec))
        if isinstance(spec, dict):
            params = dict(spec)
            kind = params.pop("kind", None)
            if kind is None:
                raise TimeFunctionError(f"time function {spec!r} has no 'kind'; allowed: {sorted(KINDS)}")
            return cls(str(kind), {k: float(v) for k, v in params.items()})
        raise TimeFunctionError(f"cannot read a time function from {spec!r}")

    def row(self) -> tuple[int, np.ndarray]:
        """The (kind code, parameter row) the compiled evaluator reads."""
        if self.kind == "callable":
            return KIND_CALLABLE, np.zeros(6)
        code, names = KINDS[self.kind]
        par = np.zeros(6)
        for i, name in enumerate(names):
            par[i] = float(self.params.get(name, 0.0))
        return code, par

    def __call__(self, t: float) -> TimeValue:
        """(f, f', f'') at time t."""
        if self.kind == "callable":
            h = 1e-5
            f0 = float(self.function(t))
            fp = float(self.function(t + h))
            fm = float(self.function(t - h))
            return TimeValue(f0, (fp - fm) / (2 * h), (fp - 2 * f0 + fm) / (h * h))
        code, par = self.row()
        out = evaluate(code, par, t)
        return TimeValue(float(out[VALUE]), float(out[RATE]), float(out[ACCELERATION]))


@njit(cache=True)
def evaluate(kind, p, t):
    """(f, f', f'') of a built-in time function at time t, indexed by VALUE, RATE, ACCELERATION.

    p is the kind's parameter row, in the order of its names in KINDS.
    """
    out = np.zeros(3)
    if kind == KIND_CONSTANT:
        out[VALUE] = p[0]
    elif kind == KIND_CONSTANT_RATE:
        out[VALUE] = p[0] + p[1] * t
        out[RATE] = p[1]
    elif kind == KIND_SMOOTH_RAMP:
        rate, tr = p[1], p[2]
        if t < tr:
            w = 2.0 * np.pi / tr
            out[VALUE] = p[0] + rate / tr * (0.5 * t * t + (np.cos(w * t) - 1.0) / (w * w))
            out[RATE] = rate / tr * (t - np.sin(w * t) / w)
            out[ACCELERATION] = rate / tr * (1.0 - np.cos(w * t))
        else:
            out[VALUE] = p[0] + rate * (0.5 * tr + (t - tr))
            out[RATE] = rate
    elif kind == KIND_SINUSOID:
        out[VALUE] = p[0] + p[1] * np.sin(p[2] * t + p[3])
        out[RATE] = p[1] * p[2] * np.cos(p[2] * t + p[3])
        out[ACCELERATION] = -p[1] * p[2] * p[2] * np.sin(p[2] * t + p[3])
    elif kind == KIND_SMOOTH_STEP:
        a, b, t0, t1 = p[0], p[1], p[2], p[3]
        if t <= t0:
            out[VALUE] = a
        elif t >= t1:
            out[VALUE] = b
        else:
            s = (t - t0) / (t1 - t0)
            out[VALUE] = a + (b - a) * s * s * (3.0 - 2.0 * s)
            out[RATE] = (b - a) * 6.0 * s * (1.0 - s) / (t1 - t0)
            out[ACCELERATION] = (b - a) * (6.0 - 12.0 * s) / ((t1 - t0) * (t1 - t0))
    elif kind == KIND_PULSE:
        if p[1] <= t < p[1] + p[2]:
            out[VALUE] = p[0]
    return out
