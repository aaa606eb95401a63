#!/usr/bin/env bash
# Benchmarks (figures, not tests): scripts/bench.sh [--quick] [--out BENCHMARKS.md]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh" >/dev/null
# shellcheck source=scripts/env.sh
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/tools/bench.py" "$@"
