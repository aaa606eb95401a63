#!/usr/bin/env python3
"""Benchmarks that print figures (not tests): ``scripts/bench.sh [--quick] [--out BENCHMARKS.md]``.

Plant step, controller step, the in-process closed loop (10 s at 1 kHz; scaling with the
simulated duration and the rate; peak memory), each with the numba kernels and as plain
Python (``SUSPENSION_JIT=0``, in a child process); the ROS graph in lockstep (every node
its own process, CPU pinning on and off, CPU time per node and step), ``scripts/run.sh`` as a
user runs it (wall, start-up, shut-down), real-time mode with and without SCHED_FIFO and with each
CPU placement, the live view's cost, what each topic form costs its publisher and subscribers
(topic_cost.py), the sweep throughput and the recorder's throughput. Each figure is the median
and the spread (min-max) of several runs. ``--out FILE`` replaces the part of FILE between the
markers below (the rest of the file, the prose around the table, is kept).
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

import topic_cost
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


_ROUGH = None


def _rough_road():
    """A 12 Hz, 3 cm road (wheel hop: the one-sided tyres of the realistic car leave it every cycle), 1 s."""
    global _ROUGH
    if _ROUGH is None:
        import math
        w = 2 * math.pi * 12.0
        _ROUGH = [(0.03 * math.sin(w * k * 1e-3), 0.03 * w * math.cos(w * k * 1e-3),
                   0.03 * math.sin(w * k * 1e-3 + 1.0), 0.03 * w * math.cos(w * k * 1e-3 + 1.0)) for k in range(1001)]
    return _ROUGH


def plant_steps_on(n, scenario):
    """The plant of a shipped scenario (its parameters and components) stepped on the rough road."""
    from suspension_bringup import scenario as S
    sc = S.load(scenario)
    p = HalfCar(sc.plant_params(), sc.plant_components())
    road = _rough_road()
    x = (0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0)
    for i in range(n):
        k = i % 1000
        x = p.step(x, 100.0, -50.0, road[k], road[k + 1], 1e-3)


_STATES = None


def controller_steps(n, backend=None):
    global _STATES
    if _STATES is None:
        _STATES = [tuple(map(float, y)) for y in run_closed_loop(LoopSpec(duration=2.0)).y]
    c = SuspensionController(ControllerConfig(backend=backend))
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


BEGIN, END = '<!-- bench:begin -->', '<!-- bench:end -->'


def in_child(expr: str, env_extra: dict) -> list:
    """Evaluate ``expr`` (a call of this module's functions) in a child Python with env_extra."""
    code = (f'import sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); import json, bench; '
            f'print(json.dumps(eval({expr!r}, vars(bench))))')
    out = subprocess.run([sys.executable, '-c', code], env={**os.environ, **env_extra}, check=True,
                         capture_output=True, text=True, timeout=900)
    return json.loads(out.stdout.strip().splitlines()[-1])


def scenario_run(env, *args):
    """One run_scenario.sh run in a temporary directory: (plant log, summary)."""
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / 'run'
        subprocess.run(['bash', str(ROOT / 'scripts/run_scenario.sh'), 'bump', *args, '--out', str(out), '--quiet'],
                       env=env, check=True, capture_output=True, timeout=900)
        return (out / 'logs' / 'plant.log').read_text(), json.loads((out / 'summary.json').read_text())


def graph_runs(duration, repeats, env, pin='auto'):
    """Lockstep runs of the whole graph: the plant's own wall time of the stepping, and the
    CPU time [us] each node spent per step while the plant stepped (from /proc)."""
    import re
    walls, cpu = [], {}
    for _ in range(repeats):
        log, s = scenario_run(env, '--duration', str(duration), '--pin', pin)
        assert s['steps'] == round(duration * 1000), s['steps']
        walls.append(float(re.search(r'simulated in ([0-9.]+) s wall', log).group(1)))
        start = s['cpu_s_at_plant_start']
        for node, c in s['cpu_s'].items():
            # the plant's own start-up (imports, discovery: about 0.6 s) is not subtracted
            cpu.setdefault(node, []).append((c - start.get(node, 0.0)) / s['steps'] * 1e6)
    return stats(walls), {k: stats(v) for k, v in cpu.items()}


def realtime_runs(duration, repeats, env, sched='auto', pin='auto'):
    """Real-time runs of the whole graph: stats of (on-time share [%], latency median, p99, max [us]) over the
    runs, and the scheduling the plant reported (summary.json's realtime block)."""
    cols, sched_seen = [], ''
    for _ in range(repeats):
        _, s = scenario_run(env, '--realtime', '--duration', str(duration), '--sched', sched, '--pin', pin)
        r = s['realtime']
        cols.append((100 * r['on_time_share'], r['latency_median_us'], r['latency_p99_us'], r['latency_max_us']))
        sched_seen = r['plant_scheduling']
    return [stats([c[i] for c in cols]) for i in range(4)], sched_seen


def sweep_throughput(n_laws=5, out_root=None):
    """A 200-run sweep of 10 s runs (5 laws x classes A-E x 2 speeds x 4 seeds), serial in this process
    and on a LocalCluster (one worker per CPU): (serial wall, cluster wall, cluster start-up, workers,
    mean compute per run) [s]. The tables are written in both cases."""
    from suspension_bringup import sweep
    laws = ['passive', 'skyhook', 'hybrid', 'lqr', 'proposed_normalized'][:n_laws]
    sw = {'name': 'bench', 'duration': 10.0, 'laws': laws,
          'road_classes': list('ABCDE'), 'speeds_kmh': [36.0, 72.0], 'payloads': ['nominal'], 'sensors': ['clean'],
          'seeds': [0, 1, 2, 3], 'regressor': 'piecewise'}
    with tempfile.TemporaryDirectory(dir=out_root) as d:
        t0 = time.perf_counter()
        sweep.run_sweep(sw, Path(d) / 'serial', serial=True, quiet=True)
        serial = time.perf_counter() - t0
        t0 = time.perf_counter()
        res = sweep.run_sweep(sw, Path(d) / 'cluster', quiet=True)
        cluster = time.perf_counter() - t0
        rows = [json.loads(ln) for ln in (Path(d) / 'cluster' / 'runs.jsonl').read_text().splitlines()]
    # the overhead: the workers' time per run up to the last result (not the tables) over its compute
    busy = res['runs_wall_s'] - res['cluster_start_s']
    return serial, cluster, res['cluster_start_s'], res['workers'], statistics.mean(r['wall_s'] for r in rows), \
        len(rows), busy


def view_overhead(repeats, env):
    """Lockstep stepping (real-time factor) of 10 s bump runs without the live view, then with the live view
    running and a Foxglove client (scripts/tools/foxglove_client, subscribed to every channel, on the observers'
    CPUs) connected: stats
    of each, and the messages the client received per run. None where Node.js or its packages are missing."""
    import shutil
    import socket

    from suspension_common.launching import free_port
    client_dir = ROOT / 'scripts' / 'tools' / 'foxglove_client'
    if shutil.which('node') is None or not (client_dir / 'node_modules').is_dir():
        return None
    plain = [10.0 / graph_runs(10.0, 1, env)[0][0] for _ in range(repeats)]
    port = free_port()
    view = subprocess.Popen(['bash', str(ROOT / 'scripts/view.sh'), '--port', str(port)], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        for _ in range(300):
            try:
                socket.create_connection(('127.0.0.1', port), timeout=0.2).close()
                break
            except OSError:
                time.sleep(0.1)
        with tempfile.TemporaryFile('w+') as out:      # a file, not a pipe: the client never waits on us
            # On the observers' CPUs, as view.sh puts the view (README: a viewer on the same machine goes
            # there too, or elsewhere): on the loop's CPU any busy process slows the loop, view or not.
            n = os.cpu_count() or 1
            pin = ['taskset', '-c', f'1-{n - 1}'] if n >= 2 and shutil.which('taskset') else []
            client = subprocess.Popen([*pin, 'node', str(client_dir / 'client.js'), f'ws://127.0.0.1:{port}', '--all',
                                       '--seconds', '600'], stdout=out, text=True)
            time.sleep(2.0)
            viewed = [10.0 / graph_runs(10.0, 1, env)[0][0] for _ in range(repeats)]
            client.terminate()
            client.wait(timeout=60)
            out.seek(0)
            received = sum(1 for line in out if '"kind":"message"' in line)
    finally:
        os.killpg(view.pid, 2)
        view.wait(timeout=30)
    return stats(plain), stats(viewed), received / repeats


def bare_exchange(env, mode='lockstep', steps=5000, prefix=(), fifo=0):
    """scripts/tools/bench_exchange.py once (under ``prefix``, e.g. taskset onto the loop's CPU; ``fifo``: its
    SCHED_FIFO priority, as the stack's loop runs): its figures."""
    out = subprocess.run([*prefix, sys.executable, str(Path(__file__).parent / 'bench_exchange.py'), '--mode', mode,
                          '--steps', str(steps), '--fifo', str(fifo), '--json'], env=env, check=True,
                         capture_output=True, text=True, timeout=300).stdout
    return json.loads(out.strip().splitlines()[-1])


def import_time(module: str, env) -> float:
    """Wall time [s] of a cold ``python -c 'import module'`` (what each node process pays first)."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, '-c', f'import {module}'], env=env, check=True, timeout=120)
    return time.perf_counter() - t0


def ratio_runs(repeats, env):
    """Figures that travel between machines, each against a baseline measured in the same run, alternated:
    lockstep stepping over the bare exchange's ceiling (both on the loop's CPU, as --pin auto places them);
    real time on time against the bare exchange at 1 kHz with the loop's CPU and priority; start-up of
    ``run.sh`` over the cold import of the heaviest node."""
    from suspension_bringup.runner import cpu_plan
    crit, _ = cpu_plan('auto')
    pin = ('taskset', '-c', ','.join(map(str, sorted(crit)))) if crit else ()
    out = {k: [] for k in ('bare_lockstep', 'lockstep', 'lockstep_share', 'bare_rt', 'rt', 'import', 'startup',
                           'startup_ratio', 'overhead')}
    for _ in range(repeats):
        bare = bare_exchange(env, 'lockstep', prefix=pin)['steps_per_s']
        (wall, _, _), _ = graph_runs(10.0, 1, env)
        out['bare_lockstep'].append(bare)
        out['lockstep'].append(10000 / wall)
        out['lockstep_share'].append(10000 / wall / bare)
        out['bare_rt'].append(100 * bare_exchange(env, 'realtime', prefix=pin, fifo=70)['on_time'])
        _, s = scenario_run(env, '--realtime', '--duration', '10')
        out['rt'].append(100 * s['realtime']['on_time_share'])
        imp = max(import_time(m, env) for m in ('halfcar_sim.sim_node',
                                                 'adaptive_suspension_controller.controller_node'))
        wall, summary = main_job_once(env)
        out['import'].append(imp)
        out['startup'].append(summary['startup_s'])
        out['startup_ratio'].append(summary['startup_s'] / imp)
        out['overhead'].append(wall - summary['startup_s'] - summary['stepping_wall_s'])
    return {k: stats(v) for k, v in out.items()}


def main_job_once(env) -> tuple[float, dict]:
    """``scripts/run.sh`` as a user runs it (set-up check included): the command's wall time [s], its summary."""
    with tempfile.TemporaryDirectory() as d:
        e = {k: v for k, v in env.items() if k != 'SUSPENSION_INVOKED_AT'}
        t0 = time.time()
        subprocess.run(['bash', str(ROOT / 'scripts/run.sh'), '--out', f'{d}/run', '--quiet'], env=e,
                       check=True, capture_output=True, timeout=900)
        return time.time() - t0, json.loads((Path(d) / 'run' / 'summary.json').read_text())


def main_job_runs(repeats, env):
    """``scripts/run.sh`` ``repeats`` times: stats of the command's wall time [s], startup_s and shutdown_s."""
    runs = [main_job_once(env) for _ in range(repeats)]
    return (stats([w for w, _ in runs]), stats([s['startup_s'] for _, s in runs]),
            stats([s['shutdown_s'] for _, s in runs]))


def recorder_throughput(rates, seconds, env):
    """Per rate: (asked, achieved, lost) from scripts/tools/bench_recorder.py."""
    out = subprocess.run([sys.executable, str(Path(__file__).parent / 'bench_recorder.py'), '--rates',
                          ','.join(str(r) for r in rates), '--seconds', str(seconds)], env=env, check=True,
                         capture_output=True, text=True, timeout=900).stdout
    rows = [ln.strip('|').split('|') for ln in out.splitlines() if ln.startswith('| ') and ln[2].isdigit()]
    return [(float(r[0]), float(r[1]), int(r[4])) for r in rows]


def write_section(path: Path, text: str):
    """Replace what lies between the markers in ``path`` (append the section when it has none)."""
    old = path.read_text() if path.exists() else '# Benchmarks\n'
    block = f'{BEGIN}\n{text}\n{END}'
    if BEGIN in old and END in old:
        new = old[:old.index(BEGIN)] + block + old[old.index(END) + len(END):]
    else:
        new = old.rstrip('\n') + '\n\n' + block + '\n'
    path.write_text(new)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--quick', action='store_true', help='fewer repeats, no 1000 s run, 10 s of real time')
    ap.add_argument('--out', type=Path, help='write the table into this markdown file (e.g. BENCHMARKS.md)')
    ap.add_argument('--ratios', action='store_true', help='only the figures measured against a baseline of the '
                    'same run (about 4 min): they compare machines')
    args = ap.parse_args(argv)
    if args.ratios:
        return ratios_main(args)
    rep = 3 if args.quick else 5
    rows = []
    plain = {'SUSPENSION_JIT': '0'}

    def row(name, target, med, lo, hi, unit, fmt='{:.2f}'):
        f = fmt.format
        rows.append(f'| {name} | {target} | {f(med)} {unit} | {f(lo)} - {f(hi)} {unit} |')
        print(rows[-1], flush=True)

    print('| figure | target | median | spread (min - max) |\n|---|---|---:|---:|')
    row('plant RK4 step (all forces), numba kernel', '<= 10 us', *per_call_us(plant_steps, 20000, rep), 'us', '{:.1f}')
    row('plant RK4 step, plain Python (SUSPENSION_JIT=0)', '-',
        *in_child(f'per_call_us(plant_steps, 20000, {rep})', plain), 'us', '{:.1f}')
    ratios = []
    for _ in range(rep):     # alternating, in the same process: a ratio that does not depend on the machine
        paper = per_call_us(lambda n: plant_steps_on(n, 'bump'), 20000, 1)[0]
        real = per_call_us(lambda n: plant_steps_on(n, 'realistic_sedan'), 20000, 1)[0]
        ratios.append(real / paper)
    row('plant RK4 step with every component on (realistic_sedan: one-sided tyres lifting off, curves, bump '
        'stops) / the paper\'s model, same 12 Hz road, numba', '<= 2x', *stats(ratios), 'x', '{:.2f}')
    row('controller step, both channels (proposed_normalized), numba kernel', '<= 50 us',
        *per_call_us(controller_steps, 5000, rep), 'us', '{:.1f}')
    row('controller step, numpy reference channel (no numba)', '-',
        *per_call_us(lambda n: controller_steps(n, 'numpy'), 5000, rep), 'us', '{:.1f}')
    med, lo, hi = loop_wall(10.0, 1000.0, rep)
    row('in-process loop (plant, road, controller, monitor), 10 s at 1 kHz: wall time', '<= 0.2 s (50x)',
        med, lo, hi, 's', '{:.3f}')
    row('in-process loop, 10 s at 1 kHz: real-time factor', '>= 50x', 10 / med, 10 / hi, 10 / lo, 'x', '{:.1f}')
    med, lo, hi = in_child('loop_wall(10.0, 1000.0, 2)', plain)
    row('in-process loop, 10 s at 1 kHz, plain Python + numpy (SUSPENSION_JIT=0): real-time factor', '-',
        10 / med, 10 / hi, 10 / lo, 'x', '{:.1f}')
    for dur in ((10.0, 100.0) if args.quick else (10.0, 100.0, 1000.0)):
        med, lo, hi = loop_wall(dur, 1000.0, 1 if dur > 100 else (2 if dur > 10 else rep))
        row(f'in-process loop, {dur:g} s at 1 kHz: wall per simulated second', 'linear in duration',
            med / dur, lo / dur, hi / dur, 's/s', '{:.4f}')
    for rate in (500.0, 1000.0, 2000.0, 5000.0):
        med, lo, hi = loop_wall(10.0, rate, 1 if args.quick else 2)
        row(f'in-process loop, 10 s at {rate:g} Hz: wall per step', 'linear in rate',
            med / (10 * rate) * 1e6, lo / (10 * rate) * 1e6, hi / (10 * rate) * 1e6, 'us', '{:.1f}')
    for dur in ((10.0, 100.0) if args.quick else (10.0, 100.0, 1000.0)):
        m = loop_peak_memory_mib(dur)
        row(f'in-process loop, {dur:g} s streaming (keep=False): peak Python allocations', 'flat in duration',
            m, m, m, 'MiB', '{:.2f}')
    env = dict(os.environ)
    env.setdefault('ROS_DOMAIN_ID', '57')
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    (med, lo, hi), cpu = graph_runs(10.0, 3 if args.quick else 5, env)
    row('ROS graph lockstep (5 processes, --pin auto), 10 s at 1 kHz: plant wall time', '<= 5 s (2x)',
        med, lo, hi, 's')
    row('ROS graph lockstep (--pin auto): real-time factor', '>= 2x', 10 / med, 10 / hi, 10 / lo, 'x')
    for node in ('plant', 'controller', 'road', 'monitor', 'recorder'):
        if node in cpu:
            row(f'ROS graph lockstep (--pin auto): CPU time of the {node} per step', '-', *cpu[node], 'us', '{:.0f}')
    (med, lo, hi), _ = graph_runs(10.0, 1 if args.quick else 3, env, pin='off')
    row('ROS graph lockstep (--pin off, the scheduler decides): real-time factor', '-',
        10 / med, 10 / hi, 10 / lo, 'x')
    (med, lo, hi), (umed, ulo, uhi), (dmed, dlo, dhi) = main_job_runs(3, env)
    row('`scripts/run.sh` (10 s bump, lockstep, set-up check included): wall time of the command', '<= 8 s',
        med, lo, hi, 's')
    row('same: start-up, invocation to the first step (summary.json startup_s)', '<= 2.5 s', umed, ulo, uhi, 's')
    row('same: shut-down, last step to the bag closed (shutdown_s)', '<= 1.5 s', dmed, dlo, dhi, 's')
    (med, lo, hi), _ = graph_runs(10.0, 1 if args.quick else 3, env, pin='split')
    row('ROS graph lockstep (--pin split: the plant alone on a CPU): real-time factor', '-',
        10 / med, 10 / hi, 10 / lo, 'x')
    rt_s = 10.0 if args.quick else 60.0
    for sched, pin, reps, target in (('auto', 'auto', 1 if args.quick else 3, '>= 99.5 %'),
                                     ('auto', 'off', 1, '-'), ('auto', 'split', 1, '-'),
                                     ('other', 'auto', 1 if args.quick else 2, '>= 90 %'), ('other', 'off', 1, '-')):
        (on, lat, p99, mx), got = realtime_runs(rt_s, reps, env, sched, pin)
        name = f'real time at 1 kHz, {rt_s:g} s, --sched {sched} --pin {pin} ({got})'
        row(f'{name}: commands before the next step', target, *on, '%')
        row(f'{name}: command latency median', '-', *lat, 'us', '{:.0f}')
        row(f'{name}: command latency p99', '<= 1000 us' if sched == 'auto' and pin == 'auto' else '-', *p99, 'us',
            '{:.0f}')
        row(f'{name}: command latency max', '-', *mx, 'us', '{:.0f}')
    ov = view_overhead(1 if args.quick else 3, env)
    if ov is not None:
        (pm, plo, phi), (vm, vlo, vhi), got = ov
        row('lockstep real-time factor, 10 s bump, without the live view', '-', pm, plo, phi, 'x')
        row(f'same with the live view (default topics) and a Foxglove client subscribed to all of them, both on the '
            f'observers\' CPUs ({got:.0f} messages per run received)', 'within 10 %', vm, vlo, vhi, 'x')
    for r in topic_cost.measure(2000 if args.quick else 3000, 3, env):
        for key, who in (('publish', f'publisher ({r["publisher"]})'), ('typed', 'typed subscriber'),
                         ('raw', 'raw subscriber (recorder)')):
            med, lo, hi = r[key]
            k = r['samples']
            row(f'topic cost, {r["label"]}: CPU of the {who} per message' + (f', per step (/{k})' if k > 1 else ''),
                '-', med / k, lo / k, hi / k, 'us', '{:.1f}')
    serial, cluster, start, nw, per_run, n, busy = sweep_throughput()
    row(f'sweep of {n} runs of 10 s (5 laws, ISO A-E, 2 speeds, 4 seeds): serial, one process', '-', serial, serial,
        serial, 's', '{:.1f}')
    row(f'same on a LocalCluster of {nw} workers: wall (cluster start-up {start:.1f} s included)', '< 60 s',
        cluster, cluster, cluster, 's', '{:.1f}')
    row('same: runs per second, LocalCluster over serial', '>= 1.7x', serial / cluster, serial / cluster,
        serial / cluster, 'x')
    row('same, cluster start-up left out: runs per second over serial', '-', serial / (cluster - start),
        serial / (cluster - start), serial / (cluster - start), 'x')
    over = 100 * (busy * nw / n - per_run) / per_run
    row('same: per-run overhead on the cluster (worker time per run over its compute)', '< 5 %', over, over, over,
        '%', '{:.1f}')
    rates = (5000, 10000, 20000, 40000) if args.quick else (2000, 5000, 10000, 20000, 30000, 40000, 60000)
    secs = 3.0 if args.quick else 10.0
    res = recorder_throughput(rates, secs, env)
    for asked, achieved, lost in res:
        rows.append(f'| recorder: HalfCarState asked at {asked:g} msg/s for {secs:g} s (published at {achieved:.0f} '
                    f'msg/s) | no loss | {lost} lost | - |')
        print(rows[-1], flush=True)
    ok = [a for _, a, lost in res if lost == 0]
    if ok:
        row('recorder: highest rate published and recorded without loss', '-', max(ok), max(ok), max(ok), 'msg/s',
            '{:.0f}')
    if args.out:
        from suspension_common.jit import BACKEND
        head = [f'Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, '
                f'{platform.platform()}; kernels: {BACKEND}; date {datetime.date.today()}.',
                f'Command: `scripts/bench.sh{" --quick" if args.quick else ""}`.', '',
                '| figure | target | median | spread (min - max) |', '|---|---|---:|---:|']
        write_section(args.out, '\n'.join(head + rows))
        print(f'\nwritten: {args.out}')
    return 0


def ratio_rows(r: dict) -> list[tuple]:
    """The ratio figures as (name, target, (median, min, max), unit, format)."""
    return [
        ('bare exchange (2 processes, HalfCarState -> ActuatorCommand, nothing computed, on the loop\'s CPU): '
         'lockstep ceiling', '-', r['bare_lockstep'], 'steps/s', '{:.0f}'),
        ('ROS graph lockstep (5 processes, --pin auto), 10 s bump', '-', r['lockstep'], 'steps/s', '{:.0f}'),
        ('same: lockstep over the bare exchange ceiling of the same run', '>= 0.85', r['lockstep_share'], 'x',
         '{:.2f}'),
        ('bare exchange in real time at 1 kHz (loop\'s CPU, executor and receive threads SCHED_FIFO 70, CPU latency '
         'request held): answers before the next step', '-',
         r['bare_rt'], '%', '{:.2f}'),
        ('real time at 1 kHz, 10 s bump, defaults: commands before the next step', '>= 99.5 %', r['rt'], '%',
         '{:.2f}'),
        ('cold import of the heaviest node module (plant or controller node)', '-', r['import'], 's', '{:.2f}'),
        ('`scripts/run.sh`: start-up (invocation to the first step)', '-', r['startup'], 's', '{:.2f}'),
        ('same: start-up over the cold import of the heaviest node', '<= 2.5x', r['startup_ratio'], 'x', '{:.2f}'),
        ('same: wall time - start-up - stepping (shut-down and the summary)', '<= 0.5 s', r['overhead'], 's',
         '{:.2f}')]


def ratios_main(args) -> int:
    env = dict(os.environ)
    env.setdefault('ROS_DOMAIN_ID', '57')
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    print('| figure | target | median | spread (min - max) |\n|---|---|---:|---:|')
    for name, target, (med, lo, hi), unit, fmt in ratio_rows(ratio_runs(3, env)):
        f = fmt.format
        print(f'| {name} | {target} | {f(med)} {unit} | {f(lo)} - {f(hi)} {unit} |', flush=True)
    if args.out:
        print(f'(--ratios does not write {args.out}: paste the rows where they belong)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
