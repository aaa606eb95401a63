#!/usr/bin/env python3
"""Benchmark: what co-simulation costs (FMI 2.0, fmpy), as ratios measured in the same run.

  plant       the paper's bump, 10 s at 1 kHz, the in-process run's commands and road replayed: the native
              ``PlantStepper.advance`` per step against the exported plant FMU stepped by fmpy (set the
              inputs, doStep, get the outputs: one FMI call each)
  closed loop the in-process loop (``run_closed_loop``: plant, supervisor, gates, controller) against the two
              FMUs connected by fmpy (``cosim.cosimulate``)
  scenario    the in-process loop of the bump against the same loop with the plant FMU as the scenario's plant
  elsewhere   the plant FMU in a Python process that cannot import the project (as in another tool: the FMU then
              runs the plain Python kernels, numba's are not used there), against the native plant

Each pair alternates ``--repeats`` times (default 5); prints the median per step [us] with its range and the
median of the per-repeat ratios. Not a test: the figures depend on the machine, the ratios less so.
    python scripts/tools/bench_fmi.py [--repeats N]
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from halfcar_sim.plant import HalfCar
from halfcar_sim.stepper import COMMAND_FRESH, PlantStepper
from suspension_bringup import fmu_export
from suspension_bringup import scenario as S
from suspension_bringup.closedloop import run_closed_loop
from suspension_bringup.cosim import ROAD_INPUTS, cosimulate
from suspension_common.fmu_host import FmuInstance
from suspension_common.vehicle import STATE_NAMES


def native_plant(spec, r) -> float:
    st = PlantStepper(HalfCar(spec.plant, spec.components), spec.rate, spec.x0)
    n = len(r.t) - 1
    t0 = time.perf_counter()
    for k in range(n):
        st.advance(r.u[k, 0], r.u[k, 1], COMMAND_FRESH, r.road[k], r.road[k + 1])
    return (time.perf_counter() - t0) / n


def fmu_plant(path, r) -> float:
    fmu = FmuInstance(path)
    put, get = fmu.setter(('u1', 'u2') + ROAD_INPUTS), fmu.getter(STATE_NAMES)
    n = len(r.t) - 1
    try:
        t0 = time.perf_counter()
        for k in range(n):
            put([r.u[k, 0], r.u[k, 1], *r.road[k], *r.road[k + 1]])
            fmu.step(k * 1e-3, 1e-3)
            get()
        return (time.perf_counter() - t0) / n
    finally:
        fmu.close()


ELSEWHERE = '''
import sys, time
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
md = read_model_description(sys.argv[1])
vr = {v.name: v.valueReference for v in md.modelVariables}
f = FMU2Slave(guid=md.guid, unzipDirectory=extract(sys.argv[1]), modelIdentifier=md.coSimulation.modelIdentifier)
f.instantiate(); f.setupExperiment(startTime=0.0); f.enterInitializationMode(); f.exitInitializationMode()
states = [vr[n] for n in ('y_c', 'y_c_dot', 'phi', 'phi_dot', 'y_1', 'y_1_dot', 'y_2', 'y_2_dot')]
inputs = [vr[n] for n in ('u1', 'u2', 'yo1', 'yo1_dot', 'yo2', 'yo2_dot', 'yo1_end', 'yo1_dot_end', 'yo2_end',
                          'yo2_dot_end')]
n = 5000
t0 = time.perf_counter()
for k in range(n):
    f.setReal(inputs, [100.0, -100.0] + [0.0] * 8)     # the set-step-get pattern of the other rows
    f.doStep(k * 1e-3, 1e-3)
    f.getReal(states)
print((time.perf_counter() - t0) / n)
'''


def elsewhere(path) -> float:
    env = {k: v for k, v in os.environ.items() if k not in ('PYTHONPATH', 'AMENT_PREFIX_PATH')}
    res = subprocess.run([sys.executable, '-c', ELSEWHERE, path], env=env, capture_output=True, text=True,
                         check=True, timeout=600)
    return float(res.stdout.split()[-1])


def row(name, a_name, b_name, pairs):
    a = [p[0] * 1e6 for p in pairs]
    b = [p[1] * 1e6 for p in pairs]
    ratios = [y / x for x, y in zip(a, b)]
    print(f'| {name} | {a_name} {statistics.median(a):.1f} ({min(a):.1f}-{max(a):.1f}) | {b_name} '
          f'{statistics.median(b):.1f} ({min(b):.1f}-{max(b):.1f}) | {statistics.median(ratios):.2f}x '
          f'({min(ratios):.2f}-{max(ratios):.2f}) |')


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--repeats', type=int, default=5)
    args = ap.parse_args()
    sc = S.load('bump')
    spec = sc.loop_spec()
    with tempfile.TemporaryDirectory() as tmp:
        plant, ctrl = (str(p) for p in fmu_export.export(Path(tmp)))
        r = run_closed_loop(spec)
        n = len(r.t)
        fmu_sc = S.validate(dict({k: v for k, v in sc.data.items() if k != 'initial_state'}, name='bump_fmu',
                                 plant={'fmu': plant}), 'bump_fmu')
        plants, loops, scenarios, outside = [], [], [], []
        for _ in range(args.repeats):
            plants.append((native_plant(spec, r), fmu_plant(plant, r)))
            native = run_closed_loop(spec).wall_time / n
            co = cosimulate(plant, ctrl, spec.road, spec.duration)
            assert np.array_equal(co.theta, r.theta)
            loops.append((native, co.wall_time / n))
            scenarios.append((run_closed_loop(spec).wall_time / n, run_closed_loop(fmu_sc.loop_spec()).wall_time / n))
            outside.append((native_plant(spec, r), elsewhere(plant)))
    print(f'bump, {n} steps at 1 kHz, {args.repeats} alternated repeats; us per step, median (range)\n')
    print('| what | native | FMI 2.0 via fmpy | ratio |')
    print('|---|---|---|---|')
    row('plant alone', 'PlantStepper', 'plant FMU', plants)
    row('closed loop', 'in-process loop', 'plant + controller FMUs', loops)
    row('scenario with plant.fmu', 'in-process loop', 'in-process loop, FMU plant', scenarios)
    row('plant FMU elsewhere', 'PlantStepper', 'plant FMU, plain Python kernels', outside)


if __name__ == '__main__':
    main()
