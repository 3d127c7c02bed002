"""Issue 13's chaser target: the default synchronisation settles on the true attitude.

Runs the `make run` scenario (params/chaser_sync_indi.yaml: flexible chaser, target tumbling at
3.5 deg/s about all axes, INDI, rate then full state, +/-50 N m, 120 s) and its PD twin with the
batch runner, and writes bench/out/sync_attitude.json: for each, the verdict of every criterion
part (ffr.loop.criteria), the largest true attitude error (rotation angle of q_R^-1 q) over the
last 60 s, the panel's peak tip deflection after the settle time, and the target

    default_sync_true_attitude: the INDI run is settled, with the attitude part asked and met, and
    the attitude error below 0.1 deg at every tick of the last 60 s.

For comparison the INDI run is repeated with the paper's pseudo-angle form (attitude_error:
pseudo_angles), which meets the paper's criterion while the attitude stays off.
"""
from __future__ import annotations

import datetime
import json
import time
from pathlib import Path

import numpy as np

from ffr.loop.batch import json_ready, run_parameters
from ffr.loop.criteria import attitude_error_deg, peak_tip_deflection_series
from ffr.scenario.parameters import load_parameter_file

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
CASES = (
    ("indi", REPO / "params" / "chaser_sync_indi.yaml", {}),
    ("pd", REPO / "params" / "chaser_sync_pd.yaml", {}),
    ("indi_pseudo_angles", REPO / "params" / "chaser_sync_indi.yaml", {"attitude_error": "pseudo_angles"}),
)
TOLERANCE_DEG = 0.1
HOLD_S = 60.0


def measure(path: Path, controller: dict) -> dict:
    parameters = load_parameter_file(path)
    parameters["controller_node"].update(controller)
    start = time.perf_counter()
    result = run_parameters(parameters)
    wall = time.perf_counter() - start
    series, summary = result.series, result.summary
    error = attitude_error_deg(series)
    last = series.t >= series.t[-1] - HOLD_S
    settle = summary["settle_time_s"]
    after = series.t >= (settle if np.isfinite(settle) else series.t[-1])
    return {
        "scenario": path.name, "controller_overrides": controller, "settled": summary["settled"],
        "settle_time_s": settle, "note": summary["note"], "criteria": summary["criteria"],
        "attitude_error_deg_max_last_60_s": float(error[last].max()),
        "attitude_error_deg_final": float(error[-1]),
        "tip_deflection_m_max_after_settle": float(peak_tip_deflection_series(series)[after].max()),
        "switch_time_s": summary["switch_time_s"], "peak_torque_nm": summary["peak_torque_nm"],
        "wall_time_s": wall,
    }


def main() -> int:
    runs = {}
    for name, path, controller in CASES:
        runs[name] = measure(path, controller)
        r = runs[name]
        print(f"{name}: settled {r['settled']} at {r['settle_time_s']}; attitude error over the last 60 s "
              f"<= {r['attitude_error_deg_max_last_60_s']:.2e} deg; {r['wall_time_s']:.0f} s wall", flush=True)
    indi = runs["indi"]
    attitude = indi["criteria"]["attitude"]
    target = bool(indi["settled"] and attitude["asked"] and attitude["met"]
                  and indi["attitude_error_deg_max_last_60_s"] < TOLERANCE_DEG)
    out = {"date": datetime.date.today().isoformat(), "runs": runs,
           "targets": {"default_sync_true_attitude": f"attitude error < {TOLERANCE_DEG} deg held {HOLD_S:g} s"},
           "targets_met": {"default_sync_true_attitude": target}}
    (HERE / "out").mkdir(exist_ok=True)
    (HERE / "out" / "sync_attitude.json").write_text(json.dumps(json_ready(out), indent=2) + "\n")
    return 0 if target else 1


if __name__ == "__main__":
    raise SystemExit(main())
