#!/usr/bin/env bash
# Export the half-car plant and the adaptive controller as FMI 2.0 co-simulation FMUs.
#   scripts/export_fmu.sh [--out DIR]        (default DIR: runs/fmu of the repository)
# Writes DIR/HalfCarPlant.fmu and DIR/AdaptiveSuspensionController.fmu, each checked with fmpy's validation;
# README "Co-simulation (FMI)" says how to use them elsewhere and how to bring an FMU here as the plant.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh" >/dev/null
# shellcheck source=scripts/env.sh
source "$ROOT/scripts/env.sh"
exec python -m suspension_bringup.fmu_export "$@"
