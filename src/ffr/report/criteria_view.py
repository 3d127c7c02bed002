"""What the plots draw of a run's success criteria: tolerances, settle time, mode switch.

Read from ``summary["criteria"]`` (the criteria parts: pseudo angles, attitude, appendages, each
with ``asked``, ``tolerances``, ``settle_time_s``, ``hold_s``) when the summary has it, else from
the older keys (``criterion``: ``rate_tol_deg_s``, ``angle_tol_deg``, ``hold_s``). Both the PNG
plots and the HTML report use it, so they draw the same bands.
"""
from __future__ import annotations

import math
from typing import Any


def _finite(value: Any) -> float | None:
    try:
        f = float(value)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def criteria_view(summary: dict[str, Any]) -> dict[str, Any]:
    """Tolerances and times to draw: ``summary["criteria"]`` when present, else today's keys.

    Keys (None when the run has no such criterion): angle_deg (true attitude), pseudo_angle_deg,
    rate_deg_s, tip_deflection_m, settle_time_s, switch_time_s, hold_s.
    """
    view: dict[str, Any] = {"angle_deg": None, "pseudo_angle_deg": None, "rate_deg_s": None,
                            "tip_deflection_m": None, "hold_s": None,
                            "settle_time_s": _finite(summary.get("settle_time_s")),
                            "switch_time_s": _finite(summary.get("switch_time_s"))}
    criteria = summary.get("criteria")
    if isinstance(criteria, dict) and criteria:
        parts = {name: part for name, part in criteria.items() if isinstance(part, dict) and part.get("asked", True)}
        for name, part in parts.items():
            tol = part.get("tolerances", {}) or {}
            if name == "attitude":
                view["angle_deg"] = _finite(tol.get("angle_deg"))
            if name == "pseudo_angles":
                view["pseudo_angle_deg"] = _finite(tol.get("angle_deg"))
            if view["rate_deg_s"] is None:
                view["rate_deg_s"] = _finite(tol.get("rate_deg_s"))
            if name == "appendages":
                view["tip_deflection_m"] = _finite(tol.get("tip_deflection_m"))
            view["hold_s"] = view["hold_s"] or _finite(part.get("hold_s"))
        return view
    criterion = summary.get("criterion") or {}
    view["pseudo_angle_deg"] = _finite(criterion.get("angle_tol_deg"))
    view["rate_deg_s"] = _finite(criterion.get("rate_tol_deg_s"))
    view["hold_s"] = _finite(criterion.get("hold_s"))
    return view
