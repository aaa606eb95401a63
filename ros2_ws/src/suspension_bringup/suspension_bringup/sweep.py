"""Seeded Monte Carlo sweeps on Dask: every combination of a sweep file is one closed-loop run.

    python -m suspension_bringup.sweep SWEEP.yaml [--scheduler ADDRESS] [--workers N] [--out DIR]
                                       [--serial] [--bags]

A sweep file names lists of laws, ISO 8608 road classes (A-H), speeds [km/h], plants (paper: Table 2's
model; realistic: the realistic_sedan scenario's car of real components and actuators), payloads (nominal,
heavy: M + 300 kg, I x 1.25 on either plant), sensor sets (clean, typical, poor: the noise of the shipped
sensors_* scenarios), seeds (of the road and of the noise) and one duration [s]. Each combination is one
in-process closed loop, the same code as ``run_scenario.sh --offline`` (a bag only with --bags), scored by
analysis.scorecard.

Engine: Dask distributed. Without --scheduler a LocalCluster with one single-threaded worker process
per CPU (--workers N otherwise); with ``--scheduler tcp://HOST:8786`` the same sweep goes to a running
cluster (``dask scheduler`` and ``dask worker`` processes that run this workspace: source
scripts/env.sh first). --serial runs in this process, no Dask.

Every run is keyed by a hash of its spec; each finished run is appended at once to
``OUT/runs.jsonl``, so an interrupted sweep started again does only the missing runs and no run is
done twice; a failed run is a row with its error. At the end: ``OUT/results.parquet`` and
``results.csv`` (one row per run, in the sweep's order), ``OUT/summary.md`` (each controller against
passive per road class) and figures.
"""
from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import math
import os
import sys
import time
import traceback
from pathlib import Path

import yaml
from suspension_common import yaml_text

from . import scenario as scn

ROAD_CLASSES = ('A', 'B', 'C', 'D', 'E', 'F', 'G', 'H')
SENSOR_SCENARIOS = {'clean': None, 'typical': 'sensors_typical', 'poor': 'sensors_poor'}
PAYLOAD_SCENARIOS = {'nominal': None, 'heavy': 'heavy_payload'}
PLANT_SCENARIOS = {'paper': None, 'realistic': 'realistic_sedan'}     # the plant and actuator of that scenario
KEYS = {'name': str, 'duration': float, 'laws': list, 'road_classes': list, 'speeds_kmh': list, 'payloads': list,
        'sensors': list, 'seeds': list, 'regressor': str, 'plants': list}
SPEC_FIELDS = ('law', 'road_class', 'speed_kmh', 'payload', 'sensors', 'seed', 'duration', 'regressor', 'plant')


class SweepError(ValueError):
    pass


def load_sweep(path: str | Path) -> dict:
    """The sweep file, checked: unknown keys, laws, classes, payloads and sensor sets are refused by name."""
    try:
        data = yaml_text.load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise SweepError(f'{path}: {exc}') from None
    if not isinstance(data, dict):
        raise SweepError(f'{path}: a mapping of {", ".join(KEYS)} expected')
    unknown = sorted(set(data) - set(KEYS))
    if unknown:
        raise SweepError(f'{path}: unknown key(s) {unknown}; valid: {", ".join(KEYS)}')
    sw = {'name': Path(path).stem, 'duration': 10.0, 'payloads': ['nominal'], 'sensors': ['clean'], 'seeds': [0],
          'regressor': 'piecewise', 'plants': ['paper'], **data}
    for key in ('laws', 'road_classes', 'speeds_kmh', 'plants'):
        if not sw.get(key):
            raise SweepError(f'{path}: {key} must be a non-empty list')
    for key, valid in (('laws', scn.LAWS), ('road_classes', ROAD_CLASSES), ('payloads', PAYLOAD_SCENARIOS),
                       ('sensors', SENSOR_SCENARIOS), ('plants', PLANT_SCENARIOS)):
        bad = [v for v in sw[key] if v not in valid]
        if bad:
            raise SweepError(f'{path}: {key} {bad} not valid; valid: {", ".join(valid)}')
    if not (isinstance(sw['duration'], (int, float)) and 0 < sw['duration'] <= 3600):
        raise SweepError(f'{path}: duration must be within (0, 3600] s, got {sw["duration"]!r}')
    if not all(isinstance(v, (int, float)) and 0 < v <= 250 for v in sw['speeds_kmh']):
        raise SweepError(f'{path}: speeds_kmh must be within (0, 250], got {sw["speeds_kmh"]}')
    if not all(isinstance(v, int) and v >= 0 for v in sw['seeds']):
        raise SweepError(f'{path}: seeds must be integers >= 0, got {sw["seeds"]}')
    return sw


def expand(sw: dict) -> list[dict]:
    """Every run of the sweep, in a fixed order (plants outermost, then laws)."""
    return [dict(zip(SPEC_FIELDS, (law, cls, float(v), pay, sens, seed, float(sw['duration']), sw['regressor'],
                                   plant)))
            for plant, law, cls, v, pay, sens, seed in itertools.product(
                sw.get('plants', ['paper']), sw['laws'], sw['road_classes'], sw['speeds_kmh'], sw['payloads'],
                sw['sensors'], sw['seeds'])]


def spec_key(spec: dict) -> str:
    """The run's identity: a hash of its spec (same spec, same key, on any machine). The paper's plant is
    left out of it, so that the runs of a sweep written before plants were an axis keep their keys."""
    ident = {k: spec[k] for k in SPEC_FIELDS if not (k == 'plant' and spec.get(k, 'paper') == 'paper')}
    return hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:16]


def _shipped_section(name: str | None, section: str) -> dict:
    if name is None:
        return {}
    return dict(yaml_text.load(scn.shipped()[name].read_text()).get(section) or {})


def _plant_section(plant: str, payload: str) -> dict:
    """The run's ``plant:`` keys: the plant's, with the payload's change of M and I against Table 2 (the payload
    scenarios are written for it) carried over: the same added mass, the inertia scaled alike."""
    from suspension_common.vehicle import TABLE2
    out = _shipped_section(PLANT_SCENARIOS[plant], 'plant')
    pay = _shipped_section(PAYLOAD_SCENARIOS[payload], 'plant')
    if 'M' in pay:
        out['M'] = out.get('M', TABLE2.M) + (pay.pop('M') - TABLE2.M)
    if 'I' in pay:
        out['I'] = out.get('I', TABLE2.I) * (pay.pop('I') / TABLE2.I)
    return {**out, **pay}


def scenario_of(spec: dict) -> scn.Scenario:
    """The scenario of one run: from equilibrium (not the paper's x(0): the road, not an initial offset,
    makes the metrics) on an ISO 8608 road of the class at the speed, seeded; the payload's plant, the
    sensor set's noise (its seed the run's seed) and the sensor_sigma its scenario tells the controller;
    the law with the settings scenario.set_law gives it."""
    data = {'name': f'sweep-{spec_key(spec)}', 'duration': spec['duration'], 'initial_state': [0.0] * 8,
            'road': {'type': 'iso8608', 'iso_class': spec['road_class'], 'speed': spec['speed_kmh'] / 3.6,
                     'seed': spec['seed']},
            'plant': _plant_section(spec.get('plant', 'paper'), spec['payload']),
            'controller': {'regressor': spec['regressor']}}
    actuator = _shipped_section(PLANT_SCENARIOS[spec.get('plant', 'paper')], 'actuator')
    if actuator:
        data['actuator'] = actuator
    noise = _shipped_section(SENSOR_SCENARIOS[spec['sensors']], 'noise')
    if noise:
        data['noise'] = {**noise, 'seed': spec['seed']}
        # what the controller is told of those sensors (their data sheet: the default estimator's compensation)
        told = _shipped_section(SENSOR_SCENARIOS[spec['sensors']], 'controller').get('sensor_sigma')
        if told:
            data['controller']['sensor_sigma'] = told
    scn.set_law(data, spec['law'])
    return scn.validate(data, data['name'])


def run_one(spec: dict, bag_dir: str | None = None) -> dict:
    """One run: its row (the spec, ``key``, ``status`` ok/error, ``error``, ``wall_s``, the scorecard)."""
    from .analysis import from_loop, scorecard
    from .closedloop import run_closed_loop
    row = {'key': spec_key(spec), **spec, 'status': 'ok', 'error': '', 'worker_pid': os.getpid()}
    t0 = time.perf_counter()
    try:
        sc = scenario_of(spec)
        observer = bag = None
        if bag_dir:
            from .offline_bag import OfflineBag
            bag = OfflineBag(Path(bag_dir) / row['key'], sc)
            observer = bag.listen
        result = run_closed_loop(sc.loop_spec(), listen=observer)
        if bag is not None:
            bag.close()
        p = sc.final_plant_params()
        run = from_loop(result, sc.law, sc.regressor)
        row.update(scorecard(run, sc.monitor_settings()['deflection_limit'], p.a, p.b, p.M, p.I))
        if not all(math.isfinite(v) for v in row.values() if isinstance(v, float)):
            raise FloatingPointError('non-finite metrics (the run diverged)')
    except Exception as exc:        # a failed run is a row with its error, not a crash of the sweep
        row.update(status='error', error=f'{exc.__class__.__name__}: {exc}',
                   traceback=traceback.format_exc(limit=3))
    row['wall_s'] = time.perf_counter() - t0
    return row


class ResultStore:
    """``runs.jsonl``: one JSON row per finished run, appended and flushed at once; a key seen twice
    (a run redone after a lost worker) is kept once, the first time."""

    def __init__(self, path: Path):
        self.path = path
        self.rows: dict[str, dict] = {}
        if path.exists():
            for line in path.read_text().splitlines():
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:      # a line cut short by a kill: that run is done again
                    continue
                if row.get('status') == 'ok' and 'airborne_s_front' not in row:
                    continue        # scored before the airborne time replaced lift-off: done again, not mixed in
                self.rows.setdefault(row['key'], row)
        self.fh = path.open('a')

    def add(self, row: dict) -> bool:
        if row['key'] in self.rows:
            return False
        self.rows[row['key']] = row
        self.fh.write(json.dumps(row) + '\n')
        self.fh.flush()
        return True

    def close(self):
        self.fh.close()


class Progress:
    """'[sweep] done / total, runs per second, ETA' on stderr, at most twice a second and at the end."""

    def __init__(self, total: int, already: int, quiet: bool = False):
        self.total, self.done, self.new, self.quiet = total, already, 0, quiet
        self.t0 = self.last = time.monotonic()

    def step(self, final: bool = False):
        now = time.monotonic()
        if self.quiet or (not final and now - self.last < 0.5):
            return
        self.last = now
        rate = self.new / max(now - self.t0, 1e-9)
        eta = (self.total - self.done) / rate if rate > 0 else float('nan')
        print(f'[sweep] {self.done} / {self.total} runs, {rate:.2f} runs/s, ETA {eta:.0f} s', file=sys.stderr,
              flush=True)


def _cluster(scheduler: str | None, workers: int | None):
    import dask
    from dask.distributed import Client, LocalCluster
    if scheduler:
        return Client(scheduler, timeout=30), None
    # Dask's nanny starts workers with MALLOC_TRIM_THRESHOLD_=65536: glibc then hands memory back at
    # every large free, and each run allocates its arrays anew: 303-310 ms per 10 s run in a worker
    # against 220 ms in a plain process; without it 242 ms (docs/baselines.md). The thread limits stay.
    env = dict(dask.config.get('distributed.nanny.pre-spawn-environ', {}))
    env.pop('MALLOC_TRIM_THRESHOLD_', None)
    dask.config.set({'distributed.nanny.pre-spawn-environ': env})
    cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    return Client(cluster), cluster


def run_sweep(sw: dict, out: Path, scheduler: str | None = None, workers: int | None = None, serial: bool = False,
              bags: bool = False, quiet: bool = False) -> dict:
    """Run what is missing of the sweep into ``out``; write the tables. Returns counts, the wall time (tables
    included), the part of it spent starting or joining the cluster and the number of workers."""
    out.mkdir(parents=True, exist_ok=True)
    specs = expand(sw)
    store = ResultStore(out / 'runs.jsonl')
    todo = [s for s in specs if spec_key(s) not in store.rows]
    progress = Progress(len(specs), len(specs) - len(todo), quiet)
    bag_dir = str(out / 'bags') if bags else None
    t0 = time.perf_counter()
    started, n_workers = 0.0, 1
    try:
        if serial or not todo:
            for s in todo:
                progress.new += store.add(run_one(s, bag_dir))
                progress.done += 1
                progress.step()
        else:
            started, n_workers = _run_on_cluster(todo, bag_dir, store, progress, scheduler, workers, t0)
    finally:
        store.close()
    progress.step(final=True)
    runs_wall = time.perf_counter() - t0      # to the last result, before the tables and figures
    rows = [store.rows[spec_key(s)] for s in specs if spec_key(s) in store.rows]
    write_tables(rows, out)
    (out / 'summary.md').write_text(summary_markdown(rows, sw))
    figures(rows, out)
    wall = time.perf_counter() - t0
    return {'runs_wall_s': runs_wall, 'runs': len(specs), 'done_now': progress.new, 'already': len(specs) - len(todo),
            'failed': sum(r['status'] != 'ok' for r in rows), 'wall_s': wall, 'cluster_start_s': started,
            'workers': n_workers}


def _run_on_cluster(todo, bag_dir, store, progress, scheduler, workers, t0) -> tuple[float, int]:
    """The runs of ``todo`` on Dask, each result stored as it comes; (time to start the cluster, workers)."""
    from dask.distributed import as_completed
    client, cluster = _cluster(scheduler, workers)
    started = time.perf_counter() - t0
    n_workers = len(client.scheduler_info()['workers'])
    try:
        futures = client.map(run_one, todo, bag_dir=bag_dir, key=[f'run-{spec_key(s)}' for s in todo], retries=0)
        for fut in as_completed(futures):
            try:
                row = fut.result()
            except Exception as exc:     # e.g. KilledWorker: its worker died too often
                spec = todo[futures.index(fut)]
                row = {'key': spec_key(spec), **spec, 'status': 'error', 'wall_s': float('nan'),
                       'error': f'{exc.__class__.__name__}: {exc}'}
            progress.new += store.add(row)
            progress.done += 1
            progress.step()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return started, n_workers


COLUMNS_FIRST = ('key',) + SPEC_FIELDS + ('status', 'error', 'wall_s', 'worker_pid')


def write_tables(rows: list[dict], out: Path):
    """results.parquet and results.csv (export.py's writers): one row per run, the spec first, then the metrics."""
    from .export import write_csv, write_parquet
    metrics = sorted({k for r in rows for k in r} - set(COLUMNS_FIRST) - {'traceback'})
    cols = list(COLUMNS_FIRST) + metrics
    write_parquet(rows, out / 'results.parquet', cols)
    write_csv(rows, out / 'results.csv', cols)


# What the markdown table compares (lower is better for each), and how it is named there.
COMPARED = (('aw_heave', 'a_w heave (Wk)'), ('aw_pitch', 'a_w pitch (We)'), ('tyre_ratio_rms', 'RMS tyre-load ratio'),
            ('travel_over_limit', 'peak travel / limit'))


def _metric(row, name):
    if name in ('tyre_ratio_rms', 'travel_over_limit'):
        return max(row[f'{name}_front'], row[f'{name}_rear'])
    return row[name]


def column(road_class: str, plant: str) -> str:
    """A table column: the road class, and the plant where it is not the paper's."""
    return road_class if plant == 'paper' else f'{road_class}, {plant}'


def columns(sw: dict) -> list[str]:
    return [column(c, p) for p in sw.get('plants', ['paper']) for c in sw['road_classes']]


def paired_changes(rows: list[dict], metric: str) -> dict:
    """{(law, column(road class, plant)): [% change of the metric against passive on the same plant, road,
    speed, payload, sensors and seed]}."""
    ok = [r for r in rows if r['status'] == 'ok']

    def pair(r):
        return r.get('plant', 'paper'), r['road_class'], r['speed_kmh'], r['payload'], r['sensors'], r['seed']
    base = {pair(r): _metric(r, metric) for r in ok if r['law'] == 'passive'}
    out: dict = {}
    for r in ok:
        b = base.get(pair(r))
        if r['law'] != 'passive' and b:
            out.setdefault((r['law'], column(r['road_class'], r.get('plant', 'paper'))), []).append(
                100.0 * (_metric(r, metric) / b - 1.0))
    return out


def summary_markdown(rows: list[dict], sw: dict) -> str:
    import statistics
    lines = [f'# Sweep {sw["name"]}: each controller against passive', '',
             f'{len(rows)} runs of {sw["duration"]:g} s: laws {", ".join(sw["laws"])}; ISO 8608 classes '
             f'{", ".join(sw["road_classes"])}; {", ".join(f"{v:g}" for v in sw["speeds_kmh"])} km/h; plants '
             f'{", ".join(sw.get("plants", ["paper"]))}; payloads '
             f'{", ".join(sw["payloads"])}; sensors {", ".join(sw["sensors"])}; seeds {sw["seeds"]}. '
             f'Failed runs: {sum(r["status"] != "ok" for r in rows)}.', '',
             'Each cell: median % change against passive on the same plant, road, speed, payload, sensors and seed '
             '(negative: better than passive), the range (min .. max) and how many of the paired runs are better.',
             '']
    if not any(r['law'] == 'passive' for r in rows):
        return '\n'.join(lines + ['(no passive runs in this sweep: nothing to compare with)', ''])
    for metric, title in COMPARED:
        ch = paired_changes(rows, metric)
        classes = [c for c in columns(sw) if any(k[1] == c for k in ch)]
        lines += [f'## {title}', '', '| law | ' + ' | '.join(f'class {c}' for c in classes) + ' |',
                  '|---|' + '---|' * len(classes)]
        for law in [x for x in sw['laws'] if x != 'passive']:
            cells = []
            for c in classes:
                v = ch.get((law, c), [])
                cells.append(f'{statistics.median(v):+.1f} % ({min(v):+.0f} .. {max(v):+.0f}; '
                             f'{sum(x < 0 for x in v)}/{len(v)})' if v else '-')
            lines.append(f'| {law} | ' + ' | '.join(cells) + ' |')
        lines.append('')
    ok = [r for r in rows if r['status'] == 'ok']
    plants = sw.get('plants', ['paper'])
    lines += ['## What it costs: actuator force and power (all classes)', '',
              '| law | RMS force [N] | peak force [N] | mean power into the vehicle [W] | mean power, magnitudes [W] |',
              '|---|---|---|---|---|']
    for plant, law in itertools.product(plants, sw['laws']):
        rs = [r for r in ok if r['law'] == law and r.get('plant', 'paper') == plant]
        if rs:
            med = {k: statistics.median(r[k] for r in rs)
                   for k in ('force_rms_N', 'force_peak_N', 'power_mean_W', 'power_abs_mean_W')}
            name = law if len(plants) == 1 else f'{law} ({plant})'
            lines.append(f"| {name} | {med['force_rms_N']:.0f} | {med['force_peak_N']:.0f} | {med['power_mean_W']:.1f} "
                         f"| {med['power_abs_mean_W']:.1f} |")
    lines += ['', '(medians over the runs of each law' + (' on each plant)' if len(plants) > 1 else ')'), '']
    return '\n'.join(lines)


def figures(rows: list[dict], out: Path):
    """One bar chart per compared metric: the median % change against passive, per law and road class."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np
    for metric, title in COMPARED:
        ch = paired_changes(rows, metric)
        if not ch:
            continue
        laws = sorted({k[0] for k in ch})
        classes = sorted({k[1] for k in ch})
        fig, ax = plt.subplots(figsize=(10, 4))
        width = 0.8 / len(laws)
        for i, law in enumerate(laws):
            ax.bar(np.arange(len(classes)) + i * width,
                   [float(np.median(ch.get((law, c), [np.nan]))) for c in classes], width, label=law)
        ax.axhline(0.0, color='k', lw=0.8)
        ax.set_xticks(np.arange(len(classes)) + 0.4 - width / 2, [f'class {c}' for c in classes])
        ax.set_ylabel('median change against passive [%]')
        ax.set_title(title)
        ax.legend(fontsize=7, bbox_to_anchor=(1.01, 1.0), loc='upper left')
        fig.tight_layout()
        fig.savefig(out / f'{metric}_vs_passive.png', dpi=110)
        plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='sweep.sh', description=__doc__.splitlines()[0])
    ap.add_argument('sweep', help='sweep file (YAML), e.g. sweeps/scorecard.yaml')
    ap.add_argument('--scheduler', help='address of a running Dask scheduler (tcp://HOST:8786); default: a '
                                        'LocalCluster on this machine')
    ap.add_argument('--workers', type=int, help='LocalCluster worker processes (default: one per CPU)')
    ap.add_argument('--out', type=Path, help='output directory (default: runs/sweep-NAME); an existing one '
                                             'is resumed')
    ap.add_argument('--serial', action='store_true', help='run in this process, without Dask')
    ap.add_argument('--bags', action='store_true', help='also write a bag of every run (OUT/bags/KEY)')
    ap.add_argument('--quiet', action='store_true', help='no progress lines')
    args = ap.parse_args(argv)
    try:
        sw = load_sweep(args.sweep)
    except SweepError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    if args.workers is not None and args.workers < 1:
        print('error: --workers must be at least 1', file=sys.stderr)
        return 2
    out = args.out or Path(os.environ.get('SUSPENSION_ROOT', '.')) / 'runs' / f'sweep-{sw["name"]}'
    res = run_sweep(sw, out, args.scheduler, args.workers, args.serial, args.bags, args.quiet)
    print(f'[sweep] {res["runs"]} runs ({res["done_now"]} now, {res["already"]} from before, {res["failed"]} failed) '
          f'in {res["wall_s"]:.1f} s -> {out / "results.parquet"}, {out / "summary.md"}')
    return 1 if res['failed'] else 0


if __name__ == '__main__':
    sys.exit(main())
