#!/usr/bin/env bash
# Republish a recording with its original timing (scaled by --rate) and /clock.
# Usage: scripts/replay.sh FILE.mcap [--rate R] [--topics T ...] [--delay S] [--wait-subscribers]
#                          [--isolated]
# Publishes on the caller's ROS_DOMAIN_ID (0 when unset) with the caller's discovery range, for
# the user's own tools; --isolated keeps bootstrap's localhost-only domain (the caller's
# ROS_DOMAIN_ID if set, else one of its own). The domain used is printed first.
set -euo pipefail
isolated=0
for arg in "$@"; do [ "$arg" = --isolated ] && isolated=1; done
source "$(dirname "$0")/bootstrap.sh"
if [ "$isolated" = 0 ]; then aiauv_caller_ros; fi
exec "$AIAUV_PYTHON_BIN" -m aiauv_description.recording.replay_node "$@"
