"""The connected-phase campaign of the paper's Table 2 and Figure 12, run across processes.

``ffr-sim campaign table2 --out DIR [--workers N] [--scheduler ADDRESS] [--duration S]
[--hub-model rigid|lumped|both] [--strategies all|paper|ours] [--plant flexible|rigid]
[--only ID,ID,...]`` runs every combination of

* the paper's five control strategies (the rows of Table 2, ``STRATEGIES``) and ours
  (``OWN_STRATEGIES``: ``momentum_braking``, docs/control.md),
* three initial stack rates (3.5 deg/s about all axes, 1.5 deg/s about all axes, 3.5 deg/s
  about z only, ``INITIAL_RATES``),
* four torque limits: the paper's 25, 50 and 100 N m, and the 10 N m sensitivity case,

on the docked stack (Eq. 20) with the rigid hub by default (the lumped hub is the paper's point
masses, Eqs. 21-23, docs/scenarios.md), 72 runs, and writes ``DIR/table2.md``, ``DIR/table2.csv``,
``DIR/runs.json`` and ``DIR/figure12_rate_vs_limit_<hub>.png``. Runs go to a local process pool by
default, or to a Dask distributed scheduler with ``--scheduler ADDRESS`` (the ``distributed``
package is imported only then). Each run is judged by the scenario success criterion
(``ffr.loop.criteria.SettlingCriterion``: attitude, appendages, and the paper's pseudo angles when asked),
the panel over the held interval (``panel_tip_check``) and the momentum bound
(``ffr.loop.momentum_bound``): PASS, FAIL or INFEASIBLE (``verdict``).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import numpy as np
from tqdm import tqdm

from ffr.gnc.gain_design import GAIN_PRESETS
from ffr.loop.batch import RunResult, execute, json_ready
from ffr.loop.criteria import SettlingCriterion, describe, failure_text
from ffr.scenario.parameters import build_scenario
from ffr.errors import CampaignError


#: Default run length (s); see docs/scenarios.md for the measured wall times behind it.
DEFAULT_DURATION_S = 600.0
TORQUE_LIMITS_NM = (25.0, 50.0, 100.0)
SENSITIVITY_LIMIT_NM = 10.0


@dataclass(frozen=True)
class Strategy:
    """One row of Table 2: a guidance profile and a control strategy/law."""

    key: str
    label: str
    guidance: dict[str, Any]
    controller: dict[str, Any]


_DETUMBLE_REORIENT = {"profile": "detumbling_reorientation", "commanded_pseudo_angles_deg": [0.0, 0.0, 0.0],
                      "phase_rate_threshold_deg_s": 0.2}

STRATEGIES: tuple[Strategy, ...] = (
    Strategy("rate_p", "Rate control [P controller]",
             {"profile": "detumbling", "angle_reference": "none"}, {"strategy": "rate_only", "law": "pd"}),
    Strategy("full_state_pd", "Full state control [PD controller]",
             _DETUMBLE_REORIENT, {"strategy": "full_state", "law": "pd"}),
    Strategy("full_state_indi", "Full state control [INDI controller]",
             _DETUMBLE_REORIENT, {"strategy": "full_state", "law": "indi"}),
    Strategy("rate_full_state_pd", "Rate + Full state control [PD controller]",
             _DETUMBLE_REORIENT, {"strategy": "rate_then_full_state", "law": "pd"}),
    Strategy("rate_full_state_indi", "Rate + Full state control [INDI controller]",
             _DETUMBLE_REORIENT, {"strategy": "rate_then_full_state", "law": "indi"}),
)

#: Our row beside the paper's five: the flexible-aware detumbling law (docs/control.md), rate-only
#: like the paper's rate control (no angle reference), so it is judged on the rates and the panel.
OWN_STRATEGIES: tuple[Strategy, ...] = (
    Strategy("momentum_braking", "Momentum-steered braking [ours]",
             {"profile": "detumbling", "angle_reference": "none"}, {"strategy": "momentum_braking"}),
)
ALL_STRATEGIES = STRATEGIES + OWN_STRATEGIES

#: Initial stack rates (deg/s): key -> (column label, rates).
INITIAL_RATES: dict[str, tuple[str, tuple[float, float, float]]] = {
    "3.5_all": ("omega = 3.5 deg/s [all axes]", (3.5, 3.5, 3.5)),
    "1.5_all": ("omega = 1.5 deg/s [all axes]", (1.5, 1.5, 1.5)),
    "3.5_z": ("omega = 3.5 deg/s [Z-axis only]", (0.0, 0.0, 3.5)),
}


#: Seconds to wait for a Dask scheduler to answer before the campaign gives up.
DASK_CONNECT_TIMEOUT_S = 10.0



@dataclass(frozen=True)
class RunSpec:
    """One campaign run: identity and the full parameter file content it runs."""

    run_id: str
    strategy: str
    rates: str
    limit_nm: float
    hub_model: str
    parameters: dict[str, dict[str, Any]]


#: The hub label of a model file's runs (a model file has no hub_model to vary).
MODEL_FILE_HUB = "model"


def stack_parameters(strategy: Strategy, rates_deg_s: Sequence[float], limit_nm: float, duration_s: float,
                     hub_model: str = "rigid", plant: str = "flexible", model: str = "stack") -> dict[str, dict[str, Any]]:
    """The parameter file (node -> ros__parameters) of one Table 2 run.

    On the stack (the default) the run is the paper's, with the stack's gain preset. On any other
    model (a built-in name or a model file) the grid is the same, and the gains are placed on
    that model's own inertia (``gain_preset: model``) at the stack preset's bandwidths, damping
    and thresholds (``ffr.gnc.gain_design.GAIN_PRESETS['stack']``).
    """
    plant_section: dict[str, Any] = {
        "model": model, "plant": plant, "initial_rates_deg_s": [float(v) for v in rates_deg_s],
        "dt": 1e-3, "rho_inf": 0.9, "duration_s": float(duration_s),
    }
    controller: dict[str, Any] = {**strategy.controller, "torque_limit_nm": float(limit_nm), "control_rate_hz": 100.0}
    if model == "stack":
        plant_section.update(hub_model=hub_model, inertia="consistent", panel_elements=1, envisat_elements=5)
        controller["gain_preset"] = "stack"
    elif strategy.controller.get("strategy") == "momentum_braking":
        raise CampaignError(
            f"strategy {strategy.key!r} is not allowed on the model {model!r}: it needs the model's panel "
            "frequencies (controller_node.panel_frequency_hz, panel_clamped_frequency_hz), which the grid does not "
            "know; allowed: the paper's strategies (--strategies paper) or model stack")
    else:
        preset = GAIN_PRESETS["stack"]
        controller.update(gain_preset="model", bandwidth_rad_s=preset.bandwidth, damping_ratio=preset.damping,
                          rate_bandwidth_rad_s=preset.rate_bandwidth,
                          switch_threshold_deg_s=preset.switch_threshold_deg_s,
                          return_threshold_deg_s=preset.return_threshold_deg_s)
    return {
        "ffr_plant_node": {"ros__parameters": plant_section},
        "guidance_node": {"ros__parameters": dict(strategy.guidance)},
        "controller_node": {"ros__parameters": controller},
    }


HUB_CHOICES = {"lumped": ("lumped",), "rigid": ("rigid",), "both": ("lumped", "rigid")}


#: ``--strategies``: the paper's five rows, ours, or all six (the stack's default).
STRATEGY_CHOICES = ("all", "paper", "ours")


def strategy_rows(strategies: str, model: str = "stack") -> tuple[Strategy, ...]:
    """The rows of ``--strategies`` (``all`` on a model file: the paper's five, ours needs panel data)."""
    if strategies not in STRATEGY_CHOICES:
        raise CampaignError(f"--strategies {strategies!r} is not allowed; allowed: {', '.join(STRATEGY_CHOICES)}")
    if strategies == "paper" or (strategies == "all" and model != "stack"):
        return STRATEGIES
    return OWN_STRATEGIES if strategies == "ours" else ALL_STRATEGIES


def table2_runs(duration_s: float = DEFAULT_DURATION_S, hub_model: str = "rigid", plant: str = "flexible",
                model: str = "stack", strategies: str = "all") -> list[RunSpec]:
    """Per hub model 12 runs per strategy: 3 initial rates x (25, 50, 100 N m and 10 N m).

    The paper's five strategies give its 60 runs per hub model (45 of Table 2 and the 15 at 10 N m);
    ``strategies`` ``all`` adds our row (72 on the stack), ``ours`` runs it alone. ``hub_model`` is
    ``rigid`` (the default), ``lumped`` (the paper's point masses, Eqs. 21-23) or ``both``. Run ids
    read ``<hub>__<strategy>__<rates>__<limit>Nm``.
    """
    if hub_model not in HUB_CHOICES:
        raise CampaignError(f"--hub-model {hub_model!r} is not allowed; allowed: {', '.join(HUB_CHOICES)}")
    rows = strategy_rows(strategies, model)
    runs = []
    for hub in (HUB_CHOICES[hub_model] if model == "stack" else (MODEL_FILE_HUB,)):
        for strategy in rows:
            for rates_key, (_, rates) in INITIAL_RATES.items():
                for limit in (SENSITIVITY_LIMIT_NM,) + TORQUE_LIMITS_NM:
                    run_id = f"{hub}__{strategy.key}__{rates_key}__{limit:g}Nm"
                    runs.append(RunSpec(run_id, strategy.key, rates_key, limit, hub,
                                        stack_parameters(strategy, rates, limit, duration_s, hub, plant, model)))
    return runs


#: The series a campaign keeps of each run (for the Figure 12 plot): every this many ticks.
HISTORY_DECIMATION = 10


@dataclass
class CampaignRun:
    """One campaign run's identity and its batch ``RunResult``.

    ``result.summary`` is JSON-ready (NaN as None, as runs.json writes it); ``result.series``
    keeps every ``HISTORY_DECIMATION``-th control tick.
    """

    run_id: str
    strategy: str
    rates: str
    limit_nm: float
    hub_model: str
    result: RunResult

    @property
    def summary(self) -> dict[str, Any]:
        return self.result.summary

    def record(self) -> dict[str, Any]:
        """The run's entry in runs.json (identity and summary)."""
        return {"run_id": self.run_id, "strategy": self.strategy, "rates": self.rates, "limit_nm": self.limit_nm,
                "hub_model": self.hub_model, "summary": self.summary}


#: The campaign's panel judgement (m): every panel tip within this of its undeformed shape over the
#: held interval. 10 mm on the 14.2 m Envisat panel is 0.07 % of its length, the issue's target
#: for the end of a detumbling; it stands in until the run's own appendage criterion
#: (summary["criteria"]["appendages"]) exists, which is then used instead.
TIP_THRESHOLD_M = 0.01


def panel_tip_check(series: Any, summary: dict[str, Any], threshold_m: float = TIP_THRESHOLD_M) -> dict[str, Any]:
    """Largest panel tip deflection (norm, any panel) over the held interval, against ``threshold_m``.

    The interval is [settle time, end] of a settled run, else the last ``hold_s`` of the run (the
    criterion's hold). Keys: ``threshold_m``, ``window_start_s``, ``max_tip_m``, ``final_tip_m``,
    ``max_elastic_energy_j`` (same window), ``met`` (max_tip_m below the threshold), and
    ``settle_time_with_panel_s``: the start of the final interval in which the rate criterion and
    the tip threshold hold together, when it lasts the hold (NaN otherwise). A rigid plant has no
    panels: met, 0 m.
    """
    t = np.asarray(series.t)
    hold = float((summary.get("criterion") or {}).get("hold_s", 60.0))
    settle = summary.get("settle_time_s")
    start = float(settle) if summary.get("settled") and settle is not None and math.isfinite(settle) else (
        float(t[-1]) - hold if len(t) else 0.0)
    window = t >= start - 1e-9
    tips = [np.linalg.norm(np.asarray(v), axis=1) for v in series.tip_deflections.values()]
    tip = np.max(np.vstack(tips), axis=0) if tips else np.zeros(len(t))
    elastic = np.asarray(series.energies.get("elastic", np.zeros(len(t))))
    max_tip = float(np.nanmax(tip[window])) if np.any(window) else float("nan")
    # the settle time with the panel asked too: the start of the final interval in which the rate
    # criterion and the tip both hold, if it lasts the hold (what the appendage criterion gives)
    settle_with_panel = float("nan")
    if len(t):
        from ffr.loop.closed_loop import SettlingCriterion, settled_mask

        crit = summary.get("criterion") or {}
        ok = settled_mask(series, SettlingCriterion(**{k: crit[k] for k in ("rate_tol_deg_s", "angle_tol_deg", "hold_s")
                                                        if k in crit})) & (tip < threshold_m)
        if ok[-1]:
            failing = np.flatnonzero(~ok)
            first = float(t[failing[-1] + 1]) if failing.size else float(t[0])
            if float(t[-1]) - first >= hold:
                settle_with_panel = first
    return {
        "threshold_m": threshold_m, "window_start_s": start, "max_tip_m": max_tip,
        "settle_time_with_panel_s": settle_with_panel,
        "final_tip_m": float(tip[-1]) if len(t) else float("nan"),
        "max_elastic_energy_j": float(np.nanmax(elastic[window])) if np.any(window) else float("nan"),
        "met": bool(math.isfinite(max_tip) and max_tip < threshold_m),
    }


def execute_run(spec: RunSpec) -> CampaignRun:
    """Run one campaign case in this process; its summary and a decimated series.

    The summary gets ``panel_tip_check`` (from the full series, before decimation). Top-level so
    that process pools and Dask workers can pickle it.
    """
    result = execute(build_scenario(spec.parameters))
    result.summary["panel_tip_check"] = panel_tip_check(result.series, result.summary)
    kept = RunResult(series=result.series.decimated(HISTORY_DECIMATION), summary=json_ready(result.summary))
    return CampaignRun(run_id=spec.run_id, strategy=spec.strategy, rates=spec.rates, limit_nm=spec.limit_nm,
                       hub_model=spec.hub_model, result=kept)


def run_local(runs: Sequence[RunSpec], workers: int, progress: Callable[[CampaignRun], None]) -> list[CampaignRun]:
    """Run on a local process pool of ``workers`` processes (1: in this process)."""
    results = []
    if workers <= 1:
        for spec in runs:
            results.append(execute_run(spec))
            progress(results[-1])
        return results
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(execute_run, spec) for spec in runs]
        for future in as_completed(futures):
            results.append(future.result())
            progress(results[-1])
    return results


def run_dask(runs: Sequence[RunSpec], scheduler: Any, progress: Callable[[CampaignRun], None]) -> list[CampaignRun]:
    """Run on a Dask distributed cluster; ``scheduler`` is an address or a ``distributed`` cluster."""
    try:
        from distributed import Client, as_completed as dask_completed
    except ImportError:
        raise CampaignError(
            f"--scheduler {scheduler!r} needs the 'distributed' package (Dask), which is not installed; "
            "allowed: run without --scheduler (local process pool)"
        ) from None
    results = []
    try:
        client = Client(scheduler, timeout=DASK_CONNECT_TIMEOUT_S)
    except OSError as exc:
        raise CampaignError(
            f"--scheduler {scheduler!r} is not allowed: no Dask scheduler answered there within "
            f"{DASK_CONNECT_TIMEOUT_S:g} s ({exc}); allowed: the address of a running scheduler, e.g. tcp://HOST:8786"
        ) from None
    with client:
        futures = client.map(execute_run, list(runs), pure=False)
        for future in dask_completed(futures):
            results.append(future.result())
            progress(results[-1])
    return results


def run_campaign(runs: Sequence[RunSpec], workers: int | None = None, scheduler: Any = None,
                 show_progress: bool = True) -> list[CampaignRun]:
    """Run every spec (local pool, or Dask when ``scheduler`` is given) in the order given."""
    workers = workers or os.cpu_count() or 1
    bar = tqdm(total=len(runs), unit="run", desc="table2", disable=not show_progress, dynamic_ncols=True)

    def progress(result: CampaignRun) -> None:
        bar.set_postfix_str(result.run_id, refresh=False)
        bar.update(1)

    try:
        results = run_dask(runs, scheduler, progress) if scheduler is not None else run_local(runs, workers, progress)
    finally:
        bar.close()
    order = {spec.run_id: i for i, spec in enumerate(runs)}
    return sorted(results, key=lambda r: order[r.run_id])


def _fmt(value: Any, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def panel_met(summary: dict[str, Any]) -> bool:
    """The panel part of the verdict: the run's appendage criterion when it has one, else ``panel_tip_check``."""
    appendages = (summary.get("criteria") or {}).get("appendages")
    if isinstance(appendages, dict) and appendages.get("asked"):
        return bool(appendages.get("met"))
    check = summary.get("panel_tip_check")
    if check is None:
        return True
    later = check.get("settle_time_with_panel_s")
    return bool(check.get("met")) or (isinstance(later, float) and math.isfinite(later))


def settle_time_with_panel(summary: dict[str, Any]) -> float:
    """The settle time with the panel asked too: the run's own when the panel held from it, else the
    later one of ``panel_tip_check`` (NaN when there is none)."""
    settle = summary.get("settle_time_s")
    check = summary.get("panel_tip_check") or {}
    if not summary.get("settled") or settle is None:
        return float("nan")
    if "criteria" in summary or check.get("met", True):
        return float(settle)
    later = check.get("settle_time_with_panel_s")
    return float(later) if isinstance(later, float) else float("nan")


def bound_infeasible(summary: dict[str, Any]) -> bool:
    """The detumbling bound plus the hold exceeds the run: no controller can settle in it."""
    return bool((summary.get("detumble_bound") or {}).get("infeasible"))


def verdict(summary: dict[str, Any]) -> str:
    """PASS (settled, panel within its threshold), INFEASIBLE (not settled, and the momentum bound
    says no controller could in this run length) or FAIL."""
    if summary.get("settled") and panel_met(summary):
        return "PASS"
    if not summary.get("settled") and bound_infeasible(summary):
        return "INFEASIBLE"
    return "FAIL"


CSV_COLUMNS = (
    "run_id", "hub_model", "strategy", "initial_rates", "torque_limit_nm", "result", "settle_time_s",
    "final_rate_error_deg_s", "final_angle_error_deg", "peak_rate_deg_s", "peak_torque_nm", "saturation_fraction",
    "peak_tip_deflection_m", "energy_drift_rel", "sim_time_s", "wall_time_s", "stopped_early", "note",
    "detumble_bound_s", "settle_to_bound_ratio", "max_tip_in_hold_m",
)


def write_csv(results: Sequence[CampaignRun], path: Path) -> None:
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(CSV_COLUMNS)
        for r in results:
            s = r.summary
            writer.writerow([
                r.run_id, r.hub_model, r.strategy, r.rates, r.limit_nm, verdict(s), s.get("settle_time_s"),
                s.get("final_rate_error_deg_s"), s.get("final_angle_error_deg"), s.get("peak_rate_deg_s"),
                s.get("peak_torque_nm"), s.get("saturation_fraction"), s.get("peak_tip_deflection_m"),
                s.get("energy_drift_rel"), s.get("sim_time_s"), s.get("wall_time_s"), s.get("stopped_early"),
                s.get("note", ""), s.get("detumble_bound_s"), s.get("settle_to_bound_ratio"),
                (s.get("panel_tip_check") or {}).get("max_tip_m"),
            ])


def _cell(summary: dict[str, Any]) -> str:
    tip = (summary.get("panel_tip_check") or {}).get("max_tip_m")
    tip_text = f", tip {tip * 1e3:.1f} mm" if isinstance(tip, float) and math.isfinite(tip) else ""
    ratio = summary.get("settle_to_bound_ratio")
    ratio_text = f", {ratio:.2f} x bound" if isinstance(ratio, float) and math.isfinite(ratio) else ""
    if summary.get("settled") and panel_met(summary):
        settle = settle_time_with_panel(summary)
        bound = summary.get("detumble_bound_s")
        if isinstance(bound, float) and bound > 0.0 and math.isfinite(settle):
            ratio_text = f", {settle / bound:.2f} x bound"
        return f"PASS ({_fmt(settle, 4)} s{ratio_text}{tip_text})"
    if summary.get("settled"):
        return f"FAIL (panel: rates settled at {_fmt(summary.get('settle_time_s'), 4)} s{tip_text})"
    if bound_infeasible(summary):
        return f"INFEASIBLE (bound {_fmt(summary.get('detumble_bound_s'), 4)} s + hold > run)"
    if summary.get("stopped_early"):
        return f"FAIL ({summary.get('failure')} at {_fmt(summary.get('stop_time_s'), 3)} s)"
    if summary.get("criteria"):
        return f"FAIL ({failure_text(summary)})"  # the parts not met (ffr.loop.criteria)
    note = str(summary.get("note", ""))
    if note.startswith("within tolerance only"):
        held = note.split("last ")[-1].split(" s")[0]
        return f"FAIL (in tolerance for the last {held} s only)"
    angle = summary.get("final_angle_error_deg")
    angle_text = f", angle err {_fmt(angle, 2)} deg" if isinstance(angle, float) and math.isfinite(angle) else ""
    return f"FAIL (rate err {_fmt(summary.get('final_rate_error_deg_s'), 2)} deg/s{angle_text})"


def write_markdown(results: Sequence[CampaignRun], path: Path, meta: dict[str, Any]) -> None:
    """Per hub model, the Table 2 layout (strategy rows, rate x limit columns); then one line per run."""
    lines = [
        "# Table 2 campaign: connected phase (stack)",
        "",
        f"Plant `{meta['plant']}`, {meta['duration_s']:g} s simulated per run, "
        f"{len(results)} runs in {meta['wall_time_s']:.0f} s wall time ({meta['executor']}).",
        f"Criterion: {describe(SettlingCriterion(**meta['criterion']))}. A cell gives the result and the settle "
        "time, the parts not met with their final values, or how and when the run was stopped. PASS also needs "
        f"every panel tip below {TIP_THRESHOLD_M * 1e3:g} mm over the held interval; INFEASIBLE: not settled, "
        "and the momentum bound plus the hold exceeds the run (ffr.loop.momentum_bound). The last row of each "
        "table is that bound.",
    ]
    for hub in sorted({r.hub_model for r in results}):
        group = [r for r in results if r.hub_model == hub]
        by_key = {(r.strategy, r.rates, r.limit_nm): r for r in group}
        limits = sorted({r.limit_nm for r in group})
        rate_keys = [k for k in INITIAL_RATES if any(r.rates == k for r in group)]
        passed = sum(1 for r in group if verdict(r.summary) == "PASS")
        infeasible = sum(1 for r in group if verdict(r.summary) == "INFEASIBLE")
        lines += ["", f"## Hub model `{hub}`: {passed} of {len(group)} runs PASS, {infeasible} INFEASIBLE by the bound", ""]
        lines.append("| strategy | " + " | ".join(f"{INITIAL_RATES[k][0]}, +/-{lim:g} N m" for k in rate_keys for lim in limits) + " |")
        lines.append("|" + " --- |" * (1 + len(rate_keys) * len(limits)))
        for strategy in ALL_STRATEGIES:
            cells = [_cell(by_key[(strategy.key, k, lim)].summary) if (strategy.key, k, lim) in by_key else ""
                     for k in rate_keys for lim in limits]
            if any(cells):
                lines.append(f"| {strategy.label} | " + " | ".join(cells) + " |")
        bounds = []
        for k in rate_keys:
            for lim in limits:
                found = [r.summary.get("detumble_bound_s") for r in group if r.rates == k and r.limit_nm == lim]
                value = next((b for b in found if isinstance(b, float)), None)
                infeasible = any(bound_infeasible(r.summary) for r in group if r.rates == k and r.limit_nm == lim)
                bounds.append("-" if value is None else f"{value:.1f} s" + (" (> run - hold)" if infeasible else ""))
        # the larger of |H0| / ||T||_2 and the bound from the gyroscopic invariants (momentum_bound)
        lines.append("| Lower bound (max of \\|H0\\| / \\|T\\|_2 and the invariant bound) | " + " | ".join(bounds) + " |")
    lines += ["", "## Runs", "",
              "| run | result | settle (s) | final rate err (deg/s) | final angle err (deg) | peak rate (deg/s) | "
              "peak torque (N m) | saturated | peak tip (m) | wall (s) | note |",
              "|" + " --- |" * 11]
    for r in results:
        s = r.summary
        lines.append(
            f"| {r.run_id} | {verdict(s)} | {_fmt(s.get('settle_time_s'), 4)} | {_fmt(s.get('final_rate_error_deg_s'))} | "
            f"{_fmt(s.get('final_angle_error_deg'))} | {_fmt(s.get('peak_rate_deg_s'))} | {_fmt(s.get('peak_torque_nm'))} | "
            f"{_fmt(s.get('saturation_fraction'), 2)} | {_fmt(s.get('peak_tip_deflection_m'))} | {_fmt(s.get('wall_time_s'), 3)} | "
            f"{s.get('note', '')} |"
        )
    path.write_text("\n".join(lines) + "\n")


def write_figure12(results: Sequence[CampaignRun], out_dir: Path) -> list[str]:
    """Per hub model: rate-control detumbling from 3.5 deg/s about all axes, one line per torque limit.

    When every 3.5 deg/s all-axes run of a hub model was stopped early (nothing to plot), the
    initial rate whose runs lasted longest is shown instead.
    """
    from ffr.report.plots import plot_rate_vs_limit

    files = []
    for hub in sorted({r.hub_model for r in results}):
        chosen = [r for r in results if r.hub_model == hub and r.strategy == "rate_p"]
        if not chosen:
            continue
        def reach(key: str) -> float:
            return min(float(r.summary.get("sim_time_s") or 0.0) for r in chosen if r.rates == key)

        keys = [k for k in INITIAL_RATES if any(r.rates == k for r in chosen)]
        longest = max(reach(k) for k in keys)
        rates_key = next(k for k in keys if reach(k) == longest)
        histories = {
            r.limit_nm: (r.result.series.t, r.result.series.omega.reshape(-1, 3))
            for r in chosen if r.rates == rates_key
        }
        files.append(plot_rate_vs_limit(
            histories, out_dir / f"figure12_rate_vs_limit_{hub}.png",
            f"Stack ({hub} hub), rate-control detumbling from {INITIAL_RATES[rates_key][0]}",
        ))
    return files


def write_outputs(results: Sequence[CampaignRun], out_dir: Path, meta: dict[str, Any]) -> list[str]:
    """table2.csv, table2.md, runs.json (identities and summaries) and the Figure 12 plots."""
    out_dir.mkdir(parents=True, exist_ok=True)
    write_csv(results, out_dir / "table2.csv")
    write_markdown(results, out_dir / "table2.md", meta)
    runs = [r.record() for r in results]
    (out_dir / "runs.json").write_text(json.dumps({"meta": meta, "runs": runs}, indent=2) + "\n")
    from ffr.report.html_report import write_sweep_pages

    pages = write_sweep_pages(out_dir, [(r.run_id, r.result.series, r.summary) for r in results])
    return ["table2.csv", "table2.md", "runs.json"] + write_figure12(results, out_dir) + pages


def _select(runs: list[RunSpec], only: str | None) -> list[RunSpec]:
    if not only:
        return runs
    wanted = [w.strip() for w in only.split(",") if w.strip()]
    known = {r.run_id: r for r in runs}
    unknown = [w for w in wanted if w not in known]
    if unknown:
        raise CampaignError(f"--only {','.join(unknown)} is not allowed; allowed: run ids such as {runs[0].run_id} "
                            "(strategy__rates__limit, see table2.csv)")
    return [known[w] for w in wanted]


def table2(out_dir: Path, workers: int | None = None, scheduler: Any = None, duration_s: float = DEFAULT_DURATION_S,
           hub_model: str = "rigid", plant: str = "flexible", only: str | None = None,
           show_progress: bool = True, model: str = "stack", strategies: str = "all") -> dict[str, Any]:
    """Run the Table 2 campaign (or the ``only`` subset) and write its outputs; returns the meta record."""
    if not (math.isfinite(duration_s) and duration_s > 0.0):
        raise CampaignError(f"--duration {duration_s!r} is not allowed; allowed: a positive number of seconds")
    runs = _select(table2_runs(duration_s, hub_model, plant, model, strategies), only)
    # check every parameter set before any process starts
    for spec in runs:
        build_scenario(spec.parameters)
    start = time.perf_counter()
    results = run_campaign(runs, workers, scheduler, show_progress)
    wall = time.perf_counter() - start
    meta = {
        "campaign": "table2", "model": model, "hub_model": hub_model if model == "stack" else None,
        "plant": plant, "duration_s": duration_s, "strategies": strategies,
        "runs": len(results), "passed": sum(1 for r in results if verdict(r.summary) == "PASS"),
        "infeasible": sum(1 for r in results if verdict(r.summary) == "INFEASIBLE"),
        "wall_time_s": wall, "executor": f"dask scheduler {scheduler}" if scheduler is not None else
        f"local pool of {workers or os.cpu_count() or 1} processes",
        "criterion": asdict(SettlingCriterion()),
    }
    meta["files"] = write_outputs(results, Path(out_dir), meta)
    return meta


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ffr-sim campaign", description="Run a control campaign (the stack's, or on any model).")
    p.add_argument("name", choices=("table2",), help="campaign: table2 (the paper's Table 2 grid and Figure 12)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--workers", type=int, default=None, metavar="N", help="local processes (default: all cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="Dask distributed scheduler address")
    p.add_argument("--duration", type=float, default=DEFAULT_DURATION_S, metavar="S",
                   help=f"simulated seconds per run (default {DEFAULT_DURATION_S:g})")
    p.add_argument("--hub-model", choices=tuple(HUB_CHOICES), default="rigid",
                   help="stack hub model: rigid (default: the hub carries the Eq. 20 inertia), lumped (the paper's "
                        "point masses, Eqs. 21-23: 0.054 kg m^2 about the panel axis, diverges at once), or both")
    p.add_argument("--strategies", choices=STRATEGY_CHOICES, default="all",
                   help="rows: all (the paper's five and ours, default), paper, or ours (momentum_braking)")
    p.add_argument("--plant", choices=("flexible", "rigid"), default="flexible", help="plant (default flexible)")
    p.add_argument("--model", default="stack", metavar="MODEL",
                   help="the vehicle: stack (default, the paper's) or any built-in name or model file; "
                        "gains on its own inertia at the stack's bandwidths")
    p.add_argument("--only", default=None, metavar="ID,ID", help="run only these run ids")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def main(argv: Iterable[str] | None = None) -> int:
    """``ffr-sim campaign ...`` entry point; returns the exit code (0 done)."""
    args = build_parser().parse_args(list(argv) if argv is not None else None)
    if args.workers is not None and args.workers < 1:
        raise CampaignError(f"--workers {args.workers} is not allowed; allowed: an integer >= 1")
    model = args.model
    if model != "stack" and (model.endswith((".yaml", ".yml")) or "/" in model):
        model = str(Path(model).expanduser().resolve())
    meta = table2(Path(args.out), args.workers, args.scheduler, args.duration, args.hub_model, args.plant,
                  args.only, not args.no_progress, model, args.strategies)
    print(f"table2: {meta['passed']}/{meta['runs']} runs settled; {meta['wall_time_s']:.0f} s wall; outputs in {args.out}")
    return 0
