#!/usr/bin/env bash
# Which printed digits of a case are decided by round-off: the case as shipped and with each
# tick's thrust command times (1 + eps N(0,1)), one table (aiauv_control.tools.studies.roundoff).
#   scripts/roundoff.sh --shape i_shape --law gsta_hosmo [--seeds 3] [--eps 1e-14] [--duration S]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/bootstrap.sh
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.studies.roundoff "$@"
