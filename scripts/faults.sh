#!/usr/bin/env bash
# The fault matrix: each fault case and one table (fault, law, survived, messages lost from the
# recording, tracking error after the fault).
#   scripts/faults.sh [--thrusters] [--duration S (300)] [--fault-time S (150)]
#     [--error-from S (170)] [--undetected] [--workers N (2)]
# --thrusters: the C-shape with each thruster stuck at zero in turn and three pairs, laws A and
# B, one-process runs (about 10 minutes on 2 cores at 300 s).
set -euo pipefail
source "$(dirname "$0")/bootstrap.sh"
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.faults "$@"
