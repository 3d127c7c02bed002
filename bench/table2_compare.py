"""Cell-by-cell comparison for docs/scenarios.md: the paper's five laws on the rigid hub (best of
the five per cell), the momentum bound, and ours, from the campaign outputs.

Reads ``bench/out/table2_paper_rigid/<strategy>/runs.json`` (``ffr-sim campaign table2 --strategies
paper --only <that strategy's runs>``, one directory per strategy; missing strategies are named)
and ``bench/out/table2_ours/runs.json`` (``--strategies ours``), and prints a Markdown table and,
per strategy of the paper's, one line of verdicts. Usage: ``python bench/table2_compare.py``.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from ffr.loop.campaign import INITIAL_RATES, SENSITIVITY_LIMIT_NM, STRATEGIES, TORQUE_LIMITS_NM, verdict  # noqa: E402

OUT = ROOT / "bench" / "out"
SHORT = {"rate_p": "rate P", "full_state_pd": "FS PD", "full_state_indi": "FS INDI",
         "rate_full_state_pd": "R+FS PD", "rate_full_state_indi": "R+FS INDI"}


def load(path: Path) -> dict[tuple[str, float], dict]:
    data = json.loads(path.read_text())
    return {(r["rates"], float(r["limit_nm"])): r["summary"] for r in data["runs"]}


def cell(summary: dict) -> str:
    v = verdict(summary)
    if v == "PASS":
        return f"PASS {summary['settle_time_s']:.1f} s"
    return v


def main() -> int:
    paper = {}
    for strategy in STRATEGIES:
        path = OUT / "table2_paper_rigid" / strategy.key / "runs.json"
        if path.exists():
            paper[strategy.key] = load(path)
        else:
            print(f"(no results for {strategy.key}: {path.relative_to(ROOT)} missing)")
    ours = load(OUT / "table2_ours" / "runs.json")
    print("| initial rate, limit | bound (kind) | paper's laws, rigid hub: PASS (best) | ours | ours / bound | tip max in hold |")
    print("| --- | --- | --- | --- | --- | --- |")
    for rates_key, (label, _) in INITIAL_RATES.items():
        for limit in (SENSITIVITY_LIMIT_NM,) + TORQUE_LIMITS_NM:
            s = ours[(rates_key, float(limit))]
            record = s.get("detumble_bound") or {}
            bound = f"{record.get('bound_s', float('nan')):.1f} s ({record.get('bound_kind', '-')})"
            if record.get("infeasible"):
                bound += ", **infeasible**"
            passes = []
            for key, runs in paper.items():
                ps = runs.get((rates_key, float(limit)))
                if ps is not None and verdict(ps) == "PASS":
                    passes.append((ps["settle_time_s"], SHORT[key]))
            best = "none" if not passes else f"{len(passes)}: best {min(passes)[1]} {min(passes)[0]:.1f} s"
            ratio = s.get("settle_to_bound_ratio")
            tip = (s.get("panel_tip_check") or {}).get("max_tip_m")
            print(f"| {label}, ±{limit:g} N m | {bound} | {best} | {cell(s)} | "
                  f"{'-' if ratio is None or not math.isfinite(ratio) else f'{ratio:.2f}'} | "
                  f"{'-' if tip is None else f'{tip * 1e3:.1f} mm'} |")
    print()
    for key, runs in paper.items():
        cells = [cell(runs[(r, float(lim))]) for r in INITIAL_RATES for lim in (SENSITIVITY_LIMIT_NM,) + TORQUE_LIMITS_NM]
        print(f"{SHORT[key]}: {sum(c.startswith('PASS') for c in cells)} PASS, "
              f"{sum(c == 'INFEASIBLE' for c in cells)} INFEASIBLE: " + "; ".join(cells))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
