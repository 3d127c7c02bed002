"""Benchmark: the full Table 2 campaign and every scenario in params/, with wall times.

Writes ``bench/out/campaign.json``: the campaign's wall time, run count, pass count and per-run
wall times, and for each ``params/*.yaml`` its wall time, simulated time and result. The
campaign outputs go to ``bench/out/table2/`` and each scenario's to ``bench/out/scenarios/NAME``.

Usage: ``python bench/bench_campaign.py [--workers N] [--skip-campaign] [--skip-scenarios]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from ffr.loop import campaign  # noqa: E402
from ffr.loop.batch import json_ready, run_from_params  # noqa: E402

OUT = ROOT / "bench" / "out"
BUDGET_S = 15 * 60.0


def bench_campaign(workers: int | None) -> dict:
    # the timed campaign is the paper's 60-run grid on the lumped hub (most runs stop within 0.02 s),
    # the one the 15 min budget was set for; the rigid-hub grid with our row (the campaign's default,
    # about an hour on this machine) is `ffr-sim campaign table2`, docs/scenarios.md
    meta = campaign.table2(OUT / "table2", workers=workers, hub_model="lumped", strategies="paper")
    runs = json.loads((OUT / "table2" / "runs.json").read_text())["runs"]
    return {
        "wall_time_s": meta["wall_time_s"], "budget_s": BUDGET_S, "within_budget": meta["wall_time_s"] <= BUDGET_S,
        "runs": meta["runs"], "passed": meta["passed"], "duration_s": meta["duration_s"],
        "hub_model": meta["hub_model"], "executor": meta["executor"],
        "run_wall_times_s": {r["run_id"]: r["summary"]["wall_time_s"] for r in runs},
    }


def bench_scenarios() -> dict:
    results = {}
    for path in sorted((ROOT / "params").glob("*.yaml")):
        start = time.perf_counter()
        summary = run_from_params(path, OUT / "scenarios" / path.stem).summary
        results[path.stem] = {
            "wall_time_s": time.perf_counter() - start, "loop_wall_time_s": summary["wall_time_s"],
            "sim_time_s": summary["sim_time_s"], "settled": summary["settled"],
            "settle_time_s": summary["settle_time_s"], "note": summary["note"],
        }
    return results


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=None, help="campaign processes (default: all cores)")
    parser.add_argument("--skip-campaign", action="store_true")
    parser.add_argument("--skip-scenarios", action="store_true")
    args = parser.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    record: dict = {"machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version()},
                    "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    if not args.skip_scenarios:
        record["scenarios"] = bench_scenarios()
    if not args.skip_campaign:
        record["campaign"] = bench_campaign(args.workers)
    (OUT / "campaign.json").write_text(json.dumps(json_ready(record), indent=2) + "\n")
    if "campaign" in record:
        c = record["campaign"]
        print(f"campaign: {c['runs']} runs, {c['passed']} settled, {c['wall_time_s']:.0f} s wall (budget {BUDGET_S:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
