#!/usr/bin/env bash
# Rewrite a killed/truncated MCAP recording with a full summary and index.
# Usage: scripts/recover.sh FILE.mcap [OUT.mcap]   (default OUT: FILE.recovered.mcap)
set -euo pipefail
source "$(dirname "$0")/bootstrap.sh"
exec "$AIAUV_PYTHON_BIN" -m aiauv_description.recording recover "$@"
