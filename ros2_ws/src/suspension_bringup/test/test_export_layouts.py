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
from suspension_common.blocks import truth_samples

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
    blocks = {t: [m for _, _, m in read_messages(bag, [t])] for t in ('/halfcar/truth_block', '/road/profile_block')}
    assert counts['/halfcar/truth_block'] == 200 and sum(int(m.count) for m in blocks['/halfcar/truth_block']) == 2000
    for topic, n in counts.items():
        with (exported / 'export' / 'csv' / f'{file_stem(topic)}.csv').open() as fh:
            rows = list(csv.DictReader(fh))
        table = read_table(exported / 'export' / 'parquet' / f'{file_stem(topic)}.parquet')
        if topic in blocks:      # one row per sample of the blocks
            n = sum(int(m.count) for m in blocks[topic])
        assert len(rows) == n and len(table['__time']) == n, topic
    truth = [s for m in blocks['/halfcar/truth_block'] for s in truth_samples(m)]
    with (exported / 'export' / 'csv' / 'halfcar.truth_block.csv').open() as fh:
        rows = list(csv.DictReader(fh))
    table = read_table(exported / 'export' / 'parquet' / 'halfcar.truth_block.parquet')
    assert len(truth) == len(rows) == 2000
    for i, m in enumerate(truth):
        t = m.stamp_ns * 1e-9
        assert float(rows[i]['__time']) == t == table['__time'][i] and int(rows[i]['step']) == m.step == i
        for col, v in (('y_c', m.state.y_c), ('front_tyre_load', m.front_tyre_load),
                       ('u1_applied_last', m.state.u1_applied_last), ('u2_applied', m.u2_applied)):
            assert float(rows[i][col]) == v == table[col][i], col       # the same double
        assert int(rows[i]['command_source']) == m.command_source == table['command_source'][i]
        assert int(rows[i]['command_fresh']) == m.command_fresh == table['command_fresh'][i]
    road = read_table(exported / 'export' / 'parquet' / 'road.profile_block.parquet')
    r = blocks['/road/profile_block']
    assert road['front_elevation'] == [float(v) for m in r for v in m.front_elevation]
    assert set(road['speed']) == {float(r[0].speed)}       # the block's scalar on each of its rows
    est = [m for _, _, m in read_messages(bag, [topics.full(topics.ESTIMATES)])]
    e = read_table(exported / 'export' / 'parquet' / 'suspension.estimates.parquet')
    assert e['w1_hat[7]'] == [float(m.w1_hat[7]) for m in est] and e['law'][0] == 'proposed_normalized'


def test_analysis_reads_the_tables_as_it_reads_the_bag(exported):
    a = summary(load_run(exported / 'bag'))
    b = summary(load_run_tables(exported / 'export' / 'parquet'))
    a.pop('plant_counters')
    b.pop('plant_counters')
    assert a == b


def field_exists(msgtype: str, path: list[str]) -> bool:
    """Does the field path exist in the type ('front_tyre_load[0]': an element of an array field)?"""
    defs = typestore().fielddefs
    for name in path:
        name, indexed = (name[:-3], True) if name.endswith('[0]') else (name, False)
        fields = dict(defs[msgtype][1])
        if name not in fields:
            return False
        kind, ref = fields[name]
        if indexed:             # an array (rosbags' node kind 3, ARRAY, or 4, SEQUENCE) of a base type
            return kind in (3, 4) and name == path[-1][:-3]
        msgtype = ref if isinstance(ref, str) else None
        if msgtype is None:
            return name == path[-1]
    return True


def test_layouts_name_only_topics_and_fields_that_exist():
    from suspension_bringup.stack import VIEW_DEFAULT_TOPICS
    known = {**topics.stack_topics(), '/clock': 'rosgraph_msgs/msg/Clock'}
    assert not field_exists('suspension_msgs/msg/PlantTruthBlock', ['count[0]'])      # a scalar is no array
    assert not field_exists('suspension_msgs/msg/PlantTruthBlock', ['state', 'y_c'])  # no nested state in blocks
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
        assert {'/suspension/estimates', '/halfcar/truth_block', '/suspension/performance'} <= named
        if f == 'live.json':    # only what the live view forwards by default
            assert named <= {topics.full(t) for t in VIEW_DEFAULT_TOPICS}
        else:
            assert '/suspension/command' in named


def test_bags_of_earlier_versions_with_per_step_truth_read_the_same(exported, tmp_path):
    """A bag holding the ground truth as one PlantTruth per step on /halfcar/truth (earlier versions)
    gives the same run as the blocks it was written from, from the bag and from its exported tables."""
    from suspension_bringup.bagio import BagWriter
    from suspension_bringup.export import export
    from suspension_common.blocks import ADDED_LATER
    store = typestore()
    T = store.types
    Time, Header = T['builtin_interfaces/msg/Time'], T['std_msgs/msg/Header']
    State, Truth = T['suspension_msgs/msg/HalfCarState'], T['suspension_msgs/msg/PlantTruth']
    legacy = BagWriter(tmp_path / 'legacy')
    legacy.add_topic('/halfcar/truth', 'suspension_msgs/msg/PlantTruth')
    for name in ('/suspension/estimates', '/suspension/command'):
        legacy.add_topic(name, topics.TYPES[name[1:]])
    n = 0
    for topic, ts, raw in raw_messages(exported / 'bag'):
        if topic in ('/suspension/estimates', '/suspension/command'):
            legacy.write_raw(topic, ts, raw)
            continue
        if topic != '/halfcar/truth_block':
            continue
        for s in truth_samples(store.deserialize_cdr(raw, topics.TYPES[topics.TRUTH])):
            h = Header(stamp=Time(sec=s.stamp_ns // 10**9, nanosec=s.stamp_ns % 10**9), frame_id='')
            st = State(header=h, accel_valid=False, heave_accel=0.0, pitch_accel=0.0,
                       **{k: v for k, v in vars(s.state).items()})
            # PlantTruth of those versions: no component forces, no contact flags (blocks.ADDED_LATER).
            legacy.write_msg('/halfcar/truth', s.stamp_ns, Truth(header=h, state=st, **{
                k: v for k, v in vars(s).items() if k not in ('state', 'stamp_ns', *ADDED_LATER)}))
            n += 1
    legacy.close()
    assert n == 2000 and topic_counts(tmp_path / 'legacy')['/halfcar/truth'] == 2000
    a, b = load_run(exported / 'bag'), load_run(tmp_path / 'legacy')
    for f in ('t', 'state', 'accel', 'deflection', 'tyre_load', 'static_load', 'u', 'source', 'mass_hat'):
        assert (getattr(a, f) == getattr(b, f)).all(), f
    export(tmp_path / 'legacy', parquet_dir=tmp_path / 'tables')
    sa, sb = summary(a), summary(load_run_tables(tmp_path / 'tables'))
    sa.pop('plant_counters')
    sb.pop('plant_counters')
    assert sa == sb


def raw_messages(bag):
    from rosbags.rosbag2 import Reader
    with Reader(bag) as reader:
        for conn, ts, raw in reader.messages():
            yield conn.topic, ts, raw
