# Source me: the project's environment (venv, colcon install, localhost-only DDS).
# Discovery and every DDS socket stay on this machine (the loopback Fast DDS profile)
# unless the caller already chose otherwise (docs/network.md).
_flexlink_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export FLEXLINK_ROOT="$_flexlink_root"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-42}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export MPLBACKEND=Agg
# shellcheck disable=SC1091
. "$_flexlink_root/.venv/bin/activate"
if [ -f "$_flexlink_root/ros2_ws/install/setup.bash" ]; then
  # colcon's setup scripts read unset variables
  set +u
  # shellcheck disable=SC1091
  . "$_flexlink_root/ros2_ws/install/setup.bash"
  # without ros2cli there is no `ros2 run`: put the installed executables on PATH
  for _d in "$_flexlink_root"/ros2_ws/install/*/lib/flexlink_*; do
    case ":$PATH:" in *":$_d:"*) ;; *) PATH="$_d:$PATH" ;; esac
  done
  export PATH
  unset _d
  # DDS listens on loopback only (flexlink_common/network.py; FLEXLINK_NETWORK=1 opts out)
  eval "$(python -m flexlink_common.network 2>/dev/null)"
fi
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
unset _flexlink_root
