"""PNG plots of closed-loop runs, after the paper's Figures 10-13 (matplotlib, Agg backend).

Each figure has one panel per body axis (x, y, z), time in s on the abscissa, units on every
axis label and a legend. A dotted vertical line marks the switch from rate to full-state
control when the run has one.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ffr.loop.timeseries import TimeSeries  # noqa: E402

AXES = ("x", "y", "z")
FIGSIZE = (9.0, 7.5)
DPI = 110


def _switch_times(series: TimeSeries) -> list[float]:
    modes = series.mode
    return [float(series.t[k]) for k in range(1, len(modes)) if modes[k] != modes[k - 1]]


def _figure(title: str, series: TimeSeries) -> tuple[plt.Figure, np.ndarray]:
    fig, axes = plt.subplots(3, 1, figsize=FIGSIZE, sharex=True)
    fig.suptitle(title)
    switches = _switch_times(series)
    for ax in axes:
        ax.grid(True, alpha=0.3)
        for i, ts in enumerate(switches):
            ax.axvline(ts, color="0.4", linestyle=":", linewidth=1.0, label="mode switch" if i == 0 else None)
    axes[-1].set_xlabel("time [s]")
    return fig, axes


def _save(fig: plt.Figure, path: Path) -> str:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path.name


def plot_rates(series: TimeSeries, path: Path, title: str = "") -> str:
    """Body rates and their reference, deg/s (Fig. 10a / 11a)."""
    fig, axes = _figure(f"Body rates {title}".strip(), series)
    for i, ax in enumerate(axes):
        ax.plot(series.t, np.rad2deg(series.omega[:, i]), label=f"omega_{AXES[i]}")
        ax.plot(series.t, np.rad2deg(series.omega_ref[:, i]), "--", label=f"reference omega_R,{AXES[i]}")
        ax.set_ylabel(f"omega_{AXES[i]} [deg/s]")
        ax.legend(loc="best", fontsize="small")
    return _save(fig, path)


def plot_angle_errors(series: TimeSeries, path: Path, title: str = "") -> str:
    """Pseudo Euler angle errors theta - theta_R and the quaternion attitude error, deg (Fig. 10b)."""
    fig, axes = _figure(f"Attitude errors {title}".strip(), series)
    pseudo = np.rad2deg(series.theta - series.theta_ref)
    quat = np.rad2deg(series.attitude_error)
    for i, ax in enumerate(axes):
        if np.any(np.isfinite(pseudo[:, i])):
            ax.plot(series.t, pseudo[:, i], label=f"pseudo angle error theta_{AXES[i]} - theta_R,{AXES[i]}")
        ax.plot(series.t, quat[:, i], "--", alpha=0.8, label="quaternion attitude error (small angle)")
        ax.set_ylabel(f"error about {AXES[i]} [deg]")
        ax.legend(loc="best", fontsize="small")
    return _save(fig, path)


def plot_torques(series: TimeSeries, path: Path, torque_limit: Sequence[float] | np.ndarray, title: str = "") -> str:
    """Applied (saturated) and commanded torques with the +/- limit, N m (Fig. 10c)."""
    limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (3,))
    fig, axes = _figure(f"Control torques {title}".strip(), series)
    for i, ax in enumerate(axes):
        ax.plot(series.t, series.torque_cmd[:, i], color="0.6", linewidth=0.8, label="commanded")
        ax.step(series.t, series.torque_applied[:, i], where="post", label="applied (held, saturated)")
        if np.isfinite(limit[i]):
            ax.axhline(limit[i], color="r", linestyle="--", linewidth=1.0, label=f"limit +/-{limit[i]:g} N m")
            ax.axhline(-limit[i], color="r", linestyle="--", linewidth=1.0)
            span = 1.3 * limit[i]
            low, high = np.nanmin(series.torque_applied[:, i]), np.nanmax(series.torque_applied[:, i])
            ax.set_ylim(min(-span, low * 1.1), max(span, high * 1.1))
        ax.set_ylabel(f"M_{AXES[i]} [N m]")
        ax.legend(loc="best", fontsize="small")
    return _save(fig, path)


def plot_tip_deflections(series: TimeSeries, path: Path, title: str = "") -> str:
    """Elastic tip deflection of each panel in the hub frame, m (Fig. 13)."""
    fig, axes = _figure(f"Panel tip elastic deflection (hub frame) {title}".strip(), series)
    for i, ax in enumerate(axes):
        for name, values in series.tip_deflections.items():
            ax.plot(series.t, values[:, i], label=f"{name}")
        if not series.tip_deflections:
            ax.text(0.5, 0.5, "rigid plant: no panels", transform=ax.transAxes, ha="center")
        ax.set_ylabel(f"deflection {AXES[i]} [m]")
        if series.tip_deflections:
            ax.legend(loc="best", fontsize="small")
    return _save(fig, path)


def plot_energies(series: TimeSeries, path: Path, title: str = "") -> str:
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
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return _save(fig, path)


def plot_run(series: TimeSeries, out_dir: Path, torque_limit: Sequence[float] | np.ndarray, title: str = "") -> list[str]:
    """All five run plots into ``out_dir``; returns the file names."""
    out_dir = Path(out_dir)
    label = f"({title})" if title else ""
    return [
        plot_rates(series, out_dir / "rates.png", label),
        plot_angle_errors(series, out_dir / "angle_errors.png", label),
        plot_torques(series, out_dir / "torques.png", torque_limit, label),
        plot_tip_deflections(series, out_dir / "tip_deflections.png", label),
        plot_energies(series, out_dir / "energies.png", label),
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
