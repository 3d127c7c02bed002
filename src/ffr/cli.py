"""The ``ffr-sim`` command line: simulate a model file, list its natural frequencies, inspect its
mass properties and labelled modes, run the validation suite, and hand parameter runs and
campaigns to the batch tools.

Exit codes: 0 success; 1 a validation case failed or the integration failed; 2 bad input (unknown
model, bad file or option, missing optional module), reported as one line on stderr; 141 the
output was cut off by a closed pipe (``| head``), quietly, as for a standard Unix tool.
"""
from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import math
import os
import sys
from pathlib import Path
from typing import Any, Sequence

import numpy as np

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
RIGID_MODE_HZ = 1e-6


class CliError(Exception):
    """A problem the user can fix from the command line; printed as one line, exit code 2."""


def _jsonable(value: Any) -> Any:
    """Plain JSON types from numpy arrays, dataclasses, paths and nested containers."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        f = float(value)
        return f if math.isfinite(f) else None
    if isinstance(value, (bool, int, str)) or value is None:
        return value
    if isinstance(value, Path):
        return str(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    return repr(value)


def _import_optional(module: str, command: str):
    """Import a module another part of the project provides; CliError if it is not there."""
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name != module:
            raise
        raise CliError(f"'{command}' needs the module {module}, which is not installed in this tree") from None


def _overrides(args: argparse.Namespace) -> dict:
    out: dict[str, Any] = {}
    if getattr(args, "dt", None) is not None:
        out["integrator"] = {"dt": args.dt}
    if getattr(args, "inertia", None) is not None:
        out["inertia"] = args.inertia
    return out


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive number")
    return v


def _non_negative_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be an integer >= 0")
    return v


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be an integer >= 1")
    return v


# -- simulate ---------------------------------------------------------------------------------
def cmd_simulate(args: argparse.Namespace) -> int:
    from ffr import __version__
    from ffr.models.model_file import load_model
    from ffr.engine.trajectory import run_recorded

    model = load_model(args.model, _overrides(args))
    t_end = args.t_end if args.t_end is not None else model.t_end
    sim = model.simulation()
    run = run_recorded(sim, t_end, record_every=args.record_every, progress=not args.quiet)
    rec, summary = run.recorder, run.summary
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rec.save(out / "trajectory.npz")
    system = model.system
    s = model.settings
    meta = {
        "model": model.name,
        "description": model.description,
        "source": str(model.source_path),
        "ffr_version": __version__,
        "settings": {"dt": s.dt, "rho_inf": s.rho_inf, "tol": s.tol, "max_iter": s.max_iter,
                     "inertia": system.inertia},
        "t_end": t_end,
        "record_every": args.record_every,
        "wall_time_s": summary.wall_time_s,
        "steps": summary.steps,
        "samples": summary.samples,
        "newton": {"iterations": summary.newton_iterations,
                   "mean_per_step": summary.newton_mean_per_step,
                   "max_per_step": summary.newton_max_per_step,
                   "failures": summary.newton_failures},
        "energy": {"initial_total": summary.initial_total_energy,
                   "final_total": summary.final_total_energy,
                   "drift_abs": summary.energy_drift_abs,
                   "drift_rel": summary.energy_drift_rel,
                   "scale": summary.energy_scale},
        "nodes": [n.name for n in system.nodes],
        "bodies": [b.name for b in system.bodies],
        "n_modes": int(sim.eta.shape[0]),
        "track_node": system.nodes[model.track_node].name if model.track_node >= 0 else None,
        "info": model.info,
    }
    (out / "meta.json").write_text(json.dumps(_jsonable(meta), indent=2) + "\n", encoding="utf-8")
    print(f"{model.name}: {summary.steps} steps to t = {sim.t:.6g} s in {summary.wall_time_s:.2f} s, "
          f"{summary.newton_mean_per_step:.2f} Newton iterations/step, "
          f"energy drift {summary.energy_drift_abs:.3e} J ({summary.energy_drift_rel:.2e} relative); "
          f"wrote {out / 'trajectory.npz'} and {out / 'meta.json'}")
    return EXIT_OK


# -- modes ------------------------------------------------------------------------------------
def cmd_modes(args: argparse.Namespace) -> int:
    from ffr.models.model_file import load_model
    from ffr.engine.modal_analysis import analyse_modes

    model = load_model(args.model, _overrides(args))
    sim = model.simulation()
    analysis = analyse_modes(sim, count=args.count, drop_below_hz=RIGID_MODE_HZ)
    f = analysis.frequencies_hz[:analysis.labelled]
    labels = [lab.text for lab in analysis.labels]
    if args.json:
        print(json.dumps({"model": model.name, "frequencies_hz": [float(v) for v in f], "labels": labels}))
        return EXIT_OK
    print(f"{model.name}: natural frequencies linearised about the initial state "
          f"(rigid modes below {RIGID_MODE_HZ:g} Hz left out)")
    print(f"{'mode':>5} {'f [Hz]':>14} {'omega [rad/s]':>14} {'period [s]':>12}  label (where the strain energy lies)")
    for i, v in enumerate(f, start=1):
        print(f"{i:>5} {v:>14.6g} {2 * math.pi * v:>14.6g} {1.0 / v:>12.5g}  {labels[i - 1]}")
    if f.size == 0:
        print("  (no elastic modes)")
    return EXIT_OK


# -- inspect ----------------------------------------------------------------------------------
def cmd_inspect(args: argparse.Namespace) -> int:
    from ffr.models.model_file import load_model
    from ffr.models.inspect import build_report

    model = load_model(args.model, _overrides(args))
    report = build_report(model, n_modes=args.modes)
    data = report.as_dict()
    if args.plots:
        from ffr.engine.modal_analysis import mode_shape
        from ffr.report.plots import plot_mode_shape

        out = Path(args.plots)
        out.mkdir(parents=True, exist_ok=True)
        a = report.modes
        files = []
        for i in range(min(args.modes, a.frequencies_hz.size)):
            shape = mode_shape(report.sim, a.shapes[:, i])
            title = f"{model.name} mode {i + 1}: {a.frequencies_hz[i]:.6g} Hz, {a.labels[i].text}"
            files.append(str(out / plot_mode_shape(shape, out / f"mode_{i + 1:02d}.png", title)))
        data["plots"] = files
    if args.json:
        print(json.dumps(_jsonable(data), indent=2))
        return EXIT_OK
    for line in report.text_lines():
        print(line)
    if args.plots:
        print(f"wrote {len(data['plots'])} mode-shape plot(s) into {args.plots}")
    return EXIT_OK


# -- validate ---------------------------------------------------------------------------------
def _case_dict(case: Any) -> dict:
    if hasattr(case, "as_dict"):
        return case.as_dict()
    if isinstance(case, dict):
        d = dict(case)
        if "passed" in d and "pass" not in d:
            d["pass"] = d.pop("passed")
        return _jsonable(d)
    raise CliError(f"the validation suite returned {type(case).__name__}, not a CaseResult")


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, (int, float)):
        return f"{v:.5g}"
    return str(v)


def cmd_validate(args: argparse.Namespace) -> int:
    validation = _import_optional("ffr.validation", "validate")
    plots = Path(args.plots) if args.plots else None
    if plots is not None:
        plots.mkdir(parents=True, exist_ok=True)
    cases = [_case_dict(c) for c in validation.run_suite(plots, args.quick)]
    header = ("case", "quantity", "ours", "reference", "error", "tolerance", "pass")
    rows = [(c["name"], c["quantity"], _fmt(c["value"]), _fmt(c["reference"]), _fmt(c["error"]),
             _fmt(c["tolerance"]), "yes" if c["pass"] else "NO") for c in cases]
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)]
    print("  ".join(h.ljust(w) for h, w in zip(header, widths)))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print("  ".join(v.ljust(w) for v, w in zip(r, widths)))
    failed = [c for c in cases if not c["pass"]]
    print(f"{len(cases) - len(failed)}/{len(cases)} checks passed")
    if args.json:
        p = Path(args.json)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps({"cases": cases}, indent=2) + "\n", encoding="utf-8")
    return EXIT_FAILED if failed else EXIT_OK


# -- run / campaign (batch tools) -------------------------------------------------------------
def cmd_run(args: argparse.Namespace) -> int:
    batch = _import_optional("ffr.loop.batch", "run")
    path = Path(args.params)
    if not path.is_file():
        raise CliError(f"parameter file {str(path)!r} does not exist")
    result = batch.run_from_params(path, Path(args.out))
    return result if isinstance(result, int) and not isinstance(result, bool) else EXIT_OK


def cmd_campaign(args: argparse.Namespace) -> int:
    campaign = _import_optional("ffr.loop.campaign", "campaign")
    result = campaign.main(list(args.campaign_args))
    return result if isinstance(result, int) and not isinstance(result, bool) else EXIT_OK


def cmd_bag(args: argparse.Namespace) -> int:
    """``ffr-sim bag markers BAG``: handed to the bag tools of the ROS package ffr_bag (not imported
    by the library itself: it needs rclpy and the message packages)."""
    tool = _import_optional("ffr_bag.bag_markers", "bag markers")
    return int(tool.main(list(args.bag_args)))


def cmd_report(args: argparse.Namespace) -> int:
    """``ffr-sim report RUN_DIR``: report.html of a run folder (as ``ffr-sim run`` and
    run_scenario.sh leave it: timeseries.npz, summary.json and the parameter file)."""
    from ffr.loop.batch import load_timeseries
    from ffr.report.html_report import write_run_page

    run_dir = Path(args.run_dir)
    if not (run_dir / "timeseries.npz").is_file() or not (run_dir / "summary.json").is_file():
        raise CliError(f"run folder {str(run_dir)!r} has no timeseries.npz and summary.json (made by "
                       "ffr-sim run or scripts/run_scenario.sh)")
    summary = json.loads((run_dir / "summary.json").read_text())
    path = write_run_page(load_timeseries(run_dir / "timeseries.npz"), summary,
                          Path(args.out) if args.out else run_dir / "report.html", run_dir)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
    return EXIT_OK


def cmd_list(args: argparse.Namespace) -> int:
    from ffr.models.model_file import available_models, models_dir

    print(f"built-in models in {models_dir()}:")
    for name in available_models():
        print(f"  {name}")
    return EXIT_OK


# -- parser -----------------------------------------------------------------------------------
def cmd_bag_recover(args: argparse.Namespace) -> int:
    """``ffr-sim bag recover BAG``: ffr.bagfile.recovery.recover_bag; prints what the bag holds."""
    from ffr.bagfile.recovery import recover_bag

    print(recover_bag(Path(args.bag)).describe())
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="ffr-sim",
        description="Flexible multibody plant: simulate model files, list and inspect natural frequencies, run "
                    "the validation suite, hand parameter runs and campaigns to the batch tools.",
        epilog="Exit codes: 0 success, 1 failed integration or validation check, 2 bad input.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def model_options(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("model", metavar="MODEL", help="a built-in model name or a path to a model YAML file")
        sp.add_argument("--dt", type=_positive_float, help="integrator step [s] (overrides the file)")
        sp.add_argument("--inertia", choices=("consistent", "lumped"),
                        help="inertia model for every body (overrides the file)")

    sp = sub.add_parser("simulate", help="integrate a model and write trajectory.npz and meta.json")
    model_options(sp)
    sp.add_argument("--t-end", type=_positive_float, help="end time [s] (default: the file's t_end)")
    sp.add_argument("--out", required=True, metavar="DIR", help="output directory")
    sp.add_argument("--record-every", type=_positive_int, default=10, metavar="N",
                    help="record one sample every N steps (default 10)")
    sp.add_argument("--quiet", action="store_true", help="no progress bar")
    sp.set_defaults(func=cmd_simulate)

    sp = sub.add_parser("modes", help="natural frequencies of the model linearised about its initial state")
    model_options(sp)
    sp.add_argument("--count", type=_positive_int, metavar="N", help="report only the lowest N")
    sp.add_argument("--json", action="store_true", help='print {"frequencies_hz": [...], "labels": [...]} as JSON')
    sp.set_defaults(func=cmd_modes)

    sp = sub.add_parser("inspect", help="mass properties, hub part and labelled structural modes of a model")
    model_options(sp)
    sp.add_argument("--modes", type=_non_negative_int, default=10, metavar="N",
                    help="list the first N structural modes (default 10)")
    sp.add_argument("--plots", metavar="DIR", help="write one mode-shape plot (PNG) per listed mode into DIR")
    sp.add_argument("--json", action="store_true", help="print the report as JSON")
    sp.set_defaults(func=cmd_inspect)

    sp = sub.add_parser("validate", help="run the validation suite; exit 1 if any check fails")
    sp.add_argument("--json", metavar="FILE", help="write the results as JSON")
    sp.add_argument("--plots", metavar="DIR", help="write comparison plots into DIR")
    sp.add_argument("--quick", action="store_true", help="shorter runs for a fast check")
    sp.set_defaults(func=cmd_validate)

    sp = sub.add_parser("run", help="run one closed-loop parameter file (ffr.loop.batch)")
    sp.add_argument("params", metavar="PARAMS.yaml")
    sp.add_argument("--out", required=True, metavar="DIR")
    sp.set_defaults(func=cmd_run)

    sp = sub.add_parser("campaign", help="run a campaign (ffr.loop.campaign); arguments are passed on",
                        add_help=False)
    sp.add_argument("campaign_args", nargs=argparse.REMAINDER)
    sp.set_defaults(func=cmd_campaign)

    sp = sub.add_parser("report", help="write report.html (one self-contained page) of a run folder")
    sp.add_argument("run_dir", metavar="RUN_DIR", help="a folder made by ffr-sim run or scripts/run_scenario.sh")
    sp.add_argument("--out", metavar="FILE", help="the HTML file (default RUN_DIR/report.html)")
    sp.set_defaults(func=cmd_report)

    sp = sub.add_parser("bag", help="rosbag2 MCAP bags: recover one whose recorder was killed; add the 3D "
                                    "markers to an old bag")
    bag_sub = sp.add_subparsers(dest="bag_command", required=True, metavar="BAG_COMMAND")
    bp = bag_sub.add_parser("recover", help="finish a bag whose recorder did not close it (in place); "
                                            "a finished bag is left as it is")
    bp.add_argument("bag", metavar="BAG", help="bag folder (or its .mcap file)")
    bp.set_defaults(func=cmd_bag_recover)
    bp = bag_sub.add_parser("markers", help="add plant/markers to an old bag (ffr_bag.bag_markers; its own "
                                            "options follow, see 'ffr-sim bag markers -h')", add_help=False)
    bp.add_argument("bag_args", nargs=argparse.REMAINDER)
    bp.set_defaults(func=cmd_bag)

    sp = sub.add_parser("list", help="list the built-in models")
    sp.set_defaults(func=cmd_list)
    return p


def _is_user_error(exc: BaseException) -> bool:
    """The project's own *Error classes derived from ValueError carry messages meant for users."""
    return isinstance(exc, ValueError) and type(exc).__module__.split(".")[0] == "ffr"


EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE: what a shell reports for a Unix tool cut off by `| head`


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command. Output cut off by a closed pipe (``ffr-sim list | head -1``) ends quietly
    with exit code 141, as a standard tool killed by SIGPIPE reports it, without a traceback."""
    try:
        try:
            code = _main(argv)
        except SystemExit:
            sys.stdout.flush()  # argparse's --help and usage errors exit through here
            raise
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        # the reader has gone: point stdout at devnull so that the interpreter's final flush of
        # whatever is still buffered does not raise again (Python docs, "Note on SIGPIPE")
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return EXIT_BROKEN_PIPE


def _main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:2] == ["bag", "markers"]:
        # everything after 'bag markers' belongs to the bag tool (its own --help and options)
        args = argparse.Namespace(func=cmd_bag, bag_command=argv[1], bag_args=argv[2:])
    elif argv[:1] == ["campaign"]:
        # everything after 'campaign' belongs to ffr.loop.campaign, options included (argparse's
        # REMAINDER would refuse a leading option here)
        args = argparse.Namespace(func=cmd_campaign, campaign_args=argv[1:])
    else:
        args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except CliError as exc:
        print(f"ffr-sim: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:
        raise
    except Exception as exc:  # noqa: BLE001 - only the project's user-facing errors are caught
        from ffr.engine.simulation import IntegrationError

        if isinstance(exc, IntegrationError):
            print(f"ffr-sim: simulation failed: {exc}", file=sys.stderr)
            return EXIT_FAILED
        if _is_user_error(exc):
            print(f"ffr-sim: error: {exc}", file=sys.stderr)
            return EXIT_USAGE
        raise
    except KeyboardInterrupt:
        print("ffr-sim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
