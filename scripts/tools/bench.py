#!/usr/bin/env python3
"""Benchmarks that print figures (not tests): ``scripts/bench.sh [--quick] [--out BENCHMARKS.md]``.

Plant step, controller step, the in-process closed loop (10 s at 1 kHz; scaling with the
simulated duration and the rate; peak memory) and the ROS graph in lockstep (every node
its own process). Each figure is the median and the spread (min-max) of several runs.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

from adaptive_suspension_controller.controller import ControllerConfig, SuspensionController
from halfcar_sim.plant import FLAT_ROAD, HalfCar
from suspension_bringup.closedloop import LoopSpec, run_closed_loop

ROOT = Path(__file__).resolve().parents[2]


def stats(xs):
    return statistics.median(xs), min(xs), max(xs)


def per_call_us(fn, n, repeats):
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(n)
        out.append((time.perf_counter() - t0) / n * 1e6)
    return stats(out)


def plant_steps(n):
    p = HalfCar()
    x = (0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0)
    for _ in range(n):
        x = p.step(x, 100.0, -50.0, FLAT_ROAD, FLAT_ROAD, 1e-3)


_STATES = None


def controller_steps(n):
    global _STATES
    if _STATES is None:
        _STATES = [tuple(y) for y in run_closed_loop(LoopSpec(duration=2.0)).y]
    c = SuspensionController(ControllerConfig())
    for i in range(n):
        c.step(_STATES[i % len(_STATES)])


def loop_wall(duration, rate, repeats):
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run_closed_loop(LoopSpec(duration=duration, rate=rate), keep=False)
        walls.append(time.perf_counter() - t0)
    return stats(walls)


def loop_peak_memory_mib(duration):
    tracemalloc.start()
    run_closed_loop(LoopSpec(duration=duration), keep=False)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 2**20


def graph_run(duration, repeats, env):
    """Wall time of the plant's stepping in a lockstep run of the whole graph (its own count)."""
    import re
    figs = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as d:
            out = Path(d) / 'run'
            subprocess.run(['bash', str(ROOT / 'scripts/run_scenario.sh'), 'bump', '--duration', str(duration),
                            '--out', str(out), '--quiet'], env=env, check=True, capture_output=True, timeout=600)
            log = (out / 'logs' / 'plant.log').read_text()
            figs.append(float(re.search(r'simulated in ([0-9.]+) s wall', log).group(1)))
            s = json.loads((out / 'summary.json').read_text())
            assert s['steps'] == round(duration * 1000), s['steps']
    return stats(figs)


def realtime_run(duration, env):
    """Real-time mode with the whole graph: on-time share and command latency (the plant's count)."""
    import re
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / 'run'
        subprocess.run(['bash', str(ROOT / 'scripts/run_scenario.sh'), 'bump', '--realtime', '--duration',
                        str(duration), '--out', str(out), '--quiet'], env=env, check=True, capture_output=True,
                       timeout=600)
        log = (out / 'logs' / 'plant.log').read_text()
    m = re.search(r'median (\d+), p99 (\d+), max (\d+) over (\d+) commands; on time \(before the next step\) '
                  r'([0-9.]+) %', log)
    return [float(g) for g in m.groups()]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--quick', action='store_true', help='fewer repeats, no 1000 s run')
    ap.add_argument('--out', type=Path, help='write the markdown here (e.g. BENCHMARKS.md)')
    args = ap.parse_args(argv)
    rep = 3 if args.quick else 5
    rows = []

    def row(name, target, med, lo, hi, unit, fmt='{:.2f}'):
        f = fmt.format
        rows.append(f'| {name} | {target} | {f(med)} {unit} | {f(lo)} - {f(hi)} {unit} |')
        print(rows[-1], flush=True)

    print('| figure | target | median | spread (min - max) |\n|---|---|---:|---:|')
    row('plant RK4 step (all forces)', '<= 10 us', *per_call_us(plant_steps, 20000, rep), 'us', '{:.1f}')
    row('controller step, both channels (proposed_normalized)', '<= 50 us',
        *per_call_us(controller_steps, 5000, rep), 'us', '{:.1f}')
    med, lo, hi = loop_wall(10.0, 1000.0, rep)
    row('in-process loop, 10 s at 1 kHz: wall time', '<= 0.2 s (50x)', med, lo, hi, 's', '{:.3f}')
    row('in-process loop, 10 s at 1 kHz: real-time factor', '>= 50x', 10 / med, 10 / hi, 10 / lo, 'x', '{:.1f}')
    for dur in ((10.0, 100.0) if args.quick else (10.0, 100.0, 1000.0)):
        med, lo, hi = loop_wall(dur, 1000.0, 1 if dur > 100 else (2 if dur > 10 else rep))
        row(f'in-process loop, {dur:g} s at 1 kHz: wall per simulated second', 'linear in duration',
            med / dur, lo / dur, hi / dur, 's/s', '{:.4f}')
    for rate in (500.0, 1000.0, 2000.0, 5000.0):
        med, lo, hi = loop_wall(10.0, rate, 1 if args.quick else 2)
        row(f'in-process loop, 10 s at {rate:g} Hz: wall per step', 'linear in rate',
            med / (10 * rate) * 1e6, lo / (10 * rate) * 1e6, hi / (10 * rate) * 1e6, 'us', '{:.1f}')
    for dur in (10.0, 100.0):
        m = loop_peak_memory_mib(dur)
        row(f'in-process loop, {dur:g} s streaming (keep=False): peak Python allocations', 'flat in duration',
            m, m, m, 'MiB', '{:.2f}')
    env = dict(os.environ)
    env.setdefault('ROS_DOMAIN_ID', '57')
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    med, lo, hi = graph_run(10.0, 1 if args.quick else 3, env)
    row('ROS graph lockstep (5 processes), 10 s at 1 kHz: plant wall time', '<= 5 s (2x)', med, lo, hi, 's')
    row('ROS graph lockstep: real-time factor', '>= 2x', 10 / med, 10 / hi, 10 / lo, 'x')
    rt = 10.0 if args.quick else 60.0
    med_us, p99_us, max_us, n_cmd, on_time = realtime_run(rt, env)
    row(f'real time at 1 kHz, {rt:g} s, whole graph: steps whose command came before the next step', '>= 99.5 %',
        on_time, on_time, on_time, '%')
    row(f'real time at 1 kHz, {rt:g} s: command latency (median; p99 - max in the last column)', '-',
        med_us, p99_us, max_us, 'us', '{:.0f}')
    if args.out:
        head = ['# Benchmarks', '', f'Machine: {platform.machine()}, {os.cpu_count()} cores, Python '
                f'{platform.python_version()}, {platform.platform()}; date {datetime.date.today()}.',
                f'Command: `scripts/bench.sh{" --quick" if args.quick else ""}`.', '',
                '| figure | target | median | spread (min - max) |', '|---|---|---:|---:|']
        args.out.write_text('\n'.join(head + rows) + '\n')
        print(f'\nwritten: {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
