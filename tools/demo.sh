#!/usr/bin/env bash
# make demo: the pick-and-place of thesis 2.3 across every module, recorded to bags/ (imap demo).
# Options after `make demo ARGS="..."`, e.g. ARGS="--object mug --y 1.8 --seed 3"; see `imap demo -h`.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
set +u; source "$root/env.sh"; set -u  # colcon scripts use unset variables
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( (RANDOM % 100) + 101 ))}"
cd "$root"
exec imap demo "$@"
