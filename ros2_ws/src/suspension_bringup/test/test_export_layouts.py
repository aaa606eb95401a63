"""Exports round-trip to the bag (CSV and Parquet, row counts and values), the analysis reads the Parquet
tables as it reads the bag, and every topic and field the shipped Foxglove layouts name exists."""
import csv
import json
import subprocess
from pathlib import Path

import pytest
from suspension_bringup.analysis import load_run, load_run_tables, summary
from suspension_bringup.bagio import read_messages, topic_counts, typestore
from suspension_bringup.export import file_stem, read_table
from suspension_common import topics

ROOT = Path(__file__).resolve().parents[4]
LAYOUTS = ROOT / 'ros2_ws' / 'src' / 'suspension_bringup' / 'layouts'


@pytest.fixture(scope='module')
def exported(tmp_path_factory):
    import os
    d = tmp_path_factory.mktemp('export')
    env = dict(os.environ)
    res = subprocess.run(['bash', str(ROOT / 'scripts/run_scenario.sh'), 'sensors_typical', '--offline', '--duration',
                          '2', '--quiet', '--out', str(d / 'run')], env=env, capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    res = subprocess.run(['bash', str(ROOT / 'scripts/export.sh'), str(d / 'run')], env=env, capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    return d / 'run'


def test_every_topic_round_trips_through_csv_and_parquet(exported):
    bag = exported / 'bag'
    counts = topic_counts(bag)
    assert counts[topics.full(topics.TRUTH)] == 2000
    for topic, n in counts.items():
        with (exported / 'export' / 'csv' / f'{file_stem(topic)}.csv').open() as fh:
            rows = list(csv.DictReader(fh))
        table = read_table(exported / 'export' / 'parquet' / f'{file_stem(topic)}.parquet')
        assert len(rows) == n and len(table['__time']) == n, topic
    truth = [m for _, _, m in read_messages(bag, [topics.full(topics.TRUTH)])]
    with (exported / 'export' / 'csv' / 'halfcar.truth.csv').open() as fh:
        rows = list(csv.DictReader(fh))
    table = read_table(exported / 'export' / 'parquet' / 'halfcar.truth.parquet')
    for i, m in enumerate(truth):
        t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
        assert float(rows[i]['__time']) == t == table['__time'][i]
        for col, v in (('state/y_c', m.state.y_c), ('front_tyre_load', m.front_tyre_load),
                       ('state/heave_accel', m.state.heave_accel), ('u2_applied', m.u2_applied)):
            assert float(rows[i][col]) == v == table[col][i], col       # the same double
        assert int(rows[i]['command_source']) == m.command_source == table['command_source'][i]
    est = [m for _, _, m in read_messages(bag, [topics.full(topics.ESTIMATES)])]
    e = read_table(exported / 'export' / 'parquet' / 'suspension.estimates.parquet')
    assert e['w1_hat[7]'] == [float(m.w1_hat[7]) for m in est] and e['law'][0] == 'proposed_iv'


def test_analysis_reads_the_tables_as_it_reads_the_bag(exported):
    a = summary(load_run(exported / 'bag'))
    b = summary(load_run_tables(exported / 'export' / 'parquet'))
    a.pop('plant_counters')
    b.pop('plant_counters')
    assert a == b


def field_exists(msgtype: str, path: list[str]) -> bool:
    defs = typestore().fielddefs
    for name in path:
        fields = dict(defs[msgtype][1])
        if name not in fields:
            return False
        kind, ref = fields[name]
        msgtype = ref if isinstance(ref, str) else None
        if msgtype is None:
            return name == path[-1]
    return True


def test_layouts_name_only_topics_and_fields_that_exist():
    known = {**topics.stack_topics(), '/clock': 'rosgraph_msgs/msg/Clock'}
    for f in ('live.json', 'bag.json'):
        layout = json.loads((LAYOUTS / f).read_text())
        panels = layout['configById']

        def leaves(node):
            return [node] if isinstance(node, str) else leaves(node['first']) + leaves(node['second'])
        assert sorted(leaves(layout['layout'])) == sorted(panels), f       # every panel placed, none missing
        paths = [p['value'] for pid, cfg in panels.items() if pid.startswith('Plot!') for p in cfg['paths']]
        assert len(paths) >= 18
        for value in paths:
            topic, _, field = value.partition('.')
            assert topic in known, value
            assert field_exists(known[topic], field.split('.')), value
        assert panels['DiagnosticSummary!diag']['topicToRender'] == '/diagnostics'
        named = {p.partition('.')[0] for p in paths}
        assert {'/suspension/estimates', '/halfcar/truth', '/suspension/performance', '/suspension/command'} <= named
