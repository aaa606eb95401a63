#!/usr/bin/env python3
"""Benchmark: compute time of one controller step (both channels, P/Q/H and the law).

Replays the measured states of an in-process bump run through a fresh controller and
times each ``SuspensionController.step`` with perf_counter_ns. Prints median, p90, p99
and max per law, and of the work done off the control path after a step's command (lqr_adaptive's
gain updates: ``SuspensionController.work``). ``--estimator accel_iv`` replays the run's body
accelerations too (the accelerometer estimator). Not a test: figures depend on the machine.
    python scripts/tools/bench_controller.py [--laws lqr,lqr_adaptive] [--estimator accel_iv]
"""
import argparse
import statistics
import time

import numpy as np
from adaptive_suspension_controller.controller import SuspensionController
from adaptive_suspension_controller.estimator import ESTIMATORS
from suspension_bringup import scenario as S
from suspension_bringup.closedloop import LoopSpec, run_closed_loop


def bench(law, regressor, states, accels, repeats, estimator='auto'):
    samples, work = [], []
    for _ in range(repeats):
        # proposed_iv with the settings it runs with (its probe: controller.IV_SETTINGS)
        data = S.set_law({'name': 'bench', 'controller': {'regressor': regressor, 'estimator': estimator}}, law)
        ctrl = SuspensionController(S.validate(data).controller_config())
        step = ctrl.step
        clock = time.perf_counter_ns
        for x, acc in zip(states, accels):
            t0 = clock()
            step(x, None, None, acc)
            t1 = clock()
            samples.append(t1 - t0)
            if ctrl.has_work:
                ctrl.work()
                work.append(clock() - t1)
    a = np.array(samples) / 1000.0
    w = np.array(work) / 1000.0 if work else np.zeros(1)
    return statistics.median(a), np.percentile(a, 90), np.percentile(a, 99), a.max(), len(work), w.max()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--duration', type=float, default=5.0, help='simulated seconds of states to replay')
    ap.add_argument('--repeats', type=int, default=3)
    ap.add_argument('--laws', default='proposed_normalized,proposed,gradient,sigma_modification,e_modification,'
                    'proposed_iv')
    ap.add_argument('--regressor', default='piecewise')
    ap.add_argument('--estimator', default='auto', choices=ESTIMATORS,
                    help='accel_iv (or auto) replays the body accelerations; law: none')
    args = ap.parse_args()
    r = run_closed_loop(LoopSpec(duration=args.duration))
    states = [tuple(x) for x in r.y]
    accels = ([tuple(a) for a in r.outputs[:, :2]] if args.estimator == 'accel_iv'
              else [None] * len(states))
    print(f'controller step, both channels, {len(states)} states x {args.repeats} runs, regressor {args.regressor}, '
          f'estimator {args.estimator}')
    print('| law | median [us] | p90 [us] | p99 [us] | max [us] | work shares | max work share [us] |')
    print('|---|---:|---:|---:|---:|---:|---:|')
    for law in args.laws.split(','):
        med, p90, p99, mx, nw, wmx = bench(law, args.regressor, states, accels, args.repeats, args.estimator)
        print(f'| {law} | {med:.1f} | {p90:.1f} | {p99:.1f} | {mx:.0f} | {nw} | {wmx:.0f} |')


if __name__ == '__main__':
    main()
