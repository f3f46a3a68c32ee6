#!/usr/bin/env bash
# Runs a command inside the workspace environment: the .venv first on PATH, then the catkin
# devel space (generated messages, the three Python packages, ROS_PACKAGE_PATH).
set -eo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cmd=("$@")
# catkin's setup.sh reads the positional parameters; give it none.
set --
# shellcheck disable=SC1091
source "$root/.venv/bin/activate"
# shellcheck disable=SC1091
source "$root/devel/setup.bash"
# Loopback unless ROS_IP / ROS_HOSTNAME is set (the env hook of arm_commander_pkg does it too;
# this covers a devel space built before the hook existed). README: "Network exposure".
if [ -z "${ROS_IP:-}" ] && [ -z "${ROS_HOSTNAME:-}" ]; then
  export ROS_IP=127.0.0.1
fi
export ROS_HOME="${ROS_HOME:-$root/build/ros_home}"
export ROS_LOG_DIR="${ROS_LOG_DIR:-$ROS_HOME/log}"
# catkin's setup.bash prepends the devel space; keep the venv python first on PATH.
export PATH="$root/.venv/bin:$PATH"
exec "${cmd[@]}"
