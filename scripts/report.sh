#!/usr/bin/env bash
# Metrics table and paper-style plots from a recording.
# Usage: scripts/report.sh FILE.mcap [--out DIR] [--transient S]   (default DIR: next to FILE)
source "$(dirname "$0")/bootstrap.sh" || exit 1
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.report "$@"
