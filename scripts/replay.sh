#!/usr/bin/env bash
# Publish a recorded bag back on its topics, with its timing and /clock:
#
#   scripts/replay.sh BAG [--rate R] [--topics T ...] [--compare controller/torque]
#                         [--report FILE] [--domain-id N] [--network]
#
#   --rate R         time scale (1: recorded pace, 2: twice as fast, 0: as fast as possible)
#   --topics T ...   replay only these topics
#   --compare TOPIC  do not replay TOPIC (nor controller/status); after the replay, report how a
#                    running controller's output on TOPIC differs from the recorded one
#   --report FILE    write that comparison as JSON
#   --domain-id N    ROS_DOMAIN_ID (default: the domain_id of the parameter file beside the bag,
#                    else 0)
#   --network        let DDS discovery leave this host (default: localhost only)
#
# Example: drive a new controller build by a recorded plant and compare its torques:
#   source scripts/ros_env.sh 7; controller_node --ros-args --params-file runs/x/scenario.yaml &
#   scripts/replay.sh runs/x/bag --domain-id 7 --compare controller/torque
set -u
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${FFR_VENV:-$ROOT/.venv}"

[ $# -ge 1 ] || { sed -n '2,19p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
BAG=""; DOMAIN=""; NETWORK=0; ARGS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --domain-id) DOMAIN="${2:?--domain-id needs a number}"; shift 2 ;;
    --network) NETWORK=1; shift ;;
    -h|--help) sed -n '2,19p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --*) ARGS+=("$1"); shift
         while [ $# -gt 0 ] && [ "${1#--}" = "$1" ]; do ARGS+=("$1"); shift; done ;;
    *) [ -z "$BAG" ] || { echo "replay.sh: one bag only (got $BAG and $1)" >&2; exit 2; }
       BAG="$1"; shift ;;
  esac
done
[ -n "$BAG" ] || { echo "replay.sh: no bag given" >&2; exit 2; }
if [ -z "$DOMAIN" ]; then
  DOMAIN=0
  for params in "$(dirname "$BAG")"/*.yaml; do
    [ -f "$params" ] || continue
    if INFO="$("$VENV/bin/python" -m ffr_bag.run_support check "$params" 2>/dev/null)"; then
      eval "$INFO"; DOMAIN="$FFR_DOMAIN_ID"; break
    fi
  done
fi
# shellcheck source=ros_env.sh
source "$ROOT/scripts/ros_env.sh" "$DOMAIN" || exit 2
if [ "$NETWORK" = 1 ]; then export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET; fi
exec "$VENV/bin/ffr_replay" "$BAG" "${ARGS[@]}"
