#!/usr/bin/env bash
# Every law on one vehicle under one protocol (aiauv_control/tools/studies/compare.py): the
# baselines with their tuned gains beside the GSTA laws, on the three shapes, in the nominal
# Sec. V case, the lab variant and paper_robustness.yaml's uncertainty, on Dask.
#   scripts/compare.sh [--laws pd,sta,adaptive_sta,ismc,gsta,gsta+hosmo,gsta_hosmo]
#     [--shapes c_shape,c_shape_moving_head,i_shape] [--cases nominal,lab,robust] [--samples N]
#     [--duration S] [--scheduler tcp://HOST:PORT] [--workers N] [--quick] [--out DIR]
#     [--restart] [--no-progress]
# DIR (default runs/compare) gets nominal/, lab/, robust/ (each a sweep: the same command
# resumes), comparison.md and plots/. --quick: 150 s runs, 2 draws (<= 15 min on 2 cores).
set -euo pipefail
source "$(dirname "$0")/bootstrap.sh"
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.studies.compare "$@"
