"""Add the 3D markers (``plant/markers``) to a bag recorded without them: ``ffr-sim bag markers BAG``.

An old bag holds the hub state, the panel tips and the applied torque of every tick, not the
positions of the beam nodes between hub and tip, and those cannot be read off the tips. They are
reconstructed by running the plant again: the run's parameter file (beside the bag) builds the
same model, and the torque the plant recorded on ``plant/applied_torque`` is applied again over
the same intervals (from each message's stamp until the next one; a lock-step run is
deterministic, so this is the run itself). The replayed plant is checked against the record
before anything is written: at every tick its true hub attitude and rates and its panel tip
positions must equal the bag's (``plant/true_state`` or ``plant/state``, ``plant/panels``) within
``POSITION_TOL_M`` / ``ATTITUDE_TOL`` / ``RATE_TOL_RAD_S``; a run that cannot be reproduced (another
model file, a realtime run whose torque changed between recorded stamps) is refused, naming the
first tick and the size of the difference, rather than drawn wrongly.

The new bag (default ``BAG_markers`` beside it) has every message of the old one, byte for byte,
plus ``plant/markers`` at the file's ``marker_rate_hz``, as the plant node would have sent them
(``ffr_ros.markers``).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import StoragePlugin, Writer

from ffr.report.markers import PlantScene, scene
from ffr.scenario.parameters import build_plant, build_scenario, load_parameter_file
from ffr_bag.bag_io import BagReadError, bench_typestore, ensure_msgtype, messages_by_key, open_bag_reader
from ffr_ros import convert, stamps, topics
from ffr_ros.markers import MARKER_TYPE, marker_array, marker_period_ticks

# The replayed plant must be the recorded one: the same model and torques give the same numbers
# to round-off (a lock-step ROS run equals the batch run exactly); these bounds are far above
# round-off (1e-12 m on a 15 m panel) and far below anything visible (1 um, 1e-9 rad).
POSITION_TOL_M = 1e-6
ATTITUDE_TOL = 1e-9
RATE_TOL_RAD_S = 1e-9


class MarkerReplayError(RuntimeError):
    """The bag cannot be given markers: no parameter file, missing topics, or the replay differs."""


def find_parameter_file(bag: Path) -> Path:
    """The run's parameter file: the one ``.yaml`` with an ``ffr_plant_node`` section beside the bag."""
    candidates = []
    for path in sorted(bag.resolve().parent.glob('*.yaml')):
        try:
            if 'ffr_plant_node' in load_parameter_file(path):
                candidates.append(path)
        except Exception:  # noqa: BLE001 - any other YAML file beside the bag is not a scenario
            continue
    if len(candidates) != 1:
        raise MarkerReplayError(
            f'bag {str(bag)!r}: found {len(candidates)} scenario files beside it '
            f'({", ".join(p.name for p in candidates) or "none"}); name the run\'s file with --params')
    return candidates[0]


def _stamp(msg: Any) -> int:
    return stamps.ns_from_stamp(msg.header.stamp)


def markers_from_bag(bag: Path, params: Path) -> tuple[list[tuple[int, Any]], dict[str, float]]:
    """Replay the run of ``bag``; return the marker arrays (stamp ns, MarkerArray) and the check.

    Raises:
        MarkerReplayError: topics missing, or the replayed plant differs from the record.
    """
    sections = load_parameter_file(params)
    scenario = build_scenario(sections)
    config, control = scenario.plant_config, scenario.control
    plant_section = sections['ffr_plant_node']
    period = marker_period_ticks(float(plant_section.get('marker_rate_hz', 20.0)), control.control_dt)
    torque_scale = float(plant_section.get('marker_torque_scale_nm',
                                           np.max(np.asarray(control.saturation.limit, dtype=float))))
    deflection_scale = float(plant_section.get('marker_deflection_scale', 10.0))
    wanted = {'state': '/' + topics.STATE_TOPIC, 'true_state': '/' + topics.TRUE_STATE_TOPIC,
              'applied': '/' + topics.APPLIED_TORQUE_TOPIC, 'reference': '/' + topics.REFERENCE_TOPIC,
              'panels': '/' + topics.PANELS_TOPIC}
    got = messages_by_key(bag, wanted)
    truth = got['true_state'] or got['state']
    if not truth:
        raise MarkerReplayError(f'bag {str(bag)!r} holds no {wanted["state"]} messages')
    states = {int(m.tick): m for m in truth}
    references = {int(m.tick): convert.reference_from_msg(m).q_RN for m in got['reference']}
    panels = {_stamp(m): m for m in got['panels']}
    applied = sorted(((_stamp(m), convert.array3(m.vector)) for m in got['applied']), key=lambda item: item[0])

    plant, _ = build_plant(config)
    view = PlantScene(plant, np.full(3, torque_scale), deflection_scale)
    period_ns = stamps.period_ns(control.control_dt)
    ticks = sorted(states)
    t0_ns = _stamp(states[ticks[0]]) - ticks[0] * period_ns
    check = {'ticks': 0, 'max_tip_position_error_m': 0.0, 'max_attitude_error': 0.0, 'max_rate_error_rad_s': 0.0}
    out: list[tuple[int, Any]] = []
    j = 0
    torque = np.zeros(3)
    for k in range(ticks[-1] + 1):
        t_ns = t0_ns + k * period_ns
        while j < len(applied) and applied[j][0] <= t_ns:
            torque = applied[j][1]
            j += 1
        if k in states:
            _compare(k, plant, view, states[k], panels.get(t_ns), check)
        if k % period == 0:
            state = plant.hub_state()
            true_panels, scaled, half = {}, {}, 1.0
            if view.geometry is not None:
                true_panels = view.geometry.node_positions()
                scaled = view.geometry.node_positions(deflection_scale)
                half = view.geometry.hub_half_size
            markers = scene(state.t, view.hub_position(), state.q_BN, _latest(references, k), torque, view.torque_limit,
                            true_panels, scaled, plant.panel_tips(), deflection_scale, half)
            out.append((t_ns, marker_array(markers, t_ns)))
        if k == ticks[-1]:
            break
        # the recorded torque over [t_k, t_k+1): each applied message holds from its stamp on
        end_ns = t_ns + period_ns
        now_ns = t_ns
        while now_ns < end_ns:
            change = applied[j][0] if j < len(applied) and applied[j][0] < end_ns else end_ns
            if change > now_ns:
                plant.advance(torque, (change - now_ns) / stamps.NS_PER_S)
                now_ns = change
            while j < len(applied) and applied[j][0] <= now_ns < end_ns:
                torque = applied[j][1]
                j += 1
    return out, check


def _latest(references: dict[int, np.ndarray], k: int) -> np.ndarray | None:
    """q_RN of tick k, else of the latest earlier tick (as the plant node takes it)."""
    if k in references:
        return references[k]
    earlier = [j for j in references if j <= k]
    return references[max(earlier)] if earlier else None


def _compare(k: int, plant: Any, view: PlantScene, state_msg: Any, panels_msg: Any, check: dict[str, float]) -> None:
    """Hold the replayed plant at tick k to the recorded state; raise on the first difference."""
    recorded = convert.hub_state_from_msg(state_msg)
    state = plant.hub_state()
    q_err = min(np.max(np.abs(state.q_BN - recorded.q_BN)), np.max(np.abs(state.q_BN + recorded.q_BN)))
    w_err = float(np.max(np.abs(state.omega_BN_B - recorded.omega_BN_B)))
    tip_err = 0.0
    if panels_msg is not None and hasattr(plant, 'tip_positions'):
        positions = plant.tip_positions()
        for panel in panels_msg.panels:
            if panel.name in positions:
                tip_err = max(tip_err, float(np.max(np.abs(positions[panel.name] - convert.array3(panel.tip_position_n)))))
    check['ticks'] += 1
    check['max_attitude_error'] = max(check['max_attitude_error'], float(q_err))
    check['max_rate_error_rad_s'] = max(check['max_rate_error_rad_s'], w_err)
    check['max_tip_position_error_m'] = max(check['max_tip_position_error_m'], tip_err)
    if q_err > ATTITUDE_TOL or w_err > RATE_TOL_RAD_S or tip_err > POSITION_TOL_M:
        raise MarkerReplayError(
            f'the replayed plant differs from the bag at tick {k} (t = {state.t:g} s): attitude {q_err:.3g}, '
            f'rate {w_err:.3g} rad/s, tip position {tip_err:.3g} m (allowed {ATTITUDE_TOL:g}, {RATE_TOL_RAD_S:g}, '
            f'{POSITION_TOL_M:g}); is the parameter file the run\'s own?')


def add_markers(bag: Path, out: Path, params: Path | None = None) -> dict[str, Any]:
    """Write ``out``: the messages of ``bag`` plus ``plant/markers`` replayed from its record."""
    bag, out = Path(bag), Path(out)
    if out.exists():
        raise MarkerReplayError(f'output bag {str(out)!r} exists already; a new bag needs a new folder')
    params = Path(params) if params is not None else find_parameter_file(bag)
    with open_bag_reader(bag) as reader:
        if '/' + topics.MARKERS_TOPIC in reader.topics:
            raise MarkerReplayError(f'bag {str(bag)!r} has {"/" + topics.MARKERS_TOPIC} already')
    arrays, check = markers_from_bag(bag, params)
    typestore = bench_typestore()
    writer = Writer(out, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    try:
        connections = {}
        with open_bag_reader(bag) as reader:
            for connection in reader._reader.connections:  # noqa: SLF001 - the raw connections of the old bag
                ensure_msgtype(typestore, connection.msgtype)
                connections[connection.id] = writer.add_connection(connection.topic, connection.msgtype,
                                                                   typestore=typestore)
            ensure_msgtype(typestore, MARKER_TYPE)
            marker_connection = writer.add_connection('/' + topics.MARKERS_TOPIC, MARKER_TYPE, typestore=typestore)
            pending = iter(arrays)
            next_marker = next(pending, None)
            for connection, timestamp, raw in reader._reader.messages():  # noqa: SLF001
                while next_marker is not None and next_marker[0] <= timestamp:
                    writer.write(marker_connection, next_marker[0], serialize_message(next_marker[1]))
                    next_marker = next(pending, None)
                writer.write(connections[connection.id], timestamp, bytes(raw))
            while next_marker is not None:
                writer.write(marker_connection, next_marker[0], serialize_message(next_marker[1]))
                next_marker = next(pending, None)
    finally:
        writer.close()
    return {'bag': str(out), 'params': str(params), 'marker_arrays': len(arrays), 'check': check}


def main(argv: list[str] | None = None) -> int:
    """``ffr-sim bag markers BAG [--out NEW_BAG] [--params PARAMS.yaml]``."""
    parser = argparse.ArgumentParser(prog='ffr-sim bag markers',
                                     description='add plant/markers to a bag recorded without them')
    parser.add_argument('bag', type=Path, metavar='BAG')
    parser.add_argument('--out', type=Path, metavar='NEW_BAG', help='the new bag (default: BAG_markers)')
    parser.add_argument('--params', type=Path, metavar='PARAMS.yaml',
                        help="the run's parameter file (default: the scenario file beside the bag)")
    args = parser.parse_args(argv)
    out = args.out or args.bag.resolve().parent / f'{args.bag.resolve().name}_markers'
    try:
        result = add_markers(args.bag, out, args.params)
    except (MarkerReplayError, BagReadError) as error:
        print(f'ffr-sim bag markers: {error}', file=sys.stderr)
        return 1
    check = result['check']
    print(f"{result['bag']}: {result['marker_arrays']} marker arrays added; replay of {check['ticks']} ticks "
          f"equals the record to {check['max_tip_position_error_m']:.2g} m (tips), "
          f"{check['max_attitude_error']:.2g} (attitude), {check['max_rate_error_rad_s']:.2g} rad/s (rates)")
    return 0 if math.isfinite(check['max_tip_position_error_m']) else 1


if __name__ == '__main__':
    sys.exit(main())
