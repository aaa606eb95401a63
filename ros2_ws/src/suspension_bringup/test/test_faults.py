"""Faults over the real nodes (separate processes, DDS): the stack keeps running and says what happened."""
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from suspension_bringup.bagio import read_messages, topic_counts
from suspension_bringup.recover import recover
from suspension_common import topics
from suspension_common.launching import start_node, stop_nodes
from suspension_msgs.msg import PlantTruth

ROOT = Path(__file__).resolve().parents[4]
FRESH, FALLBACK = PlantTruth.COMMAND_FRESH, PlantTruth.COMMAND_FALLBACK


class Watcher:
    """A test node that follows the plant's ground truth."""

    def __init__(self):
        rclpy.init()
        self.node = rclpy.create_node('fault_watcher')
        self.truths = []
        self.recorded = {}
        self.node.create_subscription(PlantTruth, topics.TRUTH, self.truths.append, topics.STREAM_QOS)
        self.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diag, 10)

    def _on_diag(self, msg):
        for st in msg.status:
            if st.name.startswith('bag_recorder'):
                self.recorded = {kv.key: kv.value for kv in st.values}

    def wait_recorded(self, n, timeout=30):
        """Until the recorder reports n states and ground-truth samples written (it may lag behind)."""
        return self.spin_until(lambda: min(int(self.recorded.get(t, -1)) for t in (topics.STATE, topics.TRUTH)) >= n,
                               timeout)

    def spin_until(self, cond, timeout):
        deadline = time.monotonic() + timeout
        while not cond() and time.monotonic() < deadline:
            rclpy.spin_once(self.node, timeout_sec=0.02)
        return cond()

    def close(self):
        self.node.destroy_node()
        rclpy.try_shutdown()


def start_stack(env, tmp, duration, plant_extra=None, controller_extra=None, recorder=True, watcher=None):
    procs = {}
    if recorder:
        procs['recorder'] = start_node('recorder', {'output': str(tmp / 'bag')}, env, str(tmp / 'recorder.log'))
        deadline = time.monotonic() + 20
        while not (tmp / 'bag').exists() and time.monotonic() < deadline:
            time.sleep(0.05)
    procs['monitor'] = start_node('monitor', {}, env, str(tmp / 'monitor.log'))
    procs['road'] = start_node('road', {'duration': duration}, env, str(tmp / 'road.log'))
    procs['controller'] = start_node('controller', controller_extra or {}, env, str(tmp / 'controller.log'))
    if recorder:    # the plant starts once the recorder hears every node (as the runner does)
        wanted = [f'publishers {t}' for t in (topics.ROAD, topics.COMMAND, topics.ESTIMATES, topics.PERFORMANCE)]
        assert watcher.spin_until(lambda: all(int(watcher.recorded.get(w, 0)) > 0 for w in wanted), 60), \
            watcher.recorded
    # A generous time-out: on a loaded 2-core CI machine a node can stall for a few hundred ms.
    procs['plant'] = start_node('plant', {'duration': duration, 'command_timeout': 1.0, 'lost_after': 3,
                                          'min_truth_subscribers': 2 + recorder, 'min_state_subscribers': 1 + recorder,
                                          **(plant_extra or {})}, env, str(tmp / 'plant.log'))
    return procs


def stop(procs):
    return dict(zip(procs, stop_nodes(list(procs.values()))))


def test_controller_killed_then_restarted_resumes_from_last_estimates(ros_env, tmp_path):
    # Long enough that the restarted controller is discovered (seconds under load) well before the end.
    n = 14000
    w = Watcher()
    procs = start_stack(ros_env, tmp_path, n / 1000, watcher=w)
    try:
        assert w.spin_until(lambda: len(w.truths) >= 2000, 60), (tmp_path / 'plant.log').read_text()
        procs['controller'].send_signal(signal.SIGKILL)
        procs['controller'].wait()
        kill_step = w.truths[-1].step
        assert w.spin_until(lambda: sum(t.command_source == FALLBACK for t in w.truths) >= 3, 30)
        # A hold long enough that the recorder (which discovers the new node late under load)
        # records some of the held estimates.
        procs['controller2'] = start_node('controller', {'resume_estimates': True, 'resume_hold': 5.0}, ros_env,
                                          str(tmp_path / 'controller2.log'))
        assert procs['plant'].wait(timeout=120) == 0
        assert w.wait_recorded(n)
    finally:
        w.close()
        stop(procs)
    plant_log = (tmp_path / 'plant.log').read_text()
    assert 'controller lost' in plant_log and 'controller back' in plant_log
    msgs = list(read_messages(tmp_path / 'bag'))
    states = [m.step for t, _, m in msgs if t == topics.STATE]
    assert states == list(range(n))                      # the bag is readable, no gap in the state stream
    truth = {m.step: m for t, _, m in msgs if t == topics.TRUTH}
    assert sorted(truth) == list(range(n))
    src = [truth[k].command_source for k in range(n)]
    assert set(src[:kill_step]) == {FRESH}
    gap = [k for k in range(kill_step, n) if src[k] != FRESH]
    assert len(gap) >= 3 and all(src[k] == FALLBACK for k in gap)
    resumed = gap[-1] + 1
    assert resumed < n and set(src[resumed:]) == {FRESH}  # control resumed and stayed
    # Control resumes within a few steps of the new controller's first command reaching the plant
    # (that command answers a state published while the plant stepped on passively).
    arrived = int(re.search(r'controller back \(command for step \d+ arrived at step (\d+)\)', plant_log).group(1))
    assert 0 <= resumed - arrived <= 3
    cmd_steps = sorted(m.step for t, _, m in msgs if t == topics.COMMAND and m.step > gap[0])
    # Resumed from the last estimates, not from theta_hat(0) = 1/1200.
    est = [(m.header.stamp.sec * 1000 + m.header.stamp.nanosec // 10**6, m.mass_hat) for t, _, m in msgs
           if t == topics.ESTIMATES]
    log2 = (tmp_path / 'controller2.log').read_text()
    found = re.search(r'resumed from the estimates of t = ([0-9.]+) s: M_hat ([0-9.e+-]+) kg', log2)
    resumed_ms, before = round(float(found.group(1)) * 1000), float(found.group(2))
    # (the very last estimates before the kill may not have reached the recorder: SIGKILL)
    after = [mh for k, mh in est if k >= cmd_steps[0]]
    # The monitor keeps the estimates it received last; under load it may lag the controller a
    # little, so the resumed ones are from before the kill, not necessarily the very last.
    assert resumed_ms <= gap[0] and abs(before / 1590 - 1) < 0.01
    assert after[0] == before                            # resumed exactly, and held while P, Q refill
    assert abs(after[-1] / 1590 - 1) < 0.01              # and right at the end
    # /diagnostics said so: the monitor ERROR on actuation, the plant ERROR 'controller lost'.
    diag = [s for t, _, m in msgs if t == topics.DIAGNOSTICS for s in m.status]
    assert any(s.name == 'suspension_monitor: actuation' and s.level == 2 and 'fallback' in s.message for s in diag)
    assert any(s.name == 'halfcar_sim: plant' and s.level == 2 and 'controller lost' in s.message for s in diag)


def test_recorder_killed_others_run_on_and_bag_is_recovered(ros_env, tmp_path):
    n = 6000
    w = Watcher()
    procs = start_stack(ros_env, tmp_path, n / 1000, watcher=w)
    try:
        assert w.spin_until(lambda: len(w.truths) >= 3000, 60)
        procs['recorder'].send_signal(signal.SIGKILL)
        procs['recorder'].wait()
        assert procs['plant'].wait(timeout=120) == 0      # the others keep running
        w.spin_until(lambda: len(w.truths) >= n, 10)
    finally:
        w.close()
        codes = stop(procs)
    assert len(w.truths) == n and codes['controller'] == 0 and codes['monitor'] == 0
    assert not (tmp_path / 'bag' / 'metadata.yaml').exists()      # the killed writer could not close it
    counts = recover(tmp_path / 'bag', tmp_path / 'recovered')
    assert counts['truncated']
    assert counts[topics.TRUTH] > 1000                              # all complete chunks before the kill
    steps = [m.step for _, _, m in read_messages(tmp_path / 'recovered', [topics.TRUTH])]
    assert steps == list(range(len(steps)))                         # a clean prefix, readable again
    assert topic_counts(tmp_path / 'recovered')[topics.TRUTH] == counts[topics.TRUTH]


def test_road_publisher_dies_plant_holds_then_stops(ros_env, tmp_path):
    w = Watcher()
    procs = start_stack(ros_env, tmp_path, 10.0, plant_extra={'road_timeout': 0.2, 'max_held_road_steps': 50},
                        recorder=False)
    try:
        assert w.spin_until(lambda: len(w.truths) >= 1000, 60)
        procs['road'].send_signal(signal.SIGKILL)
        procs['road'].wait()
        code = procs['plant'].wait(timeout=60)
        w.spin_until(lambda: False, 0.5)
    finally:
        w.close()
        stop(procs)
    log = (tmp_path / 'plant.log').read_text()
    assert code == 3, log
    assert 'holding the last one' in log and 'rather than stepping on invented road data' in log
    held = [t for t in w.truths if t.road_held]
    assert len(held) == 50                                          # the window, not one step more
    last = w.truths[-1]
    assert last.road_held and last.step == held[-1].step
    assert all(t.front_road_elevation == held[0].front_road_elevation for t in held[1:])


def _run_processes(run_dir: Path):
    pids = []
    for d in Path('/proc').iterdir():
        if d.name.isdigit():
            try:
                if f'SUSPENSION_RUN_DIR={run_dir}'.encode() in (d / 'environ').read_bytes():
                    pids.append(int(d.name))
            except OSError:
                pass
    return pids


def test_ctrl_c_on_run_sh_stops_every_node_and_leaves_bag_and_summary(ros_env, tmp_path):
    out = (tmp_path / 'run').resolve()
    proc = subprocess.Popen(['bash', str(ROOT / 'scripts/run.sh'), '--out', str(out)], env=ros_env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if line.startswith('[run] t = '):
            break
    assert len(_run_processes(out)) == 5                             # road, plant, controller, monitor, recorder
    os.killpg(proc.pid, signal.SIGINT)                               # what Ctrl-C in the terminal sends
    rest, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130, rest
    assert 'interrupted' in rest and '| M_hat (true M)' in rest
    import json
    s = json.loads((out / 'summary.json').read_text())
    assert s['interrupted'] is True and 0 < s['steps'] < 10000
    assert topic_counts(out / 'bag')[topics.TRUTH] == s['steps']    # closed cleanly: metadata agrees
    time.sleep(0.5)
    assert _run_processes(out) == []                                 # no node left behind


@pytest.mark.parametrize('unused', [None])
def test_intruding_command_publisher_is_refused(ros_env, tmp_path, unused):
    from suspension_msgs.msg import ActuatorCommand
    w = Watcher()
    # Long enough that the plant sees the intruder come and go (graph updates take seconds under
    # load) well before its last step; the test waits for each of those conditions, not for the end.
    procs = start_stack(ros_env, tmp_path, 20.0, recorder=False)
    try:
        assert w.spin_until(lambda: len(w.truths) >= 500, 60)
        intruder = w.node.create_publisher(ActuatorCommand, topics.COMMAND, topics.STREAM_QOS)
        k0 = w.truths[-1].step

        def refused():
            return any(t.command_source == PlantTruth.COMMAND_REFUSED for t in w.truths)
        assert w.spin_until(refused, 10)
        w.node.destroy_publisher(intruder)

        def resumed():
            src = [t.command_source for t in w.truths]
            last_refused = len(src) - 1 - src[::-1].index(PlantTruth.COMMAND_REFUSED)
            return FRESH in src[last_refused + 1:]
        assert w.spin_until(resumed, 60), (tmp_path / 'plant.log').read_text()
        assert procs['plant'].wait(timeout=120) == 0
        w.spin_until(lambda: False, 0.5)
    finally:
        w.close()
        stop(procs)
    log = (tmp_path / 'plant.log').read_text()
    assert 'refusing /suspension/command: published by /fault_watcher' in log
    src = [t.command_source for t in w.truths]
    first = src.index(PlantTruth.COMMAND_REFUSED)
    assert first > k0 and all(t.u1_applied == 0.0 for t in w.truths if t.command_source == PlantTruth.COMMAND_REFUSED)
    assert src[-1] == FRESH                                          # after the intruder left, control resumed


def test_saturated_commands_reach_the_monitor_through_the_ground_truth(ros_env, tmp_path):
    """The monitor counts saturation from the truth's flags (no command subscription): exactly
    the number of saturated commands the controller published, which the bag holds."""
    n = 1500
    w = Watcher()
    procs = start_stack(ros_env, tmp_path, n / 1000, controller_extra={'force_limit': 300.0}, watcher=w)
    try:
        assert procs['plant'].wait(timeout=120) == 0
        assert w.wait_recorded(n)
        w.spin_until(lambda: False, 1.0)        # the monitor's last performance message
    finally:
        w.close()
        stop(procs)
    msgs = list(read_messages(tmp_path / 'bag'))
    saturated = sum(m.saturated for t, _, m in msgs if t == topics.COMMAND and m.step < n)
    truth_flags = sum(m.command_saturated for t, _, m in msgs if t == topics.TRUTH)
    perf = [m for t, _, m in msgs if t == topics.PERFORMANCE]
    assert 0 < saturated < n                  # the 300 N limit binds part of the time
    assert truth_flags == saturated
    assert perf[-1].saturated_steps == saturated
