# Sourced by the Makefile (and by users) to get the venv, the ROS 2 wheels and the
# built workspace into one shell. Works from the repository root.
_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$_root/.venv/bin/activate"
# The venv is an ament prefix too (message packages); the workspace overlays it.
export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
if [ -f "$_root/install/setup.bash" ]; then
  # shellcheck disable=SC1091
  source "$_root/install/setup.bash"
fi
export ROS_LOG_DIR="${ROS_LOG_DIR:-$_root/build/ros-log}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
unset _root
