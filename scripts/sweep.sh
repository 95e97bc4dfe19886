#!/usr/bin/env bash
# Monte Carlo robustness sweep of the one-process run on Dask (aiauv_control/tools/sweep/engine.py).
#   scripts/sweep.sh SPEC.yaml [--samples N] [--duration S] [--workers N]
#     [--scheduler tcp://HOST:PORT] [--out DIR] [--restart] [--record-worst K] [--no-progress]
# DIR (default runs/sweep-<spec stem>) gets results.jsonl (one line per finished sample),
# samples/<id>.yaml, sweep.md and plots/; the same command again resumes.
set -euo pipefail
source "$(dirname "$0")/bootstrap.sh"
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.sweep.engine "$@"
