#!/usr/bin/env bash
# The real-time pipeline split across two computers over DDS: two network namespaces of this
# machine (a lab computer: mocap, trajectory, recorder; a vehicle computer: plant, EKF,
# controller, allocation, supervisor, recorder) joined by a veth pair, UDP only. Its figures:
# latency, discovery time, a link cut's recovery (docs/lab_guide.md, "Two computers").
# Usage: scripts/two_hosts.sh [--duration S] [--cut T0:SECONDS]
#          [--discovery multicast|server|static] [--one-namespace] [--report] [--out DIR]
set -euo pipefail
source "$(dirname "$0")/bootstrap.sh"
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.run.two_hosts "$@"
