"""Sweeps: the file is checked, runs are keyed by their spec, the in-process metrics equal the bag's, a
real Dask cluster (scheduler and two workers on 127.0.0.1) gives every row bit for bit as serial runs
do, also when a worker is killed mid-sweep, and a stopped sweep resumes with only the missing runs."""
import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from suspension_bringup import sweep
from suspension_common.launching import free_port

ROOT = Path(__file__).resolve().parents[4]
NOT_METRICS = {'wall_s', 'worker_pid'}


def write(tmp_path, text, name='s.yaml'):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_sweep_file_is_checked_by_name(tmp_path):
    for text, why in (('laws: [passive]\nroad_classes: [C]\nspeeds_kmh: [60]\ncolour: red\n', "unknown key.*colour"),
                      ('laws: [fuzzy]\nroad_classes: [C]\nspeeds_kmh: [60]\n', r"laws \['fuzzy'\] not valid"),
                      ('laws: [passive]\nroad_classes: [K]\nspeeds_kmh: [60]\n', r"road_classes \['K'\] not valid"),
                      ('laws: [passive]\nroad_classes: [C]\nspeeds_kmh: [60]\npayloads: [huge]\n', 'payloads'),
                      ('laws: [passive]\nroad_classes: [C]\nspeeds_kmh: [0]\n', 'speeds_kmh must be within'),
                      ('laws: []\nroad_classes: [C]\nspeeds_kmh: [60]\n', 'laws must be a non-empty list')):
        with pytest.raises(sweep.SweepError, match=why):
            sweep.load_sweep(write(tmp_path, text))


def test_expansion_and_keys():
    sw = sweep.load_sweep(ROOT / 'sweeps' / 'scorecard.yaml')
    specs = sweep.expand(sw)
    n = len(sw['laws']) * len(sw['road_classes']) * len(sw['speeds_kmh']) * len(sw['payloads']) * \
        len(sw['sensors']) * len(sw['seeds']) * len(sw['plants'])
    assert sw['plants'] == ['paper', 'realistic']
    assert len(specs) == n and len({sweep.spec_key(s) for s in specs}) == n
    # The paper's plant keeps the keys of the sweeps written before plants were an axis (resumable).
    paper = next(s for s in specs if s['plant'] == 'paper')
    old = {k: v for k, v in paper.items() if k != 'plant'}
    assert sweep.spec_key(paper) == sweep.spec_key({**old, 'plant': 'paper'}) == \
        hashlib.sha256(json.dumps(old, sort_keys=True).encode()).hexdigest()[:16]
    assert sweep.spec_key({**paper, 'plant': 'realistic'}) != sweep.spec_key(paper)
    # The key depends on the spec only (not on its order or on the machine): resuming relies on it.
    s = dict(specs[0])
    assert sweep.spec_key(dict(reversed(list(s.items())))) == sweep.spec_key(s)
    assert sweep.spec_key({**s, 'seed': s['seed'] + 1}) != sweep.spec_key(s)


def test_in_process_metrics_equal_those_from_the_offline_bag(ros_env, tmp_path):
    spec = {'law': 'skyhook', 'road_class': 'D', 'speed_kmh': 72.0, 'payload': 'heavy', 'sensors': 'typical',
            'seed': 3, 'duration': 3.0, 'regressor': 'piecewise'}
    row = sweep.run_one(spec)
    assert row['status'] == 'ok', row
    # The same scenario through run_scenario.sh --offline: written to a bag, read back, scored.
    sc = sweep.scenario_of(spec)
    path = tmp_path / 'sc.yaml'
    path.write_text(sc.to_yaml())
    res = subprocess.run(['bash', str(ROOT / 'scripts/run_scenario.sh'), str(path), '--offline', '--quiet', '--out',
                          str(tmp_path / 'off')], env=ros_env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    card = json.loads((tmp_path / 'off' / 'summary.json').read_text())['scorecard']
    for k, v in card.items():
        assert row[k] == pytest.approx(v, rel=1e-12, abs=1e-12) if v is not None else row[k] is None, k
    assert row['mass_error_pct'] is None and row['force_peak_N'] > 0


def test_a_failed_run_is_a_row_with_its_error():
    row = sweep.run_one({'law': 'passive', 'road_class': 'Z', 'speed_kmh': 60.0, 'payload': 'nominal',
                         'sensors': 'clean', 'seed': 0, 'duration': 1.0, 'regressor': 'piecewise'})
    assert row['status'] == 'error' and 'ISO 8608 road class' in row['error'] and 'aw_heave' not in row


def wait_lines(path: Path, n: int, proc, timeout: float) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        if path.exists() and len(path.read_text().splitlines()) >= n:
            break
        time.sleep(0.05)
    return len(path.read_text().splitlines()) if path.exists() else 0


TWELVE = 'laws: [passive, skyhook, lqr]\nroad_classes: [C]\nspeeds_kmh: [60]\nseeds: [0, 1, 2, 3]\nduration: 30.0\n'


def test_cluster_rows_equal_serial_ones_and_a_killed_worker_loses_no_run(ros_env, tmp_path):
    port = free_port()
    env = dict(ros_env)
    dask = str(Path(sys.executable).with_name('dask'))
    procs = [subprocess.Popen([dask, 'scheduler', '--host', '127.0.0.1', '--port', str(port), '--no-dashboard'],
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    procs += [subprocess.Popen([dask, 'worker', f'tcp://127.0.0.1:{port}', '--nthreads', '1', '--no-nanny',
                                '--no-dashboard', '--host', '127.0.0.1'], env=env, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL) for _ in range(2)]
    out = tmp_path / 'cluster'
    try:
        run = subprocess.Popen(['bash', str(ROOT / 'scripts/sweep.sh'), str(write(tmp_path, TWELVE)), '--scheduler',
                                f'tcp://127.0.0.1:{port}', '--out', str(out)], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)
        # A worker dies (SIGKILL) once the first runs are in: the scheduler gives its runs to the other.
        assert wait_lines(out / 'runs.jsonl', 2, run, 240) >= 2
        victim = procs[1]
        victim.kill()
        log, _ = run.communicate(timeout=600)
        assert run.returncode == 0, log
    finally:
        for p in procs:
            p.send_signal(signal.SIGINT) if p.poll() is None else None
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
    rows = [json.loads(line) for line in (out / 'runs.jsonl').read_text().splitlines()]
    keys = [r['key'] for r in rows]
    assert len(keys) == 12 and len(set(keys)) == 12          # each run exactly once
    assert all(r['status'] == 'ok' for r in rows)
    assert any(r['worker_pid'] == procs[2].pid for r in rows)   # the survivor did runs (the victim's too)
    assert '[sweep] 12 runs (12 now, 0 from before, 0 failed)' in log
    # Every row equals the serial run of the same spec, to the last bit.
    for r in rows:
        spec = {k: r[k] for k in sweep.SPEC_FIELDS}
        serial = sweep.run_one(spec)
        assert {k: v for k, v in r.items() if k not in NOT_METRICS} == \
            {k: v for k, v in serial.items() if k not in NOT_METRICS}, spec
    import pyarrow.parquet as pq
    table = pq.read_table(out / 'results.parquet').to_pylist()
    assert [t['key'] for t in table] == [sweep.spec_key(s) for s in sweep.expand(sweep.load_sweep(tmp_path / 's.yaml'))]
    assert table[0]['aw_heave'] == next(r for r in rows if r['key'] == table[0]['key'])['aw_heave']


def test_a_stopped_sweep_resumes_with_only_the_missing_runs(ros_env, tmp_path):
    f = write(tmp_path, TWELVE.replace('duration: 30.0', 'duration: 10.0'))
    out = tmp_path / 'resume'
    cmd = ['bash', str(ROOT / 'scripts/sweep.sh'), str(f), '--serial', '--out', str(out)]
    first = subprocess.Popen(cmd, env=ros_env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wait_lines(out / "runs.jsonl", 5, first, 240)
    os.kill(first.pid, signal.SIGKILL)      # stopped hard, possibly in the middle of a line
    first.wait()
    got = len([ln for ln in (out / 'runs.jsonl').read_text().splitlines() if ln.endswith('}')])
    assert 5 <= got < 12
    res = subprocess.run(cmd, env=ros_env, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr
    done = int(res.stdout.split('runs (')[1].split(' now')[0])
    before = int(res.stdout.split(' now, ')[1].split(' from before')[0])
    assert before >= got and done + before == 12, res.stdout
    rows = [json.loads(line) for line in (out / 'runs.jsonl').read_text().splitlines() if line.endswith('}')]
    assert len({r['key'] for r in rows}) == 12


@pytest.mark.parametrize('law', ['hybrid', 'lqr_adaptive'])
def test_baseline_over_dds_equals_its_offline_run(ros_env, tmp_path, law):
    # The baselines run in the same controller node as the paper's laws: lockstep over DDS equals the
    # in-process loop (through the bag and the same scorecard), gains passed as node parameters.
    cards = {}
    for mode in ('online', 'offline'):
        args = ['bash', str(ROOT / 'scripts/run_scenario.sh'), 'heavy_payload', '--law', law, '--duration', '3',
                '--quiet', '--out', str(tmp_path / mode)] + (['--offline'] if mode == 'offline' else [])
        res = subprocess.run(args, env=ros_env, capture_output=True, text=True, timeout=300)
        assert res.returncode == 0, res.stdout + res.stderr
        cards[mode] = json.loads((tmp_path / mode / 'summary.json').read_text())['scorecard']
    for k, v in cards['offline'].items():
        assert cards['online'][k] == pytest.approx(v, rel=1e-9, abs=1e-12) if v is not None else \
            cards['online'][k] is None, k
    assert cards['online']['force_peak_N'] > 100.0
    if law == 'lqr_adaptive':
        assert cards['online']['mass_error_pct'] is not None


def test_a_run_with_a_bag_writes_the_bag_its_metrics_come_from(tmp_path):
    """sweep --bags: the run's row is ok and its bag (closed, last blocks written) scores the same."""
    from suspension_bringup.analysis import load_run, scorecard
    spec = {'law': 'proposed_normalized', 'road_class': 'C', 'speed_kmh': 60.0, 'payload': 'nominal',
            'sensors': 'clean', 'seed': 1, 'duration': 1.005, 'regressor': 'piecewise'}
    row = sweep.run_one(spec, str(tmp_path))
    assert row['status'] == 'ok', row
    run = load_run(tmp_path / row['key'])
    assert len(run.t) == 1005          # the last, partial truth block too
    sc = sweep.scenario_of(spec)
    p = sc.final_plant_params()
    card = scorecard(run, sc.monitor_settings()['deflection_limit'], p.a, p.b, p.M, p.I)
    assert card['aw_heave'] == pytest.approx(row['aw_heave'], rel=1e-12)


def test_rows_scored_before_the_airborne_time_are_done_again(tmp_path):
    """A runs.jsonl of an older version (lift-off instead of airborne time) is not mixed into a resumed sweep:
    its ok rows count as not done; its error rows and rows of this version are kept."""
    f = tmp_path / 'runs.jsonl'
    rows = [{'key': 'a', 'status': 'ok', 'liftoff_s_front': 0.1}, {'key': 'b', 'status': 'error', 'error': 'x'},
            {'key': 'c', 'status': 'ok', 'airborne_s_front': 0.0, 'airborne_s_rear': 0.0}]
    f.write_text(''.join(json.dumps(r) + '\n' for r in rows))
    store = sweep.ResultStore(f)
    try:
        assert sorted(store.rows) == ['b', 'c']
        assert store.add({'key': 'a', 'status': 'ok', 'airborne_s_front': 0.2, 'airborne_s_rear': 0.0})
    finally:
        store.close()
    assert sweep.ResultStore(f).rows['a']['airborne_s_front'] == 0.2
    with pytest.raises(sweep.SweepError, match='plants must be a non-empty list'):
        bad = tmp_path / 'bad.yaml'
        bad.write_text('laws: [passive]\nroad_classes: [A]\nspeeds_kmh: [36]\nplants: []\n')
        sweep.load_sweep(bad)


def test_summary_ranks_every_law_on_each_plant():
    """With both plants, passive pairs with passive on the same plant, and the columns and the cost table
    name the plant."""
    base = {'road_class': 'C', 'speed_kmh': 72.0, 'payload': 'nominal', 'sensors': 'clean', 'seed': 0, 'status': 'ok',
            'aw_pitch': 1.0, 'tyre_ratio_rms_front': 1.0, 'tyre_ratio_rms_rear': 1.0, 'travel_over_limit_front': 1.0,
            'travel_over_limit_rear': 1.0, 'force_rms_N': 1.0, 'force_peak_N': 1.0, 'power_mean_W': 1.0,
            'power_abs_mean_W': 1.0}
    rows = [{**base, 'law': law, 'plant': plant, 'aw_heave': aw}
            for law, plant, aw in (('passive', 'paper', 0.2), ('lqr', 'paper', 0.1), ('passive', 'realistic', 1.0),
                                   ('lqr', 'realistic', 1.5))]
    ch = sweep.paired_changes(rows, 'aw_heave')
    assert ch == {('lqr', 'C'): [pytest.approx(-50.0)], ('lqr', 'C, realistic'): [pytest.approx(50.0)]}
    sw = {'name': 's', 'duration': 10.0, 'laws': ['passive', 'lqr'], 'road_classes': ['C'], 'speeds_kmh': [72.0],
          'payloads': ['nominal'], 'sensors': ['clean'], 'seeds': [0], 'plants': ['paper', 'realistic']}
    md = sweep.summary_markdown(rows, sw)
    assert '| law | class C | class C, realistic |' in md and '| lqr (realistic) | 1 |' in md
