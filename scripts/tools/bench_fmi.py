#!/usr/bin/env python3
"""Benchmark: what co-simulation costs (FMI 2.0, fmpy), as ratios measured in the same run.

  plant       the paper's bump, 10 s at 1 kHz, the in-process run's commands and road replayed: the native
              ``PlantStepper.advance`` per step against the exported plant FMU stepped by fmpy (set the
              inputs, doStep, get the outputs: one FMI call each)
  closed loop the in-process loop (``run_closed_loop``: plant, supervisor, gates, controller) against the two
              FMUs connected by fmpy (``cosim.cosimulate``)
  scenario    the in-process loop of the bump against the same loop with the plant FMU as the scenario's plant

Each pair alternates ``--repeats`` times (default 5); prints the median per step [us] with its range and the
median of the per-repeat ratios. Not a test: the figures depend on the machine, the ratios less so.
    python scripts/tools/bench_fmi.py [--repeats N]
"""
import argparse
import statistics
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
        plants, loops, scenarios = [], [], []
        for _ in range(args.repeats):
            plants.append((native_plant(spec, r), fmu_plant(plant, r)))
            native = run_closed_loop(spec).wall_time / n
            co = cosimulate(plant, ctrl, spec.road, spec.duration)
            assert np.array_equal(co.theta, r.theta)
            loops.append((native, co.wall_time / n))
            scenarios.append((run_closed_loop(spec).wall_time / n, run_closed_loop(fmu_sc.loop_spec()).wall_time / n))
    print(f'bump, {n} steps at 1 kHz, {args.repeats} alternated repeats; us per step, median (range)\n')
    print('| what | native | FMI 2.0 via fmpy | ratio |')
    print('|---|---|---|---|')
    row('plant alone', 'PlantStepper', 'plant FMU', plants)
    row('closed loop', 'in-process loop', 'plant + controller FMUs', loops)
    row('scenario with plant.fmu', 'in-process loop', 'in-process loop, FMU plant', scenarios)


if __name__ == '__main__':
    main()
