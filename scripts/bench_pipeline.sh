#!/usr/bin/env bash
# ROS pipeline benchmark: a lockstep run (default 120 s simulated) and its real-time factor
# after start-up (from the plant's progress lines), then a real-time run (default 30 s) and
# the latency from a mocap pose to the thruster command computed from it (p50, p99) and the
# recorder's drop count. Options: --duration S, --realtime-duration S, --mode both|lockstep|
# realtime, --out DIR, and after "--" more run_pipeline.sh flags (e.g. -- --estimator ekf;
# -- --compose: the composed pipeline, CPU per node and the container's executor).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/bootstrap.sh
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.bench.runs pipeline "$@"
