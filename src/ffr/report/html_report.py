"""One self-contained HTML page of a run (``ffr-sim report RUN_DIR``, ``write_run_page``): the summary and interactive plots.

The page needs no network: plotly.js (from the pinned ``plotly`` wheel, its bundled
``plotly.min.js``) and the figures are inlined, each gzip-compressed and base64-encoded, and
unpacked in the browser with the standard ``DecompressionStream`` (Chrome 80, Firefox 113,
Safari 16.4). Curves are decimated for display with ``ffr.report.decimate`` (min and max per
bucket: no peak is hidden), so a 600 s run at 1 kHz stays near 2.5 MB.

What the page holds (each plot's id in brackets; the figures of ``build_figures``):

1. the summary table (summary.json: settled, settle time, criteria parts, peaks, drift, ROS run);
2. body rates with their references [rates] and the rate error on a log scale with its
   tolerance [rate_error];
3. the true attitude error (rotation angle of q_R^-1 q) and the pseudo angle errors, linear with
   the tolerance bands [attitude] and as magnitudes on a log scale with the tolerance lines
   [attitude_log]; the settle time and the mode switch marked on every time plot;
4. applied and commanded torques with the +/- limits, saturated ticks shaded [torques];
5. panel tip deflections [tips]; energies [energies] and the total's drift [energy_drift];
6. the amplitude spectrum of each panel's tip deflection with the model's mode frequencies
   marked [spectrum];
7. ROS runs: the command latency histogram [latency] and the deadline misses [deadlines].
"""
from __future__ import annotations

import base64
import functools
import gzip
import html
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ffr.loop.timeseries import TimeSeries
from ffr.report.criteria_view import criteria_view
from ffr.report.decimate import DEFAULT_BUCKETS, minmax_indices

AXES = ("x", "y", "z")
AXIS_COLOURS = ("#d62728", "#2ca02c", "#1f77b4")
PANEL_DASH = ("solid", "dash", "dot", "dashdot")
PLOT_HEIGHT = 360


def plotly_js() -> str:
    """The text of plotly.min.js from the installed ``plotly`` package."""
    import plotly

    path = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"
    return path.read_text(encoding="utf-8")


def true_attitude_error_deg(series: TimeSeries) -> np.ndarray:
    """(N,) rotation angle of q_ref^-1 q in degrees (shortest rotation).

    ``ffr.loop.criteria.attitude_error_deg`` where the tree has it (the criteria's own
    definition), else the same quantity computed here.
    """
    try:
        from ffr.loop.criteria import attitude_error_deg
    except ImportError:
        attitude_error_deg = None
    if attitude_error_deg is not None:
        return np.asarray(attitude_error_deg(series), dtype=float)
    q, r = np.asarray(series.q, dtype=float), np.asarray(series.q_ref, dtype=float)
    # |w| of q_BR = conj(q_RN) (x) q_BN is |q_RN . q_BN| (scalar-last quaternions)
    dot = np.abs(np.sum(q * r, axis=1)) / (np.linalg.norm(q, axis=1) * np.linalg.norm(r, axis=1))
    return np.rad2deg(2.0 * np.arccos(np.clip(dot, 0.0, 1.0)))


# -- figure pieces ------------------------------------------------------------------------------
def _numbers(values: np.ndarray) -> list[float | None]:
    """Plain JSON numbers (7 significant digits: far below a pixel), NaN as null (a gap)."""
    out: list[float | None] = []
    for v in np.asarray(values, dtype=float).tolist():
        out.append(float(f"{v:.7g}") if math.isfinite(v) else None)
    return out


def line(name: str, t: np.ndarray, y: np.ndarray, buckets: int, **style: Any) -> dict[str, Any]:
    """A scatter-line trace of y(t), min/max decimated to at most 2 * ``buckets`` points."""
    kept = minmax_indices(y, buckets)
    trace = {"type": "scatter", "mode": "lines", "name": name, "x": _numbers(np.asarray(t)[kept]),
             "y": _numbers(np.asarray(y)[kept])}
    trace.update(style)
    return trace


def _vline(x: float, colour: str, dash: str, label: str) -> tuple[dict, dict]:
    shape = {"type": "line", "xref": "x", "yref": "paper", "x0": x, "x1": x, "y0": 0, "y1": 1,
             "line": {"color": colour, "dash": dash, "width": 1.5}}
    note = {"x": x, "y": 1, "xref": "x", "yref": "paper", "text": label, "showarrow": False,
            "xanchor": "left", "yanchor": "bottom", "font": {"size": 11, "color": colour}}
    return shape, note


def _band(low: float, high: float, colour: str = "rgba(44,160,44,0.12)") -> dict:
    return {"type": "rect", "xref": "paper", "yref": "y", "x0": 0, "x1": 1, "y0": low, "y1": high,
            "fillcolor": colour, "line": {"width": 0}, "layer": "below"}


def _hline(y: float, colour: str, dash: str = "dash") -> dict:
    return {"type": "line", "xref": "paper", "yref": "y", "x0": 0, "x1": 1, "y0": y, "y1": y,
            "line": {"color": colour, "dash": dash, "width": 1.2}}


def _layout(title: str, ytitle: str, xtitle: str = "time [s]", log_y: bool = False, log_x: bool = False,
            shapes: list | None = None, notes: list | None = None) -> dict[str, Any]:
    return {"title": {"text": title, "font": {"size": 15}}, "height": PLOT_HEIGHT,
            "margin": {"l": 70, "r": 20, "t": 50, "b": 45},
            "xaxis": {"title": {"text": xtitle}, "type": "log" if log_x else "linear"},
            "yaxis": {"title": {"text": ytitle}, "type": "log" if log_y else "linear", "exponentformat": "power"},
            "legend": {"orientation": "h", "y": -0.22}, "shapes": shapes or [], "annotations": notes or [],
            "hovermode": "x"}


def _time_marks(view: dict[str, Any]) -> tuple[list, list]:
    shapes, notes = [], []
    if view["switch_time_s"] is not None:
        s, n = _vline(view["switch_time_s"], "#7f7f7f", "dot", "mode switch")
        shapes.append(s)
        notes.append(n)
    if view["settle_time_s"] is not None:
        s, n = _vline(view["settle_time_s"], "#2ca02c", "dash", f"settled {view['settle_time_s']:.2f} s")
        shapes.append(s)
        notes.append(n)
    return shapes, notes


def _figure(fig_id: str, data: list, layout: dict, note: str = "") -> dict[str, Any]:
    return {"id": fig_id, "data": data, "layout": layout, "note": note}


def tip_spectrum(series: TimeSeries, name: str) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum [m] of a panel's tip deflection (Hann window, mean removed;
    the root sum of squares of the three components), frequencies in Hz from 1/T to Nyquist."""
    values = np.asarray(series.tip_deflections[name], dtype=float)
    finite = np.all(np.isfinite(values), axis=1)
    values = values[finite]
    n = values.shape[0]
    if n < 8:
        return np.zeros(0), np.zeros(0)
    window = np.hanning(n)
    spectrum = np.fft.rfft((values - values.mean(axis=0)) * window[:, None], axis=0)
    amplitude = 2.0 * np.sqrt(np.sum(np.abs(spectrum) ** 2, axis=1)) / np.sum(window)
    freq = np.fft.rfftfreq(n, d=series.control_dt)
    return freq[1:], amplitude[1:]


def build_figures(series: TimeSeries, summary: dict[str, Any], modes_hz: list[float] | None = None,
                  buckets: int = DEFAULT_BUCKETS) -> list[dict[str, Any]]:
    """The report's figures (plotly.js ``data``/``layout``, with an ``id`` and a ``note`` each)."""
    t = np.asarray(series.t, dtype=float)
    view = criteria_view(summary)
    marks, marks_notes = _time_marks(view)
    figures = []

    # 1. rates and references
    data = []
    for i in range(3):
        data.append(line(f"omega_{AXES[i]}", t, np.rad2deg(series.omega[:, i]), buckets,
                         line={"color": AXIS_COLOURS[i]}))
        data.append(line(f"reference omega_R,{AXES[i]}", t, np.rad2deg(series.omega_ref[:, i]), buckets,
                         line={"color": AXIS_COLOURS[i], "dash": "dash", "width": 1}))
    figures.append(_figure("rates", data, _layout("Body rates and references", "rate [deg/s]",
                                                  shapes=list(marks), notes=list(marks_notes))))
    data = [line(f"|omega_{AXES[i]} - omega_R,{AXES[i]}|", t, np.rad2deg(np.abs(series.omega[:, i] - series.omega_ref[:, i])),
                 buckets, line={"color": AXIS_COLOURS[i]}) for i in range(3)]
    shapes = list(marks)
    if view["rate_deg_s"] is not None:
        shapes.append(_hline(view["rate_deg_s"], "#2ca02c"))
    figures.append(_figure("rate_error", data, _layout("Rate error (log scale)", "|rate error| [deg/s]", log_y=True,
                                                       shapes=shapes, notes=list(marks_notes)),
                           note=f"tolerance {view['rate_deg_s']:g} deg/s (green dashed)" if view["rate_deg_s"] else ""))

    # 2. attitude errors, linear and log
    true_error = true_attitude_error_deg(series)
    pseudo = np.rad2deg(series.theta - series.theta_ref)
    data = [line("true attitude error (angle of q_R^-1 q)", t, true_error, buckets, line={"color": "black", "width": 2})]
    data += [line(f"pseudo angle error theta_{AXES[i]} - theta_R,{AXES[i]}", t, pseudo[:, i], buckets,
                  line={"color": AXIS_COLOURS[i], "width": 1}) for i in range(3) if np.any(np.isfinite(pseudo[:, i]))]
    shapes = list(marks)
    notes = []
    if view["angle_deg"] is not None:
        shapes.append(_band(0.0, view["angle_deg"], "rgba(0,0,0,0.10)"))
        notes.append(f"true attitude tolerance {view['angle_deg']:g} deg (grey band)")
    if view["pseudo_angle_deg"] is not None:
        shapes.append(_band(-view["pseudo_angle_deg"], view["pseudo_angle_deg"]))
        notes.append(f"pseudo angle tolerance +/-{view['pseudo_angle_deg']:g} deg (green band)")
    figures.append(_figure("attitude", data, _layout("Attitude errors", "error [deg]", shapes=shapes,
                                                     notes=list(marks_notes)), note="; ".join(notes)))
    data = [line("true attitude error", t, np.abs(true_error), buckets, line={"color": "black", "width": 2})]
    data += [line(f"|theta_{AXES[i]} - theta_R,{AXES[i]}|", t, np.abs(pseudo[:, i]), buckets,
                  line={"color": AXIS_COLOURS[i], "width": 1}) for i in range(3) if np.any(np.isfinite(pseudo[:, i]))]
    shapes = list(marks)
    if view["angle_deg"] is not None:
        shapes.append(_hline(view["angle_deg"], "black"))
    if view["pseudo_angle_deg"] is not None:
        shapes.append(_hline(view["pseudo_angle_deg"], "#2ca02c"))
    figures.append(_figure("attitude_log", data, _layout("Attitude errors (log scale)", "|error| [deg]", log_y=True,
                                                         shapes=shapes, notes=list(marks_notes)),
                           note="tolerances as dashed lines"))

    # 3. torques with limits and saturation
    limit = np.broadcast_to(np.asarray(summary.get("torque_limit_nm") or [np.inf] * 3, dtype=float), (3,))
    data = []
    for i in range(3):
        data.append(line(f"applied M_{AXES[i]}", t, series.torque_applied[:, i], buckets,
                         line={"color": AXIS_COLOURS[i], "shape": "hv"}))
        data.append(line(f"commanded M_{AXES[i]}", t, series.torque_cmd[:, i], buckets,
                         line={"color": AXIS_COLOURS[i], "width": 1, "dash": "dot"}, opacity=0.6))
    saturated = np.any(np.asarray(series.saturated, dtype=bool), axis=1).astype(float)
    data.append(line("saturated (any axis)", t, saturated, buckets, yaxis="y2", fill="tozeroy",
                     line={"width": 0, "shape": "hv"}, fillcolor="rgba(214,39,40,0.13)", hoverinfo="skip"))
    shapes = list(marks)
    for i in range(3):
        if np.isfinite(limit[i]):
            shapes += [_hline(limit[i], AXIS_COLOURS[i]), _hline(-limit[i], AXIS_COLOURS[i])]
    layout = _layout("Control torques", "torque [N m]", shapes=shapes, notes=list(marks_notes))
    layout["yaxis2"] = {"overlaying": "y", "range": [0, 1], "visible": False, "fixedrange": True}
    finite_limits = [f"{v:g}" for v in limit if np.isfinite(v)]
    figures.append(_figure("torques", data, layout,
                           note=(f"limits +/-{', '.join(finite_limits)} N m (dashed); " if finite_limits else "")
                           + f"saturated ticks shaded ({100 * float(np.mean(saturated)) if len(t) else 0:.1f} %)"))

    # 4. tip deflections
    data = []
    for p, (name, values) in enumerate(series.tip_deflections.items()):
        for i in range(3):
            data.append(line(f"{name} {AXES[i]}", t, values[:, i], buckets,
                             line={"color": AXIS_COLOURS[i], "dash": PANEL_DASH[p % len(PANEL_DASH)]}))
    shapes = list(marks)
    if view["tip_deflection_m"] is not None:
        shapes.append(_band(-view["tip_deflection_m"], view["tip_deflection_m"]))
    figures.append(_figure("tips", data, _layout("Panel tip elastic deflection (hub frame)", "deflection [m]",
                                                 shapes=shapes, notes=list(marks_notes)),
                           note="" if series.tip_deflections else "rigid plant: no panels"))

    # 5. energies and drift
    data = [line(name.replace("_", " "), t, series.energies[name], buckets)
            for name in ("kinetic", "elastic", "external_work", "total") if name in series.energies]
    figures.append(_figure("energies", data, _layout("Energies", "energy [J]", shapes=list(marks),
                                                     notes=list(marks_notes))))
    data = []
    if "total" in series.energies and len(t):
        total = np.asarray(series.energies["total"], dtype=float)
        data.append(line("total - total(0)", t, total - total[0], buckets, line={"color": "black"}))
    figures.append(_figure("energy_drift", data, _layout("Energy balance error (drift)", "energy [J]",
                                                         shapes=list(marks), notes=list(marks_notes)),
                           note=f"relative drift {summary.get('energy_drift_rel')}"))

    # 6. spectrum of the tip motion
    data = []
    for p, name in enumerate(series.tip_deflections):
        freq, amplitude = tip_spectrum(series, name)
        if freq.size:
            data.append(line(name, freq, amplitude, buckets, line={"dash": PANEL_DASH[p % len(PANEL_DASH)]}))
    shapes, notes = [], []
    nyquist = 0.5 / series.control_dt
    for m, f in enumerate(modes_hz or [], start=1):
        if 0 < f < nyquist:
            shapes.append({"type": "line", "xref": "x", "yref": "paper", "x0": f, "x1": f, "y0": 0, "y1": 1,
                           "line": {"color": "#9467bd", "dash": "dot", "width": 1}})
            notes.append({"x": math.log10(f), "y": 1 - 0.06 * ((m - 1) % 4), "xref": "x", "yref": "paper",
                          "text": f"mode {m}: {f:.4g} Hz", "showarrow": False, "xanchor": "left",
                          "font": {"size": 10, "color": "#9467bd"}})
    figures.append(_figure("spectrum", data, _layout("Spectrum of the tip deflection", "amplitude [m]",
                                                     xtitle="frequency [Hz]", log_y=True, log_x=True,
                                                     shapes=shapes, notes=notes),
                           note="model mode frequencies (linearised at rest) dotted" if modes_hz else
                           "mode frequencies not available"))

    # 7. ROS runs: latency and deadline misses
    ros = summary.get("ros")
    if isinstance(ros, dict):
        latency = ros.get("command_latency", {}) or {}
        hist = latency.get("histogram") or {}
        edges, counts = hist.get("edges_ms") or [], hist.get("counts") or []
        data = []
        if counts:
            centres = [0.5 * (a + b) for a, b in zip(edges[:-1], edges[1:])]
            widths = [b - a for a, b in zip(edges[:-1], edges[1:])]
            data.append({"type": "bar", "name": "commands", "x": centres, "y": counts, "width": widths,
                         "marker": {"color": "#1f77b4"}})
        stats = ", ".join(f"{k.replace('_ms', '')} {latency[k]:.3f} ms" for k in ("median_ms", "p99_ms", "max_ms")
                          if isinstance(latency.get(k), (int, float)))
        layout = _layout("Command latency (state published -> torque received)", "commands",
                         xtitle="latency [ms]")
        layout["hovermode"] = "closest"
        figures.append(_figure("latency", data, layout,
                               note=f"{latency.get('count', 0)} commands; {stats}" if counts or stats
                               else "no latency recorded"))
        missed = [int(k) for k in ros.get("deadline_missed_ticks", []) or []]
        t0 = float(t[0]) if len(t) else 0.0
        data = [{"type": "scatter", "mode": "markers", "name": "missed deadline",
                 "x": [t0 + k * series.control_dt for k in missed], "y": [1] * len(missed),
                 "marker": {"symbol": "line-ns-open", "size": 18, "color": "#d62728"}}]
        layout = _layout(f"Deadline misses: {ros.get('deadline_misses', 0)} ({ros.get('mode', '')})", "",
                         shapes=list(marks), notes=list(marks_notes))
        layout["yaxis"].update(visible=False, range=[0, 2])
        layout["height"] = 220
        if len(t):
            layout["xaxis"]["range"] = [float(t[0]), float(t[-1])]
        figures.append(_figure("deadlines", data, layout,
                               note=f"{ros.get('deadline_misses', 0)} missed, {ros.get('step_overruns', 0)} step "
                                    f"overruns; the first {len(missed)} ticks listed"))
    return figures


# -- page ---------------------------------------------------------------------------------------
def _cell(value: Any) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "-" if not math.isfinite(value) else f"{value:.6g}"
    if value is None:
        return "-"
    if isinstance(value, (list, tuple)):
        return ", ".join(_cell(v) for v in value)
    return html.escape(str(value))


SUMMARY_ROWS = (
    ("settled", "settled"), ("settle_time_s", "settle time [s]"), ("note", "note"),
    ("failure", "failure"), ("final_rate_error_deg_s", "final rate error [deg/s]"),
    ("final_angle_error_deg", "final pseudo angle error [deg]"), ("peak_torque_nm", "peak torque [N m]"),
    ("saturation_fraction", "saturated ticks (fraction)"), ("peak_tip_deflection_m", "peak tip deflection [m]"),
    ("energy_drift_rel", "energy drift (relative)"), ("switch_time_s", "mode switch [s]"),
    ("sim_time_s", "simulated [s]"), ("wall_time_s", "wall [s]"), ("model", "model"), ("plant", "plant"),
    ("torque_limit_nm", "torque limit [N m]"), ("control_dt_s", "control period [s]"),
)


def summary_html(summary: dict[str, Any], series: TimeSeries) -> str:
    """The summary tables: the run, the criteria parts (when present), the ROS run (when one)."""
    rows = [f"<tr><th>{label}</th><td>{_cell(summary.get(key))}</td></tr>" for key, label in SUMMARY_ROWS
            if key in summary]
    error = true_attitude_error_deg(series)
    if len(error):
        rows.append(f"<tr><th>final true attitude error [deg]</th><td>{_cell(float(error[-1]))}</td></tr>")
    out = ["<table class='summary'>" + "".join(rows) + "</table>"]
    criteria = summary.get("criteria")
    if isinstance(criteria, dict) and criteria:
        head = "<tr><th>criterion</th><th>asked</th><th>met</th><th>settle time [s]</th><th>hold [s]</th>" \
               "<th>tolerances</th><th>final</th><th>note</th></tr>"
        body = []
        for name, part in criteria.items():
            if not isinstance(part, dict):
                continue
            tol = ", ".join(f"{k} {_cell(v)}" for k, v in (part.get("tolerances") or {}).items())
            final = ", ".join(f"{k} {_cell(v)}" for k, v in (part.get("final") or {}).items())
            body.append(f"<tr><td>{html.escape(name)}</td><td>{_cell(part.get('asked'))}</td>"
                        f"<td>{_cell(part.get('met'))}</td><td>{_cell(part.get('settle_time_s'))}</td>"
                        f"<td>{_cell(part.get('hold_s'))}</td><td>{tol}</td><td>{final}</td>"
                        f"<td>{_cell(part.get('note'))}</td></tr>")
        out.append("<h3>Criteria</h3><table class='summary'>" + head + "".join(body) + "</table>")
    ros = summary.get("ros")
    if isinstance(ros, dict):
        latency = ros.get("command_latency", {}) or {}
        items = [("timing mode", ros.get("mode")), ("outcome", ros.get("outcome")),
                 ("fault policy", ros.get("fault_policy")), ("ticks published", ros.get("ticks_published")),
                 ("ticks commanded", ros.get("ticks_commanded")), ("faults", ros.get("faults")),
                 ("rejected commands", ros.get("rejected_commands")), ("deadline misses", ros.get("deadline_misses")),
                 ("latency median [ms]", latency.get("median_ms")), ("latency p99 [ms]", latency.get("p99_ms")),
                 ("latency max [ms]", latency.get("max_ms")), ("bag", summary.get("bag"))]
        out.append("<h3>ROS run</h3><table class='summary'>"
                   + "".join(f"<tr><th>{k}</th><td>{_cell(v)}</td></tr>" for k, v in items) + "</table>")
    return "\n".join(out)


@functools.lru_cache(maxsize=1)
def _packed_plotly() -> str:
    return _packed(plotly_js())


def _packed(text: str) -> str:
    return base64.b64encode(gzip.compress(text.encode("utf-8"), compresslevel=9, mtime=0)).decode("ascii")


_SCRIPT = """
async function unpack(id) {
  const text = atob(document.getElementById(id).textContent.trim());
  const bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('gzip'));
  return await new Response(stream).text();
}
(async function () {
  const status = document.getElementById('status');
  try {
    if (!window.Plotly) (0, eval)(await unpack('plotly-js'));
    const figures = JSON.parse(await unpack('figures'));
    for (const fig of figures) {
      await Plotly.newPlot(document.getElementById(fig.id), fig.data, fig.layout,
                           {responsive: true, displaylogo: false});
    }
    status.textContent = '';
    document.body.dataset.ready = String(figures.length);
  } catch (error) {
    status.textContent = 'The plots could not be drawn: ' + error + ' (this page needs a browser with ' +
      'DecompressionStream: Chrome 80, Firefox 113, Safari 16.4 or later).';
    document.body.dataset.error = String(error);
    throw error;
  }
})();
"""

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 1.5em; color: #222; }
table.summary { border-collapse: collapse; margin-bottom: 1em; font-size: 0.9em; }
table.summary th, table.summary td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; }
table.summary th { background: #f4f4f4; font-weight: 600; }
.plot { width: 100%; min-height: 200px; }
.note { color: #555; font-size: 0.85em; margin: 0 0 1.2em 70px; }
#status { color: #a00; }
"""


def render_html(title: str, summary: dict[str, Any], series: TimeSeries, figures: list[dict[str, Any]],
                plotly_src: str | None = None) -> str:
    """The page: summary tables, one div per figure, plotly.js and the figures inlined (gzip, base64);
    with ``plotly_src`` plotly.js is loaded from that relative URL instead."""
    divs = []
    for fig in figures:
        divs.append(f"<div class='plot' id='{fig['id']}'></div>")
        if fig.get("note"):
            divs.append(f"<p class='note'>{html.escape(fig['note'])}</p>")
    payload = json.dumps([{"id": f["id"], "data": f["data"], "layout": f["layout"]} for f in figures],
                         separators=(",", ":"), allow_nan=False)
    return (
        "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
        f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>\n"
        f"<h1>{html.escape(title)}</h1>\n<p id='status'>Drawing the plots...</p>\n"
        f"{summary_html(summary, series)}\n<h2>Plots</h2>\n" + "\n".join(divs) + "\n"
        + (f"<script src='{html.escape(plotly_src)}'></script>\n" if plotly_src else
           f"<script id='plotly-js' type='application/octet-stream'>{_packed_plotly()}</script>\n")
        + f"<script id='figures' type='application/octet-stream'>{_packed(payload)}</script>\n"
        f"<script>{_SCRIPT}</script>\n</body></html>\n"
    )


def model_mode_frequencies(run_dir: Path, count: int = 10) -> list[float]:
    """The first ``count`` elastic mode frequencies [Hz] of the run's model (its parameter file in
    ``run_dir``), linearised at rest as ``ffr-sim modes``; [] for a rigid plant."""
    from ffr.engine.modal_analysis import analyse_modes
    from ffr.scenario.parameters import build_plant, build_scenario, load_parameter_file

    for path in sorted(Path(run_dir).glob("*.yaml")):
        try:
            sections = load_parameter_file(path)
        except Exception:  # noqa: BLE001 - another YAML file in the folder is not the run's
            continue
        if "ffr_plant_node" not in sections:
            continue
        plant, _ = build_plant(build_scenario(sections).plant_config)
        if not hasattr(plant, "sim"):
            return []
        analysis = analyse_modes(plant.sim, count=count)
        return [float(f) for f in analysis.frequencies_hz[:count]]
    return []


def write_run_page(series: TimeSeries, summary: dict[str, Any], path: Path, model_dir: Path | None = None,
                   buckets: int = DEFAULT_BUCKETS, plotly_src: str | None = None,
                   modes_hz: list[float] | None = None) -> Path:
    """Write the page of one run to ``path``; returns ``path``.

    The model's mode frequencies come from ``modes_hz`` or the parameter file in ``model_dir``
    (none when neither is given or the model cannot be built). ``plotly_src``: a relative URL of
    a plotly.min.js beside the page (the pages of a sweep share one) instead of inlining it.
    """
    if modes_hz is None and model_dir is not None:
        try:
            modes_hz = model_mode_frequencies(Path(model_dir))
        except Exception:  # noqa: BLE001 - a report without the mode lines beats no report
            modes_hz = []
    figures = build_figures(series, summary, modes_hz or [], buckets)
    title = f"Run {summary.get('scenario') or Path(path).parent.name}"
    path = Path(path)
    path.write_text(render_html(title, summary, series, figures, plotly_src), encoding="utf-8")
    return path


#: Buckets of the pages of a sweep (one page per run; plotly.js shared): about 0.3 MB a page.
SWEEP_BUCKETS = 600


def write_sweep_pages(out_dir: Path, runs: list[tuple[str, TimeSeries, dict[str, Any]]],
                      modes_hz: list[float] | None = None, folder: str = "reports") -> list[str]:
    """One page per run of a sweep in ``out_dir/folder`` and an ``index.html`` linking them.

    ``runs``: (run id, series, summary). The pages share one plotly.min.js in the folder (still no
    network). Returns the written files relative to ``out_dir``.
    """
    folder_path = Path(out_dir) / folder
    folder_path.mkdir(parents=True, exist_ok=True)
    (folder_path / "plotly.min.js").write_text(plotly_js(), encoding="utf-8")
    rows = []
    for run_id, series, summary in runs:
        page = write_run_page(series, summary, folder_path / f"{run_id}.html", buckets=SWEEP_BUCKETS,
                              plotly_src="plotly.min.js", modes_hz=modes_hz or [])
        settled = summary.get("settled")
        rows.append(f"<tr><td><a href='{html.escape(page.name)}'>{html.escape(run_id)}</a></td>"
                    f"<td>{'settled' if settled else 'not settled'}</td><td>{_cell(summary.get('settle_time_s'))}</td>"
                    f"<td>{_cell(summary.get('peak_torque_nm'))}</td><td>{_cell(summary.get('peak_tip_deflection_m'))}</td>"
                    f"<td>{_cell(summary.get('note'))}</td></tr>")
    index = ("<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'><title>Sweep runs</title>"
             f"<style>{_STYLE}</style></head><body><h1>Runs of the sweep</h1><table class='summary'>"
             "<tr><th>run (its page)</th><th>result</th><th>settle time [s]</th><th>peak torque [N m]</th>"
             "<th>peak tip deflection [m]</th><th>note</th></tr>" + "".join(rows) + "</table></body></html>\n")
    (folder_path / "index.html").write_text(index, encoding="utf-8")
    return [f"{folder}/index.html"] + [f"{folder}/{run_id}.html" for run_id, _, _ in runs]
