#!/usr/bin/env bash
# The paper's six cases (3 shapes x 2 laws), Table II's printed law-B cases and the Sec. VI lab
# variants through the ROS pipeline (or --one-process), one summary table and every Sec. V-D
# claim judged per set of cases (aiauv_control/tools/studies/claims.py).
#   scripts/suite.sh [--duration S] [--seed N] [--out DIR] [--one-process]
#   scripts/suite.sh --render DIR   (the summary again from a finished suite's rows)
set -euo pipefail
source "$(dirname "$0")/bootstrap.sh"
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.studies.suite "$@"
