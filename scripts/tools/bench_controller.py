#!/usr/bin/env python3
"""Benchmark: compute time of one controller step (both channels, P/Q/H and the law).

Replays the measured states of an in-process bump run through a fresh controller and
times each ``SuspensionController.step`` with perf_counter_ns. Prints median, p90, p99
and max per law. Not a test: figures depend on the machine.
    python scripts/tools/bench_controller.py      (after: source scripts/env.sh)
"""
import argparse
import statistics
import time

import numpy as np
from adaptive_suspension_controller.controller import SuspensionController
from suspension_bringup import scenario as S
from suspension_bringup.closedloop import LoopSpec, run_closed_loop


def bench(law, regressor, states, repeats):
    samples = []
    for _ in range(repeats):
        # proposed_iv with the settings it runs with (its probe: controller.IV_SETTINGS)
        data = S.set_law({'name': 'bench', 'controller': {'regressor': regressor}}, law)
        ctrl = SuspensionController(S.validate(data).controller_config())
        step = ctrl.step
        clock = time.perf_counter_ns
        for x in states:
            t0 = clock()
            step(x)
            samples.append(clock() - t0)
    a = np.array(samples) / 1000.0
    return statistics.median(a), np.percentile(a, 90), np.percentile(a, 99), a.max()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--duration', type=float, default=5.0, help='simulated seconds of states to replay')
    ap.add_argument('--repeats', type=int, default=3)
    ap.add_argument('--laws', default='proposed_normalized,proposed,gradient,sigma_modification,e_modification,'
                    'proposed_iv')
    ap.add_argument('--regressor', default='piecewise')
    args = ap.parse_args()
    states = [tuple(x) for x in run_closed_loop(LoopSpec(duration=args.duration)).y]
    print(f'controller step, both channels, {len(states)} states x {args.repeats} runs, regressor {args.regressor}')
    print('| law | median [us] | p90 [us] | p99 [us] | max [us] |')
    print('|---|---:|---:|---:|---:|')
    for law in args.laws.split(','):
        med, p90, p99, mx = bench(law, args.regressor, states, args.repeats)
        print(f'| {law} | {med:.1f} | {p90:.1f} | {p99:.1f} | {mx:.0f} |')


if __name__ == '__main__':
    main()
