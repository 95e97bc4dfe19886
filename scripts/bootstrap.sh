#!/usr/bin/env bash
# Sourced by every script (which sets -euo pipefail itself): a sourced file must not change
# the caller's shell options.
# Source this file (". scripts/bootstrap.sh") from every script: it creates or refreshes
# .venv from requirements.lock (pinned, from PyPI) and sets the environment the nodes need.
# Silent and fast (a hash comparison) when the venv is already up to date.
if [ "${BASH_SOURCE[0]}" = "$0" ]; then   # run, not sourced
  case "${1:-}" in
    -h|--help)
      echo "usage: . scripts/bootstrap.sh   (sourced by every script)"
      echo "Create or refresh the venv (\$AIAUV_VENV, else .venv) from requirements.lock and set"
      echo "the environment the nodes need: PYTHONPATH, a localhost-only ROS domain, AIAUV_CACHE."
      exit 0 ;;
  esac
fi
AIAUV_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export AIAUV_ROOT
_aiauv_venv="${AIAUV_VENV:-$AIAUV_ROOT/.venv}"
_aiauv_py="${AIAUV_PYTHON:-python3.11}"
_aiauv_hash="$(sha256sum "$AIAUV_ROOT/requirements.lock" | cut -d' ' -f1)"
if [ ! -x "$_aiauv_venv/bin/python" ] || [ "$(cat "$_aiauv_venv/.lock-hash" 2>/dev/null)" != "$_aiauv_hash" ]; then
  command -v "$_aiauv_py" >/dev/null 2>&1 || { echo "bootstrap: $_aiauv_py not found (Python 3.11 is required)" >&2; return 1 2>/dev/null || exit 1; }
  echo "bootstrap: installing pinned dependencies into $_aiauv_venv (about a minute) ..." >&2
  [ -x "$_aiauv_venv/bin/python" ] || "$_aiauv_py" -m venv "$_aiauv_venv" || { echo "bootstrap: venv creation failed" >&2; return 1 2>/dev/null || exit 1; }
  "$_aiauv_venv/bin/python" -m pip install -q --disable-pip-version-check -r "$AIAUV_ROOT/requirements.lock" >&2 \
    || { echo "bootstrap: pip install failed" >&2; return 1 2>/dev/null || exit 1; }
  echo "$_aiauv_hash" > "$_aiauv_venv/.lock-hash"
fi
export AIAUV_PYTHON_BIN="$_aiauv_venv/bin/python"
# The packages run from the source tree (no install step needed for scripts and tests).
_aiauv_pp="$AIAUV_ROOT/aiauv_description:$AIAUV_ROOT/aiauv_sim:$AIAUV_ROOT/aiauv_control:$AIAUV_ROOT/aiauv_observers:$AIAUV_ROOT/aiauv_allocation"
export PYTHONPATH="$_aiauv_pp${PYTHONPATH:+:$PYTHONPATH}"
# Isolate ROS traffic: localhost only; a domain of its own unless the caller chose one. What
# the caller had is kept, for the tools that must use the user's own domain.
AIAUV_CALLER_DOMAIN="${ROS_DOMAIN_ID:-0}"
AIAUV_CALLER_RANGE_SET="${ROS_AUTOMATIC_DISCOVERY_RANGE+set}"
AIAUV_CALLER_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE-}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( ($$ % 80) + 20 ))}"
# aiauv_caller_ros: undo the isolation: the caller's ROS_DOMAIN_ID (0 when unset) and
# discovery range (unset if it was), for replay, vehicle mode and the live view.
aiauv_caller_ros() {
  export ROS_DOMAIN_ID="$AIAUV_CALLER_DOMAIN"
  if [ -n "$AIAUV_CALLER_RANGE_SET" ]; then
    export ROS_AUTOMATIC_DISCOVERY_RANGE="$AIAUV_CALLER_RANGE"
  else
    unset ROS_AUTOMATIC_DISCOVERY_RANGE
  fi
}
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# Compiled CasADi code is cached here between runs.
export AIAUV_CACHE="${AIAUV_CACHE:-$AIAUV_ROOT/.cache}"
unset _aiauv_venv _aiauv_py _aiauv_hash _aiauv_pp
