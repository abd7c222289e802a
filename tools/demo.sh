#!/usr/bin/env bash
# make demo: for now, the kit's demo module started with `imap up`, called and echoed by the CLI.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
set +u; source "$root/env.sh"; set -u  # colcon scripts use unset variables
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( (RANDOM % 100) + 1 ))}"
imap up "$root/graphs/demo.yaml" & up=$!
trap 'kill -INT $up 2>/dev/null; wait $up 2>/dev/null || true' EXIT
imap wait demo
imap call /demo/set_value '{value: 42.0}'
imap echo /demo/value
imap call /demo/wait '{duration: 0.5}'
imap call /demo/set_value '{value: 1000.0}' || echo "(refused, as it should be)"
