"""ROS 2 node `ffr_plant_node`: integrates the spacecraft plant of a scenario and publishes its states.

The node holds no physics: it builds the plant with ``ffr.scenario.parameters`` from its section of
the scenario file and calls ``hub_state`` / ``advance`` / ``energy`` / ``panel_tips`` at each
control tick, as the batch runner does.

Sensors: as a HIL plant simulator it also emulates the hub sensors. The ``sensor_*`` keys of its
section build an ``ffr.plant.sensors.SensorModel`` (``ffr.scenario.factory.build_sensor``,
noise, bias, whole-tick delay), measured once per control tick; ``plant/state`` and
``plant/imu`` carry the measured state, so guidance, controller and an external flight computer
see what the batch loop's guidance and law see. With a sensor that is not ideal the true state
goes out on ``plant/true_state`` too (same stamp and tick); with ideal sensors ``plant/state``
is the truth and that topic is not published. The divergence check and everything physical use
the true state.

Timing modes (parameter ``mode``):

- ``lockstep``: the plant owns simulated time. For control tick k it publishes ``/clock``
  (t_k), ``plant/state``, ``plant/imu``, ``plant/energy`` and ``plant/panels`` stamped t_k, then
  waits for a ``controller/torque`` stamped exactly t_k, holds it (zero-order hold) for one
  control period of plant steps, and moves on. No torque within ``lockstep_timeout_s`` of wall
  time is a fault handled by ``fault_policy``; after such a timeout the command source counts
  as lost and each later tick waits at most one control period (wall) until a valid command
  arrives again.
- ``realtime``: one plant step per ``dt`` of wall clock; the latest valid command is applied at
  each step; ``/clock`` and the tick topics are published at every control tick (a 1 kHz clock
  would double the middleware load for no reader that needs it); it counts deadline misses (no command for tick k before tick k+1 began), step
  overruns and the command latency (state k published -> torque stamped t_k received).

Every command is checked (``torque_check.check_torque``): body frame, finite, stamp neither
stale nor in the future; clipped to ``torque_safety_limit_nm``. What the plant really holds is
published on ``plant/applied_torque``. A non-finite or wrong-frame command for the awaited tick
is a fault of that tick, handled by ``fault_policy`` (``hold_last``: the last applied torque,
``zero_torque``, ``stop``: end the run). SIGINT / SIGTERM end the run after the current tick.
"""
from __future__ import annotations

import copy
import json
import sys
import time
from collections import Counter, deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Vector3Stamped
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.experimental import EventsExecutor
from rclpy.task import Future
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu

from ffr.scenario.factory import ParameterError, build_sensor, control_period
from ffr.models.satellites import inertia_warnings
from ffr.report.latency import latency_histogram_ms
from ffr.scenario.parameters import PLANT_KEYS, build_plant, parse_plant_section
from ffr.schema.scenario import PLANT_SECTION
from ffr_msgs.msg import Energy, PanelStates, PlantState
from ffr_plant_node.torque_check import (BAD_STAMP, FUTURE, MALFORMED, OVERFLOW, STALE, TorqueVerdict,
                                         check_torque)
from ffr_ros import intruders, stamps, topics, wire
from ffr_ros.markers import PlantMarkers
from ffr_ros.node_parameters import (
    NodeParameterError,
    check,
    check_topic,
    declare,
    log_configuration,
    section_specs,
    topic_spec,
)
from ffr_ros.node_process import SPIN_SLICE_S, StopFlag, run_node_process
from ffr_ros.qos import ACK_TIMEOUT_S, SENTINEL_QOS, EitherReliability, ReaderSwapGuard, loop_qos, torque_reader_qos, wait_for_acks

if TYPE_CHECKING:
    from ffr.plant.interface import HubState

NODE_NAME = 'ffr_plant_node'
TIMEOUT_FAULT = 'timeout'
#: Outcome (and summary failure) of a run stopped by the intruder policy; exit code 8.
INTRUDER_OUTCOME = 'intruder'
EXIT_INTRUDER = 8
#: Nodes of the bench itself that read plant/imu (an external controller is any other reader).
BENCH_NODES = frozenset({'ffr_recorder', 'guidance_node', 'controller_node', NODE_NAME})
#: After every expected peer has matched, tick 0 waits this much longer (wall, s). The plant sees
#: its own side of each match (its writer matched the peer's reader, its reader the peer's
#: writer); the peer's side completes a moment later, and a best-effort sample sent before it
#: has is lost for good (tick 0 would then wait for the start-up timeout). On one host the two
#: sides complete within a few ms of each other.
HANDSHAKE_SETTLE_S = 0.25
#: Torque samples kept between two looks at the queue (the plant drains it after every spin, so
#: only a flood fills it): beyond this the oldest are dropped unread and counted as `overflow`.
COMMAND_QUEUE_LIMIT = 256
#: Commands refused during one timed-out wait from which the timeout warning names a flood.
FLOOD_NOTE_MIN = 1000
#: Keep-last depth of the torque reader at least: one second of a 10 kHz flood on controller/torque.
#: The plant drops a flood sample in its callback, but each still costs its taking: 28 us of the
#: plant's CPU, middleware included (measured, 10 kHz; 27 us with a callback that does nothing), so
#: a 10 kHz flood takes 0.28 of a core. A process starved of CPU for a moment lets the reader's
#: history fill, and keep-last then evicts the oldest sample, which may be the tick's own command
#: (seen at 1000 with five benches on two cores); a machine that cannot give the plant that share
#: for longer evicts commands all along (each timed-out tick then says so, _note_flood).
TORQUE_READER_MIN_DEPTH = 10000
#: How long a foreign writer may stay without a node name before it is reported without one (s).
NAME_WAIT_S = 1.0

# The section keys of ffr.scenario.parameters, described for the parameter descriptors.
# The file keys come from the schema (ffr.schema.scenario.PLANT_SECTION), so do the node-only
# keys that run_scenario.sh sets on the command line (COMMAND_LINE_SPECS).
SECTION_SPECS = section_specs(PLANT_SECTION) + (
    topic_spec('clock_topic', topics.CLOCK_TOPIC, 'the simulated clock (lock-step)'),
    topic_spec('imu_topic', topics.IMU_TOPIC, 'the hub IMU, measured (sensor_msgs/Imu)'),
    topic_spec('state_topic', topics.STATE_TOPIC, 'the measured hub state (ffr_msgs/PlantState)'),
    topic_spec('true_state_topic', topics.TRUE_STATE_TOPIC,
               'the true hub state (ffr_msgs/PlantState), published only when the sensor model is not ideal'),
    topic_spec('panels_topic', topics.PANELS_TOPIC, 'the panel tip states'),
    topic_spec('energy_topic', topics.ENERGY_TOPIC, 'the energy balance'),
    topic_spec('applied_torque_topic', topics.APPLIED_TORQUE_TOPIC, 'the torque the plant applies'),
    topic_spec('torque_topic', topics.TORQUE_TOPIC, 'the torque commands (geometry_msgs/Vector3Stamped)'),
    topic_spec('outcome_topic', topics.OUTCOME_TOPIC,
               'why the run ended, once at its end (diagnostic_msgs/DiagnosticStatus)'),
)

COMMAND_LINE_SPECS = section_specs(PLANT_SECTION, node_only=True)

# Ticks whose deadline was missed, listed in the run report (when they happened tells a stall of
# the machine from a slow start or a periodic cause); the count goes on past this.
MISSED_TICKS_KEPT = 1000
# Publication wall times kept for the latency of a command (a command for an older tick is stale):
# a bound, so the plant's memory does not grow with the run (it grew ~160 bytes per tick).
PUBLISHED_WALL_KEPT = 200


def _ignore(_data: bytes) -> None:
    """The sentinels' callback: a transient-local foreign writer's samples are not used."""


@dataclass
class RunReport:
    """What happened in one run (written to ``report_path`` as JSON)."""

    mode: str
    fault_policy: str
    control_dt: float
    outcome: str = 'running'
    ticks_published: int = 0
    ticks_commanded: int = 0
    faults: Counter = field(default_factory=Counter)
    rejected: Counter = field(default_factory=Counter)
    clipped_ticks: int = 0
    deadline_misses: int = 0
    missed_ticks: list[int] = field(default_factory=list)  # the first MISSED_TICKS_KEPT of them
    step_overruns: int = 0
    latencies_s: np.ndarray = field(default_factory=lambda: np.empty(0))  # the first latency_count are set
    latency_count: int = 0
    wall_time_s: float = 0.0
    sim_time_s: float = 0.0
    stop_signal: str = ''
    phase_wall_s: Counter = field(default_factory=Counter)
    torque_reliability: str = 'either'
    intruder_policy: str = 'stop'
    external_controller: bool = False
    torque_writers: list[dict[str, str]] = field(default_factory=list)  # matched at tick 0
    intruders: list[dict[str, Any]] = field(default_factory=list)
    intruder_stop: dict[str, Any] = field(default_factory=dict)  # tick and wall time of the stop

    def add_latency(self, seconds: float) -> None:
        """Keep one command latency (the array is allocated once for the run: no growth per tick)."""
        if self.latency_count < self.latencies_s.size:
            self.latencies_s[self.latency_count] = seconds
            self.latency_count += 1

    def as_dict(self) -> dict[str, Any]:
        lat = self.latencies_s[:self.latency_count] * 1e3
        latency = {'count': int(lat.size)}
        if lat.size:
            latency.update(median_ms=float(np.median(lat)), p99_ms=float(np.percentile(lat, 99)),
                           max_ms=float(np.max(lat)), mean_ms=float(np.mean(lat)))
            latency['histogram'] = latency_histogram_ms(lat)  # for the HTML run report
        return {
            'mode': self.mode, 'fault_policy': self.fault_policy, 'control_dt_s': self.control_dt,
            'outcome': self.outcome, 'ticks_published': self.ticks_published,
            'ticks_commanded': self.ticks_commanded, 'faults': dict(self.faults),
            'rejected_commands': dict(self.rejected), 'clipped_ticks': self.clipped_ticks,
            'deadline_misses': self.deadline_misses, 'deadline_missed_ticks': self.missed_ticks,
            'step_overruns': self.step_overruns,
            'command_latency': latency, 'wall_time_s': self.wall_time_s, 'sim_time_s': self.sim_time_s,
            'stop_signal': self.stop_signal,
            'wall_time_by_phase_s': {k: float(v) for k, v in self.phase_wall_s.items()},
            'controller': 'external' if self.external_controller else 'controller_node',
            'torque_reliability': self.torque_reliability, 'torque_writers': self.torque_writers,
            'intruder_policy': self.intruder_policy, 'intruders': self.intruders,
            'intruder_stop': self.intruder_stop,
        }


class PlantNode(Node):
    """Plant of one scenario behind the topic contract (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        specs = SECTION_SPECS + COMMAND_LINE_SPECS
        values = declare(self, specs)
        log_configuration(self, values, specs)
        section = {k: v for k, v in values.items() if k in PLANT_KEYS or k.endswith('_topic')}
        # The plant node sees only its own section; the run script has checked the whole file,
        # so a control rate given here is checked against itself, as the controller's.
        rate = {'control_rate_hz': section['control_rate_hz']} if 'control_rate_hz' in section else None
        self.config = parse_plant_section(section, rate)
        ros = self.config.ros
        self.mode = str(ros['mode'])
        self.fault_policy = str(ros['fault_policy'])
        self.lockstep_timeout_s = float(ros['lockstep_timeout_s'])
        self.control_dt = control_period({'control_rate_hz': values.get('control_rate_hz', 100.0)}, self.config.dt)
        self.steps_per_tick = int(round(self.control_dt / self.config.dt))
        ratio = self.config.duration_s / self.control_dt
        self.n_ticks = int(round(ratio))
        if abs(ratio - self.n_ticks) > 1e-9 * ratio:
            raise NodeParameterError(
                f'{NODE_NAME}.duration_s = {self.config.duration_s!r} is not allowed; allowed: a whole number of '
                f'control periods of {self.control_dt:g} s')
        own = {name: check(NODE_NAME, values, PLANT_SECTION[name]) for name in (
            'report_path', 'wait_for_subscribers', 'wait_for_torque_publishers', 'wait_for_file', 'startup_timeout_s',
            'max_command_age_s', 'body_frame_id', 'external_controller', 'torque_reliability', 'intruder_policy')}
        self.report_path = own['report_path']
        self.wait_for_subscribers = own['wait_for_subscribers']
        self.wait_for_torque_publishers = own['wait_for_torque_publishers']
        self.wait_for_file = own['wait_for_file']
        self.startup_timeout_s = own['startup_timeout_s']
        self.max_command_age_ns = stamps.period_ns(own['max_command_age_s'])
        self.body_frame_id = own['body_frame_id']
        self.external_controller = bool(own['external_controller'])
        self.torque_reliability = own['torque_reliability']
        self.intruder_policy = own['intruder_policy']
        if not self.body_frame_id:
            raise NodeParameterError(f'{NODE_NAME}.body_frame_id = \'\' is not allowed; allowed: a non-empty frame id')
        self.divergence_rate = np.deg2rad(self.config.divergence_rate_limit_deg_s)
        self.safety_limit = float(self.config.torque_safety_limit_nm)
        # The emulated sensors: measured once per control tick in publish_loop_inputs.
        self.sensor = build_sensor(section)
        self.sensor_ideal = self.sensor.is_ideal

        self.get_logger().info(f'building the {self.config.plant} {self.config.model} plant')
        self.plant, self.model_report = build_plant(self.config)
        for warning in inertia_warnings(self.model_report):
            self.get_logger().warning(warning)
        self.warm_up()
        self.t0_ns = stamps.period_ns(float(self.plant.hub_state().t))
        self.period_ns = stamps.period_ns(self.control_dt)
        self.step_ns = stamps.period_ns(self.config.dt)

        qos = loop_qos(ros['qos_depth'])
        topic = {key: check_topic(NODE_NAME, values, key) for key in values if key.endswith('_topic')}
        # The sentinels (ffr_ros.intruders) request what no bench writer offers: each of our own
        # writers sees them as incompatible readers, which is expected and not worth a warning.
        quiet = PublisherEventCallbacks(incompatible_qos=self._on_reader_mismatch)
        self.clock_pub = self.create_publisher(Clock, topic['clock_topic'], qos, event_callbacks=quiet)
        self.state_pub = self.create_publisher(PlantState, topic['state_topic'], qos, event_callbacks=quiet)
        self.imu_pub = self.create_publisher(Imu, topic['imu_topic'], qos, event_callbacks=quiet)
        self.energy_pub = self.create_publisher(Energy, topic['energy_topic'], qos, event_callbacks=quiet)
        self.panels_pub = self.create_publisher(PanelStates, topic['panels_topic'], qos, event_callbacks=quiet)
        self.applied_pub = self.create_publisher(Vector3Stamped, topic['applied_torque_topic'], qos,
                                                 event_callbacks=quiet)
        # Why the run ended, once, into the bag (the recorder reads it; the summary has it too).
        self.outcome_pub = self.create_publisher(DiagnosticStatus, topic['outcome_topic'], qos,
                                                 event_callbacks=quiet)
        # With ideal sensors plant/state is the truth: no copy of it (one DDS send per tick less).
        self.true_state_pub = (None if self.sensor_ideal
                               else self.create_publisher(PlantState, topic['true_state_topic'], qos,
                                                          event_callbacks=quiet))
        self.torque_topic = topic['torque_topic']
        # Only commands stamped inside the window of the tick being waited for are queued (see
        # _on_torque); bounded all the same (the oldest beyond the limit are dropped, `overflow`).
        self.commands: deque[tuple[bytes, float]] = deque(maxlen=COMMAND_QUEUE_LIMIT)
        # [earliest, latest] stamp (ns) a command may have to be of use now; None before tick 0
        self.window: tuple[int, int] | None = None
        # Completed (_wake) when _on_torque queues a command and by every event that may reveal
        # an intruder: the waits spin until it is done, so a flood is taken inside the executor,
        # one callback per sample, instead of one pass of the wait loop (intruder check, graph
        # count, clock) per sample, which cost 40 instead of 28 us of CPU per flood sample and on
        # the loaded machine took samples slower than a 10 kHz flood sends them (the reader's
        # keep-last history then evicted the tick's own command).
        self.wake_wait = Future()
        self.never_done = Future()  # spin_through's: never completed
        # Raw: the command's CDR bytes are unpacked by `wire` (see there why not a message object).
        self.torque_depth = torque_depth = max(int(ros['qos_depth']), TORQUE_READER_MIN_DEPTH)
        torque_events = SubscriptionEventCallbacks(matched=self._on_torque_matched,
                                                   incompatible_qos=self._on_torque_mismatch)
        if self.torque_reliability == 'either':
            # A reliable writer's samples on both readers, each kept once; `torque_sub` is the
            # best-effort one, which matches every writer (handshake, writer counts, events).
            self.torque_readers = EitherReliability(
                self, Vector3Stamped, self.torque_topic, self._on_torque, torque_depth, event_callbacks=torque_events,
                reliable_events=SubscriptionEventCallbacks(matched=self._on_torque_matched,
                                                           incompatible_qos=self._on_torque_mismatch))
            self.torque_sub = self.torque_readers.subscription
        else:
            self.torque_readers = None
            self.torque_sub = self.create_subscription(
                Vector3Stamped, self.torque_topic, self._on_torque,
                torque_reader_qos(torque_depth, self.torque_reliability), raw=True, event_callbacks=torque_events)

        # Intruder watch (ffr_ros.intruders): own identity, a sentinel on each own topic and /clock.
        identity = intruders.identity_topic()
        self._identity_pub = self.create_publisher(Clock, identity, 1)
        self.own_participant = intruders.own_participant(self, identity)
        watched = [pub.topic_name for pub in (self.clock_pub, self.state_pub, self.imu_pub, self.energy_pub,
                                              self.panels_pub, self.applied_pub, self.outcome_pub)]
        watched.append(self.resolve_topic_name(topic['true_state_topic']))
        types = {self.clock_pub.topic_name: Clock, self.imu_pub.topic_name: Imu,
                 self.energy_pub.topic_name: Energy, self.panels_pub.topic_name: PanelStates,
                 self.applied_pub.topic_name: Vector3Stamped, self.outcome_pub.topic_name: DiagnosticStatus}
        # Writers each sentinel has seen (matched + incompatible, from the events' total counts)
        # and how many of them are the plant's own: one per topic it publishes.
        self.writers_seen: dict[str, dict[str, int]] = {name: {'matched': 0, 'incompatible': 0} for name in watched}
        self.own_writers = {name: 1 for name in watched}
        if self.true_state_pub is None:
            self.own_writers[watched[-1]] = 0
        self.suspected_topic = ''
        self._sentinels = [
            self.create_subscription(types.get(name, PlantState), name, _ignore, SENTINEL_QOS, raw=True,
                                     event_callbacks=self._sentinel_events(name))
            for name in watched]
        self.watched_topics = watched + [self.torque_sub.topic_name]
        self.graph_changed = True
        self.allowed_torque_gids: frozenset[str] | None = None  # set at tick 0 (arm_intruder_watch)
        self.known_intruders: set[str] = set()
        # foreign writers seen whose node the graph cannot name yet (endpoint, first seen)
        self.pending_intruders: dict[str, tuple[intruders.Endpoint, float]] = {}
        self.intruder_stop = ''

        self.report = RunReport(self.mode, self.fault_policy, self.control_dt,
                                torque_reliability=self.torque_reliability, intruder_policy=self.intruder_policy,
                                external_controller=self.external_controller,
                                latencies_s=np.zeros(self.n_ticks + 1))
        self.applied = np.zeros(3)
        self.lost = False
        # 3D markers on plant/markers (ffr_ros.markers): one call per tick, after the loop inputs
        self.markers = PlantMarkers(self, self.plant, values, self.control_dt, qos, lambda: self.applied)
        self.published_wall: dict[int, float] = {}
        self.get_logger().info(
            f'{self.mode} run of {self.config.duration_s:g} s: {self.n_ticks} control ticks of '
            f'{self.control_dt:g} s, {self.steps_per_tick} plant steps of {self.config.dt:g} s each; '
            f'fault policy {self.fault_policy}, lock-step timeout {self.lockstep_timeout_s:g} s, '
            f'safety limit {self.safety_limit:g} N m; sensors '
            + ('ideal (plant/state is the true state)' if self.sensor_ideal else
               f'modelled (delay {self.sensor.delay_ticks} ticks, seed {self.sensor.seed}): plant/state and '
               f'plant/imu measured, the true state on {topic["true_state_topic"]}'))

    def warm_up(self) -> None:
        """Run one plant step and every state query on a copy of the plant, before tick 0.

        The first call of each compiled kernel loads its machine code from numba's cache (about
        40 ms for the flexible chaser): inside the loop that would be a real-time step 40 ms
        late. The copy is discarded; the plant itself is untouched.
        """
        scratch = copy.deepcopy(self.plant)
        scratch.advance(np.zeros(3), self.config.dt)
        scratch.hub_state()
        scratch.energy()
        scratch.panel_tips()
        for query in ('tip_positions', 'tip_velocities'):
            getattr(scratch, query, dict)()

    def _on_torque(self, data: bytes) -> None:
        """Take one torque sample: refuse it at once unless its stamp is of use now.

        The plant reads only what the tick needs: a sample that does not decode (empty,
        truncated), whose stamp is not normalised, or that is stamped outside the window of the
        tick being waited for (stale, future) is counted and dropped here, so a flood on
        controller/torque costs one header decode per sample (a few us) and never pushes the
        tick's own command out of the queue. Before tick 0 nothing is kept (the handshake
        clears the queue).
        """
        received = time.monotonic()
        if self.window is None:
            return
        try:
            stamp_ns = wire.decode_stamp_ns(data)
        except wire.StampError:
            self.report.rejected[BAD_STAMP] += 1
            return
        except wire.WireFormatError:
            self.report.rejected[MALFORMED] += 1
            return
        earliest, latest = self.window
        if stamp_ns < earliest:
            self.report.rejected[STALE] += 1
            return
        if stamp_ns > latest:
            self.report.rejected[FUTURE] += 1
            return
        if len(self.commands) == COMMAND_QUEUE_LIMIT:
            self.report.rejected[OVERFLOW] += 1
        self.commands.append((data, received))
        self._wake()

    def spin_through(self, executor: EventsExecutor, seconds: float) -> None:
        """Spin for `seconds`, every callback inside the executor (a flood costs no pass of a loop of ours)."""
        executor.spin_until_future_complete(self.never_done, timeout_sec=max(seconds, 0.0))

    def _graph_event(self) -> None:
        """An event that may change the graph: look at it at the next check, and end the current spin."""
        self.graph_changed = True
        self._wake()

    def _wake(self) -> None:
        """End the current wait's spin (spin_until_woken): a command is queued or the graph changed."""
        if not self.wake_wait.done():
            self.wake_wait.set_result(True)

    def spin_until_woken(self, executor: EventsExecutor, timeout_s: float) -> None:
        """Spin until a command is queued, an event may change the graph (_wake) or `timeout_s` has passed."""
        if self.wake_wait.done():
            self.wake_wait = Future()
        executor.spin_until_future_complete(self.wake_wait, timeout_sec=timeout_s)

    def _on_torque_matched(self, event: Any) -> None:
        self._graph_event()
        allowed = self.allowed_torque_gids
        if allowed is not None and int(event.current_count) > max(len(allowed), 1):
            self._discovered()

    def _discovered(self) -> None:
        """The first moment the plant's middleware told of a foreign writer (wall clock, s)."""
        if 'discovered_wall_s' not in self.report.intruder_stop:
            self.report.intruder_stop['discovered_wall_s'] = time.time()

    def _sentinel_events(self, topic_name: str) -> SubscriptionEventCallbacks:
        """Events of the sentinel on `topic_name`: a writer beyond the plant's own is foreign.

        Counted from the events themselves, not the graph: the graph may list the writer a
        moment after the event (and the node's name later still).
        """
        def seen(kind: str, event: Any) -> None:
            self.writers_seen[topic_name][kind] = int(event.total_count)
            self._graph_event()
            if sum(self.writers_seen[topic_name].values()) > self.own_writers[topic_name] and not self.suspected_topic:
                self.suspected_topic = topic_name
                self._discovered()
        return SubscriptionEventCallbacks(matched=lambda event: seen('matched', event),
                                          incompatible_qos=lambda event: seen('incompatible', event))

    def _on_reader_mismatch(self, _event: object) -> None:
        # A reader our writer cannot serve: our own sentinels, or a foreign reader (a second
        # plant's sentinels): look at the graph.
        self._graph_event()

    def _on_torque_mismatch(self, event: object) -> None:
        self._graph_event()
        policy = getattr(getattr(event, 'last_policy_kind', None), 'name', '?').removeprefix('RMW_QOS_POLICY_')
        self.get_logger().warning(
            f'a writer on {self.torque_topic} does not match the plant\'s reader (torque_reliability '
            f'{self.torque_reliability}): incompatible QoS, last policy {policy}; writers: '
            + '; '.join(e.describe() for e in intruders.writers(self, self.torque_topic)))

    # -- intruders ----------------------------------------------------------------------------
    def arm_intruder_watch(self) -> None:
        """From tick 0 on, the torque writers matched now are the controller; any other is foreign."""
        present = intruders.writers(self, self.torque_topic)
        self.report.torque_writers = [e.as_dict() for e in present]
        readers = self.torque_readers
        if readers is not None and present and all(e.reliability == 'reliable' for e in present):
            # torque_reliability either with a reliable controller: its samples on one reader only
            readers.keep_reliable_only(self)
            self.torque_sub = readers.subscription
            self.get_logger().info(f'{self.torque_topic}: every writer is reliable; read with the reliable reader only')
        # One controller: when several writers are there already, none is trusted.
        self.allowed_torque_gids = frozenset(e.gid for e in present) if len(present) <= 1 else frozenset()
        self.graph_changed = True

    def intruder_found(self) -> bool:
        """Look for foreign writers when the graph changed; True when the run must stop now.

        Costs one flag test and one matched-writer count per call unless something was
        discovered. Under ``stop`` a matched torque writer beyond the armed one stops the run at
        once, even before the graph can name it (named at the end, `name_intruders`), so that no
        sample of it is applied.
        """
        allowed = self.allowed_torque_gids
        extra_writer = allowed is not None and self.torque_sub.get_publisher_count() > max(len(allowed), 1)
        if not (self.graph_changed or extra_writer):
            return False
        if extra_writer:
            self._discovered()
        if self.intruder_policy == 'stop' and (extra_writer or self.suspected_topic):
            # the middleware's count is evidence enough: stop first, name it from the graph after
            if not self.intruder_stop:
                self.intruder_stop = (f'a second writer matched on {self.torque_sub.topic_name}' if extra_writer else
                                      f'a foreign writer on {self.suspected_topic}') + ' (not yet named by the graph)'
            self._record_stop()
            return True
        self.graph_changed = False
        self.name_intruders()
        if self.intruder_policy == 'stop' and (self.report.intruders or self.pending_intruders):
            self.intruder_stop = (self.report.intruders[0]['what'] if self.report.intruders else
                                  intruders.describe_intruder(next(iter(self.pending_intruders.values()))[0]))
            self._discovered()
            self._record_stop()
            return True
        if extra_writer and self.intruder_policy == 'warn':
            # warned once: the writers matched now are the new normal
            self.allowed_torque_gids = frozenset(e.gid for e in intruders.writers(self, self.torque_topic))
        return False

    def _record_stop(self) -> None:
        if 'wall_s' not in self.report.intruder_stop:
            self.report.intruder_stop.update({'tick': self.report.ticks_published - 1, 'wall_s': time.time(),
                                              'why': self.intruder_stop})

    def name_intruders(self, force: bool = False) -> None:
        """Add every foreign writer the graph lists now to the report (once each), and log it.

        A ROS writer's node name reaches the graph a moment after the writer itself (it travels
        on its own topic, ros_discovery_info): a writer without a node name is held back up to
        NAME_WAIT_S (the run stops meanwhile under ``stop``), then reported as it is (a plain DDS
        writer has no node name at all), or at once with `force`.
        """
        allowed = self.allowed_torque_gids or frozenset()
        found = intruders.foreign_writers(self, self.watched_topics[:-1], self.own_participant)
        if self.allowed_torque_gids is not None:
            found += intruders.foreign_writers(self, [self.torque_topic], self.own_participant, allowed)
        now = time.monotonic()
        for endpoint in found:
            key = f'{endpoint.topic} {endpoint.gid}'
            if key in self.known_intruders:
                continue
            first_seen = self.pending_intruders.get(key, (endpoint, now))[1]
            if endpoint.named or force or now - first_seen > NAME_WAIT_S:
                self.pending_intruders.pop(key, None)
                self._report_intruder(endpoint)
            else:
                self.pending_intruders[key] = (endpoint, first_seen)
        if self.pending_intruders:
            self.graph_changed = True  # look again at the next check
        if force:
            for key, (endpoint, _) in list(self.pending_intruders.items()):
                self.pending_intruders.pop(key)
                self._report_intruder(endpoint)

    def _report_intruder(self, endpoint: intruders.Endpoint) -> None:
        key = f'{endpoint.topic} {endpoint.gid}'
        if key in self.known_intruders:
            return
        self.known_intruders.add(key)
        what = intruders.describe_intruder(endpoint)
        tick = self.report.ticks_published - 1
        # wall clock (s since the epoch) of the detection and of the tick in progress, to compare
        # with the intruder's own time of match
        offset = time.time() - time.monotonic()
        published = self.published_wall.get(tick)
        self.report.intruders.append({**endpoint.as_dict(), 'what': what, 'tick': tick,
                                      'sim_time_s': self.report.sim_time_s, 'detected_wall_s': time.time(),
                                      'tick_published_wall_s': None if published is None else published + offset})
        self.get_logger().error(f'intruder: {what}; intruder policy {self.intruder_policy}')

    # -- publishing -------------------------------------------------------------------------
    def tick_ns(self, k: int) -> int:
        return self.t0_ns + k * self.period_ns

    def publish_clock(self, t_ns: int) -> None:
        self.clock_pub.publish(wire.clock(t_ns))

    def publish_loop_inputs(self, k: int, t_ns: int, state: HubState | None = None) -> tuple[np.ndarray, tuple]:
        """Publish clock, measured state and IMU of tick k (what guidance and controller wait for).

        The sensor model measures the true state exactly once per call (once per control tick,
        as in the batch loop); ``plant/state`` and ``plant/imu`` carry the measurement, and with
        a sensor that is not ideal the true state follows on ``plant/true_state``. With ideal
        sensors the measurement is the true state itself and nothing extra is done.

        Returns the TRUE body rates (for the divergence check) and the energy and panel values of
        the same instant, for ``publish_records``: the messages only the recorder reads are built
        and sent after the controller has its inputs (in lock-step right away, in real time half
        a tick later, so that the plant is back on its step schedule and takes the command as it
        arrives). `state` is the plant's (true) hub state when the caller has it already.
        """
        if state is None:
            state = self.plant.hub_state()
        measured = state if self.sensor_ideal else self.sensor.measure(state)
        self.publish_clock(t_ns)
        frame = self.body_frame_id
        self.state_pub.publish(wire.plant_state(
            measured.q_BN, measured.omega_BN_B, measured.omega_dot_BN_B, measured.theta_pseudo, k, t_ns, frame))
        self.published_wall[k] = time.monotonic()
        self.published_wall.pop(k - PUBLISHED_WALL_KEPT, None)
        self.imu_pub.publish(wire.imu(measured.q_BN, measured.omega_BN_B, t_ns, frame,
                                      self.sensor.angle_noise_std ** 2, self.sensor.rate_noise_std ** 2))
        if self.true_state_pub is not None:
            self.true_state_pub.publish(wire.plant_state(
                state.q_BN, state.omega_BN_B, state.omega_dot_BN_B, state.theta_pseudo, k, t_ns, frame))
        self.report.ticks_published += 1
        positions = getattr(self.plant, 'tip_positions', dict)()
        velocities = getattr(self.plant, 'tip_velocities', dict)()
        records = (t_ns, self.plant.energy(), self.plant.panel_tips(), positions, velocities)
        return state.omega_BN_B, records

    def publish_records(self, records: tuple) -> None:
        """Publish energy and panel states captured by ``publish_loop_inputs`` (stamped t_k)."""
        t_ns, energy, tips, positions, velocities = records
        self.energy_pub.publish(wire.energy(energy, t_ns, topics.INERTIAL_FRAME_ID))
        self.panels_pub.publish(wire.panel_states(tips, positions, velocities, t_ns, self.body_frame_id))

    def publish_applied(self, t_ns: int) -> None:
        self.applied_pub.publish(wire.vector3_stamped(self.applied, t_ns, self.body_frame_id))

    # -- commands ---------------------------------------------------------------------------
    def _judge(self, data: bytes, earliest_ns: int, latest_ns: int) -> tuple[TorqueVerdict, int]:
        """The verdict on one received command and its stamp (-1 for bytes that are no Vector3Stamped)."""
        try:
            command = wire.decode_vector3_stamped(data)
        except wire.StampError:
            return TorqueVerdict(False, BAD_STAMP, np.zeros(3), np.zeros(3, dtype=bool)), -1
        except wire.WireFormatError:
            return TorqueVerdict(False, MALFORMED, np.zeros(3), np.zeros(3, dtype=bool)), -1
        verdict = check_torque(command.vector, command.frame_id, command.stamp_ns, self.body_frame_id,
                               earliest_ns, latest_ns, self.safety_limit)
        return verdict, command.stamp_ns

    def wait_for_tick_command(self, k: int, t_ns: int, executor: EventsExecutor, stop: StopFlag) -> str:
        """Wait for the command of tick k; set ``self.applied``. Returns '' or the fault reason."""
        wait_s = self.control_dt if self.lost else self.lockstep_timeout_s
        if k == 0:
            # Tick 0 also waits for the peers' own matches (see wait_for_peers).
            wait_s = max(wait_s, self.startup_timeout_s)
        start = time.monotonic()
        deadline = start + wait_s
        refused_before = sum(self.report.rejected.values())
        self.window = (t_ns, t_ns)
        while True:
            if self.intruder_found():
                return INTRUDER_OUTCOME
            while self.commands:
                data, received = self.commands.popleft()
                verdict, _ = self._judge(data, t_ns, t_ns)
                if verdict.reason in (STALE, FUTURE, MALFORMED, BAD_STAMP):
                    self.report.rejected[verdict.reason] += 1
                    continue
                if not verdict.accepted:
                    self.report.rejected[verdict.reason] += 1
                    return verdict.reason
                self.applied = verdict.torque_B
                self.report.clipped_ticks += int(np.any(verdict.clipped))
                self.report.add_latency(received - self.published_wall[k])
                return ''
            remaining = deadline - time.monotonic()
            if remaining <= 0.0 or stop.signal_name is not None:
                self._note_flood(k, sum(self.report.rejected.values()) - refused_before, time.monotonic() - start)
                return TIMEOUT_FAULT
            self.spin_until_woken(executor, min(remaining, SPIN_SLICE_S))

    def _note_flood(self, k: int, refused: int, waited_s: float) -> None:
        """Say so when tick k timed out while a flood was refused: the likely cause, not the controller."""
        if refused < FLOOD_NOTE_MIN or waited_s <= 0.0:
            return
        self.get_logger().warning(
            f'tick {k}: {refused} commands of no use refused while waiting {waited_s:.1f} s '
            f'({refused / waited_s:.0f} per s): a flood faster than this machine lets the plant take it fills '
            f'the torque reader\'s history ({self.torque_depth} deep) and evicts the oldest sample, which may be '
            f'the tick\'s own command', throttle_duration_sec=1.0)

    def apply_fault(self, k: int, reason: str) -> bool:
        """Count a fault of tick k and apply the policy; return False when the run must stop."""
        self.report.faults[reason] += 1
        self.get_logger().warning(
            f'tick {k}: no valid torque ({reason}); fault policy {self.fault_policy}',
            throttle_duration_sec=1.0)
        if self.fault_policy == 'zero_torque':
            self.applied = np.zeros(3)
        return self.fault_policy != 'stop'

    def diverged(self, omega_B: np.ndarray) -> bool:
        return not bool(np.all(np.abs(omega_B) <= self.divergence_rate))

    # -- the two timing modes -----------------------------------------------------------------
    def run_lockstep(self, executor: EventsExecutor, stop: StopFlag) -> None:
        # plant/applied_torque of tick k is published in tick k + 1's wait, after the inputs that
        # guidance and controller need: only the recorder reads it, and on two cores every send
        # before the wait is on the loop's critical path. The last one goes out on every way out.
        unpublished_applied: list[int] = []
        try:
            self._lockstep_ticks(executor, stop, unpublished_applied)
        finally:
            for t_ns in unpublished_applied:
                self.publish_applied(t_ns)
            self.markers.finish(executor)

    def _lockstep_ticks(self, executor: EventsExecutor, stop: StopFlag, unpublished_applied: list[int]) -> None:
        state = self.plant.hub_state()
        for k in range(self.n_ticks + 1):
            if stop.signal_name is not None:
                self.report.outcome = 'stopped_by_signal'
                return
            t_ns = self.tick_ns(k)
            clock = time.perf_counter()
            _, records = self.publish_loop_inputs(k, t_ns, state)
            self.publish_records(records)
            self.markers.tick(k, t_ns)
            while unpublished_applied:
                self.publish_applied(unpublished_applied.pop())
            published = time.perf_counter()
            reason = self.wait_for_tick_command(k, t_ns, executor, stop)
            answered = time.perf_counter()
            self.report.phase_wall_s['publish'] += published - clock
            self.report.phase_wall_s['wait'] += answered - published
            if stop.signal_name is not None and reason == TIMEOUT_FAULT:
                self.report.outcome = 'stopped_by_signal'
                return
            if reason == INTRUDER_OUTCOME:
                self.report.outcome = f'{INTRUDER_OUTCOME} ({self.intruder_stop}; at tick {k})'
                return
            if reason:
                if reason == TIMEOUT_FAULT:
                    self.lost = True
                if not self.apply_fault(k, reason):
                    self.report.outcome = f'fault_stop ({reason} at tick {k})'
                    return
            else:
                self.lost = False
                self.report.ticks_commanded += 1
                if k == 0:
                    self.get_logger().info('tick 0 commanded: the loop is closed')
            unpublished_applied.append(t_ns)
            self.report.sim_time_s = (t_ns - self.t0_ns) / stamps.NS_PER_S
            if k < self.n_ticks:
                self.plant.advance(self.applied, self.control_dt)
                state = self.plant.hub_state()
                self.report.phase_wall_s['advance'] += time.perf_counter() - answered
                # As the batch runner: a state beyond the divergence limit ends the run unpublished.
                if self.diverged(state.omega_BN_B):
                    self.report.outcome = f'diverged after tick {k}'
                    return
        self.report.outcome = 'completed'

    def run_realtime(self, executor: EventsExecutor, stop: StopFlag) -> None:
        total_steps = self.n_ticks * self.steps_per_tick
        dt = self.config.dt
        answered: set[int] = set()
        start = time.monotonic()
        for j in range(total_steps + 1):
            if stop.signal_name is not None:
                self.report.outcome = 'stopped_by_signal'
                return
            now_ns = self.t0_ns + j * self.step_ns
            if j % self.steps_per_tick == 0:
                k = j // self.steps_per_tick
                if self.intruder_found():
                    self.report.outcome = f'{INTRUDER_OUTCOME} ({self.intruder_stop}; at tick {k})'
                    return
                if k > 0 and (k - 1) not in answered:
                    self.report.deadline_misses += 1
                    if len(self.report.missed_ticks) < MISSED_TICKS_KEPT:
                        self.report.missed_ticks.append(k - 1)
                omega, records = self.publish_loop_inputs(k, self.tick_ns(k))
                self.markers.tick(k, self.tick_ns(k))
                self.report.sim_time_s = (now_ns - self.t0_ns) / stamps.NS_PER_S
                if self.diverged(omega) or j == total_steps or self.steps_per_tick == 1:
                    self.publish_records(records)
                if self.diverged(omega):
                    self.report.outcome = f'diverged at tick {k}'
                    return
            elif j % self.steps_per_tick == self.steps_per_tick // 2:
                self.publish_records(records)
                self.markers.send(k + 1)  # half a tick on, as the records: tick k's markers, its torque held
            if j == total_steps:
                break
            deadline = start + (j + 1) * dt
            while True:
                remaining = deadline - time.monotonic()
                # Behind schedule (catching up after a stall) the spin still runs with a zero
                # timeout: a command that arrived meanwhile is taken before the next tick is
                # judged, instead of waiting in the executor and counting as a deadline miss.
                self.window = (now_ns - self.max_command_age_ns, now_ns)
                self.spin_until_woken(executor, max(remaining, 0.0))
                if self.commands and self.intruder_found():
                    self.report.outcome = f'{INTRUDER_OUTCOME} ({self.intruder_stop}; at step {j})'
                    return
                self._take_latest(now_ns, answered)
                if remaining <= 0.0:
                    break
            if time.monotonic() - deadline > dt:
                self.report.step_overruns += 1
            self.plant.advance(self.applied, dt)
        self.markers.finish(executor)
        self.report.outcome = 'completed'

    def _take_latest(self, now_ns: int, answered: set[int]) -> None:
        """Apply the newest valid command; count latency of commands stamped for a published tick."""
        while self.commands:
            data, received = self.commands.popleft()
            verdict, stamp_ns = self._judge(data, now_ns - self.max_command_age_ns, now_ns)
            if not verdict.accepted:
                self.report.rejected[verdict.reason] += 1
                continue
            k, rest = divmod(stamp_ns - self.t0_ns, self.period_ns)
            if rest == 0 and k in self.published_wall and k not in answered:
                answered.add(k)
                answered.discard(k - PUBLISHED_WALL_KEPT)
                self.report.add_latency(received - self.published_wall[k])
                self.report.ticks_commanded += 1
            self.applied = verdict.torque_B
            self.report.clipped_ticks += int(np.any(verdict.clipped))
            self.publish_applied(now_ns)

    # -- start and end ------------------------------------------------------------------------
    def wait_for_peers(self, executor: EventsExecutor, stop: StopFlag) -> bool:
        """Wait until every expected peer has matched (the start-up handshake); False on timeout.

        Expected: ``wait_for_subscribers`` matched readers of plant/state + plant/imu (guidance,
        our controller, the recorder), ``wait_for_torque_publishers`` writers of controller/torque
        matched by the plant's reader (our controller or the flight computer), the recorder's
        ready file, and with ``external_controller`` at least one matched plant/imu reader that is
        not a bench node (the flight computer's). Matches are the plant's own (``matched`` counts
        of its writers and its reader), not graph entries: a reader the graph lists but the
        middleware has not matched yet would lose tick 0. Then HANDSHAKE_SETTLE_S more, for the
        peers' side of the same matches. A second plant or a foreign writer on the plant's topics
        ends the wait at once (outcome ``intruder``).
        """
        deadline = time.monotonic() + self.startup_timeout_s
        while stop.signal_name is None:
            if self.intruder_found():
                return False
            external = self.external_imu_readers()
            # wait_for_subscribers counts the bench's own readers: a flight computer's reader
            # matched first must not stand in for the guidance's (seen across two hosts)
            subscribers = (self.state_pub.get_subscription_count() + self.imu_pub.get_subscription_count()
                           - self.foreign_readers())
            publishers = self.torque_sub.get_publisher_count()
            recorder_ready = not self.wait_for_file or Path(self.wait_for_file).is_file()
            if (subscribers >= self.wait_for_subscribers and publishers >= self.wait_for_torque_publishers
                    and recorder_ready and (not self.external_controller or external >= 1)):
                settle_end = time.monotonic() + HANDSHAKE_SETTLE_S
                self.spin_through(executor, settle_end - time.monotonic())
                # Matches between the other nodes (guidance -> controller -> recorder) are theirs
                # to wait for: guidance and controller hold their answers until their readers are
                # matched, and tick 0 waits up to startup_timeout_s for its torque.
                self.commands.clear()
                self.arm_intruder_watch()
                return not self.intruder_found()
            if time.monotonic() > deadline:
                self.get_logger().error(
                    f'startup: {subscribers} of {self.wait_for_subscribers} state/imu subscriptions and '
                    f'{publishers} of {self.wait_for_torque_publishers} torque publishers matched, recorder ready: '
                    f'{recorder_ready}'
                    + (f', {external} flight-computer readers of plant/imu matched' if self.external_controller else '')
                    + f' after {self.startup_timeout_s:g} s; torque writers in the graph: '
                    + ('; '.join(e.describe() for e in intruders.writers(self, self.torque_topic)) or 'none'))
                return False
            # graph events end the spin early (_wake); a flood costs no pass of this loop and its
            # graph queries per sample (which left the readers' histories full at tick 0)
            self.spin_until_woken(executor, 0.05)
        return False

    def foreign_readers(self) -> int:
        """Readers of plant/state and plant/imu in the graph that are not bench nodes (start-up only)."""
        return sum(1 for pub in (self.state_pub, self.imu_pub)
                   for info in self.get_subscriptions_info_by_topic(pub.topic_name) if info.node_name not in BENCH_NODES)

    def external_imu_readers(self) -> int:
        """Matched plant/imu readers that are not bench nodes (0 unless ``external_controller``).

        The graph tells whose readers there are; the writer's matched count tells that all of
        them are matched: external = matched - the bench's own readers, at most the foreign ones.
        """
        if not self.external_controller:
            return 0
        readers = self.get_subscriptions_info_by_topic(self.imu_pub.topic_name)
        # the plant's own reader there is its sentinel, which no writer matches
        ours = sum(1 for info in readers if info.node_name in BENCH_NODES - {NODE_NAME})
        foreign = sum(1 for info in readers if info.node_name not in BENCH_NODES)
        return max(0, min(foreign, self.imu_pub.get_subscription_count() - ours))

    def linger(self, executor: EventsExecutor, seconds: float = 0.1) -> None:
        """Take the last commands, then wait until every reader has acknowledged every sample."""
        self.spin_through(executor, seconds)
        publishers = (self.clock_pub, self.state_pub, self.imu_pub, self.energy_pub, self.panels_pub, self.applied_pub,
                      self.outcome_pub, self.markers.publisher)
        if self.true_state_pub is not None:
            publishers += (self.true_state_pub,)
        if not wait_for_acks(publishers, ACK_TIMEOUT_S):
            self.get_logger().warning(f'not every sample acknowledged by every reader within {ACK_TIMEOUT_S:g} s')

    def publish_outcome(self) -> None:
        """Why the run ended, into the bag: level ERROR for an intruder or a fault stop."""
        status = DiagnosticStatus()
        outcome = self.report.outcome
        failed = outcome.startswith((INTRUDER_OUTCOME, 'fault_stop', 'startup_timeout'))
        status.level = DiagnosticStatus.ERROR if failed else DiagnosticStatus.OK
        status.name = NODE_NAME
        status.message = outcome
        status.hardware_id = ''  # the same bag payload for the same parameters
        values = [('ticks_published', self.report.ticks_published), ('ticks_commanded', self.report.ticks_commanded),
                  ('faults', dict(self.report.faults)), ('rejected_commands', dict(self.report.rejected))]
        values += [(f'intruder_{i}', item['what']) for i, item in enumerate(self.report.intruders)]
        status.values = [KeyValue(key=str(key), value=str(value)) for key, value in values]
        self.outcome_pub.publish(status)

    def name_late_intruders(self, executor: EventsExecutor) -> None:
        """A run stopped for a writer the graph did not list or name yet: wait for its name."""
        end = time.monotonic() + NAME_WAIT_S
        while (self.pending_intruders or not self.report.intruders) and time.monotonic() < end:
            self.spin_until_woken(executor, 0.05)
            self.name_intruders()
        self.name_intruders(force=True)

    def write_report(self) -> dict[str, Any]:
        # a writer's node name reaches the graph after the writer: name the torque writers now
        names = {e.gid: e.node for e in intruders.writers(self, self.torque_topic)}
        for writer in self.report.torque_writers:
            writer['node'] = names.get(writer['gid'], writer['node'])
        data = self.report.as_dict()
        data['model'] = self.model_report
        if self.report_path:
            path = Path(self.report_path)
            tmp = path.with_name(f'.{path.name}.tmp')
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                tmp.write_text(json.dumps(data, indent=2, default=str) + '\n')
                tmp.replace(path)  # a complete report or none
            except OSError as error:
                # a full disk: said once, clearly; the run script reports the run without a report
                tmp.unlink(missing_ok=True)
                self.get_logger().error(f'could not write the run report {path}: {error.strerror or error}')
        return data


def run_plant(node: PlantNode, executor: EventsExecutor, stop: StopFlag) -> int:
    """Wait for the peers, run the scenario in the node's timing mode, report; the exit code."""
    wall_start = time.monotonic()
    executor = ReaderSwapGuard(executor, node.torque_readers)
    if not node.wait_for_peers(executor, stop):
        if node.intruder_stop:
            node.report.outcome = f'{INTRUDER_OUTCOME} ({node.intruder_stop}; before tick 0)'
        else:
            node.report.outcome = 'stopped_by_signal' if stop.signal_name else 'startup_timeout'
    else:
        wall_start = time.monotonic()
        if node.mode == 'lockstep':
            node.run_lockstep(executor, stop)
        else:
            node.run_realtime(executor, stop)
    node.report.wall_time_s = time.monotonic() - wall_start
    # after the loop no command is of use: none is judged or counted (the real-time loop ends
    # on the last tick's state, whose torque arrives during the linger)
    node.window = None
    if node.report.outcome.startswith(INTRUDER_OUTCOME):
        node.name_late_intruders(executor)
        if node.report.intruders:  # the outcome names the first intruder as the graph names it now
            where = node.report.outcome.rsplit('; ', 1)[-1]
            node.report.outcome = f"{INTRUDER_OUTCOME} ({node.report.intruders[0]['what']}; {where}"
            node.report.intruder_stop['why'] = node.report.intruders[0]['what']
        node.get_logger().error(f'run stopped by the intruder policy: {node.report.outcome}')
    node.publish_outcome()
    node.linger(executor)
    node.report.stop_signal = stop.signal_name or ''
    data = node.write_report()
    latency = data['command_latency']
    node.get_logger().info(
        f"outcome {data['outcome']}: {data['ticks_published']} ticks in {data['wall_time_s']:.2f} s wall, "
        f"faults {data['faults']}, rejected {data['rejected_commands']}, deadline misses "
        f"{data['deadline_misses']}, latency median {latency.get('median_ms', float('nan')):.3f} ms "
        f"p99 {latency.get('p99_ms', float('nan')):.3f} ms")
    if data['outcome'].startswith('fault_stop'):
        return 3
    if data['outcome'] == 'startup_timeout':
        return 4
    if data['outcome'].startswith(INTRUDER_OUTCOME):
        return EXIT_INTRUDER
    return 0


def main(args: list[str] | None = None) -> int:
    """Console script ``ffr_plant_node``."""
    return run_node_process(PlantNode, NODE_NAME, args, (ParameterError, NodeParameterError), run_plant)

if __name__ == '__main__':
    sys.exit(main())
