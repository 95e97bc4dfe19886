#!/usr/bin/env bash
# Metrics table and paper-style plots from a recording.
# Usage: scripts/report.sh FILE.mcap [--out DIR] [--transient S] [--no-animation]
#        (default DIR: next to FILE; --no-animation skips vehicle.gif)
set -euo pipefail
source "$(dirname "$0")/bootstrap.sh"
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.report.recording "$@"
