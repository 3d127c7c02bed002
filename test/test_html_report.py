"""The HTML run report: decimation that keeps every peak, a 600 s run at 1 kHz under 5 MB, the
criteria read from summary.json, and the page drawn by a real headless browser.

The browser test needs Debian's chromium (``apt-get install -y chromium``; ``make test`` installs
it as root) and the pinned playwright, pointed at /usr/bin/chromium: no browser is downloaded.
"""
from __future__ import annotations

import base64
import gzip
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from ffr.loop.batch import load_timeseries, run_parameters, save_timeseries
from ffr.loop.timeseries import TimeSeries
from ffr.report.decimate import DEFAULT_BUCKETS, minmax_indices
from ffr.cli import main as ffr_sim
from ffr.report.html_report import build_figures, criteria_view, render_html, true_attitude_error_deg
from ffr.scenario.parameters import load_parameter_file

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
TIME_FIGURES = ("rates", "rate_error", "attitude", "attitude_log", "torques", "tips", "energies", "energy_drift")


def synthetic_series(n: int, dt: float, peak_at: int | None = None, peak: float = 0.0) -> TimeSeries:
    """A run of n ticks: decaying rates, a small attitude error, two panels ringing at 0.3 Hz."""
    t = dt * np.arange(n)
    decay = np.exp(-t / 60.0)
    omega = np.deg2rad(np.stack([2.0 * decay * np.cos(0.05 * t), -1.0 * decay, 0.5 * decay], axis=1))
    angle = np.deg2rad(0.5) * decay
    q = np.stack([np.sin(angle / 2), np.zeros(n), np.zeros(n), np.cos(angle / 2)], axis=1)
    q_ref = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    torque = np.stack([20.0 * decay * np.sin(0.2 * t)] * 3, axis=1)
    tip = 0.03 * decay[:, None] * np.sin(2 * np.pi * 0.3 * t)[:, None] * np.array([1.0, 0.1, 0.3])
    tips = {"panel_plus_y": tip.copy(), "panel_minus_y": -tip}
    if peak_at is not None:
        tips["panel_plus_y"][peak_at, 2] = peak
    kinetic = 100.0 * decay ** 2
    energies = {"kinetic": kinetic, "elastic": 0.1 * decay, "external_work": 100.0 - kinetic,
                "total": 100.0 + 1e-6 * t}
    return TimeSeries(t=t, omega=omega, theta=np.zeros((n, 3)), q=q, omega_ref=np.zeros((n, 3)),
                      theta_ref=np.zeros((n, 3)), q_ref=q_ref, attitude_error=np.zeros((n, 3)),
                      torque_cmd=1.2 * torque, torque_applied=np.clip(1.2 * torque, -20.0, 20.0),
                      saturated=np.abs(1.2 * torque) > 20.0, mode=np.array(["full_state"] * n),
                      phase=np.array(["hold"] * n), energies=energies, tip_deflections=tips, control_dt=dt)


SUMMARY = {"scenario": "synthetic", "settled": True, "settle_time_s": 250.0, "switch_time_s": 10.0,
           "torque_limit_nm": [20.0, 20.0, 20.0], "criterion": {"rate_tol_deg_s": 0.01, "angle_tol_deg": 0.1,
                                                                "hold_s": 60.0}}


def unpack_figures(page: str) -> list[dict]:
    """The figures a page carries (gzip + base64 in the <script id='figures'> element)."""
    packed = re.search(r"<script id='figures' type='application/octet-stream'>([^<]+)</script>", page).group(1)
    return json.loads(gzip.decompress(base64.b64decode(packed)))


def test_minmax_decimation_keeps_a_one_sample_peak():
    """A one-sample spike in 600 001 samples is kept (its index and value); plain subsampling to the
    same count loses it (negative control)."""
    rng = np.random.default_rng(3)
    y = rng.normal(0.0, 1.0, 600_001)
    spike = 412_345
    y[spike] = 25.0
    kept = minmax_indices(y, DEFAULT_BUCKETS)
    assert spike in kept and np.max(y[kept]) == 25.0
    assert len(kept) <= 2 * DEFAULT_BUCKETS
    every = len(y) // len(kept) + 1
    assert spike % every != 0 and np.max(y[::every]) < 25.0  # what subsampling would have shown
    # the minimum is kept too, and a short series is not decimated at all
    y[7] = -30.0
    assert 7 in minmax_indices(y, DEFAULT_BUCKETS)
    assert np.array_equal(minmax_indices(y[:3000], DEFAULT_BUCKETS), np.arange(3000))


def test_600_s_at_1_khz_report_under_5_mb_and_the_peak_is_in_it(tmp_path):
    """The page of a 600 s run at 1 kHz (600 001 ticks) stays under 5 MB and its tip plot still holds
    a one-sample peak planted in the record (the largest value of that trace, at its time)."""
    n, dt, at, peak = 600_001, 1e-3, 345_678, 0.7
    series = synthetic_series(n, dt, at, peak)
    figures = build_figures(series, SUMMARY, [0.3, 1.9])
    page = render_html("synthetic", SUMMARY, series, figures)
    size = len(page.encode("utf-8"))
    assert size < 5e6, f"{size / 1e6:.2f} MB"
    tips = next(f for f in unpack_figures(page) if f["id"] == "tips")
    trace = next(tr for tr in tips["data"] if tr["name"] == "panel_plus_y z")
    k = int(np.argmax(trace["y"]))
    assert trace["y"][k] == pytest.approx(peak, rel=1e-6)
    assert trace["x"][k] == pytest.approx(at * dt, abs=1e-9)
    # every time trace holds at most 2 points per bucket
    for fig in unpack_figures(page):
        if fig["id"] in TIME_FIGURES:
            assert all(len(tr["x"]) <= 2 * DEFAULT_BUCKETS for tr in fig["data"]), fig["id"]


def test_criteria_read_from_summary_criteria_else_todays_keys():
    """summary['criteria'] (the criteria contract) wins; without it the old criterion keys are used."""
    today = criteria_view(SUMMARY)
    assert today["pseudo_angle_deg"] == 0.1 and today["rate_deg_s"] == 0.01 and today["angle_deg"] is None
    new = dict(SUMMARY, criteria={
        "attitude": {"asked": True, "met": True, "settle_time_s": 30.0, "hold_s": 60.0,
                     "tolerances": {"angle_deg": 0.5, "rate_deg_s": 0.02}, "final": {}, "note": ""},
        "appendages": {"asked": True, "met": False, "settle_time_s": None, "hold_s": 60.0,
                       "tolerances": {"tip_deflection_m": 0.01}, "final": {}, "note": ""},
        "pseudo_angles": {"asked": False, "met": False, "settle_time_s": None, "hold_s": 60.0,
                          "tolerances": {"angle_deg": 0.1}, "final": {}, "note": ""}})
    view = criteria_view(new)
    assert view["angle_deg"] == 0.5 and view["tip_deflection_m"] == 0.01 and view["rate_deg_s"] == 0.02
    assert view["pseudo_angle_deg"] is None  # not asked: no band drawn


def test_true_attitude_error_is_the_rotation_angle():
    """A rotation of 170 deg about z against an identity reference reads 170 deg (not a small-angle value),
    and the quaternion's sign does not matter (shortest rotation)."""
    series = synthetic_series(3, 0.01)
    half = np.deg2rad(170.0) / 2
    series.q = np.array([[0, 0, np.sin(half), np.cos(half)], [0, 0, -np.sin(half), -np.cos(half)], [0, 0, 0, 1.0]])
    assert true_attitude_error_deg(series) == pytest.approx([170.0, 170.0, 0.0], abs=1e-9)


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """A 5 s batch run of the shipped two-panel spacecraft (501 ticks) with its report.html."""
    out = tmp_path_factory.mktemp("report_run")
    params = ROOT / "params" / "two_panel_sat_detumble_pd.yaml"
    sections = load_parameter_file(params)
    sections["ffr_plant_node"]["duration_s"] = 5.0
    shutil.copyfile(params, out / params.name)  # the model's modes are read from the file beside the run
    text = (out / params.name).read_text().replace("models/two_panel_sat.yaml",
                                                   str(ROOT / "params" / "models" / "two_panel_sat.yaml"))
    (out / params.name).write_text(text)
    run_parameters(sections, out, name="two_panel_short")
    return out


def _browser():
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed (make venv)")
    if not Path(CHROMIUM).is_file():
        pytest.skip("no chromium: install Debian's browser with `apt-get install -y chromium` (as root; "
                    "make test does it) to run the HTML report test")
    return sync_api


def open_page(sync_api, page_path: Path, screenshot: Path | None = None) -> tuple[dict, list[str]]:
    """Open a page in headless chromium; the trace lengths of every plot and the script errors."""
    errors: list[str] = []
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        try:
            page = browser.new_page(viewport={"width": 1200, "height": 900})
            page.on("pageerror", lambda e: errors.append(f"page error: {e}"))
            page.on("console", lambda m: errors.append(f"console {m.text}") if m.type == "error" else None)
            page.on("request", lambda r: errors.append(f"network request {r.url}")
                    if not r.url.startswith(("file:", "data:", "blob:")) else None)
            page.goto(page_path.resolve().as_uri())
            # generous: the machine is shared; the page draws in about 3 s
            page.wait_for_function("document.body.dataset.ready || document.body.dataset.error", timeout=90_000)
            errors += [f"page reports: {e}"] if (e := page.evaluate("document.body.dataset.error")) else []
            lengths = page.evaluate("Object.fromEntries(Array.from(document.querySelectorAll('.plot'))"
                                    ".map(d => [d.id, (d.data || []).map(t => [t.name, t.x.length, t.y.length])]))")
            drawn = page.evaluate("document.querySelectorAll('.plot .main-svg').length")
            if screenshot is not None:  # kept for a person to look at (pytest --basetemp)
                page.screenshot(path=str(screenshot), full_page=True)
        finally:
            browser.close()
    return {"lengths": lengths, "svg": drawn}, errors


def test_report_renders_in_a_headless_browser_with_the_runs_data(short_run, tmp_path):
    """The page of a real run draws in chromium without a script error or a network request, and every
    time plot holds the whole run: each trace has as many points as the series has ticks (501, below
    the decimation threshold); the spectrum has one point per FFT bin."""
    sync_api = _browser()
    series = load_timeseries(short_run / "timeseries.npz")
    assert len(series.t) == 501
    result, errors = open_page(sync_api, short_run / "report.html", tmp_path / "report.png")
    assert errors == []
    lengths = result["lengths"]
    assert set(TIME_FIGURES) <= set(lengths) and "spectrum" in lengths
    for fig in TIME_FIGURES:
        assert lengths[fig], f"{fig} has no trace"
        for name, nx, ny in lengths[fig]:
            assert nx == ny == len(series.t), (fig, name, nx)
    assert len(lengths["tips"]) == 6  # two panels, three axes
    n_bins = len(series.t) // 2  # rfft bins without the mean
    assert [nx for _, nx, _ in lengths["spectrum"]] == [n_bins, n_bins]
    assert result["svg"] >= len(lengths)
    # the model's modes are marked on the spectrum (the shipped model's first bending is 0.30 Hz)
    spectrum = next(f for f in unpack_figures((short_run / "report.html").read_text()) if f["id"] == "spectrum")
    marked = sorted(shape["x0"] for shape in spectrum["layout"]["shapes"])
    assert marked and marked[0] == pytest.approx(0.30, abs=0.01)


def test_decimated_report_in_the_browser_holds_the_decimated_lengths(tmp_path):
    """A long run's page (60 001 ticks) in chromium: each time trace has exactly the length the min/max
    decimation gives for that curve."""
    sync_api = _browser()
    series = synthetic_series(60_001, 1e-2)
    save_timeseries(tmp_path / "timeseries.npz", series)
    (tmp_path / "summary.json").write_text(json.dumps(SUMMARY))
    assert ffr_sim(["report", str(tmp_path)]) == 0  # as a user makes the page of a run folder
    page = tmp_path / "report.html"
    result, errors = open_page(sync_api, page)
    assert errors == []
    expected = len(minmax_indices(np.rad2deg(series.omega[:, 0])))
    assert 2 * DEFAULT_BUCKETS >= expected > DEFAULT_BUCKETS
    assert result["lengths"]["rates"][0][1] == expected
    tips = {name: nx for name, nx, _ in result["lengths"]["tips"]}
    assert tips["panel_plus_y x"] == len(minmax_indices(series.tip_deflections["panel_plus_y"][:, 0]))


def test_sweep_index_links_every_runs_page(tmp_path):
    """A sweep's reports/index.html links one page per run; the pages share one plotly.min.js beside
    them (no network) instead of carrying 2 MB each."""
    from ffr.report.html_report import write_sweep_pages

    runs = [(f"run_{i}", synthetic_series(3001, 1e-2), dict(SUMMARY, settled=bool(i))) for i in range(2)]
    files = write_sweep_pages(tmp_path, runs)
    assert files == ["reports/index.html", "reports/run_0.html", "reports/run_1.html"]
    index = (tmp_path / "reports" / "index.html").read_text()
    assert "href='run_0.html'" in index and "href='run_1.html'" in index and "not settled" in index
    page = (tmp_path / "reports" / "run_1.html").read_text()
    assert "<script src='plotly.min.js'></script>" in page and len(page) < 1e6
    assert (tmp_path / "reports" / "plotly.min.js").stat().st_size > 1e6
    assert len(unpack_figures(page)[0]["data"][0]["x"]) <= 2 * 600  # the sweep's coarser decimation
