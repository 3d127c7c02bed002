"""Study: the momentum_braking law on the flexible stack, nominal and off-design.

Runs ``params/stack_detumbling_momentum_braking.yaml`` (3.5 deg/s about all axes, +/-50 N m, the
law designed for the nominal 0.0669 Hz panel) as it is and with

* the panel 20 % softer and 20 % stiffer in frequency (Young's modulus x 0.64 and x 1.44, the
  frequency goes as its square root), the law left at the nominal design;
* 50 ms of sensor delay (5 ticks) with the sensor noise model below, and that with the softer and
  with the stiffer panel.

The sensor noise model: white rate noise 0.001 deg/s, angle noise 0.002 deg and angular
acceleration noise 0.001 deg/s^2 (1 sigma per 10 ms sample) and a constant rate bias of
0.0005 deg/s on every axis: a navigation-grade gyro and star tracker, the bias a twentieth of the
0.01 deg/s rate tolerance. Each case reports the settle time, the momentum bound and their ratio,
and the panel tip over the held interval (``ffr.loop.campaign.panel_tip_check``, 10 mm).

Writes ``bench/out/detumble_study.json``. Usage: ``python bench/bench_detumble.py [--workers N]
[--duration S] [--only NAME,NAME]``.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from ffr.loop.batch import execute, json_ready  # noqa: E402
from ffr.loop.campaign import panel_tip_check  # noqa: E402
from ffr.scenario.parameters import build_scenario, load_parameter_file  # noqa: E402

SCENARIO = ROOT / "params" / "stack_detumbling_momentum_braking.yaml"
OUT = ROOT / "bench" / "out"
E_NOMINAL = 1.71e11
SENSORS = {"sensor_delay_ticks": 5, "sensor_rate_noise_std_deg_s": 0.001, "sensor_angle_noise_std_deg": 0.002,
           "sensor_accel_noise_std_deg_s2": 0.001, "sensor_rate_bias_deg_s": 0.0005, "sensor_seed": 7}
CASES = {
    "nominal": {},
    "panel_minus_20pct": {"young_modulus": E_NOMINAL * 0.64},
    "panel_plus_20pct": {"young_modulus": E_NOMINAL * 1.44},
    "delay_50ms_noise": dict(SENSORS),
    "delay_50ms_noise_panel_minus_20pct": {**SENSORS, "young_modulus": E_NOMINAL * 0.64},
    "delay_50ms_noise_panel_plus_20pct": {**SENSORS, "young_modulus": E_NOMINAL * 1.44},
}


def run_case(args: tuple[str, dict, float]) -> dict:
    name, plant_overrides, duration = args
    params = copy.deepcopy(load_parameter_file(SCENARIO))
    plant = params["ffr_plant_node"]
    plant = plant.get("ros__parameters", plant)   # load_parameter_file gives the bare sections
    plant.update(plant_overrides, duration_s=duration)
    start = time.perf_counter()
    scenario = build_scenario(params)
    result = execute(scenario)
    s = result.summary
    return json_ready({
        "case": name, "overrides": plant_overrides, "settled": s["settled"], "settle_time_s": s["settle_time_s"],
        "detumble_bound_s": s["detumble_bound_s"], "settle_to_bound_ratio": s["settle_to_bound_ratio"],
        "panel_tip_check": panel_tip_check(result.series, s), "peak_tip_deflection_m": s["peak_tip_deflection_m"],
        "peak_torque_nm": s["peak_torque_nm"], "note": s["note"], "wall_time_s": time.perf_counter() - start,
        "criteria": {k: {"met": v.get("met"), "settle_time_s": v.get("settle_time_s")}
                     for k, v in s["criteria"].items() if isinstance(v, dict)},
        "detumble_bound": s.get("detumble_bound"),
        # the shaping period the law ended with (measured on the hub rate; design 1 / 0.0669 Hz)
        "shaping_time_s": getattr(scenario.control.controller, "shaping_time_s", None),
    })


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--duration", type=float, default=300.0, help="simulated seconds per case")
    parser.add_argument("--only", default="", help="comma-separated case names")
    args = parser.parse_args()
    names = [n for n in args.only.split(",") if n] or list(CASES)
    jobs = [(n, CASES[n], args.duration) for n in names]
    start = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        results = list(pool.map(run_case, jobs))
    record = {"date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
              "machine": {"cpus": os.cpu_count(), "load_average_1_5_15": list(os.getloadavg()),
                          "platform": platform.platform()},
              "scenario": str(SCENARIO.relative_to(ROOT)), "duration_s": args.duration,
              "wall_time_s": time.perf_counter() - start, "cases": results}
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "detumble_study.json").write_text(json.dumps(record, indent=2) + "\n")
    for r in results:
        tip = r["panel_tip_check"]
        print(f"{r['case']:>36}: settled {r['settled']} at {r['settle_time_s']} s, bound {r['detumble_bound_s']:.1f} s, "
              f"ratio {r['settle_to_bound_ratio']}, tip max {tip['max_tip_m'] * 1e3:.1f} mm in hold, "
              f"final {tip['final_tip_m'] * 1e3:.1f} mm, shaping period {r['shaping_time_s']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
