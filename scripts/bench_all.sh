#!/usr/bin/env bash
# Every speed figure in one table, with the machine's load and a fixed calibration figure
# (aiauv_control/tools/bench/table.py). Options: --duration S (one-process rows, default 900;
# the plant row is always its fixed 900 s workload), --pipeline-duration S (default 120;
# 0 skips), --realtime-duration S (default 30).
# About 12 minutes with the defaults on this 2-core machine.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/bootstrap.sh
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.bench.table "$@"
