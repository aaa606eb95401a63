#!/usr/bin/env bash
# The main job: the paper's bump scenario with the best estimator (proposed_normalized,
# piecewise regressor), every node its own process, lockstep, a bag and a summary.
# Set-up (venv, ROS 2 Jazzy, colcon build) runs first and is skipped when up to date.
# Extra arguments go to run_scenario.sh, e.g. scripts/run.sh --out runs/mine
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export SUSPENSION_INVOKED_AT="${SUSPENSION_INVOKED_AT:-$(date +%s.%N)}"   # summary.json's startup_s counts from here
bash "$ROOT/scripts/setup.sh"
export SUSPENSION_SETUP_CHECKED=1      # run_scenario.sh need not check it a second time (0.5 s)
exec bash "$ROOT/scripts/run_scenario.sh" bump --law proposed_normalized --regressor piecewise "$@"
