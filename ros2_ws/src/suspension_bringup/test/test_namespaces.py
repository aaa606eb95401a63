"""Two whole stacks in one ROS domain at once, each under its own namespace, do not see each other."""
import json
import subprocess
from pathlib import Path

import numpy as np
from suspension_bringup.analysis import load_run
from suspension_bringup.bagio import topic_counts
from suspension_common import topics

ROOT = Path(__file__).resolve().parents[4]
DURATION = '2.0'
# car2: the typical sensor set with the robust law (its probe and filters go through the node's parameters)
CARS = {'car1': 'bump', 'car2': 'sensors_typical'}


def run_scenario(env, name, out, *extra):
    return subprocess.Popen(['bash', str(ROOT / 'scripts/run_scenario.sh'), name, '--duration', DURATION,
                             '--out', str(out), '--quiet', *extra], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def test_two_namespaced_stacks_share_a_domain_and_each_equals_its_solo_run(ros_env, tmp_path):
    procs = {car: run_scenario(ros_env, name, tmp_path / car, '--namespace', car) for car, name in CARS.items()}
    logs = {car: p.communicate(timeout=600)[0] for car, p in procs.items()}
    for car, p in procs.items():
        assert p.returncode == 0, logs[car]
    n = round(float(DURATION) * 1000)
    for car, name in CARS.items():
        bag = tmp_path / car / 'bag'
        counts = topic_counts(bag)
        # Every topic of the stack is under /carN, the other stack's are absent.
        assert set(counts) == set(topics.stack_topics(car)), counts
        assert counts[topics.full(topics.TRUTH, car)] == n // 10 and counts[topics.full(topics.STATE, car)] == n
        s = json.loads((tmp_path / car / 'summary.json').read_text())
        assert s['namespace'] == f'/{car}' and s['fallback_steps'] == 0 and s['steps'] == n
        # The same scenario alone, in-process (which the lockstep graph equals, test_controller_dds):
        # bit for bit the same ground truth, forces and estimates.
        solo = tmp_path / f'{car}-solo'
        p = run_scenario(ros_env, name, solo, '--offline')
        assert p.wait(timeout=300) == 0, p.communicate()[0]
        a, b = load_run(bag), load_run(solo / 'bag')
        assert np.array_equal(a.state, b.state) and np.array_equal(a.u, b.u)
        assert np.array_equal(a.mass_hat, b.mass_hat) and np.array_equal(a.inertia_hat, b.inertia_hat)
    # The two runs differ (different roads): the comparison above could fail.
    assert not np.array_equal(load_run(tmp_path / 'car1' / 'bag').state, load_run(tmp_path / 'car2' / 'bag').state)


def test_topic_names_resolve_in_a_namespace_and_back():
    assert topics.full(topics.STATE) == '/halfcar/state'
    assert topics.full(topics.STATE, 'car1') == topics.full(topics.STATE, '/car1/') == '/car1/halfcar/state'
    assert topics.full('/clock', 'car1') == '/clock'                       # an absolute name stays
    assert topics.split_namespace('/car1/halfcar/truth_block', topics.TRUTH) == '/car1'
    assert topics.split_namespace('/halfcar/truth_block', topics.TRUTH) == ''
    assert topics.split_namespace('/halfcar/truth', topics.TRUTH_PER_STEP) == ''      # earlier bags
    assert topics.split_namespace('/car1/halfcar/state', topics.TRUTH) is None
    assert len(topics.stack_topics('a/b')) == 7 and '/a/b/diagnostics' in topics.stack_topics('a/b')
