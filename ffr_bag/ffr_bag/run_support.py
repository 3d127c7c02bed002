"""What the run scripts need around the nodes: check a scenario file, and turn a bag into results.

``python -m ffr_bag.run_support check PARAMS.yaml`` checks the whole file with the batch
runner's own code (``ffr.scenario.parameters.build_scenario``) and prints the values the script
needs as shell assignments; ``start`` does that for a run's own copy of the file and checks its
bag folder and disk space too (``start_run``). ``python -m ffr_bag.run_support summarise --bag BAG --params
PARAMS.yaml --out DIR [--report plant_report.json]`` reads a run's bag back into an
``ffr.loop.timeseries.TimeSeries`` and writes timeseries.npz, summary.json and the plots with
``ffr.loop.batch.write_outputs``, so a ROS run and a batch run are summarised by the same code.
"""
from __future__ import annotations

import argparse
import errno
import json
import math
import shlex
import shutil
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ffr.loop.batch import RunResult, scenario_keys, switch_time, write_outputs
from ffr.loop.closed_loop import summarise
from ffr.loop.criteria import mark_stopped
from ffr.loop.momentum_bound import add_detumble_bound
from ffr.loop.timeseries import TimeSeries, TimeSeriesBuilder
from ffr.errors import ParameterError, ScenarioError
from ffr.models.satellites import inertia_warnings
from ffr.scenario.parameters import (Scenario, body_inertia, build_scenario, load_parameter_file, looks_like_path,
                                    needs_model_inertia, parse_plant_section)
from ffr.schema.scenario import GUIDANCE_SECTION, PLANT_SECTION
from ffr.schema.yaml_files import parse_yaml_text, read_text_file
from ffr_bag.bag_io import RESERVE_BYTES, BagReadError, messages_by_key, open_bag_reader
from ffr_ros import convert, stamps
from ffr_ros.topics import (
    APPLIED_TORQUE_TOPIC,
    ENERGY_TOPIC,
    PANELS_TOPIC,
    REFERENCE_TOPIC,
    STATE_TOPIC,
    STATUS_TOPIC,
    TRUE_STATE_TOPIC,
)


class RunRecordError(RuntimeError):
    """A bag does not hold what a run summary needs (no plant states, ticks missing)."""


def check_writable_folder(folder: str, what: str) -> None:
    """Refuse `folder` unless it exists or can be made, and a file can be written in it.

    Tried for real (a temporary file is made and removed): permission bits do not tell root
    about read-only or virtual file systems.

    Raises:
        ParameterError: naming `what`, the folder and why it cannot be written.
    """
    path = Path(folder).expanduser()
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path, prefix='.ffr-write-check-'):
            pass
    except OSError as error:
        raise ParameterError(f'{what} = {folder!r} is not allowed; allowed: a folder this user can create and '
                             f'write ({error.strerror or error})') from None


def check(params_path: Path, scenario: Scenario | None = None) -> dict[str, Any]:
    """Check every section of a scenario file; return what the run script needs.

    `scenario` is the file already built (``build_scenario``), when the caller has it.
    """
    scenario = scenario or build_scenario(load_parameter_file(params_path))
    config = scenario.plant_config
    if config.ros['record_bag'] and config.ros['bag_dir']:
        check_writable_folder(config.ros['bag_dir'], 'ffr_plant_node.bag_dir')
    return {
        'FFR_DOMAIN_ID': config.ros['domain_id'],
        'FFR_DURATION_S': repr(config.duration_s),
        'FFR_MODE': config.ros['mode'],
        'FFR_CONTROL_RATE_HZ': repr(1.0 / scenario.control.control_dt),
        # ticks 0..N of the run, as the plant counts them (duration_s is whole control periods)
        'FFR_LAST_TICK': str(int(round(config.duration_s / scenario.control.control_dt))),
        'FFR_RECORD_BAG': 'true' if config.ros['record_bag'] else 'false',
        'FFR_BAG_DIR': config.ros['bag_dir'],
        # false: the plant publishes plant/true_state (the sensor model alters plant/state)
        'FFR_SENSOR_IDEAL': 'true' if scenario.control.sensor.is_ideal else 'false',
        # the torque the 3D markers draw as a full-length arrow: the controller's largest axis limit
        'FFR_TORQUE_LIMIT_NM': repr(float(np.max(np.asarray(scenario.control.saturation.limit, dtype=float)))),
    }


def prepare(params_path: Path, out_path: Path, duration_s: float | None, mode: str | None) -> None:
    """Write the parameter file the run uses: a copy of `params_path`, with overrides applied.

    Without overrides the file is copied byte for byte (comments kept). With ``--duration`` or
    ``--mode`` the ``ffr_plant_node`` section gets the new ``duration_s`` / ``mode``, and a model
    file named relative to the scenario file gets its absolute path; the nodes, the summary and
    the copy left beside the bag then all read the same file.
    """
    import yaml

    out_path.parent.mkdir(parents=True, exist_ok=True)
    text = read_text_file(params_path, ScenarioError, 'parameter file')
    # read as ROS reads it (1e-3 is a float), so a copy written back keeps numbers numbers
    content = parse_yaml_text(text, f'parameter file {str(params_path)!r}', ScenarioError)
    if not isinstance(content, dict):
        raise ParameterError(f'parameter file content = {content!r} is not allowed; allowed: a mapping of node names')
    plant = content.get('ffr_plant_node', {})
    plant = plant.get('ros__parameters', plant) if isinstance(plant, dict) else {}
    model = plant.get('model') if isinstance(plant, dict) else None
    # a model file named relative to the scenario file must still be found from the copy's folder
    relative_model = isinstance(model, str) and looks_like_path(model) and not Path(model).expanduser().is_absolute()
    # gain_preset: model designs on the plant model's inertia: the controller node cannot build the
    # model, so the run's copy carries the inertia the batch runner computes from the same file
    sections = load_parameter_file(params_path)
    inertia = body_inertia(parse_plant_section(sections['ffr_plant_node'], sections['controller_node'])) \
        if needs_model_inertia(sections) else None
    if duration_s is None and mode is None and not relative_model and inertia is None:
        out_path.write_text(text)
        return
    section = content.setdefault('ffr_plant_node', {}).setdefault('ros__parameters', {})
    overrides = []
    if relative_model:
        section['model'] = str((params_path.resolve().parent / model).resolve())
        overrides.append(f'model={section["model"]}')
    if inertia is not None:
        controller = content.setdefault('controller_node', {}).setdefault('ros__parameters', {})
        controller['model_inertia'] = [float(v) for v in np.asarray(inertia).reshape(9)]
        overrides.append('controller_node.model_inertia from the model file (gain_preset: model)')
    if duration_s is not None:
        section['duration_s'] = float(duration_s)
        overrides.append(f'duration_s={float(duration_s)!r}')
    if mode is not None:
        section['mode'] = str(mode)
        overrides.append(f'mode={mode}')
    header = f'# Parameters of this run: {params_path} with {", ".join(overrides)}.\n'
    out_path.write_text(header + yaml.safe_dump(content, default_flow_style=None, sort_keys=False))


def _by_tick(messages: list[Any], period_ns: int, t0_ns: int) -> dict[int, Any]:
    out = {}
    for msg in messages:
        tick = getattr(msg, 'tick', None)
        if tick is None:
            tick = (stamps.ns_from_stamp(msg.header.stamp) - t0_ns) // period_ns
        out[int(tick)] = msg
    return out


def _stamp_ns(msg: Any) -> int:
    return int(msg.header.stamp.sec) * stamps.NS_PER_S + int(msg.header.stamp.nanosec)


def series_from_bag(bag: Path, control_dt: float) -> tuple[TimeSeries, dict[str, Any]]:
    """The run in `bag` as a TimeSeries (one row per control tick that has a true plant state).

    The hub rows are the TRUE states, as in the batch runner's series and summary:
    ``plant/true_state`` when the bag has messages on it (the plant publishes it when its sensor
    model is not ideal, and ``plant/state`` is then the measurement), else ``plant/state``
    (ideal sensors: the truth). Other rows: ``guidance/reference``, ``controller/status``
    (command before saturation, clip mask, mode; without a status topic, e.g. an external
    flight computer, the command is the applied torque and the mode ``external``),
    ``plant/applied_torque`` (what the plant held from that tick on: the last applied message
    stamped before the next tick), ``plant/energy`` and ``plant/panels``. Returns the series
    and a record of what was missing per topic.

    Raises:
        RunRecordError: the bag has no plant states, or a tick lacks its reference.
    """
    topics = {'state': '/' + STATE_TOPIC, 'true_state': '/' + TRUE_STATE_TOPIC,
              'reference': '/' + REFERENCE_TOPIC,
              'status': '/' + STATUS_TOPIC, 'applied': '/' + APPLIED_TORQUE_TOPIC,
              'energy': '/' + ENERGY_TOPIC, 'panels': '/' + PANELS_TOPIC}
    collected = messages_by_key(bag, topics)
    truth = 'true_state' if collected['true_state'] else 'state'
    if not collected[truth]:
        raise RunRecordError(f'bag {str(bag)!r} holds no {topics["state"]} messages')
    period_ns = stamps.period_ns(control_dt)
    states = {int(m.tick): m for m in collected[truth]}
    measured_ticks = {int(m.tick) for m in collected['state']}
    ticks = sorted(states)
    t0_ns = _stamp_ns(states[ticks[0]]) - ticks[0] * period_ns
    refs = _by_tick(collected['reference'], period_ns, t0_ns)
    status = _by_tick(collected['status'], period_ns, t0_ns)
    energies = _by_tick(collected['energy'], period_ns, t0_ns)
    panels = _by_tick(collected['panels'], period_ns, t0_ns)
    missing_refs = [k for k in ticks if k not in refs]
    if missing_refs and missing_refs[0] == ticks[0]:
        raise RunRecordError(f'bag {str(bag)!r}: ticks {missing_refs[:10]} have no guidance reference')
    # Ticks after the first one without its reference (the guidance was lost) are left out of the
    # series: it ends where the loop it records stopped being the scenario's (counted below).
    without_reference = len(missing_refs)
    if missing_refs:
        ticks = [k for k in ticks if k < missing_refs[0]]
    applied_msgs = sorted(collected['applied'], key=_stamp_ns)
    applied = np.zeros((len(ticks), 3))
    j = 0
    current = np.zeros(3)
    for row, k in enumerate(ticks):
        end_ns = t0_ns + (k + 1) * period_ns
        while j < len(applied_msgs) and _stamp_ns(applied_msgs[j]) < end_ns:
            current = convert.array3(applied_msgs[j].vector)
            j += 1
        applied[row] = current

    # the one builder of the batch runner's series (ffr.loop.timeseries), so both derive alike

    n = len(ticks)
    builder = TimeSeriesBuilder(control_dt)
    for row, k in enumerate(ticks):
        if not status:
            command, saturated, mode = applied[row].copy(), np.zeros(3, dtype=bool), 'external'
        elif k in status:
            command = convert.array3(status[k].torque_unsaturated_b)
            saturated, mode = np.array(list(status[k].saturated), dtype=bool), str(status[k].mode)
        else:
            command, saturated, mode = applied[row], np.zeros(3, dtype=bool), ''
        energy = ({name: getattr(energies[k], name) for name in ('kinetic', 'elastic', 'external_work', 'total')}
                  if k in energies else None)
        tips = ({panel.name: convert.array3(panel.tip_deflection_b) for panel in panels[k].panels}
                if k in panels else None)
        builder.append(_stamp_ns(states[k]) / stamps.NS_PER_S, convert.hub_state_from_msg(states[k]),
                       convert.reference_from_msg(refs[k]), command, applied[row], saturated, mode, energy, tips)
    series = builder.build()
    gaps = [b for a, b in zip(ticks, ticks[1:]) if b != a + 1]
    record = {'truth_topic': topics[truth], 'ticks': n, 'first_tick': ticks[0], 'last_tick': ticks[-1],
              'tick_gaps': gaps,
              'ticks_without_reference': without_reference,
              'ticks_without_state': sum(1 for k in ticks if k not in measured_ticks),
              'ticks_without_status': sum(1 for k in ticks if k not in status) if status else n,
              'ticks_without_energy': sum(1 for k in ticks if k not in energies),
              'ticks_without_panels': sum(1 for k in ticks if k not in panels)}
    return series, record


#: The outcome of a run whose plant wrote no run report.
PLANT_LOST = 'plant_lost (the plant node wrote no run report: it was killed or it crashed)'
#: The outcome of a run the plant calls completed whose bag holds fewer ticks than the run had.
INCOMPLETE_RECORD = 'incomplete_record'
#: Exit codes of ``summarise`` (the run script's table, docs/faults.md): the summary was written
#: but the record is incomplete, or it could not be written for a full disk.
EXIT_RECORD_INCOMPLETE = 5
EXIT_DISK_FULL = 7


@dataclass
class RunEvents:
    """What the run script saw happen to the processes of a run (its --interrupted, --node-lost,
    --recorder-lost arguments), and what the recorder said of itself (its stats file)."""

    interrupted: str = ''
    lost_nodes: list[str] = field(default_factory=list)
    recorder_lost: str = ''
    recorder: dict[str, Any] = field(default_factory=dict)

    @property
    def disk_full(self) -> bool:
        return self.recorder.get('state') == 'disk_full'


def record_check(published: dict[str, int], recorded: dict[str, int], recorder: dict[str, Any]) -> dict[str, Any]:
    """Compare what each topic's publishers published with what the bag holds.

    ``published``: topic -> messages the run's nodes published (their count files, at most
    ``ffr_ros.node_process.PUBLISHED_PERIOD_S`` old for a node that was killed); ``recorded``: topic
    -> messages in the bag. A topic is incomplete when the bag holds fewer. (The recorder counts no
    middleware loss events: see ffr_bag.recorder; a loss shows as a shortfall here.)
    """
    incomplete = {topic: count - recorded.get(topic, 0) for topic, count in sorted(published.items())
                  if recorded.get(topic, 0) < count}
    return {'complete': not incomplete, 'incomplete_topics': incomplete, 'published': dict(sorted(published.items())),
            'recorded': dict(sorted(recorded.items())), 'recorder_state': recorder.get('state', 'unknown'),
            'recorder_error': recorder.get('error', '')}


def honest_outcome(plant_outcome: str, events: RunEvents, record: dict[str, Any]) -> str:
    """The run's outcome from the plant's and from what the script and the recorder saw.

    A full disk or a lost recorder is the outcome whatever the plant says (it was stopped for
    it); a node lost while the plant ran to its end or was stopped by the script is; a plant
    that completed with a short record is ``incomplete_record``; otherwise the plant's own.
    """
    if events.disk_full:
        return f'disk_full (the recorder stopped: {events.recorder.get("error", "no space left")})'
    if events.recorder_lost:
        return f'record_lost (the recorder {events.recorder_lost})'
    stopped_for_it = plant_outcome == 'stopped_by_signal' and not events.interrupted
    if events.lost_nodes and (plant_outcome == 'completed' or stopped_for_it) \
            and not any(n.startswith('plant') for n in events.lost_nodes):
        return f'node_lost ({", ".join(events.lost_nodes)})'
    if plant_outcome == 'completed' and not record.get('complete', True):
        missing = ', '.join(f'{t} {n}' for t, n in record['incomplete_topics'].items())
        return f'{INCOMPLETE_RECORD} (missing from the bag: {missing})'
    return plant_outcome


def run_summary(scenario: Scenario, series: TimeSeries, plant_report: dict[str, Any],
                events: RunEvents | None = None, record: dict[str, Any] | None = None) -> dict[str, Any]:
    """The batch runner's summary keys for a ROS run, plus the plant node's run report.

    The settling figures come from ``ffr.loop.closed_loop.summarise`` and the switch time from
    ``ffr.loop.batch.switch_time``; the scenario keys are those ``ffr.loop.batch.execute``
    adds (``ffr.loop.batch.scenario_keys``), taken from the same parsed scenario. The outcome is
    ``honest_outcome``: ``stopped_early`` is true for every outcome but ``completed``.
    """
    events = events or RunEvents()
    record = record or {'complete': True, 'incomplete_topics': {}}
    config = scenario.plant_config
    series.wall_time_s = float(plant_report.get('wall_time_s', 0.0))
    summary = summarise(series, config.criterion)
    # no report: the plant process ended without writing one (killed, or it crashed), so the run
    # cannot count as completed whatever the bag holds
    outcome = honest_outcome(str(plant_report.get('outcome', PLANT_LOST)), events, record)
    expected_ticks = int(round(config.duration_s / scenario.control.control_dt)) + 1
    if outcome == 'completed' and len(series.t) < expected_ticks:
        outcome = f'{INCOMPLETE_RECORD} ({len(series.t)} of {expected_ticks} ticks in the bag)'
    failure = ''
    if outcome.startswith('diverged'):
        failure = 'diverged'
    elif outcome.startswith('fault_stop'):
        failure = 'fault_stop'
    elif outcome != 'completed':
        failure = outcome.split(' (')[0]
    if failure:
        summary['settled'] = False
        summary['settle_time_s'] = float('nan')
        summary['note'] = f'stopped at t = {float(series.t[-1]):g} s ({failure}): outcome {outcome}'
        summary['stop_time_s'] = float(series.t[-1])
        mark_stopped(summary, summary['note'])  # every criteria part too (ffr.loop.criteria)
    summary['outcome'] = outcome
    summary['stopped_early'] = bool(failure)
    summary['failure'] = failure
    summary['interrupted'] = events.interrupted
    summary['lost_nodes'] = list(events.lost_nodes)
    summary['record'] = record
    summary['switch_time_s'] = switch_time(series)
    summary['peak_rate_deg_s'] = math.degrees(float(np.max(np.abs(series.omega))))
    summary['safety_clip_ticks'] = int(plant_report.get('clipped_ticks', 0))
    summary.update(scenario_keys(scenario))
    add_detumble_bound(summary, scenario)
    summary['inertia_report'] = plant_report.get('model', {})
    summary['warnings'] = inertia_warnings(summary['inertia_report'])
    summary['ros'] = {key: value for key, value in plant_report.items() if key != 'model'}
    summary.update(judged_by_what_was_applied(scenario, series, plant_report))
    return summary


def published_counts(folder: Path | None) -> dict[str, int]:
    """Topic -> messages published, added over the nodes' count files in `folder`."""
    counts: dict[str, int] = {}
    if folder is None or not folder.is_dir():
        return counts
    for path in sorted(folder.glob('*.json')):
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        for topic, count in data.items():
            counts[topic] = counts.get(topic, 0) + int(count)
    return counts


def _read_json(path: Path | None) -> dict[str, Any]:
    if path is None or not path.is_file():
        return {}
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


#: Relative margin below the actuator limit that still counts as "at the limit": a saturated
#: command is the limit itself (np.clip), a flight computer's own clip may round in its last bit.
AT_LIMIT_REL = 1e-9


def applied_torque_figures(series: TimeSeries, limit_nm: Any) -> dict[str, Any]:
    """Saturation, peak and statistics of the torques the plant applied (``plant/applied_torque``).

    Saturation is read from what was applied, not from a controller's status: the fraction of
    ticks with any axis at the scenario's actuator limit (``controller_node.torque_limit_nm``)
    within AT_LIMIT_REL. For our controller this equals the fraction of ticks it clipped (a
    clipped command is the limit exactly); an external controller is judged the same way.
    """
    applied = np.asarray(series.torque_applied, dtype=float)
    limit = np.broadcast_to(np.asarray(limit_nm, dtype=float), (3,))
    at_limit = np.abs(applied) >= limit * (1.0 - AT_LIMIT_REL)
    return {
        'peak_torque_nm': float(np.max(np.abs(applied))),
        'saturation_fraction': float(np.mean(np.any(at_limit, axis=1))),
        'torque_applied_stats': {
            'source': '/' + APPLIED_TORQUE_TOPIC,
            'limit_nm': limit.tolist(),
            'ticks_at_limit_per_axis': [int(v) for v in at_limit.sum(axis=0)],
            'rms_nm': [float(v) for v in np.sqrt(np.mean(applied ** 2, axis=0))],
            'mean_nm': [float(v) for v in np.mean(applied, axis=0)],
            'max_abs_nm': [float(v) for v in np.max(np.abs(applied), axis=0)],
        },
    }


def controller_judged(scenario: Scenario, series: TimeSeries, plant_report: dict[str, Any]) -> dict[str, Any]:
    """Who commanded the run, and the reference its criterion was judged on.

    The criterion (``settle_*`` keys) is judged on the reference recorded on guidance/reference:
    the one our controller used or, with an external controller, the one the flight computer was
    sent. A flight computer that follows a reference of its own is still judged on that one; the
    summary says so instead of leaving it silent.
    """
    external = plant_report.get('controller') == 'external' or set(map(str, series.mode)) == {'external'}
    guidance = scenario.parameters.get('guidance_node', {}) or {}
    profile = str(guidance.get('profile', GUIDANCE_SECTION['profile'].default))
    judged = {'reference_topic': '/' + REFERENCE_TOPIC, 'guidance_profile': profile}
    if external:
        judged['note'] = (f'external controller: judged on the reference it was sent on /{REFERENCE_TOPIC} '
                          f'(guidance_node profile {profile}); a flight computer following another reference '
                          'of its own is not judged on that one')
    return {'controller': 'external' if external else 'controller_node', 'judged_on': judged}


def judged_by_what_was_applied(scenario: Scenario, series: TimeSeries, plant_report: dict[str, Any]) -> dict[str, Any]:
    """The summary keys of issue 12: torque figures from what the plant applied, who commanded, intruders."""
    out = applied_torque_figures(series, scenario.control.saturation.limit)
    out.update(controller_judged(scenario, series, plant_report))
    out['intruders'] = [item.get('what', '') for item in plant_report.get('intruders', [])]
    return out


def summarise_run(bag: Path, params_path: Path, out_dir: Path, report_path: Path | None,
                  plots: bool = True, events: RunEvents | None = None,
                  published_dir: Path | None = None) -> dict[str, Any]:
    """Write timeseries.npz, summary.json, the parameter file and plots of a ROS run into `out_dir`."""
    scenario = build_scenario(load_parameter_file(params_path))
    events = events or RunEvents()
    plant_report = _read_json(report_path)
    series, bag_record = series_from_bag(bag, scenario.control.control_dt)
    with open_bag_reader(bag) as reader:
        recorded = reader.message_counts
    # only the recorded topics count (a node also publishes /parameter_events, /rosout, ...)
    recorded_topics = set(recorded) | set((events.recorder.get('counts') or {}))
    published = {t: n for t, n in published_counts(published_dir).items() if t in recorded_topics}
    record = record_check(published, recorded, events.recorder)
    summary = run_summary(scenario, series, plant_report, events, record)
    summary['scenario'] = params_path.stem
    summary['bag'] = str(bag)
    summary['bag_record'] = bag_record
    params_copy = params_path if (out_dir / params_path.name).resolve() != params_path.resolve() else None
    return write_outputs(RunResult(series=series, summary=summary), out_dir, params_copy, plots)


BYTES_PER_MESSAGE_OVERHEAD = 31 + 16  # MCAP message record head + its message-index entry
# Bytes of each topic's CDR message as the plant, guidance and controller write them (measured
# on the bench's bags; plant/panels grows with the number of panels, counted per panel).
TOPIC_BYTES = {'/clock': 12, '/plant/state': 176, '/plant/imu': 332, '/plant/energy': 60,
               '/plant/applied_torque': 60, '/guidance/reference': 200, '/controller/torque': 60,
               '/controller/status': 120}
PANEL_BYTES = 120
BAG_FIXED_BYTES = RESERVE_BYTES + 3 * 512 * 1024  # the recorder's reserve, schemas, summary and a margin


def expected_bag_bytes(scenario: Scenario) -> int:
    """The size a run's bag is expected to reach: every tick's messages on every topic, plus
    the fixed part (schemas, summary, reserve); a margin of a quarter on the per-tick part."""
    ticks = int(round(scenario.plant_config.duration_s / scenario.control.control_dt)) + 1
    per_tick = sum(size + BYTES_PER_MESSAGE_OVERHEAD for size in TOPIC_BYTES.values())
    per_tick += PANEL_BYTES * 4 + BYTES_PER_MESSAGE_OVERHEAD  # plant/panels: up to four panels
    if not scenario.control.sensor.is_ideal:
        per_tick += TOPIC_BYTES['/plant/state'] + BYTES_PER_MESSAGE_OVERHEAD
    return int(1.25 * ticks * per_tick) + BAG_FIXED_BYTES


def check_space(scenario: Scenario, bag: Path) -> str:
    """Refuse a run whose bag cannot fit on the file system of `bag` (its nearest existing folder).

    Raises:
        DiskSpaceError: naming the bag, the space needed and the space free.
    """
    needed = expected_bag_bytes(scenario)
    folder = Path(bag).expanduser().absolute()
    while not folder.exists():
        folder = folder.parent
    free = shutil.disk_usage(folder).free
    if free < needed:
        raise DiskSpaceError(
            f'bag {str(bag)!r}: this run needs about {needed / 1e6:.1f} MB '
            f'({scenario.plant_config.duration_s:g} s of every topic) and {str(folder)!r} has '
            f'{free / 1e6:.1f} MB free; free some space, put the bag elsewhere (--bag DIR) or run shorter')
    return f'bag: about {needed / 1e6:.1f} MB expected, {free / 1e6:.1f} MB free on {folder}'


class DiskSpaceError(RuntimeError):
    """Too little free space for a run's bag."""


class BagExistsError(RuntimeError):
    """The bag folder of a run exists already (a bag is never written over)."""


def start_run(params_path: Path, run_params: Path, out: Path, name: str, duration_s: float | None,
              mode: str | None, bag: str) -> dict[str, Any]:
    """Everything run_scenario.sh checks before it starts a node, in one process.

    Writes the run's parameter file (``prepare``), checks it whole (``check``), names the bag
    folder (`bag`, else ``bag_dir``/NAME_OUTNAME with ``ffr_plant_node.bag_dir`` set, else
    OUT/bag) and, when the run records, refuses a bag folder that exists and a bag that cannot fit
    on its disk. One Python start-up instead of three (each costs more than a second: numpy, scipy
    and the engine's imports). Returns ``check``'s assignments plus ``BAG``.

    Raises:
        ParameterError, ScenarioError: a bad scenario file.
        BagExistsError, DiskSpaceError: see above.
    """
    prepare(params_path, run_params, duration_s, mode)
    scenario = build_scenario(load_parameter_file(run_params))
    info = check(run_params, scenario)
    if not bag:
        bag = f"{info['FFR_BAG_DIR']}/{name}_{out.name}" if info['FFR_BAG_DIR'] else str(out / 'bag')
    info['BAG'] = bag
    if info['FFR_RECORD_BAG'] == 'true':
        if Path(bag).exists():
            raise BagExistsError(f'bag folder {bag} exists already')
        print(f'run_scenario.sh: {check_space(scenario, Path(bag))}', file=sys.stderr)
    return info


def main(argv: list[str] | None = None) -> int:
    """Command line of the run scripts (see the module docstring)."""
    parser = argparse.ArgumentParser(prog='python -m ffr_bag.run_support')
    sub = parser.add_subparsers(dest='command', required=True)
    p_check = sub.add_parser('check', help='check a scenario file; print shell assignments')
    p_check.add_argument('params', type=Path)
    p_start = sub.add_parser('start', help="write and check a run's parameter file, name its bag, check the "
                             "disk (exit 7 when the bag cannot fit); print shell assignments")
    p_start.add_argument('params', type=Path)
    p_start.add_argument('run_params', type=Path, help="the run's own parameter file, written here")
    p_start.add_argument('--out', type=Path, required=True, help="the run's output folder")
    p_start.add_argument('--name', required=True, help="the run's name (the scenario file's stem)")
    p_start.add_argument('--duration', type=float)
    p_start.add_argument('--mode', choices=PLANT_SECTION['mode'].choices)
    p_start.add_argument('--bag', default='', help='the bag folder (default: from bag_dir, else OUT/bag)')
    p_sum = sub.add_parser('summarise', help='bag -> timeseries.npz, summary.json, plots')
    p_sum.add_argument('--bag', type=Path, required=True)
    p_sum.add_argument('--params', type=Path, required=True)
    p_sum.add_argument('--out', type=Path, required=True)
    p_sum.add_argument('--report', type=Path)
    p_sum.add_argument('--published', type=Path, help="folder of the nodes' publication counts")
    p_sum.add_argument('--recorder-stats', type=Path, help="the recorder's stats file")
    p_sum.add_argument('--interrupted', default='', help='the signal that stopped the run')
    p_sum.add_argument('--node-lost', action='append', default=[], help='a node that ended during the run')
    p_sum.add_argument('--recorder-lost', default='', help='how the recorder ended, when it did not stop as asked')
    p_sum.add_argument('--no-plots', action='store_true')
    args = parser.parse_args(argv)
    try:
        if args.command == 'start':
            try:
                info = start_run(args.params, args.run_params, args.out, args.name, args.duration, args.mode,
                                 args.bag)
            except BagExistsError as error:
                print(f'run_scenario.sh: {error}', file=sys.stderr)
                return 2
            except DiskSpaceError as error:
                print(f'run_scenario.sh: not enough disk space: {error}', file=sys.stderr)
                return EXIT_DISK_FULL
            for key, value in info.items():
                print(f'{key}={shlex.quote(str(value))}')
            return 0
        if args.command == 'check':
            for key, value in check(args.params).items():
                print(f'{key}={shlex.quote(str(value))}')
            return 0
    except ParameterError as error:
        print(f'scenario file {str(args.params)!r}: {error}', file=sys.stderr)
        return 2
    except OSError as error:
        print(f'scenario file {str(args.params)!r}: {error}', file=sys.stderr)
        return 2
    events = RunEvents(args.interrupted, list(args.node_lost), args.recorder_lost, _read_json(args.recorder_stats))
    try:
        summary = summarise_run(args.bag, args.params, args.out, args.report, plots=not args.no_plots,
                                events=events, published_dir=args.published)
    except ParameterError as error:
        print(f'scenario file {str(args.params)!r}: {error}', file=sys.stderr)
        return 2
    except (BagReadError, RunRecordError) as error:
        print(f'run summary: {error}', file=sys.stderr)
        return EXIT_RECORD_INCOMPLETE
    except OSError as error:
        if error.errno in (errno.ENOSPC, errno.EDQUOT):
            print(f'run summary: could not write the summary into {str(args.out)!r}: {error.strerror}',
                  file=sys.stderr)
            return EXIT_DISK_FULL
        print(f'run summary: {error}', file=sys.stderr)
        return EXIT_RECORD_INCOMPLETE
    state = 'settled' if summary['settled'] else 'not settled'
    print(f"{args.params.stem} (ROS): {summary['outcome']}, {state}; peak torque {summary['peak_torque_nm']:.1f} N m, "
          f"peak tip deflection {summary['peak_tip_deflection_m']:.4f} m, "
          f"{summary['sim_time_s']:g} s simulated in {summary['wall_time_s']:.1f} s wall")
    record = summary['record']
    if not record['complete']:
        print(f"run summary: the record is incomplete: missing from the bag per topic "
              f"{record['incomplete_topics']}",
              file=sys.stderr)
        return EXIT_RECORD_INCOMPLETE
    return 0


if __name__ == '__main__':
    sys.exit(main())
