#!/usr/bin/env bash
# The main job: the paper's system as separate ROS 2 processes (plant, mocap, estimator,
# trajectory, controller, allocator, recorder), recorded to DIR/run.mcap, reported to
# DIR/report.md. Usage (docs/interfaces.md):
#   scripts/run_pipeline.sh [--shape SHAPE] [--law LAW] [--estimator ESTIMATOR] [--duration S]
#     [--mode lockstep|realtime] [--scenario FILE.yaml] [--seed N] [--out DIR]
#     [--view [--view-port P]] [--compose [all|split]]
# Shapes, laws and estimators come from the registries: --help lists each with its description.
# --compose: the same nodes hosted in node containers (one process, or two with split).
# --view: a live Foxglove WebSocket server (default ws://localhost:8765) in the run's domain.
#   scripts/run_pipeline.sh --vehicle --mocap qualisys|optitrack [--driver mock] ...
# --vehicle: the nodes beside a real vehicle (docs/lab_guide.md), in the caller's ROS domain
# (0 when unset) and discovery range, not an isolated one: a vehicle's driver must reach them.
set -euo pipefail
vehicle=0
for arg in "$@"; do [ "$arg" = --vehicle ] && vehicle=1; done
source "$(dirname "$0")/bootstrap.sh"
if [ "$vehicle" = 1 ]; then aiauv_caller_ros; fi
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.run.pipeline "$@"
