#!/usr/bin/env bash
# The venv, the ROS 2 wheels and the built workspace in one shell. Two ways:
#   source scripts/env.sh                         # this shell, from now on
#   scripts/env.sh python -m auv_bringup.run ...  # one command (the script runs it)
# Works from any folder; says in one line what is missing (`make build` makes both).
if [ "${BASH_SOURCE[0]}" = "$0" ] && { [ "${1:-}" = --help ] || [ "${1:-}" = -h ]; }; then
  printf '%s\n' 'usage: scripts/env.sh [COMMAND ...]   (or: source scripts/env.sh)' '' \
    'The venv, the ROS 2 wheels and the built workspace (install/) in one shell: sourced, in this shell from now on; run with a command, that command in this environment (`make build` makes both).' '' \
    'It sets ROS_LOG_DIR (default build/ros-log) and ROS_AUTOMATIC_DISCOVERY_RANGE (default LOCALHOST) when they are unset; ROS_DOMAIN_ID is left as it is. A run uses both when set (auv_bringup.isolation).'
  exit 0
fi
_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ ! -x "$_root/.venv/bin/python" ] || [ ! -f "$_root/install/setup.bash" ]; then
  echo "scripts/env.sh: no $([ -x "$_root/.venv/bin/python" ] && echo "install/ (built workspace)" || echo ".venv") in $_root: run \`make build\` there first" >&2
  unset _root
  # shellcheck disable=SC2317
  return 2 2>/dev/null || exit 2
fi
source "$_root/.venv/bin/activate"
# The venv is an ament prefix too (message packages); the workspace overlays it.
export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
# shellcheck disable=SC1091
source "$_root/install/setup.bash"
export ROS_LOG_DIR="${ROS_LOG_DIR:-$_root/build/ros-log}"
# Unset, discovery stays on this machine (as the runner's graphs and the tests' do), so
# that `ros2 topic echo` here meets a run's graph; the marker tells the runner the range
# is this default, not the user's choice (auv_bringup.isolation.discovery_choice). An
# exported ROS_AUTOMATIC_DISCOVERY_RANGE (SUBNET, say) is kept, and the runner uses it.
if [ -z "${ROS_AUTOMATIC_DISCOVERY_RANGE:-}" ]; then
  export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST AUV_DISCOVERY_RANGE_DEFAULTED=LOCALHOST
fi
unset _root
# Run as a command (not sourced) with arguments: run them in this environment.
if [ "${BASH_SOURCE[0]}" = "$0" ] && [ $# -gt 0 ]; then
  exec "$@"
fi
