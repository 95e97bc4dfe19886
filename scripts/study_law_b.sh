#!/usr/bin/env bash
# Law B's departure from the print, chosen by evidence: one factor at a time (HOSMO gain set,
# L, control period, joint servo, joint model) around the print and today's default, C- and
# I-shape, one-process runs; one table (DIR/study.md, .json) and a figure (DIR/study.png).
#   scripts/study_law_b.sh [--out DIR] [--duration S (>= 120, default 200)] [--pairs] [--full]
#     [--workers N (default 2)]
# About 10 minutes on 2 cores by default; --pairs adds every two-factor change from the print
# (~10 minutes more); --full runs the whole factorial grid (hours).
set -euo pipefail
source "$(dirname "$0")/bootstrap.sh"
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.studies.law_b "$@"
