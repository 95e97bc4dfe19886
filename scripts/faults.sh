#!/usr/bin/env bash
# The fault matrix: each fault case and one table (fault, law, survived, messages lost from the
# recording, tracking error after the fault).
#   scripts/faults.sh [--thrusters] [--duration S (450)] [--fault-time S (150)]
#     [--error-from S (170)] [--undetected] [--sets 0,1,5,1+5] [--laws gsta,gsta_hosmo]
#     [--workers N (2)]
# --thrusters: the C-shape with each thruster stuck at zero in turn and two pairs, laws A and
# B, one-process runs (20 runs of 450 s: about 10 minutes of CPU; ~40 minutes with 4 workers
# on this shared, loaded machine).
set -euo pipefail
source "$(dirname "$0")/bootstrap.sh"
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.faults "$@"
