#!/usr/bin/env bash
# One-process closed-loop benchmark (no ROS, no recording): the C-shape law-A case for 120 s
# simulated, resolved like run_pipeline.sh. Options (--shape, --law, --estimator as
# run_pipeline.sh --help lists them, --duration S, --scenario FILE, --seed N, --profile, --wire:
# the recording runs' CDR path) go to aiauv_control.tools.bench.runs. It prints the start-up
# (process start to the first tick), the ms per tick, and last "closed loop: 120 s simulated in
# W s, real-time factor Nx".
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/bootstrap.sh
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.bench.runs closed-loop "$@"
