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
from geometry_msgs.msg import Vector3Stamped
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu

from ffr.scenario.factory import ParameterError, build_sensor, control_period
from ffr.models.satellites import inertia_warnings
from ffr.report.latency import latency_histogram_ms
from ffr.scenario.parameters import PLANT_KEYS, build_plant, parse_plant_section
from ffr.schema.scenario import PLANT_SECTION
from ffr_msgs.msg import Energy, PanelStates, PlantState
from ffr_plant_node.torque_check import FUTURE, MALFORMED, STALE, TorqueVerdict, check_torque
from ffr_ros import stamps, topics, wire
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
from ffr_ros.qos import ACK_TIMEOUT_S, loop_qos, wait_for_acks

if TYPE_CHECKING:
    from ffr.plant.interface import HubState

NODE_NAME = 'ffr_plant_node'
TIMEOUT_FAULT = 'timeout'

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
)

COMMAND_LINE_SPECS = section_specs(PLANT_SECTION, node_only=True)

# Ticks whose deadline was missed, listed in the run report (when they happened tells a stall of
# the machine from a slow start or a periodic cause); the count goes on past this.
MISSED_TICKS_KEPT = 1000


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
    latencies_s: list[float] = field(default_factory=list)
    wall_time_s: float = 0.0
    sim_time_s: float = 0.0
    stop_signal: str = ''
    phase_wall_s: Counter = field(default_factory=Counter)

    def as_dict(self) -> dict[str, Any]:
        lat = np.asarray(self.latencies_s) * 1e3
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
            'max_command_age_s', 'body_frame_id')}
        self.report_path = own['report_path']
        self.wait_for_subscribers = own['wait_for_subscribers']
        self.wait_for_torque_publishers = own['wait_for_torque_publishers']
        self.wait_for_file = own['wait_for_file']
        self.startup_timeout_s = own['startup_timeout_s']
        self.max_command_age_ns = stamps.period_ns(own['max_command_age_s'])
        self.body_frame_id = own['body_frame_id']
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
        self.clock_pub = self.create_publisher(Clock, topic['clock_topic'], qos)
        self.state_pub = self.create_publisher(PlantState, topic['state_topic'], qos)
        self.imu_pub = self.create_publisher(Imu, topic['imu_topic'], qos)
        self.energy_pub = self.create_publisher(Energy, topic['energy_topic'], qos)
        self.panels_pub = self.create_publisher(PanelStates, topic['panels_topic'], qos)
        self.applied_pub = self.create_publisher(Vector3Stamped, topic['applied_torque_topic'], qos)
        # With ideal sensors plant/state is the truth: no copy of it (one DDS send per tick less).
        self.true_state_pub = (None if self.sensor_ideal
                               else self.create_publisher(PlantState, topic['true_state_topic'], qos))
        self.torque_topic = topic['torque_topic']
        self.commands: deque[tuple[bytes, float]] = deque()
        # Raw: the command's CDR bytes are unpacked by `wire` (see there why not a message object).
        self.create_subscription(Vector3Stamped, self.torque_topic, self._on_torque, qos, raw=True)

        self.report = RunReport(self.mode, self.fault_policy, self.control_dt)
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
        self.commands.append((data, time.monotonic()))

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
        deadline = time.monotonic() + wait_s
        while True:
            while self.commands:
                data, received = self.commands.popleft()
                verdict, _ = self._judge(data, t_ns, t_ns)
                if verdict.reason in (STALE, FUTURE, MALFORMED):
                    self.report.rejected[verdict.reason] += 1
                    continue
                if not verdict.accepted:
                    self.report.rejected[verdict.reason] += 1
                    return verdict.reason
                self.applied = verdict.torque_B
                self.report.clipped_ticks += int(np.any(verdict.clipped))
                self.report.latencies_s.append(received - self.published_wall[k])
                return ''
            remaining = deadline - time.monotonic()
            if remaining <= 0.0 or stop.signal_name is not None:
                return TIMEOUT_FAULT
            executor.spin_once(timeout_sec=min(remaining, SPIN_SLICE_S))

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
                executor.spin_once(timeout_sec=max(remaining, 0.0))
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
                self.report.latencies_s.append(received - self.published_wall[k])
                self.report.ticks_commanded += 1
            self.applied = verdict.torque_B
            self.report.clipped_ticks += int(np.any(verdict.clipped))
            self.publish_applied(now_ns)

    # -- start and end ------------------------------------------------------------------------
    def wait_for_peers(self, executor: EventsExecutor, stop: StopFlag) -> bool:
        """Wait until the subscribers and torque publishers asked for are matched."""
        deadline = time.monotonic() + self.startup_timeout_s
        while stop.signal_name is None:
            subscribers = self.state_pub.get_subscription_count() + self.imu_pub.get_subscription_count()
            publishers = self.count_publishers(self.torque_topic)
            recorder_ready = not self.wait_for_file or Path(self.wait_for_file).is_file()
            if (subscribers >= self.wait_for_subscribers and publishers >= self.wait_for_torque_publishers
                    and recorder_ready):
                # Matches between the other nodes (guidance -> controller -> recorder) are theirs
                # to wait for: guidance and controller hold their answers until their readers are
                # matched, and tick 0 waits up to startup_timeout_s for its torque.
                self.commands.clear()
                return True
            if time.monotonic() > deadline:
                self.get_logger().error(
                    f'startup: {subscribers} of {self.wait_for_subscribers} state/imu subscriptions and '
                    f'{publishers} of {self.wait_for_torque_publishers} torque publishers, recorder ready: '
                    f'{recorder_ready}, after '
                    f'{self.startup_timeout_s:g} s')
                return False
            executor.spin_once(timeout_sec=0.05)
        return False

    def linger(self, executor: EventsExecutor, seconds: float = 0.1) -> None:
        """Take the last commands, then wait until every reader has acknowledged every sample."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        publishers = (self.clock_pub, self.state_pub, self.imu_pub, self.energy_pub, self.panels_pub, self.applied_pub,
                      self.markers.publisher)
        if self.true_state_pub is not None:
            publishers += (self.true_state_pub,)
        if not wait_for_acks(publishers, ACK_TIMEOUT_S):
            self.get_logger().warning(f'not every sample acknowledged by every reader within {ACK_TIMEOUT_S:g} s')

    def write_report(self) -> dict[str, Any]:
        data = self.report.as_dict()
        data['model'] = self.model_report
        if self.report_path:
            path = Path(self.report_path)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(data, indent=2, default=str) + '\n')
        return data


def run_plant(node: PlantNode, executor: EventsExecutor, stop: StopFlag) -> int:
    """Wait for the peers, run the scenario in the node's timing mode, report; the exit code."""
    wall_start = time.monotonic()
    if not node.wait_for_peers(executor, stop):
        node.report.outcome = 'stopped_by_signal' if stop.signal_name else 'startup_timeout'
    else:
        wall_start = time.monotonic()
        if node.mode == 'lockstep':
            node.run_lockstep(executor, stop)
        else:
            node.run_realtime(executor, stop)
    node.report.wall_time_s = time.monotonic() - wall_start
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
    return 0


def main(args: list[str] | None = None) -> int:
    """Console script ``ffr_plant_node``."""
    return run_node_process(PlantNode, NODE_NAME, args, (ParameterError, NodeParameterError), run_plant)

if __name__ == '__main__':
    sys.exit(main())
