#!/usr/bin/env bash
# Fair tuning of the baseline laws on the sweep engine (aiauv_control/tools/studies/tune.py):
# the same procedure, budget, case (the nominal C-shape started off: tune_c_shape.yaml) and cost
# for every law of the spec.
#   scripts/tune.sh [--spec FILE] [--laws pd,sta,...] [--workers N] [--scheduler tcp://HOST:PORT]
#                   [--out DIR] [--restart] [--no-progress]
# DIR (default runs/tune) gets spec.json, <law>/round1/, <law>/round2/ (results.jsonl: the same
# command resumes), tuning.md, tuning.png and tuned/<law>.yaml (the best gains as a ROS 2
# parameter file).
set -euo pipefail
source "$(dirname "$0")/bootstrap.sh"
exec "$AIAUV_PYTHON_BIN" -m aiauv_control.tools.studies.tune "$@"
