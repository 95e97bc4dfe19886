#!/usr/bin/env bash
# Plant benchmark: the paper's 900 s C-shape case at the 0.002 s step in one process (no ROS),
# inputs changing every 0.01 s. Last line: "plant: 900 s simulated in W s, real-time factor Nx".
# Options are passed to aiauv_sim.bench (--duration S, --reference, --vehicle FILE).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/bootstrap.sh
exec "$AIAUV_PYTHON_BIN" -m aiauv_sim.bench "$@"
