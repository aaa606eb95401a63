#!/usr/bin/env bash
# Seeded Monte Carlo sweep on Dask (see the README's "Baselines and sweeps"):
#   scripts/sweep.sh SWEEP.yaml [--scheduler ADDRESS] [--workers N] [--out DIR] [--serial] [--bags] [--quiet]
# Set-up (venv, ROS 2, build) runs first and is skipped when up to date.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh" >/dev/null
# shellcheck source=scripts/env.sh
source "$ROOT/scripts/env.sh"
exec python -m suspension_bringup.sweep "$@"
