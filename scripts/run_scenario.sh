#!/usr/bin/env bash
# Run one scenario; see `scripts/run_scenario.sh --help`.
#   scripts/run_scenario.sh SCENARIO [--law NAME] [--regressor NAME] [--out DIR] [--offline] [--realtime]
#                           [--duration S] [--namespace NS] [--prefix KIND=COMMAND]
# Every node runs as its own process (road, plant, controller, monitor, recorder) unless
# --offline; all of them stop when this script stops (Ctrl-C included).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# When the run was invoked (summary.json's startup_s counts from here, set-up included).
export SUSPENSION_INVOKED_AT="${SUSPENSION_INVOKED_AT:-$(date +%s.%N)}"
if [[ "${SUSPENSION_SETUP_CHECKED:-}" != 1 ]]; then bash "$ROOT/scripts/setup.sh" >/dev/null; fi
# shellcheck source=scripts/env.sh
source "$ROOT/scripts/env.sh"
exec python -m suspension_bringup.run_cli "$@"
