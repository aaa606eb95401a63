"""The controller on another host: two network namespaces joined by a veth pair (root only).

Plant, road, monitor and recorder run in one namespace ("the vehicle's sensor host"), the controller
in the other ("the ECU"); DDS discovers across the link with ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET
(this test only). Addresses come from the benchmarking range 198.18.0.0/15 and exist only inside the
two namespaces, which the test removes again.
"""
import json
import os
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from suspension_bringup import netns
from suspension_bringup.analysis import load_run
from suspension_bringup.bagio import read_messages
from suspension_common import topics

ROOT = Path(__file__).resolve().parents[4]


@pytest.fixture
def two_hosts():
    why = netns.unavailable()
    if why:
        pytest.skip(f'{why} (network namespaces and a veth pair)')
    try:
        h = netns.make(str(os.getpid())[-5:])
    except subprocess.CalledProcessError as exc:
        pytest.skip(f'network namespaces not available here: {exc.stderr.strip()}')
    try:
        yield h
    finally:
        netns.remove(h)


def _run(ros_env, host, ecu, out, *extra, scenario='bump'):
    env = dict(ros_env, ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET')
    return subprocess.Popen(['ip', 'netns', 'exec', host, 'bash', str(ROOT / 'scripts/run_scenario.sh'), scenario,
                             '--out', str(out), '--prefix', f'controller=ip netns exec {ecu}', *extra],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def test_controller_on_another_host_equals_the_single_host_run(ros_env, tmp_path, two_hosts):
    host, ecu, _ = two_hosts
    p = _run(ros_env, host, ecu, tmp_path / 'two', '--duration', '3', '--quiet')
    log = p.communicate(timeout=300)[0]
    assert p.returncode == 0, log
    s = json.loads((tmp_path / 'two' / 'summary.json').read_text())
    assert s['steps'] == 3000 and s['fallback_steps'] == 0
    solo = subprocess.run(['bash', str(ROOT / 'scripts/run_scenario.sh'), 'bump', '--duration', '3', '--offline',
                           '--out', str(tmp_path / 'solo'), '--quiet'], env=ros_env, capture_output=True, text=True)
    assert solo.returncode == 0, solo.stdout
    a, b = load_run(tmp_path / 'two' / 'bag'), load_run(tmp_path / 'solo' / 'bag')
    assert np.array_equal(a.state, b.state) and np.array_equal(a.u, b.u) and np.array_equal(a.mass_hat, b.mass_hat)


def test_link_down_for_300_ms_plant_goes_passive_then_lockstep_resumes(ros_env, tmp_path, two_hosts):
    host, ecu, _ = two_hosts
    n = 10000
    # A 0.1 s command time-out, so that the 300 ms cut makes passive steps (DDS retransmits after it).
    scenario = tmp_path / 'bump_link.yaml'
    scenario.write_text(json.dumps({'name': 'bump_link', 'duration': n / 1000, 'command_timeout': 0.1,
                                    'road': {'type': 'bump'}}))
    p = _run(ros_env, host, ecu, tmp_path / 'run', scenario=str(scenario))
    # Once the plant steps (the first progress line), cut the link for 300 ms.
    deadline = time.monotonic() + 120
    lines = []
    while time.monotonic() < deadline:
        line = p.stdout.readline()
        lines.append(line)
        if line.startswith('[run] t = ') or not line:
            break
    netns.set_link(two_hosts, False)
    time.sleep(0.3)
    netns.set_link(two_hosts, True)
    log = ''.join(lines) + p.communicate(timeout=300)[0]
    s = json.loads((tmp_path / 'run' / 'summary.json').read_text())
    assert s['steps'] == n, log
    counters = s['plant_counters']
    assert counters['fallback_steps'] > 0 and counters['fallback_steps'] == s['fallback_steps'], counters
    steps = [m.step for _, _, m in read_messages(tmp_path / 'run' / 'bag', [topics.full(topics.STATE)])]
    assert steps == list(range(n))                         # the plant's side recorded every state
    src = load_run(tmp_path / 'run' / 'bag').source
    assert int(np.sum(src[-1000:] != 0)) == 0              # lockstep (fresh commands) at the end again
