"""The engine's validation suite: `ffr-sim validate` runs it (see cases.py for each truth)."""
from __future__ import annotations

from pathlib import Path

from ffr.validation.result import CaseResult
from ffr.validation.cases import ALL_CASES


def run_suite(plots_dir: str | Path | None = None, quick: bool = False) -> list[CaseResult]:
    """Run every validation case; plots go to plots_dir when given. `quick` shortens long runs."""
    plots = Path(plots_dir) if plots_dir else None
    results: list[CaseResult] = []
    for case in ALL_CASES:
        results.extend(case(plots, quick))
    return results
