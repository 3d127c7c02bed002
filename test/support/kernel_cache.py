"""Compile the engine's kernels into numba's cache once, before the tests start.

A fresh clone has no cache: the first plant to step compiles every kernel (40 s on one core of
the 2-core machine). When several bench runs start side by side on a cold cache, each compiles
them at once beside the others (100 s measured for three, which the fault tests' 120 s timeout
did not allow). One short batch run of each kind of plant, in this process, leaves the cache
warm for every test; with the cache warm it takes a few seconds.
"""
from __future__ import annotations

import copy
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
# one of each plant kind the tests start: flexible chaser, flexible stack (rigid hub), rigid body
SCENARIOS = (("chaser_sync_indi.yaml", {}), ("stack_detumbling_rate_p_rigid_hub.yaml", {}),
             ("chaser_sync_indi.yaml", {"plant": "rigid"}))


def warm() -> float:
    """Step each scenario of SCENARIOS for 0.02 s (compiling what the cache lacks); the wall time, s."""
    from ffr.loop.batch import execute
    from ffr.report.markers import AppendageGeometry
    from ffr.scenario.parameters import build_plant, build_scenario, load_parameter_file

    start = time.perf_counter()
    for name, plant_keys in SCENARIOS:
        params = copy.deepcopy(load_parameter_file(REPO / "params" / name))
        params["ffr_plant_node"].update(plant_keys, duration_s=0.02)
        scenario = build_scenario(params)
        plant, _ = build_plant(scenario.plant_config)
        execute(scenario, plant)
        if hasattr(plant, "sim") and plant.model.panel_tip_nodes:
            AppendageGeometry(plant).node_positions()  # the plant node's markers
    return time.perf_counter() - start
