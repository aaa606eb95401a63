"""Export the plant and the controller as FMI 2.0 co-simulation FMUs (``scripts/export_fmu.sh``).

Each FMU is built with pythonfmu from a slave script of ``fmu_slaves`` and carries, in its resources, the
project's pure packages it runs (``suspension_common``, ``halfcar_sim``; the controller also
``adaptive_suspension_controller``) and ``variables.json``: its parameters, written here from the project's
own tables (the plant node's parameter table, the controller's schema) with their units and descriptions.
An FMU then runs wherever a CPython 3 with numpy loads it (pythonfmu's binary embeds that interpreter);
neither ROS nor this repository is needed there. Each FMU is checked with fmpy's validation before it is
reported.

    python -m suspension_bringup.fmu_export [--out DIR]     (default: $SUSPENSION_ROOT/runs/fmu, else ./runs/fmu)
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from importlib import metadata
from pathlib import Path

import adaptive_suspension_controller
import halfcar_sim
import suspension_common
from adaptive_suspension_controller import fmi_controller
from halfcar_sim.node_params import PARAMS
from suspension_common.fmi import param_vars
from suspension_common.vehicle import STATE_UNITS

SLAVES = Path(__file__).resolve().parent / 'fmu_slaves'
PLANT, CONTROLLER = 'HalfCarPlant', 'AdaptiveSuspensionController'
DESCRIPTIONS = {
    PLANT: 'Half car with non-linear springs, piecewise dampers, tyres (linear or one-sided), bump stops and '
           'actuator dynamics (the adaptive active-suspension stack\'s plant); step h a multiple of 1/rate',
    CONTROLLER: 'Adaptive sliding-mode active-suspension controller with online mass and inertia estimation '
                '(the adaptive active-suspension stack\'s controller); step it before the plant, h = 1/rate',
}


def plant_parameter_vars() -> list:
    """The plant FMU's parameters: the plant node's rows for the rate, the initial state, the actuator and
    the plant (Table 2 and the components), with the node's names, units and descriptions."""
    out = []
    for row in PARAMS:
        if row.name in ('rate', 'initial_state') or row.name.startswith(('actuator.', 'plant.')):
            out += param_vars(row.name, row.default, row.unit, row.description, row.choices,
                              STATE_UNITS if row.name == 'initial_state' else ())
    return out


def _package_dir(module) -> Path:
    return Path(module.__file__).resolve().parent


def build(name: str, parameters: list, packages: list, out: Path) -> Path:
    """One FMU ``out/<name>.fmu`` from its slave script, ``variables.json`` and the packages it runs."""
    from pythonfmu.builder import FmuBuilder
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix='fmu_export_') as tmp:
        spec = Path(tmp) / 'variables.json'
        spec.write_text(json.dumps({'description': DESCRIPTIONS[name], 'version': metadata.version('halfcar_sim'),
                                    'parameters': [list(v) for v in parameters]}, indent=1))
        files = [SLAVES / 'fmi_base.py', spec] + [_package_dir(m) for m in packages]
        return Path(FmuBuilder.build_FMU(SLAVES / f'{name}.py', dest=out / f'{name}.fmu', project_files=files,
                                         needsExecutionTool='true', canHandleVariableCommunicationStepSize='true'))


def export(out: Path) -> list[Path]:
    """Both FMUs into ``out``; a ValueError lists what fmpy's validation found wrong."""
    from fmpy.validation import validate_fmu
    fmus = [build(PLANT, plant_parameter_vars(), [suspension_common, halfcar_sim], out),
            build(CONTROLLER, fmi_controller.parameter_vars(),
                  [suspension_common, halfcar_sim, adaptive_suspension_controller], out)]
    for path in fmus:
        problems = validate_fmu(str(path))
        if problems:
            raise ValueError(f'{path}: fmpy validation: ' + '; '.join(problems))
    return fmus


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--out', type=Path, default=Path(os.environ.get('SUSPENSION_ROOT', '.')) / 'runs' / 'fmu',
                    help='directory of the FMUs [runs/fmu of the repository]')
    args = ap.parse_args(argv)
    try:
        fmus = export(args.out)
    except ValueError as exc:
        print(f'export_fmu: {exc}', file=sys.stderr)
        return 1
    for path in fmus:
        print(f'{path}  ({path.stat().st_size / 1e6:.2f} MB, FMI 2.0 co-simulation, fmpy validation passed)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
