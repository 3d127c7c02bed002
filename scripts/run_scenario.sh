#!/usr/bin/env bash
# Run one scenario through the ROS 2 graph: plant, guidance and controller nodes and the bag
# recorder as separate processes; then summary.json and the plots from the bag.
#
#   scripts/run_scenario.sh PARAMS.yaml [--duration S] [--bag DIR] [--mode lockstep|realtime]
#                           [--no-controller] [--out DIR] [--network] [--startup-timeout S]
#                           [--rt-priority P] [--no-plots]
#
#   --duration S        run length in simulated seconds (default: the file's duration_s)
#   --bag DIR           bag folder (must not exist; default: OUT/bag)
#   --mode M            lockstep (default of the files) or realtime
#   --no-controller     start no controller_node: the loop is open for an external flight
#                       computer that publishes controller/torque (the plant waits for it)
#   --out DIR           output folder (default: runs/<scenario>_<UTC time>)
#   --network           let DDS discovery leave this host (default: localhost only)
#   --startup-timeout S how long the plant waits for its peers (default 30 s)
#   --rt-priority P     run plant, guidance and controller under SCHED_FIFO priority P (1..99,
#                       chrt -f; needs root or an rtprio limit): what a real-time run on a shared
#                       machine needs for steady command latency (the recorder stays normal)
#   --no-plots          summary.json and timeseries.npz without the PNG plots
#
# DDS traffic stays on this host and on the file's ffr_plant_node.domain_id unless --network
# is given. Ctrl-C (or SIGTERM, SIGHUP) at any time, start-up included, stops the plant after its
# current tick, then the other nodes, then the recorder, which closes the bag; the summary is made
# from what was recorded (a second Ctrl-C does not stop the summary). Every node is watched: one
# that ends during the run, a recorder that dies or falls behind, a full disk, each ends the run
# the way docs/faults.md says, and a bag the recorder could not close is recovered.
# Exit codes (docs/faults.md):
#   0  the run ended (completed or diverged: see summary.json) and every message is in the bag
#   2  bad parameter file or argument
#   3  stopped by the fault policy stop
#   4  peers never came (startup timeout)
#   5  record incomplete: the recorder died, failed or fell behind (summary.json names the topics)
#   6  a node of the run ended unexpectedly (plant, guidance or controller killed or crashed)
#   7  disk: too little free space for the bag at start, or the disk filled during the run
#   8  an intruder stopped the run: a foreign writer on the bench's topics (summary.json names it)
#   129/130/143  interrupted by SIGHUP/SIGINT/SIGTERM
set -u

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${FFR_VENV:-$ROOT/.venv}"
PY="$VENV/bin/python"

# Signals are taken from the first line on: one that comes during start-up ends the run as one
# that comes later does (set here, before anything is started).
STOP_SIGNAL=""
declare -A PIDS=()
on_signal() {
  [ -n "$STOP_SIGNAL" ] || echo "run_scenario.sh: SIG$1: stopping the run" >&2
  STOP_SIGNAL="$1"
  if [ -n "${PIDS[plant]:-}" ]; then kill -INT "${PIDS[plant]}" 2>/dev/null; fi
}
trap 'on_signal INT' INT
trap 'on_signal TERM' TERM
trap 'on_signal HUP' HUP
signal_code() { case "$1" in INT) echo 130 ;; TERM) echo 143 ;; HUP) echo 129 ;; *) echo 1 ;; esac; }
# Called between start-up steps: a signal during start-up stops what was started and exits.
stop_if_signalled() {
  [ -n "$STOP_SIGNAL" ] || return 0
  echo "run_scenario.sh: interrupted during start-up (SIG$STOP_SIGNAL)" >&2
  exit "$(signal_code "$STOP_SIGNAL")"
}

usage() { sed -n '2,/^[^#]/{/^#/p}' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }

PARAMS=""; DURATION=""; BAG=""; MODE=""; CONTROLLER=1; OUT=""; NETWORK=0; STARTUP_TIMEOUT=30.0; RT_PRIORITY=""; PLOTS=1
while [ $# -gt 0 ]; do
  case "$1" in
    --duration) DURATION="${2:?--duration needs seconds}"; shift 2 ;;
    --bag) BAG="${2:?--bag needs a folder}"; shift 2 ;;
    --mode) MODE="${2:?--mode needs lockstep or realtime}"; shift 2 ;;
    --no-controller) CONTROLLER=0; shift ;;
    --out) OUT="${2:?--out needs a folder}"; shift 2 ;;
    --network) NETWORK=1; shift ;;
    --no-plots) PLOTS=0; shift ;;
    --startup-timeout) STARTUP_TIMEOUT="${2:?--startup-timeout needs seconds}"; shift 2 ;;
    --rt-priority) RT_PRIORITY="${2:?--rt-priority needs a priority 1..99}"; shift 2 ;;
    -h|--help) usage ;;
    -*) echo "run_scenario.sh: unknown option $1" >&2; usage ;;
    *) [ -z "$PARAMS" ] || { echo "run_scenario.sh: one parameter file only (got $PARAMS and $1)" >&2; exit 2; }
       PARAMS="$1"; shift ;;
  esac
done
[ -n "$PARAMS" ] || usage
[ -f "$PARAMS" ] || { echo "run_scenario.sh: parameter file $PARAMS not found" >&2; exit 2; }
# Option values are checked with the scenario keys' own rules (src/ffr/schema, docs/parameters.md).
check_value() {  # option key value
  local msg
  msg="$(env -u _ROS_WHEELS_BOOTSTRAP_COMPLETE "$PY" -m ffr.schema check-value "$2" "$3" 2>&1)" || {
    echo "run_scenario.sh: $1: $msg" >&2; exit 2; }
}
[ -x "$PY" ] || { echo "run_scenario.sh: $PY missing; run make venv" >&2; exit 2; }
[ -z "$MODE" ] || check_value --mode ffr_plant_node.mode "$MODE"
[ -z "$DURATION" ] || check_value --duration ffr_plant_node.duration_s "$DURATION"
check_value --startup-timeout ffr_plant_node.startup_timeout_s "$STARTUP_TIMEOUT"
LOOP_PREFIX=()
if [ -n "$RT_PRIORITY" ]; then
  case "$RT_PRIORITY" in *[!0-9]*) RT_OK=0 ;; *) RT_OK=$([ "$RT_PRIORITY" -ge 1 ] && [ "$RT_PRIORITY" -le 99 ] && echo 1 || echo 0) ;; esac
  [ "$RT_OK" = 1 ] || { echo "run_scenario.sh: --rt-priority $RT_PRIORITY; allowed: an integer 1..99" >&2; exit 2; }
  chrt -f "$RT_PRIORITY" true 2>/dev/null || {
    echo "run_scenario.sh: --rt-priority $RT_PRIORITY: SCHED_FIFO not permitted here (needs root, CAP_SYS_NICE or an rtprio limit in /etc/security/limits.conf)" >&2
    exit 2; }
  LOOP_PREFIX=(chrt -f "$RT_PRIORITY")
fi
[ -x "$VENV/bin/ffr_plant_node" ] || { echo "run_scenario.sh: $VENV/bin/ffr_plant_node missing; run make venv" >&2; exit 2; }

NAME="$(basename "$PARAMS")"; NAME="${NAME%.*}"
[ -n "$OUT" ] || OUT="$ROOT/runs/${NAME}_$(date -u +%Y%m%dT%H%M%SZ)"
mkdir -p "$OUT/logs/published" || exit 2
OUT="$(cd "$OUT" && pwd)"
: > "$OUT/logs/pids"
RUN_PARAMS="$OUT/$NAME.yaml"
stop_if_signalled

# The run's own parameter file (overrides applied), checked as a whole by the batch runner's code;
# the bag folder named (exit 2 if it exists) and the run's expected bag size checked against its
# file system's free space (exit 7): one Python start-up for all of it.
start_args=()
[ -n "$DURATION" ] && start_args+=(--duration "$DURATION")
[ -n "$MODE" ] && start_args+=(--mode "$MODE")
[ -n "$BAG" ] && start_args+=(--bag "$BAG")
INFO="$("$PY" -m ffr_bag.run_support start "$PARAMS" "$RUN_PARAMS" --out "$OUT" --name "$NAME" "${start_args[@]}")" || {
  rc=$?; [ "$rc" = 7 ] && exit 7; exit 2; }
eval "$INFO"
RECORD=1
[ "$FFR_RECORD_BAG" = true ] || RECORD=0
stop_if_signalled

# shellcheck source=ros_env.sh
source "$ROOT/scripts/ros_env.sh" "$FFR_DOMAIN_ID" || exit 2
if [ "$NETWORK" = 1 ]; then export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET; fi
export ROS_LOG_DIR="$OUT/logs/ros"
# Never join a bench already running on this domain (ffr_ros.intruders: exit 2 naming it).
"$PY" -m ffr_ros.intruders check-domain || exit 2
export PYTHONUNBUFFERED=1
# Every node stops (SIGTERM from the kernel) when this script dies, even by SIGKILL: the
# recorder then closes its bag (ffr_ros.node_process.stop_with_parent).
export FFR_STOP_WITH_PARENT=1 FFR_PARENT_PID=$$
# Each node counts what it publishes per topic (ffr_ros.node_process.PublicationCounter): the
# summary compares the bag with it.
export FFR_PUBLISHED_DIR="$OUT/logs/published"

start() {  # name argv...: own session, so a terminal's Ctrl-C reaches this script alone
  local name="$1"; shift
  setsid "$@" >"$OUT/logs/$name.log" 2>&1 < /dev/null &
  PIDS[$name]=$!
  echo "$name=$!" >> "$OUT/logs/pids"
}
alive() { [ -n "${PIDS[$1]:-}" ] && kill -0 "${PIDS[$1]}" 2>/dev/null; }
describe_rc() {  # exit status -> words
  if [ "$1" -gt 128 ]; then echo "killed by SIG$(kill -l $(($1 - 128)) 2>/dev/null || echo $(($1 - 128)))"
  else echo "exit code $1"; fi
}
declare -A RC=()
reap() {  # name: collect the exit status of a node that has ended
  local name="$1"
  wait "${PIDS[$name]}" 2>/dev/null; RC[$name]=$?
  unset "PIDS[$name]"
}
stop_process() {  # name: SIGINT (again every second: a node still importing ignores it), SIGKILL after 10 s
  local name="$1" pid="${PIDS[$1]:-}"
  [ -n "$pid" ] || return 0
  local i=0
  while kill -0 "$pid" 2>/dev/null && [ $i -lt 100 ]; do
    [ $((i % 10)) -eq 0 ] && kill -INT "$pid" 2>/dev/null
    sleep 0.1; i=$((i + 1))
  done
  if kill -0 "$pid" 2>/dev/null; then
    echo "run_scenario.sh: $name did not stop on SIGINT; killing it" >&2
    kill -KILL "$pid" 2>/dev/null
  fi
  reap "$name"
}
cleanup() { for name in "${!PIDS[@]}"; do stop_process "$name"; done; }
trap cleanup EXIT

TOPICS="[/clock, plant/state, plant/imu, plant/energy, plant/panels, plant/applied_torque, guidance/reference, controller/torque, controller/status, plant/true_state, plant/outcome, plant/markers]"
TYPES="[rosgraph_msgs/msg/Clock, ffr_msgs/msg/PlantState, sensor_msgs/msg/Imu, ffr_msgs/msg/Energy, ffr_msgs/msg/PanelStates, geometry_msgs/msg/Vector3Stamped, ffr_msgs/msg/Reference, geometry_msgs/msg/Vector3Stamped, ffr_msgs/msg/ControllerStatus, ffr_msgs/msg/PlantState, diagnostic_msgs/msg/DiagnosticStatus, visualization_msgs/msg/MarkerArray]"
# The recorder writes READY once each topic has a matched publisher; the plant starts tick 0 only
# then, so nothing published by any node (ours or a flight computer) is missed by the bag.
# plant/true_state has a publisher only when the file's sensor model is not ideal (plant/state
# is then the measurement); with ideal sensors nobody publishes it, so it is not waited for.
READY_TOPICS="[/clock, plant/state, plant/imu, plant/energy, plant/panels, plant/applied_torque, plant/outcome, plant/markers, guidance/reference, controller/torque$([ "$CONTROLLER" = 1 ] && echo ', controller/status')$([ "$FFR_SENSOR_IDEAL" = true ] || echo ', plant/true_state')]"
READY="$OUT/logs/recorder.ready"
SUBSCRIBERS=1  # guidance_node on plant/state
PLANT_WAIT=()
if [ "$RECORD" = 1 ]; then
  start recorder "$VENV/bin/ffr_recorder" --ros-args -p "bag_path:=$BAG" -p "topics:=$TOPICS" \
    -p "topic_types:=$TYPES" -p timestamp_source:=header -p "ready_file:=$READY" -p "ready_topics:=$READY_TOPICS" \
    -p "stats_file:=$OUT/logs/recorder_stats.json"
  SUBSCRIBERS=$((SUBSCRIBERS + 2))  # plant/state and plant/imu
  PLANT_WAIT=(-p "wait_for_file:=$READY")
fi
# Guidance and controller answer only once their readers are matched (a sample published
# before a reliable reader is matched never reaches it): reference -> controller + recorder,
# torque -> plant + recorder, status -> recorder; the reference also -> plant (the 3D markers' ghost axes).
# With our controller (it pairs state and reference by tick and stamp) the guidance publishes
# the next tick's reference ahead where its profile depends on time alone: the loop is then
# plant -> controller -> plant. An external flight computer gets each reference with its state.
PREVIEW=$([ "$CONTROLLER" = 1 ] && echo true || echo false)
stop_if_signalled
start guidance "${LOOP_PREFIX[@]}" "$VENV/bin/guidance_node" --ros-args --params-file "$RUN_PARAMS" \
  -p "wait_for_subscribers:=$((CONTROLLER + RECORD + 1))" -p "preview_next_tick:=$PREVIEW" \
  -p "control_rate_hz:=$FFR_CONTROL_RATE_HZ" -p "last_tick:=$FFR_LAST_TICK"
if [ "$CONTROLLER" = 1 ]; then
  start controller "${LOOP_PREFIX[@]}" "$VENV/bin/controller_node" --ros-args --params-file "$RUN_PARAMS" \
    -p "wait_for_subscribers:=$((1 + 2 * RECORD))"
  SUBSCRIBERS=$((SUBSCRIBERS + 1))
fi
stop_if_signalled
start plant "${LOOP_PREFIX[@]}" "$VENV/bin/ffr_plant_node" --ros-args --params-file "$RUN_PARAMS" \
  -p "control_rate_hz:=$FFR_CONTROL_RATE_HZ" -p "report_path:=$OUT/plant_report.json" \
  -p "wait_for_subscribers:=$SUBSCRIBERS" -p wait_for_torque_publishers:=1 \
  -p "startup_timeout_s:=$STARTUP_TIMEOUT" -p "external_controller:=$([ "$CONTROLLER" = 1 ] && echo false || echo true)" \
  -p "marker_torque_scale_nm:=$FFR_TORQUE_LIMIT_NM" "${PLANT_WAIT[@]}"

echo "run_scenario.sh: $NAME, $FFR_MODE, ${FFR_DURATION_S} s, ROS_DOMAIN_ID=$ROS_DOMAIN_ID" \
  "($ROS_AUTOMATIC_DISCOVERY_RANGE discovery)$([ "$CONTROLLER" = 1 ] || echo ', no controller: waiting for controller/torque from outside')"

# Supervision: every node is watched while the plant runs. A stop signal is passed on to the plant
# again each second (a node still importing its modules ignores SIGINT: bash starts background
# processes with SIGINT ignored until the node installs its own handler). A recorder that ends
# stops the run (nothing more would be recorded); guidance or controller that end leave the
# missing commands to the plant's fault policy, and the run is reported as a lost node.
LOST=()        # "name (how)" of each node that ended while the run needed it
RECORDER_GONE=""
REFUSED=0
last_forward=$SECONDS
while alive plant; do
  if [ -n "$STOP_SIGNAL" ] && [ $SECONDS -ne $last_forward ]; then
    kill -INT "${PIDS[plant]}" 2>/dev/null; last_forward=$SECONDS
  fi
  for name in recorder guidance controller; do
    if [ -n "${PIDS[$name]:-}" ] && ! alive "$name"; then
      reap "$name"
      how="$(describe_rc "${RC[$name]}")"
      if [ "$name" = recorder ]; then
        RECORDER_GONE="$how"
        echo "run_scenario.sh: the recorder ended during the run ($how); stopping the run" >&2
        tail -n 3 "$OUT/logs/recorder.log" >&2
        kill -INT "${PIDS[plant]}" 2>/dev/null
      elif [ "${RC[$name]}" -eq 2 ]; then
        REFUSED=1  # a bad parameter: its log says which
        echo "run_scenario.sh: $name refused its parameters; stopping the run:" >&2; tail -n 5 "$OUT/logs/$name.log" >&2
        kill -INT "${PIDS[plant]}" 2>/dev/null
      else
        LOST+=("$name $how")
        echo "run_scenario.sh: $name ended during the run ($how); the plant's fault policy handles the missing commands" >&2
      fi
    fi
  done
  sleep 0.2
done
reap plant
PLANT_RC=${RC[plant]}
if [ $PLANT_RC -ne 0 ]; then
  echo "run_scenario.sh: plant exited with $PLANT_RC:" >&2; tail -n 5 "$OUT/logs/plant.log" >&2
  case $PLANT_RC in 2|3|4|8) ;; *) LOST+=("plant $(describe_rc $PLANT_RC)") ;; esac
fi
# Failed nodes at start (exit 2: bad parameters) say why in their logs.
for name in guidance controller; do
  if [ -n "${PIDS[$name]:-}" ] && ! alive "$name"; then
    reap "$name"
    [ "${RC[$name]}" -eq 0 ] || { echo "run_scenario.sh: $name exited with ${RC[$name]}:" >&2; tail -n 5 "$OUT/logs/$name.log" >&2
                                  [ "${RC[$name]}" -eq 2 ] || LOST+=("$name $(describe_rc "${RC[$name]}")"); }
  fi
done
# Controller and guidance together (each waits for the recorder to acknowledge its last
# samples before it exits), then the recorder.
for name in controller guidance; do
  [ -n "${PIDS[$name]:-}" ] && kill -INT "${PIDS[$name]}" 2>/dev/null
done
stop_process controller
stop_process guidance
if [ -n "${PIDS[recorder]:-}" ]; then
  stop_process recorder
  case "${RC[recorder]}" in
    0) ;;
    *) RECORDER_GONE="$(describe_rc "${RC[recorder]}")" ;;
  esac
fi
# From here on a signal does not stop the summary (it is noted, and ends the script's code).
SECOND_SIGNAL=""
trap 'SECOND_SIGNAL=INT; [ -n "$STOP_SIGNAL" ] || STOP_SIGNAL=INT' INT
trap 'SECOND_SIGNAL=TERM; [ -n "$STOP_SIGNAL" ] || STOP_SIGNAL=TERM' TERM
trap 'SECOND_SIGNAL=HUP; [ -n "$STOP_SIGNAL" ] || STOP_SIGNAL=HUP' HUP
in_background() {  # argv...: run it where the script's signals do not reach it, wait for it
  "$@" &
  local pid=$! rc
  while :; do wait "$pid"; rc=$?; kill -0 "$pid" 2>/dev/null || break; done
  return $rc
}

DISK_FULL=0
[ "${RC[recorder]:-0}" = 7 ] && DISK_FULL=1
SUMMARY_RC=0
if [ "$RECORD" = 1 ]; then
  # A bag the recorder did not close (killed, or a full disk) is finished here: complete chunks kept.
  if [ -d "$BAG" ] && ! in_background "$PY" -m ffr.bagfile.recovery --check "$BAG"; then
    echo "run_scenario.sh: the recorder did not close the bag; recovering it:" >&2
    in_background "$PY" -m ffr.bagfile.recovery "$BAG" >&2 || echo "run_scenario.sh: the bag could not be recovered" >&2
  fi
  summary_args=(--bag "$BAG" --params "$RUN_PARAMS" --out "$OUT" --report "$OUT/plant_report.json"
                --published "$OUT/logs/published" --recorder-stats "$OUT/logs/recorder_stats.json")
  [ -n "$STOP_SIGNAL" ] && summary_args+=(--interrupted "SIG$STOP_SIGNAL")
  [ "$PLOTS" = 1 ] || summary_args+=(--no-plots)
  [ -n "$RECORDER_GONE" ] && summary_args+=(--recorder-lost "$RECORDER_GONE")
  for lost in "${LOST[@]}"; do summary_args+=(--node-lost "$lost"); done
  if [ -f "$BAG/metadata.yaml" ]; then
    in_background "$PY" -m ffr_bag.run_support summarise "${summary_args[@]}" || SUMMARY_RC=$?
  else
    echo "run_scenario.sh: no bag at $BAG: no summary" >&2; SUMMARY_RC=5
  fi
  [ $SUMMARY_RC -eq 7 ] && DISK_FULL=1
fi
[ -n "$SECOND_SIGNAL" ] && echo "run_scenario.sh: SIG$SECOND_SIGNAL during the summary: the summary was finished first" >&2
echo "run_scenario.sh: outputs in $OUT"
[ "$RECORD" = 1 ] && echo "  bag:        $BAG"
echo "  parameters: $RUN_PARAMS"
[ -f "$OUT/summary.json" ] && echo "  summary:    $OUT/summary.json"
ls "$OUT"/*.png >/dev/null 2>&1 && echo "  plots:      $(cd "$OUT" && ls *.png | tr '\n' ' ')"
[ -f "$OUT/report.html" ] && echo "  report:     $OUT/report.html (open in a browser; the bag in Foxglove with $OUT/foxglove_layout.json)"
echo "  logs:       $OUT/logs"

# One exit code, the first that applies (the table in the header and in docs/faults.md).
[ -n "$STOP_SIGNAL" ] && exit "$(signal_code "$STOP_SIGNAL")"
[ $REFUSED = 1 ] && exit 2
if [ $DISK_FULL = 1 ]; then echo "run_scenario.sh: the disk filled during the run (exit 7)" >&2; exit 7; fi
if [ ${#LOST[@]} -gt 0 ]; then echo "run_scenario.sh: lost during the run: ${LOST[*]} (exit 6)" >&2; exit 6; fi
case $PLANT_RC in 0) ;; 2|3|4|8) exit $PLANT_RC ;; *) exit 6 ;; esac
if [ -n "$RECORDER_GONE" ] || [ $SUMMARY_RC -ne 0 ]; then
  echo "run_scenario.sh: the record is incomplete (exit 5)$([ -n "$RECORDER_GONE" ] && echo ": recorder $RECORDER_GONE")" >&2
  exit 5
fi
exit 0
