"""A real-time run asks for SCHED_FIFO where permitted and reports what the plant obtained; bad
priorities are refused before anything starts."""
import json
import subprocess
from pathlib import Path

import pytest
from suspension_common import rt

ROOT = Path(__file__).resolve().parents[4]


def run_scenario(env, *args, timeout=300):
    return subprocess.run(['bash', str(ROOT / 'scripts/run_scenario.sh'), 'bump', *args], env=env,
                          capture_output=True, text=True, timeout=timeout)


def test_realtime_run_reports_the_scheduling_obtained(ros_env, tmp_path):
    out = tmp_path / 'rt'
    res = run_scenario(ros_env, '--realtime', '--duration', '2', '--quiet', '--out', str(out))
    assert res.returncode == 0, res.stdout + res.stderr
    s = json.loads((out / 'summary.json').read_text())
    r = s['realtime']
    if rt.fifo_permitted() is None:
        # What the plant's own threads report (sched_getscheduler), not what was asked for.
        assert r['plant_scheduling'] == 'stepping thread SCHED_FIFO 80, executor thread SCHED_FIFO 70', r
        assert r['plant_memory_locked'] is True
        assert r['scheduling'].startswith('SCHED_FIFO plant_stepping 80, plant 70, controller 70')
    else:
        assert r['plant_scheduling'] == 'stepping thread SCHED_OTHER, executor thread SCHED_OTHER', r
        assert 'real-time scheduling not available' in res.stderr
    steps = s['steps']
    assert steps == 2000 and 0 < r['on_time_share'] <= 1
    assert r['latency_median_us'] <= r['latency_p99_us'] <= r['latency_max_us']
    assert '| real time: on time, latency median / p99 / max' in res.stdout


def test_bad_priorities_are_refused_before_anything_starts(ros_env, tmp_path):
    out = tmp_path / 'bad'
    res = run_scenario(ros_env, '--realtime', '--priorities', 'plant=100', '--out', str(out), timeout=120)
    assert res.returncode == 2 and "'plant=100': the priority must be within 1-99" in res.stderr, res.stderr
    assert not out.exists()


@pytest.mark.skipif(rt.fifo_permitted() is None, reason='SCHED_FIFO is permitted here: nothing to refuse')
def test_fifo_demanded_but_not_permitted_is_an_error(ros_env, tmp_path):
    res = run_scenario(ros_env, '--realtime', '--sched', 'fifo', '--out', str(tmp_path / 'x'), timeout=120)
    assert res.returncode == 2 and '--sched fifo' in res.stderr
