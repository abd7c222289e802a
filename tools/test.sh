#!/usr/bin/env bash
# make test: every test, on this machine only (env.sh's Fast DDS profile: 127.0.0.1), a fresh
# ROS_DOMAIN_ID and a temporary ROS_LOG_DIR.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
set +u; source "$root/env.sh"; set -u  # colcon scripts use unset variables
# env.sh's profile keeps DDS on 127.0.0.1 (range SYSTEM_DEFAULT); without it, the rmw's LOCALHOST
[ "$ROS_AUTOMATIC_DISCOVERY_RANGE" = SYSTEM_DEFAULT ] || export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${IMAP_TEST_DOMAIN_ID:-$(( (RANDOM % 100) + 1 ))}"
ROS_LOG_DIR="$(mktemp -d -t imap-roslog.XXXXXX)"
export ROS_LOG_DIR
trap 'rm -rf "$ROS_LOG_DIR"' EXIT
cd "$root"
echo "test: ROS_DOMAIN_ID=$ROS_DOMAIN_ID ROS_LOG_DIR=$ROS_LOG_DIR FASTRTPS_DEFAULT_PROFILES_FILE=${FASTRTPS_DEFAULT_PROFILES_FILE:-}"
python -m pytest "$@"
