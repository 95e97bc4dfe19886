#!/usr/bin/env bash
# Lockstep speed with the live view (--view) and a connected Foxglove client against without:
# interleaved runs, medians. Usage: scripts/bench_view.sh [--duration S] [--repeat N]
#                                   [--topics all|layout] [--out DIR]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/bootstrap.sh
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.bench.runs view "$@"
