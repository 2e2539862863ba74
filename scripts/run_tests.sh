#!/usr/bin/env bash
# Set up, then run the whole test suite in two tiers. Extra arguments go to pytest (both tiers).
#   tier 1 (fast, no DDS):        pytest -m "not ros and not slow"  -- stops here on a failure
#   tier 2 (ROS graph, colcon):   pytest -m "ros or slow"
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh"
cd "$root"

tier() {  # tier NAME MARKERS [pytest args]; exit code 5 (nothing selected) counts as passed
  local name="$1" markers="$2" status=0
  shift 2
  echo "== $name (-m \"$markers\")"
  .venv/bin/python -m pytest -q test -m "$markers" "$@" || status=$?
  if [ "$status" -ne 0 ] && [ "$status" -ne 5 ]; then
    echo "== $name failed (pytest exit $status)" >&2
    exit "$status"
  fi
}

tier "tier 1: fast tests" "not ros and not slow" "$@"
tier "tier 2: ROS processes and slow tests" "ros or slow" "$@"
