#!/usr/bin/env bash
# The same cores as the pipeline in one process, without ROS: fast sweeps.
#   scripts/simulate.sh [--shape ...] [--law ...] [--estimator ...] [--duration S]
#     [--scenario FILE.yaml] [--seed N] [--out DIR] [--cases] [--no-record]
# Writes DIR/run.mcap (the same topics, types and stamps as a lockstep pipeline run) and
# DIR/summary.json; --cases runs the paper's six cases and prints one table.
set -euo pipefail
source "$(dirname "$0")/bootstrap.sh"
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.run.simulate "$@"
