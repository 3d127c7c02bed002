"""The Table 2 campaign machinery (ffr.loop.campaign): grid, local pool, Dask, outputs."""

from __future__ import annotations

import csv
import importlib.util
import json

import numpy as np
import pytest

from ffr.loop import campaign
from ffr.loop.campaign import CampaignError, STRATEGIES, execute_run, table2, table2_runs
from ffr.scenario.parameters import build_scenario

SUBSET = "lumped__rate_p__3.5_all__50Nm,rigid__rate_p__1.5_all__100Nm"


def test_table2_grid_is_5_strategies_x_3_rates_x_4_limits_per_hub():
    """60 runs per hub model of the paper's strategies (45 of Table 2 plus the 15 at 10 N m), unique
    ids, every parameter set valid; our row adds 12 (72 by default); 'both' gives the two hub
    models' 120 paper runs; the default hub is the rigid one."""
    runs = table2_runs(600.0, "lumped", strategies="paper")
    assert len(runs) == 60 and len({r.run_id for r in runs}) == 60
    assert len(table2_runs(600.0, "lumped")) == 72 and len(table2_runs(600.0, strategies="ours")) == 12
    assert {r.hub_model for r in table2_runs(600.0)} == {"rigid"}
    assert {r.limit_nm for r in runs} == {10.0, 25.0, 50.0, 100.0}
    assert sum(1 for r in runs if r.limit_nm == 10.0) == 15
    assert {r.strategy for r in runs} == {s.key for s in STRATEGIES} and len(STRATEGIES) == 5
    for spec in runs:
        scenario = build_scenario(spec.parameters)
        assert scenario.plant_config.model == "stack" and scenario.plant_config.hub_model == "lumped"
        assert float(np.max(scenario.control.saturation.limit)) == spec.limit_nm
    assert len(table2_runs(600.0, "both", strategies="paper")) == 120


def test_bad_campaign_options_are_refused_by_name(tmp_path):
    """Unknown run ids, hub models and durations are refused naming the option and the value."""
    with pytest.raises(CampaignError, match="--only nonsense"):
        table2(tmp_path, only="nonsense", show_progress=False)
    with pytest.raises(CampaignError, match="--hub-model 'soft'"):
        table2_runs(60.0, "soft")
    with pytest.raises(CampaignError, match="--duration"):
        table2(tmp_path, duration_s=-1.0, show_progress=False)


def test_two_run_subset_on_a_local_pool_writes_table_and_matches_in_process_runs(tmp_path):
    """Two runs (one lumped-hub, one rigid-hub stack, 20 s) on a 2-process pool through the CLI
    entry point: table2.md/csv list both as INFEASIBLE (20 s is shorter than the momentum bound plus
    the 60 s hold, so no controller could settle), with the bound row; runs.json holds the
    summaries, the Figure 12 plots exist, and the pool's numbers equal an in-process run of the same
    spec exactly (the runs are deterministic)."""
    out = tmp_path / "camp"
    code = campaign.main(["table2", "--out", str(out), "--workers", "2", "--duration", "20",
                          "--hub-model", "both", "--only", SUBSET, "--no-progress"])
    assert code == 0
    rows = list(csv.DictReader((out / "table2.csv").open()))
    assert [r["run_id"] for r in rows] == SUBSET.split(",")
    assert all(r["result"] == "INFEASIBLE" for r in rows)
    assert all(float(r["detumble_bound_s"]) > 0.0 for r in rows)
    table = (out / "table2.md").read_text()
    assert "Lower bound" in table
    assert "Hub model `lumped`" in table and "Hub model `rigid`" in table
    assert "Rate control [P controller]" in table
    runs = json.loads((out / "runs.json").read_text())
    assert runs["meta"]["runs"] == 2
    for hub in ("lumped", "rigid"):
        assert (out / f"figure12_rate_vs_limit_{hub}.png").stat().st_size > 0
    rigid_spec = {r.run_id: r for r in table2_runs(20.0, "both")}[SUBSET.split(",")[1]]
    direct = execute_run(rigid_spec).summary
    pooled = next(r for r in runs["runs"] if r["run_id"] == rigid_spec.run_id)["summary"]
    assert pooled["sim_time_s"] == pytest.approx(20.0)
    for key in ("final_rate_error_deg_s", "peak_tip_deflection_m", "peak_torque_nm"):
        assert pooled[key] == direct[key], key


@pytest.mark.skipif(importlib.util.find_spec("distributed") is None,
                    reason="Dask 'distributed' is not installed (optional: only `--scheduler ADDRESS` needs it)")
def test_same_subset_on_a_dask_local_cluster(tmp_path):
    """The Dask path on a LocalCluster of two worker processes gives the same table as the pool."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        meta = table2(tmp_path, scheduler=cluster.scheduler_address, duration_s=20.0, hub_model="both",
                      only=SUBSET, show_progress=False)
    assert meta["runs"] == 2 and meta["executor"].startswith("dask")
    rows = list(csv.DictReader((tmp_path / "table2.csv").open()))
    assert [r["run_id"] for r in rows] == SUBSET.split(",")
    rigid_spec = {r.run_id: r for r in table2_runs(20.0, "both")}[SUBSET.split(",")[1]]
    assert float(rows[1]["final_rate_error_deg_s"]) == execute_run(rigid_spec).summary["final_rate_error_deg_s"]


@pytest.mark.skipif(importlib.util.find_spec("distributed") is None,
                    reason="Dask 'distributed' is not installed (optional: only `--scheduler ADDRESS` needs it)")
def test_unreachable_scheduler_is_a_named_error_not_a_traceback(tmp_path, monkeypatch):
    """A scheduler address where nothing listens gives a CampaignError naming --scheduler and the
    address (loopback port 9 is the discard port; nothing serves Dask there)."""
    monkeypatch.setattr(campaign, "DASK_CONNECT_TIMEOUT_S", 2.0)
    with pytest.raises(CampaignError, match=r"--scheduler 'tcp://127\.0\.0\.1:9'"):
        table2(tmp_path, scheduler="tcp://127.0.0.1:9", duration_s=20.0, only="lumped__rate_p__3.5_all__50Nm",
               hub_model="lumped", show_progress=False)


def test_campaign_runs_on_a_model_file(tmp_path):
    """`ffr-sim campaign table2 --model FILE`: the same grid on the user's vehicle, the gains placed
    on its own inertia (gain_preset: model) at the stack's bandwidths; no hub_model key (a model
    file has none to vary)."""
    from pathlib import Path as _Path

    from ffr.loop.campaign import table2
    model = str(_Path(__file__).resolve().parents[1] / "params" / "models" / "two_panel_sat.yaml")
    runs = table2_runs(20.0, "lumped", model=model)
    assert len(runs) == 60 and {r.hub_model for r in runs} == {"model"}  # one grid, as per hub model
    plant = runs[0].parameters["ffr_plant_node"]["ros__parameters"]
    assert plant["model"] == model and "hub_model" not in plant and "panel_elements" not in plant
    assert runs[0].parameters["controller_node"]["ros__parameters"]["gain_preset"] == "model"
    scenario = build_scenario(runs[0].parameters)
    inertia = scenario.control.gains["design_inertia_kg_m2"]
    assert inertia == pytest.approx([3080.0, 700.2, 2780.0], rel=1e-3)
    meta = table2(tmp_path, workers=1, duration_s=2.0, only=runs[0].run_id, show_progress=False, model=model)
    assert meta["runs"] == 1 and meta["model"] == model


def test_verdict_needs_the_panel_and_infeasible_needs_the_bound():
    """PASS needs the rates settled and the panel within its threshold (the run's appendage
    criterion when it has one, else the campaign's tip check); a run that did not settle is
    INFEASIBLE only when the bound plus the hold exceeds the run, else FAIL."""
    from ffr.loop.campaign import verdict

    feasible = {"detumble_bound": {"infeasible": False}}
    assert verdict({"settled": True, "panel_tip_check": {"met": True}, **feasible}) == "PASS"
    assert verdict({"settled": True, "panel_tip_check": {"met": False}, **feasible}) == "FAIL"
    appendages = {"appendages": {"asked": True, "met": False}}
    assert verdict({"settled": True, "panel_tip_check": {"met": True}, "criteria": appendages}) == "FAIL"
    assert verdict({"settled": False, **feasible}) == "FAIL"
    assert verdict({"settled": False, "detumble_bound": {"infeasible": True}}) == "INFEASIBLE"
    assert verdict({"settled": False}) == "FAIL"   # not momentum-limited: no bound, no excuse
