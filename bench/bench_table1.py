"""Engine benchmarks: the paper's Table 1 runs, the stack, and the cost per step vs element count.

Writes bench/out/table1.json. Every figure is measured in this run, on this machine, with the
numba kernels compiled and cached beforehand (the first, compiling call is not timed).
"""
from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path

from ffr.models.satellites import build, chaser_spec, stack_spec
from ffr.engine.simulation import IntegratorSettings, Simulation

PAPER_S = {1: 993.0, 3: 6717.0, 5: 11131.0}  # Table 1: mean computation time over 10 runs
OUT = Path(__file__).resolve().parent / "out"


def timed_run(spec, t_end: float, dt: float = 1e-3) -> tuple[float, dict]:
    """Wall seconds to integrate `spec` for t_end (model build and compilation excluded)."""
    sat = build(spec)
    sim = Simulation(sat.system.compile(), IntegratorSettings(dt=dt), track_node=sat.hub_node)
    n = int(round(t_end / dt))
    t0 = time.perf_counter()
    sim.step(n)
    wall = time.perf_counter() - t0
    e = sim.energies()
    c = sim.counters()
    return wall, {"steps": c.steps, "newton_per_step": float(c.newton_iterations / c.steps),
                  "matrix_builds": c.matrix_builds,
                  "energy_drift_rel": float((e.total - sim.initial_total) / sim.initial_total)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=5, help="runs per case (min and median reported)")
    ap.add_argument("--out", type=Path, default=OUT / "table1.json")
    args = ap.parse_args()

    # warm-up: compile (or load from the numba cache) every kernel once
    timed_run(chaser_spec(elements=1, omega0_deg_s=(2, 2, 2)), 0.01)

    cases = []
    for elements in (1, 3, 5):
        walls, info = [], {}
        for _ in range(args.repeats):
            w, info = timed_run(chaser_spec(elements=elements, omega0_deg_s=(2, 2, 2)), 30.0)
            walls.append(w)
        cases.append({"elements": elements, "wall_s_min": min(walls), "wall_s_median": statistics.median(walls),
                      "paper_s": PAPER_S[elements], "speed_up_vs_paper": PAPER_S[elements] / statistics.median(walls),
                      **info})
        print(f"Table 1 case, {elements} element(s): min {min(walls):.3f} s, median {statistics.median(walls):.3f} s "
              f"(paper {PAPER_S[elements]:.0f} s)", flush=True)

    stack_walls = []
    for _ in range(args.repeats):
        w, stack_info = timed_run(stack_spec(omega0_deg_s=(3.5, 3.5, 3.5)), 30.0)
        stack_walls.append(w)
    print(f"stack 30 s: min {min(stack_walls):.3f} s, median {statistics.median(stack_walls):.3f} s", flush=True)

    w20 = []
    for _ in range(max(1, args.repeats // 2)):
        w, info20 = timed_run(chaser_spec(elements=20, E=1.71e11, omega0_deg_s=(2, 2, 2)), 30.0)
        w20.append(w)
    print(f"chaser with a 20-element panel, 30 s: min {min(w20):.3f} s", flush=True)

    per_step = []
    for n in (5, 10, 20, 40):
        spec = stack_spec(envisat_elements=n, omega0_deg_s=(3.5, 3.5, 3.5))
        steps = 3000
        walls = [timed_run(spec, steps * 1e-3)[0] for _ in range(3)]
        per_step.append({"panel_elements": n, "us_per_step_min": min(walls) / steps * 1e6})
        print(f"stack, Envisat panel in {n} elements: {min(walls) / steps * 1e6:.1f} us/step", flush=True)
    base = per_step[0]["us_per_step_min"]
    for row in per_step:
        row["cost_ratio_vs_5"] = row["us_per_step_min"] / base
        row["element_ratio_vs_5"] = row["panel_elements"] / 5.0

    targets = {
        "table1_case1_under_1s": cases[0]["wall_s_median"] < 1.0,
        "table1_case3_under_3s": cases[2]["wall_s_median"] < 3.0,
        "stack_under_3s": statistics.median(stack_walls) < 3.0,
        "panel_20_elements_under_10s": min(w20) < 10.0,
        "cost_per_step_at_most_linear": all(r["cost_ratio_vs_5"] <= r["element_ratio_vs_5"] * 1.1 for r in per_step),
    }
    result = {"machine": {"python": platform.python_version(), "processor": platform.processor() or platform.machine()},
              "repeats": args.repeats, "cases": cases,
              "stack": {"t_end_s": 30.0, "wall_s_min": min(stack_walls), "wall_s_median": statistics.median(stack_walls),
                        **stack_info},
              "chaser_panel_20_elements": {"t_end_s": 30.0, "wall_s_min": min(w20), **info20},
              "cost_per_step": per_step, "targets_met": targets}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2))
    print(json.dumps(targets, indent=2))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
