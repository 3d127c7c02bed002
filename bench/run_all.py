"""`make bench`: run every benchmark script in bench/ and collect their figures in bench/out/*.json.

Each script measures in one run and writes its own JSON; this driver runs them one after another
(never in parallel: they would disturb each other's timings on a 2-core machine) and prints a summary.
"""
from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCRIPTS = ["bench_table1.py", "bench_campaign.py", "bench_ros.py", "bench_sync_attitude.py", "bench_markers.py", "bench_recorder.py"]


def main() -> int:
    failed = []
    for name in SCRIPTS:
        path = HERE / name
        if not path.exists():
            print(f"[bench] {name}: not present, skipped", flush=True)
            continue
        print(f"[bench] {name} ...", flush=True)
        t0 = time.perf_counter()
        rc = subprocess.call([sys.executable, str(path)])
        print(f"[bench] {name}: exit {rc} after {time.perf_counter() - t0:.0f} s", flush=True)
        if rc != 0:
            failed.append(name)
    for out in sorted((HERE / "out").glob("*.json")):
        data = json.loads(out.read_text())
        targets = data.get("targets_met") or data.get("targets")
        print(f"[bench] {out.relative_to(HERE.parent)}" + (f": targets {json.dumps(targets)}" if targets else ""))
    if failed:
        print(f"[bench] failed: {failed}")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
