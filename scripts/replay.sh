#!/usr/bin/env bash
# Republish a recording with its original timing (scaled by --rate) and /clock.
# Usage: scripts/replay.sh FILE.mcap [--rate R] [--topics T ...] [--delay S] [--wait-subscribers]
source "$(dirname "$0")/bootstrap.sh" || exit 1
exec "$AIAUV_PYTHON_BIN" -m aiauv_description.recording.replay_node "$@"
