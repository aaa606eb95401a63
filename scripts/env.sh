# Source this file (bash or zsh) to enter the project's ROS 2 environment:
#     source scripts/env.sh
# It does what `source install/setup.bash` does on a stock install: the ROS 2 Jazzy
# underlay (/opt/ros/jazzy, or the wheels in .venv), then the workspace overlay
# ros2_ws/install. It also keeps the ROS graph on this host unless you chose otherwise:
# ROS_DOMAIN_ID defaults to 42 and ROS_AUTOMATIC_DISCOVERY_RANGE to LOCALHOST.
# Run scripts/setup.sh first (scripts/test.sh and scripts/run.sh do).

if [ -n "${BASH_SOURCE[0]:-}" ]; then
  _susp_here="${BASH_SOURCE[0]}"
else
  _susp_here="${(%):-%x}"   # zsh
fi
SUSPENSION_ROOT="$(cd "$(dirname "$_susp_here")/.." && pwd)"
export SUSPENSION_ROOT
unset _susp_here

if [ ! -x "$SUSPENSION_ROOT/.venv/bin/python" ]; then
  echo "env.sh: no venv at $SUSPENSION_ROOT/.venv; run scripts/setup.sh first" >&2
  return 1 2>/dev/null || exit 1
fi

# The ROS setup files read unset variables; do not let a caller's `set -u` trip them.
_susp_nounset=0
case $- in *u*) _susp_nounset=1; set +u ;; esac

if [ -f /opt/ros/jazzy/setup.bash ] && [ "${SUSPENSION_FORCE_WHEELS:-0}" != 1 ]; then
  SUSPENSION_ROS_MODE=stock
  . /opt/ros/jazzy/setup.bash
  . "$SUSPENSION_ROOT/.venv/bin/activate"
else
  SUSPENSION_ROS_MODE=wheels
  . "$SUSPENSION_ROOT/.venv/bin/activate"
  # The wheels install the ROS prefix into the venv itself (share/, lib/).
  case ":${AMENT_PREFIX_PATH:-}:" in *":$VIRTUAL_ENV:"*) ;; *)
    export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;; esac
  case ":${CMAKE_PREFIX_PATH:-}:" in *":$VIRTUAL_ENV:"*) ;; *)
    export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}" ;; esac
fi
export SUSPENSION_ROS_MODE

if [ -z "${SUSPENSION_ENV_NO_WORKSPACE:-}" ]; then
  if [ -f "$SUSPENSION_ROOT/ros2_ws/install/setup.bash" ] && [ -n "${BASH_VERSION:-}" ]; then
    . "$SUSPENSION_ROOT/ros2_ws/install/setup.bash"
  elif [ -f "$SUSPENSION_ROOT/ros2_ws/install/setup.zsh" ] && [ -n "${ZSH_VERSION:-}" ]; then
    . "$SUSPENSION_ROOT/ros2_ws/install/setup.zsh"
  else
    echo "env.sh: ros2_ws is not built yet; run scripts/setup.sh" >&2
  fi
fi

export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-42}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
# Fast DDS: nodes joining a running graph are discovered in under 0.4 s instead of up to 3 s
# (the profile says why); a profile of your own wins.
_susp_dds="$SUSPENSION_ROOT/ros2_ws/src/suspension_bringup/config/fastdds_discovery.xml"
export FASTRTPS_DEFAULT_PROFILES_FILE="${FASTRTPS_DEFAULT_PROFILES_FILE:-$_susp_dds}"
export FASTDDS_DEFAULT_PROFILES_FILE="${FASTDDS_DEFAULT_PROFILES_FILE:-$_susp_dds}"
unset _susp_dds
export PATH="$SUSPENSION_ROOT/scripts:$PATH"

[ "$_susp_nounset" = 1 ] && set -u
unset _susp_nounset
