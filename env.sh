# source env.sh: a shell with the venv, the ROS 2 Jazzy prefix inside it and the colcon workspace.
# Defaults keep DDS on this machine: the Fast DDS profile tools/fastdds_localhost.xml (every socket
# on 127.0.0.1, discovery by unicast on it) unless FASTRTPS_DEFAULT_PROFILES_FILE or
# FASTDDS_DEFAULT_PROFILES_FILE is set before sourcing (set to "" for Fast DDS's defaults); see
# README.md, "DDS on a network", to reach a robot network.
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
if [ -z "${FASTRTPS_DEFAULT_PROFILES_FILE+set}${FASTDDS_DEFAULT_PROFILES_FILE+set}" ] || \
   [ "${FASTRTPS_DEFAULT_PROFILES_FILE:-}" = "$_imap_root/tools/fastdds_localhost.xml" ]; then
  export FASTRTPS_DEFAULT_PROFILES_FILE="$_imap_root/tools/fastdds_localhost.xml"   # Fast DDS 2 (Jazzy)
  export FASTDDS_DEFAULT_PROFILES_FILE="$FASTRTPS_DEFAULT_PROFILES_FILE"            # Fast DDS 3
  # the profile confines discovery to 127.0.0.1; the rmw's LOCALHOST range would add a UDP
  # transport on every interface, so the rmw keeps the profile's settings
  case "${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}" in
    LOCALHOST) export ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT ;;
  esac
fi
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export IMAP_ROOT="$_imap_root"
unset _ROS_WHEELS_BOOTSTRAP_COMPLETE _imap_root
