#!/usr/bin/env bash
# The fault matrix: each fault case and one table (fault, law, survived, messages lost from the
# recording, tracking error after the fault).
#   scripts/faults.sh [--thrusters] [--runtime] [--out DIR] [--duration S (450)] [--fault-time S (150)]
#     [--error-from S (170)] [--undetected] [--sets 0,1,5,1+5] [--laws LAW,...]
#     [--workers N (2)]
# --thrusters: the C-shape with each thruster stuck at zero in turn and two pairs, laws A and
# B, one-process runs (20 runs of 450 s: about 10 minutes of CPU; ~40 minutes with 4 workers
# on this shared, loaded machine). --runtime: the lab case (law A, EKF, 30 s) with a mocap
# dropout of 2 s, 1 % outliers of 1 m, sign flips (one process), the controller, the EKF and the
# recorder killed and restarted, and the bad-input flood (real-time pipelines, one at a time;
# about 5 minutes). Neither flag: both groups, one table.
set -euo pipefail
source "$(dirname "$0")/bootstrap.sh"
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.studies.faults "$@"
