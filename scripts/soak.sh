#!/usr/bin/env bash
# The soak: the stack in real time and in lockstep for N minutes under faults together, then a report.
#   scripts/soak.sh [--minutes 30] [--seed 1] [--out DIR] [--no-netns] [--no-pair]
# See the README, "Soak", and `scripts/soak.sh --help`.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh" >/dev/null
# shellcheck source=scripts/env.sh
source "$ROOT/scripts/env.sh"
exec python -m suspension_bringup.soak "$@"
