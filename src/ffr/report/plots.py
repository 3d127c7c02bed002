"""PNG plots of closed-loop runs, after the paper's Figures 10-13 (matplotlib, Agg backend).

Each figure has one panel per body axis (x, y, z), time in s on the abscissa, units on every
axis label and a legend. A dotted vertical line marks the switch from rate to full-state
control when the run has one, a dashed green one the settle time; the criteria's tolerances are
green bands (``ffr.report.criteria_view``), the actuator limits red dashed lines, saturated ticks
shaded red.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ffr.loop.timeseries import TimeSeries  # noqa: E402
from ffr.report.criteria_view import criteria_view  # noqa: E402

AXES = ("x", "y", "z")
FIGSIZE = (9.0, 7.5)
DPI = 110


def _switch_times(series: TimeSeries) -> list[float]:
    modes = series.mode
    return [float(series.t[k]) for k in range(1, len(modes)) if modes[k] != modes[k - 1]]


def _figure(title: str, series: TimeSeries, view: dict | None = None) -> tuple[plt.Figure, np.ndarray]:
    """Three panels (x, y, z) with the mode switches dotted and the settle time dashed green."""
    fig, axes = plt.subplots(3, 1, figsize=FIGSIZE, sharex=True)
    fig.suptitle(title)
    switches = _switch_times(series)
    settle = (view or {}).get("settle_time_s")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        for i, ts in enumerate(switches):
            ax.axvline(ts, color="0.4", linestyle=":", linewidth=1.0, label="mode switch" if i == 0 else None)
        if settle is not None:
            ax.axvline(settle, color="tab:green", linestyle="--", linewidth=1.2, label=f"settled {settle:.2f} s")
    axes[-1].set_xlabel("time [s]")
    return fig, axes


def _save(fig: plt.Figure, path: Path) -> str:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path.name


def _view(summary: dict | None) -> dict:
    return criteria_view(summary) if summary else criteria_view({})


def plot_rates(series: TimeSeries, path: Path, title: str = "", summary: dict | None = None) -> str:
    """Body rates and their reference, deg/s (Fig. 10a / 11a), the rate tolerance as a band about
    the reference and the settle time marked (``summary``: the run's summary.json content)."""
    view = _view(summary)
    fig, axes = _figure(f"Body rates {title}".strip(), series, view)
    for i, ax in enumerate(axes):
        ref = np.rad2deg(series.omega_ref[:, i])
        ax.plot(series.t, np.rad2deg(series.omega[:, i]), label=f"omega_{AXES[i]}")
        ax.plot(series.t, ref, "--", label=f"reference omega_R,{AXES[i]}")
        if view["rate_deg_s"] is not None:
            tol = view["rate_deg_s"]
            ax.fill_between(series.t, ref - tol, ref + tol, color="tab:green", alpha=0.2, linewidth=0,
                            label=f"tolerance +/-{tol:g} deg/s")
        ax.set_ylabel(f"omega_{AXES[i]} [deg/s]")
        ax.legend(loc="best", fontsize="small")
    return _save(fig, path)


def plot_angle_errors(series: TimeSeries, path: Path, title: str = "", summary: dict | None = None) -> str:
    """Pseudo Euler angle errors theta - theta_R and the quaternion attitude error, deg (Fig. 10b),
    with the pseudo angle tolerance as a band, the true attitude tolerance as lines and the settle
    time marked."""
    view = _view(summary)
    fig, axes = _figure(f"Attitude errors {title}".strip(), series, view)
    pseudo = np.rad2deg(series.theta - series.theta_ref)
    quat = np.rad2deg(series.attitude_error)
    for i, ax in enumerate(axes):
        if np.any(np.isfinite(pseudo[:, i])):
            ax.plot(series.t, pseudo[:, i], label=f"pseudo angle error theta_{AXES[i]} - theta_R,{AXES[i]}")
        ax.plot(series.t, quat[:, i], "--", alpha=0.8, label="quaternion attitude error (small angle)")
        if view["pseudo_angle_deg"] is not None:
            tol = view["pseudo_angle_deg"]
            ax.axhspan(-tol, tol, color="tab:green", alpha=0.15, linewidth=0, label=f"pseudo angle tolerance +/-{tol:g} deg")
        if view["angle_deg"] is not None:
            tol = view["angle_deg"]
            ax.axhline(tol, color="k", linestyle="-.", linewidth=1.0, label=f"attitude tolerance {tol:g} deg")
            ax.axhline(-tol, color="k", linestyle="-.", linewidth=1.0)
        ax.set_ylabel(f"error about {AXES[i]} [deg]")
        ax.legend(loc="best", fontsize="small")
    return _save(fig, path)


def plot_torques(series: TimeSeries, path: Path, torque_limit: Sequence[float] | np.ndarray, title: str = "",
                 summary: dict | None = None) -> str:
    """Applied (saturated) and commanded torques with the +/- limit, N m (Fig. 10c); the ticks with
    an axis saturated are shaded and the settle time marked."""
    limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (3,))
    fig, axes = _figure(f"Control torques {title}".strip(), series, _view(summary))
    for i, ax in enumerate(axes):
        ax.plot(series.t, series.torque_cmd[:, i], color="0.6", linewidth=0.8, label="commanded")
        ax.step(series.t, series.torque_applied[:, i], where="post", label="applied (held, saturated)")
        saturated = np.asarray(series.saturated, dtype=bool)[:, i]
        if np.any(saturated):
            ax.fill_between(series.t, 0, 1, where=saturated, step="post", transform=ax.get_xaxis_transform(),
                            color="tab:red", alpha=0.12, linewidth=0, label="saturated")
        if np.isfinite(limit[i]):
            ax.axhline(limit[i], color="r", linestyle="--", linewidth=1.0, label=f"limit +/-{limit[i]:g} N m")
            ax.axhline(-limit[i], color="r", linestyle="--", linewidth=1.0)
            span = 1.3 * limit[i]
            low, high = np.nanmin(series.torque_applied[:, i]), np.nanmax(series.torque_applied[:, i])
            ax.set_ylim(min(-span, low * 1.1), max(span, high * 1.1))
        ax.set_ylabel(f"M_{AXES[i]} [N m]")
        ax.legend(loc="best", fontsize="small")
    return _save(fig, path)


def plot_tip_deflections(series: TimeSeries, path: Path, title: str = "", summary: dict | None = None) -> str:
    """Elastic tip deflection of each panel in the hub frame, m (Fig. 13), with the appendage
    tolerance as a band when the criteria ask for one, and the settle time marked."""
    view = _view(summary)
    fig, axes = _figure(f"Panel tip elastic deflection (hub frame) {title}".strip(), series, view)
    for i, ax in enumerate(axes):
        for name, values in series.tip_deflections.items():
            ax.plot(series.t, values[:, i], label=f"{name}")
        if not series.tip_deflections:
            ax.text(0.5, 0.5, "rigid plant: no panels", transform=ax.transAxes, ha="center")
        if view["tip_deflection_m"] is not None:
            tol = view["tip_deflection_m"]
            ax.axhspan(-tol, tol, color="tab:green", alpha=0.15, linewidth=0, label=f"tolerance +/-{tol:g} m")
        ax.set_ylabel(f"deflection {AXES[i]} [m]")
        if series.tip_deflections:
            ax.legend(loc="best", fontsize="small")
    return _save(fig, path)


def plot_energies(series: TimeSeries, path: Path, title: str = "", summary: dict | None = None) -> str:
    """Kinetic, elastic, external work and total energy (J), and the total's drift."""
    fig, axes = plt.subplots(2, 1, figsize=FIGSIZE, sharex=True)
    fig.suptitle(f"Energies {title}".strip())
    for name in ("kinetic", "elastic", "external_work", "total"):
        if name in series.energies:
            axes[0].plot(series.t, series.energies[name], label=name.replace("_", " "))
    axes[0].set_ylabel("energy [J]")
    axes[0].legend(loc="best", fontsize="small")
    if "total" in series.energies and len(series.t):
        total = series.energies["total"]
        axes[1].plot(series.t, total - total[0], label="total - total(0)")
        axes[1].legend(loc="best", fontsize="small")
    axes[1].set_ylabel("energy balance error [J]")
    axes[1].set_xlabel("time [s]")
    settle = _view(summary)["settle_time_s"]
    for ax in axes:
        ax.grid(True, alpha=0.3)
        if settle is not None:
            ax.axvline(settle, color="tab:green", linestyle="--", linewidth=1.2)
    return _save(fig, path)


def plot_run(series: TimeSeries, out_dir: Path, torque_limit: Sequence[float] | np.ndarray, title: str = "",
             summary: dict | None = None) -> list[str]:
    """All five run plots into ``out_dir``; returns the file names. With ``summary`` (the run's
    summary.json content) the tolerance bands and the settle time are drawn."""
    out_dir = Path(out_dir)
    label = f"({title})" if title else ""
    return [
        plot_rates(series, out_dir / "rates.png", label, summary),
        plot_angle_errors(series, out_dir / "angle_errors.png", label, summary),
        plot_torques(series, out_dir / "torques.png", torque_limit, label, summary),
        plot_tip_deflections(series, out_dir / "tip_deflections.png", label, summary),
        plot_energies(series, out_dir / "energies.png", label, summary),
    ]


def plot_rate_vs_limit(histories: dict[float, tuple[np.ndarray, np.ndarray]], path: Path, title: str = "") -> str:
    """Figure 12 style: body rates (deg/s) against time, one line per control torque limit.

    ``histories`` maps the limit (N m) to ``(t, omega)`` with ``omega`` in rad/s, shape (N, 3).
    """
    fig, axes = plt.subplots(3, 1, figsize=FIGSIZE, sharex=True)
    fig.suptitle(title or "Angular rate for different control limits")
    for limit in sorted(histories):
        t, omega = histories[limit]
        for i, ax in enumerate(axes):
            ax.plot(t, np.rad2deg(omega[:, i]), label=f"+/-{limit:g} N m")
    for i, ax in enumerate(axes):
        ax.set_ylabel(f"omega_{AXES[i]} [deg/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time [s]")
    return _save(fig, path)


def plot_mode_shape(shape, path: Path, title: str = "", fraction: float = 0.12) -> str:
    """One structural mode in three views (x-y, x-z, y-z): undeformed and deformed positions of the
    model's nodes and beam mesh nodes, elements as lines, nodes with point masses or rigid bodies
    as squares.

    ``shape`` has ``points`` and ``displacement`` (n, 3) [m], ``lines`` (pairs of point indices),
    and optionally ``rotation`` (n, 3), ``normals`` (n, 3) and ``mass_points`` (like
    ``ffr.engine.modal_analysis.ModeShape``). The displacement is exaggerated so that the largest
    is `fraction` of the model's size; a short tick across each beam node (along the element's
    local y axis) turns with the node's rotation, so that torsion shows too.
    """
    P = np.asarray(shape.points, float).reshape(-1, 3)
    U = np.asarray(shape.displacement, float).reshape(-1, 3)
    rot = np.asarray(getattr(shape, "rotation", np.zeros_like(U)), float).reshape(-1, 3)
    normals = np.asarray(getattr(shape, "normals", np.zeros_like(U)), float).reshape(-1, 3)
    masses = list(getattr(shape, "mass_points", []))
    extent = float(np.max(np.ptp(P, axis=0))) if len(P) > 1 else 0.0
    extent = extent if extent > 0 else 1.0
    umax = float(np.max(np.linalg.norm(U, axis=1))) if len(U) else 0.0
    tmax = float(np.max(np.linalg.norm(rot, axis=1))) if len(rot) else 0.0
    # a mode that only turns the sections (torsion) has translations at round-off: do not blow them up
    s_u = fraction * extent / umax if umax > 1e-6 * tmax * extent and umax > 0 else 0.0
    s_r = min(s_u, 0.6 / tmax) if (s_u > 0 and tmax > 0) else (0.6 / tmax if tmax > 0 else 0.0)
    D = P + s_u * U
    tick = 0.04 * extent
    fig, axes = plt.subplots(1, 3, figsize=(13.0, 4.8))
    scales = f"translations x {s_u:.3g}" + (f", section rotations x {s_r:.3g}" if s_r > 0 else "")
    fig.suptitle(f"{title}\n{scales}".strip())
    for ax, (i, j) in zip(axes, ((0, 1), (0, 2), (1, 2))):
        for k, (a, b) in enumerate(shape.lines):
            ax.plot(P[[a, b], i], P[[a, b], j], color="0.65", linestyle="--", linewidth=1.0,
                    label="undeformed" if k == 0 else None)
            ax.plot(D[[a, b], i], D[[a, b], j], color="C0", linewidth=1.8, label="mode shape" if k == 0 else None)
        ax.plot(P[:, i], P[:, j], "o", color="0.65", markersize=3)
        ax.plot(D[:, i], D[:, j], "o", color="C0", markersize=3)
        for n in range(len(P)):
            nv = normals[n]
            if not np.any(nv):
                continue
            t1 = nv + s_r * np.cross(rot[n], nv)
            t1 = t1 / max(np.linalg.norm(t1), 1e-300)
            for base, vec, col in ((P[n], nv, "0.65"), (D[n], t1, "C1")):
                seg = np.array([base - 0.5 * tick * vec, base + 0.5 * tick * vec])
                ax.plot(seg[:, i], seg[:, j], color=col, linewidth=1.0)
        if masses:
            ax.plot(D[masses, i], D[masses, j], "s", color="C3", markersize=6, label="point mass / rigid body")
        ax.set_xlabel(f"{AXES[i]} [m]")
        ax.set_ylabel(f"{AXES[j]} [m]")
        ax.set_title(f"{AXES[i]}-{AXES[j]} view")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize="small")
    return _save(fig, path)
