#!/usr/bin/env bash
# Run one scenario through the ROS 2 graph: plant, guidance and controller nodes and the bag
# recorder as separate processes; then summary.json and the plots from the bag.
#
#   scripts/run_scenario.sh PARAMS.yaml [--duration S] [--bag DIR] [--mode lockstep|realtime]
#                           [--no-controller] [--out DIR] [--network] [--startup-timeout S]
#                           [--rt-priority P]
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
#
# DDS traffic stays on this host and on the file's ffr_plant_node.domain_id unless --network
# is given. Ctrl-C (or SIGTERM) at any time stops the plant after its current tick, then the
# other nodes, then the recorder, which closes the bag; the summary is made from what was
# recorded. Exit code: the plant's (0 run ended, 3 stopped by the fault policy, 4 peers never
# came), 2 for a bad parameter file or argument, 130/143 when interrupted.
set -u

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${FFR_VENV:-$ROOT/.venv}"
PY="$VENV/bin/python"

usage() { sed -n '2,/^[^#]/{/^#/p}' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }

PARAMS=""; DURATION=""; BAG=""; MODE=""; CONTROLLER=1; OUT=""; NETWORK=0; STARTUP_TIMEOUT=30.0; RT_PRIORITY=""
while [ $# -gt 0 ]; do
  case "$1" in
    --duration) DURATION="${2:?--duration needs seconds}"; shift 2 ;;
    --bag) BAG="${2:?--bag needs a folder}"; shift 2 ;;
    --mode) MODE="${2:?--mode needs lockstep or realtime}"; shift 2 ;;
    --no-controller) CONTROLLER=0; shift ;;
    --out) OUT="${2:?--out needs a folder}"; shift 2 ;;
    --network) NETWORK=1; shift ;;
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
mkdir -p "$OUT/logs" || exit 2
OUT="$(cd "$OUT" && pwd)"
: > "$OUT/logs/pids"
RUN_PARAMS="$OUT/$NAME.yaml"

# The run's own parameter file (overrides applied), checked as a whole by the batch runner's code.
prepare_args=()
[ -n "$DURATION" ] && prepare_args+=(--duration "$DURATION")
[ -n "$MODE" ] && prepare_args+=(--mode "$MODE")
"$PY" -m ffr_bag.run_support prepare "$PARAMS" "$RUN_PARAMS" "${prepare_args[@]}" || exit 2
INFO="$("$PY" -m ffr_bag.run_support check "$RUN_PARAMS")" || exit 2
eval "$INFO"

[ -n "$BAG" ] || { if [ -n "$FFR_BAG_DIR" ]; then BAG="$FFR_BAG_DIR/${NAME}_$(basename "$OUT")"; else BAG="$OUT/bag"; fi; }
RECORD=1
[ "$FFR_RECORD_BAG" = true ] || RECORD=0
if [ "$RECORD" = 1 ] && [ -e "$BAG" ]; then echo "run_scenario.sh: bag folder $BAG exists already" >&2; exit 2; fi

# shellcheck source=ros_env.sh
source "$ROOT/scripts/ros_env.sh" "$FFR_DOMAIN_ID" || exit 2
if [ "$NETWORK" = 1 ]; then export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET; fi
export ROS_LOG_DIR="$OUT/logs/ros"
export PYTHONUNBUFFERED=1
# Every node stops (SIGTERM from the kernel) when this script dies, even by SIGKILL: the
# recorder then closes its bag (ffr_ros.node_process.stop_with_parent).
export FFR_STOP_WITH_PARENT=1 FFR_PARENT_PID=$$

declare -A PIDS=()
start() {  # name argv...: own session, so a terminal's Ctrl-C reaches this script alone
  local name="$1"; shift
  setsid "$@" >"$OUT/logs/$name.log" 2>&1 < /dev/null &
  PIDS[$name]=$!
  echo "$name=$!" >> "$OUT/logs/pids"
}
stop_process() {  # name: SIGINT, then SIGKILL after 10 s
  local name="$1" pid="${PIDS[$1]:-}"
  [ -n "$pid" ] || return 0
  kill -INT "$pid" 2>/dev/null
  local i=0
  while kill -0 "$pid" 2>/dev/null && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
  if kill -0 "$pid" 2>/dev/null; then
    echo "run_scenario.sh: $name did not stop on SIGINT; killing it" >&2
    kill -KILL "$pid" 2>/dev/null
  fi
  wait "$pid" 2>/dev/null
  unset "PIDS[$name]"
}
STOP_SIGNAL=""
on_signal() {
  STOP_SIGNAL="$1"
  if [ -n "${PIDS[plant]:-}" ]; then kill -INT "${PIDS[plant]}" 2>/dev/null; fi
}
trap 'on_signal INT' INT
trap 'on_signal TERM' TERM
cleanup() { for name in "${!PIDS[@]}"; do stop_process "$name"; done; }
trap cleanup EXIT

TOPICS="[/clock, plant/state, plant/imu, plant/energy, plant/panels, plant/applied_torque, guidance/reference, controller/torque, controller/status, plant/true_state, plant/markers]"
TYPES="[rosgraph_msgs/msg/Clock, ffr_msgs/msg/PlantState, sensor_msgs/msg/Imu, ffr_msgs/msg/Energy, ffr_msgs/msg/PanelStates, geometry_msgs/msg/Vector3Stamped, ffr_msgs/msg/Reference, geometry_msgs/msg/Vector3Stamped, ffr_msgs/msg/ControllerStatus, ffr_msgs/msg/PlantState, visualization_msgs/msg/MarkerArray]"
# The recorder writes READY once each topic has a matched publisher; the plant starts tick 0 only
# then, so nothing published by any node (ours or a flight computer) is missed by the bag.
# plant/true_state has a publisher only when the file's sensor model is not ideal (plant/state
# is then the measurement); with ideal sensors nobody publishes it, so it is not waited for.
READY_TOPICS="[/clock, plant/state, plant/imu, plant/energy, plant/panels, plant/applied_torque, plant/markers, guidance/reference, controller/torque$([ "$CONTROLLER" = 1 ] && echo ', controller/status')$([ "$FFR_SENSOR_IDEAL" = true ] || echo ', plant/true_state')]"
READY="$OUT/logs/recorder.ready"
SUBSCRIBERS=1  # guidance_node on plant/state
PLANT_WAIT=()
if [ "$RECORD" = 1 ]; then
  start recorder "$VENV/bin/ffr_recorder" --ros-args -p "bag_path:=$BAG" -p "topics:=$TOPICS" \
    -p "topic_types:=$TYPES" -p timestamp_source:=header -p "ready_file:=$READY" -p "ready_topics:=$READY_TOPICS"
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
start guidance "${LOOP_PREFIX[@]}" "$VENV/bin/guidance_node" --ros-args --params-file "$RUN_PARAMS" \
  -p "wait_for_subscribers:=$((CONTROLLER + RECORD + 1))" -p "preview_next_tick:=$PREVIEW" \
  -p "control_rate_hz:=$FFR_CONTROL_RATE_HZ" -p "last_tick:=$FFR_LAST_TICK"
if [ "$CONTROLLER" = 1 ]; then
  start controller "${LOOP_PREFIX[@]}" "$VENV/bin/controller_node" --ros-args --params-file "$RUN_PARAMS" \
    -p "wait_for_subscribers:=$((1 + 2 * RECORD))"
  SUBSCRIBERS=$((SUBSCRIBERS + 1))
fi
start plant "${LOOP_PREFIX[@]}" "$VENV/bin/ffr_plant_node" --ros-args --params-file "$RUN_PARAMS" \
  -p "control_rate_hz:=$FFR_CONTROL_RATE_HZ" -p "report_path:=$OUT/plant_report.json" \
  -p "wait_for_subscribers:=$SUBSCRIBERS" -p wait_for_torque_publishers:=1 \
  -p "startup_timeout_s:=$STARTUP_TIMEOUT" -p "marker_torque_scale_nm:=$FFR_TORQUE_LIMIT_NM" "${PLANT_WAIT[@]}"

echo "run_scenario.sh: $NAME, $FFR_MODE, ${FFR_DURATION_S} s, ROS_DOMAIN_ID=$ROS_DOMAIN_ID" \
  "($ROS_AUTOMATIC_DISCOVERY_RANGE discovery)$([ "$CONTROLLER" = 1 ] || echo ', no controller: waiting for controller/torque from outside')"

# wait returns early when a trapped signal arrives; the plant is then asked to stop and waited for.
PLANT_RC=0
while :; do
  wait "${PIDS[plant]}"; PLANT_RC=$?
  kill -0 "${PIDS[plant]}" 2>/dev/null || break
done
unset "PIDS[plant]"
# Failed nodes at start (exit 2: bad parameters) say why in their logs.
for name in guidance controller; do
  pid="${PIDS[$name]:-}"
  if [ -n "$pid" ] && ! kill -0 "$pid" 2>/dev/null; then
    wait "$pid"; rc=$?
    [ $rc -eq 0 ] || { echo "run_scenario.sh: $name exited with $rc:" >&2; tail -n 5 "$OUT/logs/$name.log" >&2; }
    unset "PIDS[$name]"
  fi
done
if [ $PLANT_RC -ne 0 ]; then
  echo "run_scenario.sh: plant exited with $PLANT_RC:" >&2; tail -n 5 "$OUT/logs/plant.log" >&2
fi
# Controller and guidance together (each waits for the recorder to acknowledge its last
# samples before it exits), then the recorder.
for name in controller guidance; do
  [ -n "${PIDS[$name]:-}" ] && kill -INT "${PIDS[$name]}" 2>/dev/null
done
stop_process controller
stop_process guidance
stop_process recorder
trap - INT TERM

SUMMARY_RC=0
if [ "$RECORD" = 1 ] && [ -f "$BAG/metadata.yaml" ]; then
  "$PY" -m ffr_bag.run_support summarise --bag "$BAG" --params "$RUN_PARAMS" --out "$OUT" \
    --report "$OUT/plant_report.json" || SUMMARY_RC=$?
fi
echo "run_scenario.sh: outputs in $OUT"
[ "$RECORD" = 1 ] && echo "  bag:        $BAG"
echo "  parameters: $RUN_PARAMS"
[ -f "$OUT/summary.json" ] && echo "  summary:    $OUT/summary.json"
ls "$OUT"/*.png >/dev/null 2>&1 && echo "  plots:      $(cd "$OUT" && ls *.png | tr '\n' ' ')"
[ -f "$OUT/report.html" ] && echo "  report:     $OUT/report.html (open in a browser; the bag in Foxglove with $OUT/foxglove_layout.json)"
echo "  logs:       $OUT/logs"

case "$STOP_SIGNAL" in INT) exit 130 ;; TERM) exit 143 ;; esac
[ $PLANT_RC -ne 0 ] && exit $PLANT_RC
exit $SUMMARY_RC
