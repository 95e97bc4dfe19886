#!/usr/bin/env bash
# The paper's six cases (3 shapes x 2 laws) and the Sec. VI lab variant through the ROS
# pipeline, one summary table with the paper's claims checked.
#   scripts/suite.sh [--duration S] [--seed N] [--out DIR] [--one-process]
set -euo pipefail
source "$(dirname "$0")/bootstrap.sh"
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.suite "$@"
