#!/usr/bin/env bash
# The README's test command: sets up .venv from requirements.lock if needed, then runs every
# package's tests and the cross-package tests. Extra arguments go to pytest.
set -euo pipefail
source "$(dirname "$0")/bootstrap.sh"
cd "$AIAUV_ROOT"
# ROS tests pick their own domain ids; keep discovery on this machine.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
exec "$AIAUV_PYTHON_BIN" -m pytest -q -p no:cacheprovider \
  aiauv_description/test aiauv_sim/test aiauv_observers/test aiauv_allocation/test \
  aiauv_control/test test "$@"
