#!/usr/bin/env bash
# The live Foxglove view of a running pipeline or replay: a WebSocket server (default
# ws://localhost:8765) serving the contract topics found in the ROS graph of one domain.
# Usage: scripts/view.sh [--domain N] [--port P] [--host H] [--rate HZ]
#   --domain  ROS domain of the run (default: your ROS_DOMAIN_ID, 0 when unset; the pipeline
#             and replay.sh print theirs)
# Then in Foxglove: Open connection -> Foxglove WebSocket -> ws://localhost:P, and import the
# layout aiauv_description/config/foxglove_layout.json.
set -euo pipefail
domain="" ; args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --domain|--port|--host|--rate)
      [ $# -ge 2 ] || { echo "view.sh: $1 needs a value (see --help)" >&2; exit 2; } ;;
  esac
  case "$1" in
    --domain) domain="$2"; shift 2 ;;
    --port) args+=(-p "port:=$2"); shift 2 ;;
    --host) args+=(-p "host:=$2"); shift 2 ;;
    --rate) args+=(-p "rate_hz:=$2"); shift 2 ;;
    -h|--help) sed -n '2,8p' "$0"; exit 0 ;;
    *) echo "view.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
case "${domain:-${ROS_DOMAIN_ID:-0}}" in
  ''|*[!0-9]*) echo "view.sh: --domain must be a number, got '${domain}'" >&2; exit 2 ;;
esac
source "$(dirname "$0")/bootstrap.sh"
# the user's own domain and discovery range, or the domain given
aiauv_caller_ros
if [ -n "$domain" ]; then export ROS_DOMAIN_ID="$domain"; fi
exec "$AIAUV_PYTHON_BIN" -m aiauv_description.visualization.live_view_node --ros-args -r __ns:=/aiauv "${args[@]}"
