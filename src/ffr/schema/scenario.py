"""Every key of a scenario parameter file, by node section, with type, unit, range and default.

A scenario is one ROS 2 parameter file with the sections of the three nodes. These tables are
the only place where a key's rules are written: the batch runner and ``ffr-sim`` check files
with them (``ffr.scenario.parameters``, ``ffr.scenario.factory``), the ROS nodes declare their
parameters from them (descriptions, ranges), the run scripts check their arguments with them
(``python -m ffr.schema check-value``), and ``docs/parameters.md`` is generated from them.

Keys marked ``node_only`` are set by the run scripts on a node's command line, never by a
scenario file. Any key ending in ``_topic`` renames one of a node's topics.

Ranges keep values physically sensible and a run inside this machine's means; each bound that is
not obvious says why in ``why``. Cross-key rules (``return_threshold_deg_s`` above
``switch_threshold_deg_s``, a duration of whole control periods, ...) are checked by the
builders after these per-key checks.
"""
from __future__ import annotations

import math

from ffr.schema.keys import Key, Section

PLANT_NODE = "ffr_plant_node"
GUIDANCE_NODE = "guidance_node"
CONTROLLER_NODE = "controller_node"
NODES = (PLANT_NODE, GUIDANCE_NODE, CONTROLLER_NODE)

MODELS = ("chaser", "stack")
PLANT_KINDS = ("flexible", "rigid")
HUB_MODELS = ("rigid", "lumped")
INERTIA_OPTIONS = ("consistent", "lumped")
TIMING_MODES = ("lockstep", "realtime")
FAULT_POLICIES = ("hold_last", "zero_torque", "stop")
TORQUE_RELIABILITIES = ("either", "best_effort", "reliable")
INTRUDER_POLICIES = ("stop", "warn")
PROFILES = ("synchronisation", "detumbling", "detumbling_reorientation", "reorientation", "hold", "slew", "rate_track")
LAWS = ("pd", "ndi", "indi")
STRATEGIES = ("rate_then_full_state", "full_state", "rate_only", "momentum_braking")
GAIN_PRESETS = ("chaser", "stack", "model")
RATE_ERROR_METRICS = ("max_abs", "norm")
ATTITUDE_ERRORS = ("quaternion", "pseudo_angles")
SWITCH_MODES = ("one_way", "with_return")
REORIENTATION_ORIGINS = ("braked", "initial")

#: The largest simulated run: one day. Every run keeps its time series in memory, about 0.5 kB
#: per control tick (8.6e6 ticks at 100 Hz: about 4 GB, within this machine's 24 GB).
MAX_DURATION_S = 86400.0
#: Highest body rate anywhere (deg/s): half a turn per second is far beyond any tumbling
#: spacecraft (Envisat: 3.5 deg/s assumed); the divergence limit stops runs well below it.
MAX_RATE_DEG_S = 180.0
#: Highest commanded angular acceleration (deg/s^2): half a turn per second squared. The chaser's
#: 50 N m on its smallest moment (560 kg m^2) gives 5 deg/s^2; a larger command is a typo.
MAX_ACCEL_DEG_S2 = 180.0
#: Most breakpoints of a rate_track profile: a ROS parameter holds no nested list, so the
#: profile is one flat list of 4 numbers per breakpoint, and the schema lists each allowed length.
MAX_RATE_BREAKPOINTS = 32

#: scenario keys that only a ``template: satellite`` model takes, and the template key each sets
#: (the chaser names its panel ``panel_*``, the stack ``chaser_*``)
TEMPLATE_OVERRIDES = {
    "hub_model": {"chaser": "hub_model", "stack": "hub_model"},
    "panel_elements": {"chaser": "panel_elements", "stack": "chaser_elements"},
    "envisat_elements": {"stack": "envisat_elements"},
    "young_modulus": {"chaser": "young_modulus", "stack": "young_modulus"},
    "chaser_panel_mass_kg": {"chaser": "panel_mass", "stack": "chaser_panel_mass"},
    "envisat_panel_mass_kg": {"stack": "envisat_panel_mass"},
    "panel_modes": {"chaser": "modes", "stack": "modes"},
}

QOS_DEPTH = Key(
    "qos_depth", "int", "keep-last depth of every publisher and subscription of the node",
    default=1000, low=1, high=100000,
    why="deep enough for the recorder to catch up after a 10 s stall at 100 Hz; above 1e5 the "
        "middleware's preallocated history costs hundreds of MB per topic")
USE_SIM_TIME = Key("use_sim_time", "bool", "take time from /clock (ROS's own parameter)", default=False)

SENSOR_KEYS = (
    Key("sensor_rate_noise_std_deg_s", "float", "rate sensor white noise (standard deviation)", "deg/s",
        default=0.0, low=0.0, high=10.0, why="10 deg/s of noise is no sensor; larger values are typos"),
    Key("sensor_angle_noise_std_deg", "float", "angle sensor white noise (standard deviation)", "deg",
        default=0.0, low=0.0, high=90.0),
    Key("sensor_accel_noise_std_deg_s2", "float", "angular acceleration white noise (standard deviation)",
        "deg/s^2", default=0.0, low=0.0, high=100.0),
    Key("sensor_rate_bias_deg_s", "vector", "rate sensor bias, per axis or one for all", "deg/s",
        default=0.0, lengths=(3,), scalar_ok=True, low=-10.0, high=10.0),
    Key("sensor_angle_bias_deg", "vector", "angle sensor bias, per axis or one for all", "deg",
        default=0.0, lengths=(3,), scalar_ok=True, low=-90.0, high=90.0),
    Key("sensor_delay_ticks", "int", "sensor delay in whole control ticks", default=0, low=0, high=1000,
        why="10 s at 100 Hz; the delay line holds one state per tick"),
    Key("sensor_seed", "int", "seed of the sensor noise generator", default=0, low=0, high=2**32 - 1,
        why="numpy's seed range"),
)

PLANT_SECTION = Section(PLANT_NODE, (
    Key("model", "str", "the spacecraft: a built-in model (chaser, Eq. 18; stack, Eq. 20; ...) or a model "
        "file path, relative to the scenario file or absolute", default="chaser"),
    Key("plant", "choice", "plant kind: the flexible multibody model, or one rigid body with its total inertia",
        default="flexible", choices=PLANT_KINDS),
    Key("hub_model", "choice", "satellite template: hub inertia, rigid (completes Eq. 18/20) or lumped point "
        "masses (Eqs. 21-23)",
        default="rigid", choices=HUB_MODELS),
    Key("inertia", "choice", "beam mass matrix", default="consistent", choices=INERTIA_OPTIONS),
    Key("panel_elements", "int", "satellite template: beam elements of the chaser panel", default=1, low=1, high=50,
        why="without young_modulus only 1, 3 or 5 (Table 1); 50 elements resolve the first panel "
            "modes to 1e-6 and the dense reduction of a panel grows as (6 (n+1))^2"),
    Key("envisat_elements", "int", "satellite template: beam elements of Envisat's panel (stack only)", default=5, low=1, high=50,
        why="as panel_elements"),
    Key("young_modulus", "float", "satellite template: panel Young's modulus", "Pa", low=1e6, high=1e14,
        default_note="the Table 1 value of the element count for the chaser, 1.71e11 for the stack",
        why="from soft rubber (1e6) to 50 times diamond (1e14, a rigid-limit study); outside that the "
            "panel is not a structure or the step cannot resolve it"),
    Key("chaser_panel_mass_kg", "float", "satellite template: chaser panel mass", "kg", default=25.0, low=0.0, high=1e4, low_open=True),
    Key("envisat_panel_mass_kg", "float", "satellite template: Envisat panel mass (stack only)", "kg", default=338.0,
        low=0.0, high=1e5, low_open=True),
    Key("panel_modes", "int", "satellite template: fixed-interface modes kept per panel (0: the full beam model)", default=0,
        low=0, high=20),
    Key("initial_rates_deg_s", "vector", "initial hub body rates", "deg/s", default=[0.0, 0.0, 0.0],
        lengths=(3,), low=-MAX_RATE_DEG_S, high=MAX_RATE_DEG_S, why="see MAX_RATE_DEG_S"),
    Key("dt", "float", "plant integration step", "s", default=1e-3, low=1e-5, high=0.1,
        why="below 10 us a run of minutes takes days of wall time; above 0.1 s no panel mode is resolved"),
    Key("rho_inf", "float", "generalised-alpha spectral radius at infinite frequency", default=0.9,
        low=0.0, high=1.0),
    Key("newton_tol", "float", "Newton tolerance of the integrator", default=1e-8, low=0.0, high=1e-3,
        low_open=True),
    Key("newton_max_iter", "int", "Newton iterations per step at most", default=25, low=1, high=1000),
    Key("jacobian_every", "int", "steps between iteration-matrix updates", default=20, low=1, high=100000),
    Key("duration_s", "float", "run length in simulated time (whole control periods)", "s", default=120.0,
        low=0.0, high=MAX_DURATION_S, low_open=True, why="see MAX_DURATION_S"),
    Key("control_rate_hz", "float", "control rate; must equal controller_node.control_rate_hz", "Hz",
        low=0.0, high=1000.0, low_open=True, default_note="controller_node.control_rate_hz"),
    Key("torque_safety_limit_nm", "float", "the plant's per-axis clip of any torque it receives", "N m",
        default=1000.0, low=0.0, high=1e6, low_open=True),
    Key("divergence_rate_limit_deg_s", "float", "hub rate on any axis that ends the run as diverged", "deg/s",
        default=60.0, low=0.0, high=2 * MAX_RATE_DEG_S, low_open=True),
    Key("settle_pseudo_angles", "bool", "settling criterion: ask for the paper's pseudo-angle criterion (always "
        "judged and reported; asked, it must be met to count as settled)", default=False,
        why="pseudo angles are integrals of the rates, not an attitude: a run can meet them 2 deg off the "
            "target (docs/control.md, success criterion)"),
    Key("settle_rate_tol_deg_s", "float", "settling criterion, pseudo angles: rate error tolerance per axis",
        "deg/s", default=0.01, low=0.0, high=MAX_RATE_DEG_S, low_open=True),
    Key("settle_angle_tol_deg", "float", "settling criterion, pseudo angles: angle error tolerance per axis", "deg",
        default=0.1, low=0.0, high=180.0, low_open=True),
    Key("settle_attitude", "bool", "settling criterion: ask for the true attitude (rotation angle of q_R^-1 q) and "
        "rate error", default=True),
    Key("settle_attitude_tol_deg", "float", "settling criterion, attitude: rotation angle of q_R^-1 q (shortest)",
        "deg", default=0.1, low=0.0, high=180.0, low_open=True,
        why="docking with a tumbling target needs the axes aligned to tenths of a degree"),
    Key("settle_attitude_rate_tol_deg_s", "float", "settling criterion, attitude: norm of omega - C_BR omega_R",
        "deg/s", default=0.01, low=0.0, high=MAX_RATE_DEG_S, low_open=True,
        why="0.01 deg/s over the 60 s hold moves the attitude by at most 0.6 deg"),
    Key("settle_appendages", "bool", "settling criterion: ask for the appendages at rest (flexible plants; a plant "
        "without appendages is not judged on them)", default=True),
    Key("settle_tip_deflection_m", "float", "settling criterion, appendages: largest elastic tip deflection of any "
        "panel", "m", default=0.01, low=0.0, high=100.0, low_open=True,
        why="10 mm turns the 14.2 m Envisat panel's tip by about 0.06 deg in its first mode, below the attitude "
            "tolerance; following the tumbling target bends the chaser panel by 0.15 mm"),
    Key("settle_elastic_energy_j", "float", "settling criterion, appendages: elastic energy of the plant", "J",
        default=1e-3, low=0.0, high=1e9, low_open=True,
        why="a static 10 mm tip deflection of the Envisat panel stores 6e-4 J; the energy also shows modes the "
            "tip does not (torsion)"),
    Key("settle_hold_s", "float", "settling criterion: time every asked part must stay inside, together", "s",
        default=60.0, low=0.0, high=MAX_DURATION_S, low_open=True),
    Key("mode", "choice", "timing mode: lock-step (deterministic) or paced by the wall clock",
        default="lockstep", choices=TIMING_MODES),
    Key("lockstep_timeout_s", "float", "wall time to wait for a tick's torque before it is a fault", "s",
        default=5.0, low=0.0, high=3600.0, low_open=True),
    Key("fault_policy", "choice", "what the plant applies when a tick has no valid torque", default="stop",
        choices=FAULT_POLICIES),
    Key("torque_reliability", "choice", "QoS reliability of the plant's controller/torque reader: either "
        "(two readers) takes a reliable writer's samples reliably (lost ones repaired) and a best-effort "
        "writer's best effort; best_effort takes every writer's samples best effort (a lost sample is a "
        "timeout fault of its tick); reliable matches reliable writers only (best-effort writers never match)",
        default="either", choices=TORQUE_RELIABILITIES),
    Key("intruder_policy", "choice", "what the plant does when a foreign writer appears on controller/torque "
        "(a second one), on its own topics or /clock (a second plant, a spoofer): stop ends the run at once "
        "(exit code 8) naming the endpoint; warn names and counts it and goes on (its samples may be used)",
        default="stop", choices=INTRUDER_POLICIES),
    Key("domain_id", "int", "ROS_DOMAIN_ID of the run (read by the run scripts)", default=0, low=0, high=101,
        why="ROS 2's domain ids that are safe on Linux whatever the participant count (0-101); "
            "the ports of 215-232 allow only a few participants"),
    Key("record_bag", "bool", "whether run_scenario.sh records a bag", default=True),
    Key("bag_dir", "path", "folder of the bag (empty: next to the run output)", default=""),
    # the 3D markers on plant/markers (ffr.report.markers, ffr_ros.markers)
    Key("marker_rate_hz", "float", "rate of the 3D markers (plant/markers), in simulated time", "Hz", default=20.0,
        low=0.0, high=1000.0, low_open=True, why="never faster than the control loop: the plant sends them "
        "at most once per control tick"),
    Key("marker_deflection_scale", "float", "3D markers: exaggeration of the appendages' elastic deflection "
        "(shown in the marker text; the true-scale strip is drawn too)", default=10.0, low=1.0, high=1e6),
    Key("marker_torque_scale_nm", "float", "3D markers: torque drawn as the full length of the torque arrow "
        "(run_scenario.sh sets the controller's torque limit)", "N m", default=50.0, low=0.0, high=1e6,
        low_open=True),
    *SENSOR_KEYS,
    QOS_DEPTH,
    USE_SIM_TIME,
    # set by run_scenario.sh on the node's command line
    Key("report_path", "path", "JSON file for the run report (faults, deadline misses, latency); empty: none",
        default="", node_only=True),
    Key("wait_for_subscribers", "int", "matched subscriptions of plant/state + plant/imu to wait for before tick 0",
        default=1, low=0, high=1000, node_only=True),
    Key("wait_for_torque_publishers", "int", "publishers of controller/torque to wait for before tick 0",
        default=1, low=0, high=1000, node_only=True),
    Key("wait_for_file", "path", "a file that must exist before tick 0 (the recorder writes one when it has "
        "matched every publisher it records); empty: none", default="", node_only=True),
    Key("startup_timeout_s", "float", "wall time to wait for those before giving up", "s", default=30.0,
        low=0.0, high=3600.0, low_open=True, node_only=True),
    Key("max_command_age_s", "float", "real time: oldest command stamp still applied", "s", default=0.05,
        low=0.0, high=10.0, low_open=True, node_only=True),
    Key("external_controller", "bool", "the torque comes from outside the bench (run_scenario.sh "
        "--no-controller): tick 0 waits for a foreign plant/imu reader and a controller/torque writer",
        default=False, node_only=True),
    Key("body_frame_id", "str", "frame id of the hub body frame B in every stamped message",
        default="base_link", node_only=True),
), topic_keys=True, description="the plant: model, integrator, run length, success criterion, sensors, timing")

GUIDANCE_SECTION = Section(GUIDANCE_NODE, (
    Key("profile", "choice", "guidance profile (hold, slew, rate_track and detumbling need no target: any "
        "vehicle)", default="synchronisation", choices=PROFILES),
    Key("target_inertia", "vector", "principal inertia of the tumbling target (3, or a diagonal 3x3 as 9)",
        "kg m^2", lengths=(3, 9), low=0.0, high=1e9, default_note="Envisat's, Eq. 17",
        why="the moments must also satisfy the triangle inequality"),
    Key("target_rates_deg_s", "vector", "initial body rates of the target", "deg/s", default=[3.5, 3.5, 3.5],
        lengths=(3,), low=-MAX_RATE_DEG_S, high=MAX_RATE_DEG_S,
        why="see MAX_RATE_DEG_S; the propagation's step count grows with the rate"),
    Key("initial_attitude_q", "vector", "initial reference attitude quaternion (x, y, z, w), normalised on use "
        "(hold, slew, rate_track: the start assumed until the first state is observed)",
        default=[0.0, 0.0, 0.0, 1.0], lengths=(4,), low=-1e6, high=1e6, why="must not be zero"),
    Key("initial_pseudo_angles_deg", "vector", "initial reference pseudo Euler angles", "deg",
        default=[0.0, 0.0, 0.0], lengths=(3,), low=-1e6, high=1e6),
    Key("commanded_pseudo_angles_deg", "vector", "commanded pseudo Euler angles of a reorientation", "deg",
        lengths=(3,), low=-1e6, high=1e6, default_note="required for the reorientation profiles"),
    Key("slew_target_q", "vector", "slew: commanded attitude quaternion (x, y, z, w) of the body relative to "
        "inertial, normalised on use; reached the short way round", lengths=(4,), low=-1e6, high=1e6,
        default_note="required for profile slew", why="must not be zero"),
    Key("slew_rate_limit_deg_s", "float", "slew: largest rate of the eigen-axis rotation", "deg/s",
        low=0.0, high=MAX_RATE_DEG_S, low_open=True, default_note="required for profile slew",
        why="see MAX_RATE_DEG_S"),
    Key("slew_accel_limit_deg_s2", "float", "slew: largest angular acceleration of the eigen-axis rotation",
        "deg/s^2", low=0.0, high=MAX_ACCEL_DEG_S2, low_open=True, default_note="required for profile slew",
        why="see MAX_ACCEL_DEG_S2: the chaser's 50 N m on 560 kg m^2 gives 5 deg/s^2"),
    Key("rate_profile_deg_s", "vector", "rate_track: body-rate breakpoints [t, wx, wy, wz] flattened into one "
        "list (t in s from the first observed state, first t = 0, increasing; rates in deg/s); linear between "
        "breakpoints, held after the last", "s, deg/s",
        lengths=tuple(range(4, 4 * MAX_RATE_BREAKPOINTS + 1, 4)), low=-MAX_RATE_DEG_S, high=MAX_DURATION_S,
        default_note="required for profile rate_track",
        why=f"a ROS parameter holds no list of rows, so 4 numbers per breakpoint, at most {MAX_RATE_BREAKPOINTS} "
            "breakpoints; the builder checks times in [0, MAX_DURATION_S] and rates within +/-MAX_RATE_DEG_S"),
    Key("angle_reference", "choice", "detumbling: hold the attitude reached, or no angle reference",
        default="hold", choices=("hold", "none")),
    Key("phase_rate_threshold_deg_s", "float", "rate below which a detumbling phase ends", "deg/s",
        default=2.0, low=0.0, high=MAX_RATE_DEG_S, low_open=True),
    Key("reorientation_origin", "choice", "detumbling_reorientation: the commanded rotation (commanded minus "
        "initial pseudo angles) starts where braking ended, the reference following the hub until then (braked), "
        "or the command is absolute from the start (initial: the angles integrated while braking are unwound)",
        default="braked", choices=REORIENTATION_ORIGINS,
        why="after minutes of tumbling the pseudo angles have grown by radians; commanding them back to zero "
            "turns the vehicle through all of them again"),
    Key("propagation_rtol", "float", "relative tolerance of the target propagation", default=1e-12,
        low=0.0, high=1e-3, low_open=True, high_open=True),
    Key("propagation_atol", "float", "absolute tolerance of the target propagation", default=1e-14,
        low=0.0, high=1e-3, low_open=True, high_open=True),
    QOS_DEPTH,
    USE_SIM_TIME,
    Key("wait_for_subscribers", "int", "matched subscriptions of its reference publisher before it answers "
        "(states arriving earlier are held and answered then)", default=0, low=0, high=1000, node_only=True),
    Key("preview_next_tick", "bool", "publish the reference of tick k + 1 on the state of tick k when the "
        "profile's reference depends on time alone (for a controller that pairs state and reference by tick "
        "and stamp, as controller_node does)", default=False, node_only=True),
    Key("control_rate_hz", "float", "control rate: the stamp step of a previewed reference (the plant's)", "Hz",
        default=100.0, low=0.0, high=1000.0, low_open=True, node_only=True),
    Key("last_tick", "int", "the run's last control tick: no reference is previewed past it (-1: not known)",
        default=-1, low=-1, high=2**62, node_only=True),
), topic_keys=True, description="the guidance: the reference profile and the tumbling target")

_GAIN = dict(kind="vector", lengths=(3,), low=0.0, high=1e12, low_open=True,
             default_note="designed from model_inertia, bandwidth and damping (docs/control.md)")
CONTROLLER_SECTION = Section(CONTROLLER_NODE, (
    Key("strategy", "choice", "control strategy (momentum_braking: shaped, momentum-steered detumbling with a "
        "panel-damping rate loop, docs/control.md)", default="rate_then_full_state", choices=STRATEGIES),
    Key("law", "choice", "full-state control law", default="indi", choices=LAWS),
    Key("gain_preset", "choice", "vehicle design point of the gains (inertia, bandwidths, thresholds): the "
        "paper's chaser or stack, or model (the plant model's inertia with the bandwidths, damping and thresholds "
        "given here)", default="chaser", choices=GAIN_PRESETS),
    Key("model_inertia", "vector", "controller's model inertia: 3 principal moments, or a symmetric "
        "positive-definite 3x3 as 9 numbers (row major)", "kg m^2", lengths=(3, 9), low=-1e9, high=1e9,
        default_note="the gain preset's; with gain_preset model the plant model's inertia about the hub (this "
        "key wins when given)"),
    Key("bandwidth_rad_s", "float", "full-state loop natural frequency", "rad/s", low=0.0, high=100.0,
        low_open=True, default_note="the gain preset's; required with gain_preset model"),
    Key("rate_bandwidth_rad_s", "float", "rate loop bandwidth", "rad/s", low=0.0, high=100.0, low_open=True,
        default_note="the gain preset's; required with gain_preset model",
        why="at 100 Hz control a loop above 100 rad/s is not sampled"),
    Key("damping_ratio", "float", "full-state loop damping ratio", low=0.0, high=10.0, low_open=True,
        default_note="the gain preset's; required with gain_preset model"),
    Key(name="pd_kp", description="PD proportional gains (Eq. 27)", unit="N m/rad", **_GAIN),
    Key(name="pd_kd", description="PD derivative gains (Eq. 27)", unit="N m s/rad", **_GAIN),
    Key(name="ndi_kp", description="NDI proportional gains (Eq. 28)", unit="1/s^2", **_GAIN),
    Key(name="ndi_kd", description="NDI derivative gains (Eq. 28)", unit="1/s", **_GAIN),
    Key(name="indi_kp", description="INDI outer-loop gains (Eqs. 33-34)", unit="1/s", **_GAIN),
    Key(name="indi_kd", description="INDI inner-loop gains (Eq. 35)", unit="1/s", **_GAIN),
    Key(name="rate_kr", description="rate-damping gains", unit="N m s/rad", **_GAIN),
    Key("pd_feedforward", "choice", "PD reference feedforward", default="reference", choices=("none", "reference")),
    Key("reference_feedforward", "bool", "NDI/INDI reference feedforward", default=True),
    Key("attitude_error", "choice", "the attitude error the laws act on: quaternion (the true attitude, "
        "2 vec(q_R^-1 q) the short way, reference rates in body axes) or pseudo_angles (the paper's theta - "
        "theta_R, Eq. 24)", default="quaternion", choices=ATTITUDE_ERRORS,
        why="pseudo angles are not an attitude: a law on them can track them while the attitude is 2 deg off "
            "(docs/control.md)"),
    Key("mode_switch", "choice", "strategy rate_then_full_state: one_way (the paper's: full state to the end) or "
        "with_return (back to rate control above return_threshold_deg_s)", default="one_way",
        choices=SWITCH_MODES, why="a switch that returns cycles when the full-state law demands rates above the "
                                  "return threshold"),
    Key("switch_metric", "choice", "rate-error size the mode switch compares", default="max_abs",
        choices=RATE_ERROR_METRICS),
    Key("switch_threshold_deg_s", "float", "rate error below which full-state control starts", "deg/s",
        low=0.0, high=MAX_RATE_DEG_S, low_open=True,
        default_note="the gain preset's; required with gain_preset model and strategy rate_then_full_state"),
    Key("return_threshold_deg_s", "float", "mode_switch with_return: rate error above which rate control returns "
        "(above the switch threshold)", "deg/s", low=0.0, high=MAX_RATE_DEG_S, low_open=True,
        default_note="the gain preset's; required with gain_preset model, strategy rate_then_full_state and "
                     "mode_switch with_return"),
    Key("panel_frequency_hz", "float", "momentum_braking: first panel bending frequency of the vehicle (free "
        "hub; `ffr-sim modes`): one period is the torque ramp until the law has measured the panel's "
        "ring period on the hub rate", "Hz", low=0.0, high=100.0, low_open=True,
        default_note="the stack's 0.0669 Hz with gain_preset stack; required otherwise",
        why="above 100 Hz the 100 Hz control cannot shape the torque for it"),
    Key("panel_clamped_frequency_hz", "float", "momentum_braking: the same panel's frequency with its root "
        "clamped (the zero of torque -> hub rate); with panel_frequency_hz it places the rate loop for panel "
        "damping", "Hz", low=0.0, high=100.0, low_open=True,
        default_note="the stack's 0.0611 Hz with gain_preset stack; required otherwise",
        why="must be below panel_frequency_hz"),
    Key("momentum_steering", "bool", "momentum_braking: steer the momentum through the axis of least inertia "
        "onto a diagonal of the torque box", default=True),
    Key("torque_limit_nm", "vector", "actuator torque limit per body axis, or one for all", "N m", default=50.0,
        lengths=(3,), scalar_ok=True, low=0.0, high=math.inf, low_open=True, allow_inf=True),
    Key("control_rate_hz", "float", "control rate (its period is whole plant steps)", "Hz", default=100.0,
        low=0.0, high=1000.0, low_open=True, why="above 1 kHz the period is shorter than the default plant step"),
    QOS_DEPTH,
    USE_SIM_TIME,
    Key("wait_for_subscribers", "int", "matched subscriptions of its torque + status publishers before it "
        "answers (ticks complete earlier are held and answered then)", default=0, low=0, high=1000,
        node_only=True),
), topic_keys=True, description="the controller: strategy, law, gains, mode switch, actuator limit")

SECTIONS = {s.name: s for s in (PLANT_SECTION, GUIDANCE_SECTION, CONTROLLER_SECTION)}
SENSOR_KEY_NAMES = frozenset(k.name for k in SENSOR_KEYS)


def key(dotted: str) -> Key:
    """The key ``section.name`` (e.g. ``ffr_plant_node.domain_id``).

    Raises:
        KeyError: naming the key and the sections or keys there are.
    """
    section, _, name = dotted.partition(".")
    if section not in SECTIONS:
        raise KeyError(f"{dotted}: no section {section!r}; sections: {', '.join(SECTIONS)}")
    table = SECTIONS[section].by_name
    if name not in table:
        raise KeyError(f"{dotted}: {section} has no key {name!r}")
    return table[name]
