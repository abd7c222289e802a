# source env.sh: a shell with the venv, the ROS 2 Jazzy prefix inside it and the colcon workspace.
# Defaults keep DDS on this machine; override ROS_AUTOMATIC_DISCOVERY_RANGE / RMW_IMPLEMENTATION
# before sourcing to reach a real robot network.
_imap_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"
if [ ! -f "$_imap_root/ros_ws/install/setup.sh" ]; then
  echo "env.sh: run 'make setup' first" >&2
  return 1 2>/dev/null || exit 1
fi
export VIRTUAL_ENV="$_imap_root/.venv"
case ":$PATH:" in *":$VIRTUAL_ENV/bin:"*) ;; *) export PATH="$VIRTUAL_ENV/bin:$PATH" ;; esac
case ":${AMENT_PREFIX_PATH:-}:" in
  *":$VIRTUAL_ENV:"*) ;;
  *) export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;;
esac
# colcon's generated script (POSIX sh); it prepends the workspace to the paths above.
COLCON_CURRENT_PREFIX="$_imap_root/ros_ws/install" . "$_imap_root/ros_ws/install/setup.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export IMAP_ROOT="$_imap_root"
unset _ROS_WHEELS_BOOTSTRAP_COMPLETE _imap_root
