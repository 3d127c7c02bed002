"""What the 3D markers cost the lock-step loop: the same runs with markers at 20 Hz (the default),
at 100 Hz (every control tick) and practically off (one array in the whole run), side by side.

Each case runs scripts/run_scenario.sh (nodes and recorder as separate processes on a private
domain), in alternation (off, 20 Hz, 100 Hz, off, ...) so that a change in the machine's load hits
every case alike; the figure is the median loop wall time of the repeats (the plant's own
``wall_time_s``: tick 0 to the last tick) and the real-time ratio. Writes bench/out/markers.json.

Usage: python bench/bench_markers.py [--quick] (quick: 30 s of the chaser, 2 repeats; else 120 s of
the chaser and 60 s of the two-panel spacecraft, 3 repeats)
"""
from __future__ import annotations

import argparse
import json
import statistics
import tempfile
from pathlib import Path

from bench_ros import REPO, ros_run, scenario_copy

from ffr_ros.processes import domain_id_for

HERE = Path(__file__).resolve().parent
RATES = {"off": 1e-3, "20 Hz": 20.0, "100 Hz": 100.0}


def case(source: Path, duration: float, repeats: int, folder: Path, **plant: object) -> dict:
    walls: dict[str, list[float]] = {name: [] for name in RATES}
    arrays: dict[str, int] = {}
    failures: dict[str, list[str]] = {}
    for r in range(repeats):
        for name, rate in RATES.items():
            label = f"{source.stem}_{name.replace(' ', '')}_{r}"
            params = scenario_copy(source, folder, domain_id_for(f"bench_markers_{label}"), duration_s=duration,
                                   marker_rate_hz=rate, **plant)
            try:
                result = ros_run(params, folder / label)
            except RuntimeError as error:  # a run that failed is a finding, not a crash of the bench
                failures.setdefault(name, []).append(str(error).strip().splitlines()[-1])
                continue
            walls[name].append(float(result["report"]["wall_time_s"]))
            arrays[name] = int(duration * min(rate, 100.0)) + 1
    median = {name: statistics.median(values) if values else float("nan") for name, values in walls.items()}
    return {
        "scenario": source.name, "sim_time_s": duration, "repeats": repeats,
        "marker_arrays_per_run": arrays,
        "loop_wall_s": walls, "median_loop_wall_s": median,
        "real_time_ratio": {name: duration / wall for name, wall in median.items()},
        "cost_vs_off": {name: median[name] / median["off"] - 1.0 for name in RATES if name != "off"},
        "failed_runs": failures,
    }


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    cases = []
    with tempfile.TemporaryDirectory(prefix="ffr_bench_markers_") as tmp:
        folder = Path(tmp)
        if args.quick:
            cases.append(case(REPO / "params" / "chaser_sync_indi.yaml", 30.0, 2, folder))
        else:
            cases.append(case(REPO / "params" / "chaser_sync_indi.yaml", 120.0, 3, folder))
            cases.append(case(REPO / "params" / "two_panel_sat_detumble_pd.yaml", 60.0, 3, folder,
                              model=str(REPO / "params" / "models" / "two_panel_sat.yaml")))
    out = HERE / "out" / "markers.json"
    out.write_text(json.dumps({"cases": cases}, indent=2) + "\n")
    for c in cases:
        cost = ", ".join(f"{name} {100 * v:+.1f} %" for name, v in c["cost_vs_off"].items())
        ratios = ", ".join(f"{name} {v:.1f}x" for name, v in c["real_time_ratio"].items())
        print(f"{c['scenario']}: real-time ratio {ratios}; loop wall time vs markers off: {cost}; "
              f"failed runs: {c['failed_runs'] or 'none'}")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
