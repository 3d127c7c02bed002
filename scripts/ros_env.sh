# Source this file to set up a shell for running the bench's ROS 2 nodes from the project venv:
#   source scripts/ros_env.sh [DOMAIN_ID]
# DOMAIN_ID (default 0) keeps concurrent runs apart; it is checked with the same rule as a
# scenario file's ffr_plant_node.domain_id (src/ffr/schema, docs/parameters.md). DDS traffic
# stays on this host, float fields are type-checked on assignment (unchecked, an int assigned to a
# float64 field is sent as garbage), and the middleware is Fast DDS, the one the venv's wheels ship
# (reliable writers heartbeat every 100 ms: config/fastdds/bench.xml).

_ffr_domain="${1:-0}"
_ffr_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_ffr_py="${FFR_VENV:-$_ffr_root/.venv}/bin/python"
if [ ! -x "$_ffr_py" ]; then
  echo "ros_env.sh: $_ffr_py missing; run make venv" >&2
  unset _ffr_domain _ffr_root _ffr_py
  return 1 2>/dev/null || exit 1
fi
if ! _ffr_checked="$(env -u _ROS_WHEELS_BOOTSTRAP_COMPLETE "$_ffr_py" -m ffr.schema check-value \
    ffr_plant_node.domain_id "$_ffr_domain" 2>&1)"; then
  echo "ros_env.sh: DOMAIN_ID: $_ffr_checked" >&2
  unset _ffr_domain _ffr_root _ffr_py _ffr_checked
  return 1 2>/dev/null || exit 1
fi

export ROS_DOMAIN_ID="$_ffr_checked"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_PYTHON_CHECK_FIELDS=1
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
# Reliable writers' heartbeat every 100 ms (config/fastdds/bench.xml says why); a profile file of
# your own wins.
export FASTRTPS_DEFAULT_PROFILES_FILE="${FASTRTPS_DEFAULT_PROFILES_FILE:-$_ffr_root/config/fastdds/bench.xml}"
unset _ffr_domain _ffr_root _ffr_py _ffr_checked
