#!/usr/bin/env bash
# A run's bag as tables: one CSV per topic (PlotJuggler) and one Parquet file per topic (pandas, polars).
#   scripts/export.sh RUN_DIR [--csv DIR] [--parquet DIR]      (default: both under RUN_DIR/export/)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh" >/dev/null
# shellcheck source=scripts/env.sh
source "$ROOT/scripts/env.sh"
exec python -m suspension_bringup.export "$@"
