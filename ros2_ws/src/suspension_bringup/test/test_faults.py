"""Faults over the real nodes (separate processes, DDS): the stack keeps running and says what happened."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from suspension_bringup.bagio import read_messages, topic_counts
from suspension_bringup.recover import recover
from suspension_bringup.stack import Stack
from suspension_common import topics
from suspension_common.blocks import truth_samples
from suspension_msgs.msg import PlantTruth

ROOT = Path(__file__).resolve().parents[4]
FRESH, FALLBACK = PlantTruth.COMMAND_FRESH, PlantTruth.COMMAND_FALLBACK
# The stack topics as the bag names them (the root namespace)
BAG_STATE, BAG_TRUTH, BAG_COMMAND, BAG_ESTIMATES, BAG_PERFORMANCE, BAG_DIAGNOSTICS = (
    topics.full(t) for t in (topics.STATE, topics.TRUTH, topics.COMMAND, topics.ESTIMATES, topics.PERFORMANCE,
                             topics.DIAGNOSTICS))


def start_stack(env, tmp, duration, plant_extra=None, controller_extra=None, recorder=True):
    """The stack of the runner (suspension_bringup.stack), watching every ground-truth sample."""
    stack = Stack(tmp, env, watch_truth=True)
    # A generous time-out: on a loaded 2-core CI machine a node can stall for a few hundred ms.
    stack.start({'road': {'duration': duration}, 'controller': controller_extra or {},
                 'plant': {'duration': duration, 'command_timeout': 1.0, 'lost_after': 3, **(plant_extra or {})}},
                recorder=recorder)
    return stack


def plant_status(stack, n_steps=None, timeout=10.0):
    """The plant's last status values (its final one once it reports step n_steps)."""
    if n_steps is not None:
        stack.spin_until(lambda: stack.counter(': plant', 'step') >= n_steps, timeout)
    return stack.values(': plant')


def test_controller_killed_then_restarted_resumes_from_last_estimates(ros_env, tmp_path):
    # Long enough that the restarted controller is discovered (seconds under load) well before the end.
    n = 14000
    w = start_stack(ros_env, tmp_path, n / 1000)
    procs = w.procs
    try:
        assert w.spin_until(lambda: len(w.truths) >= 2000, 60), (w.logs / 'plant.log').read_text()
        procs['controller'].send_signal(signal.SIGKILL)
        procs['controller'].wait()
        kill_step = w.truths[-1].step
        assert w.spin_until(lambda: sum(t.command_source == FALLBACK for t in w.truths) >= 3, 30)
        # A hold long enough that the recorder (which discovers the new node late under load)
        # records some of the held estimates.
        w.start_node('controller', {'resume_estimates': True, 'resume_hold': 5.0}, 'controller2')
        # What it resumed from, on its status (every 1 s of wall time)
        assert w.spin_until(lambda: 'resumed_from_s' in w.values(': controller'), 60)
        resumed_from = w.values(': controller')
        assert w.wait_exit('plant', 120) == 0
        assert w.wait_recorded(n)
        status = plant_status(w, n)
    finally:
        w.close()
    assert int(status['controller_lost']) == 1 and int(status['controller_back_at_step']) > kill_step
    msgs = list(read_messages(tmp_path / 'bag'))
    states = [m.step for t, _, m in msgs if t == BAG_STATE]
    assert states == list(range(n))                      # the bag is readable, no gap in the state stream
    truth = {s.step: s for t, _, m in msgs if t == BAG_TRUTH for s in truth_samples(m)}
    assert sorted(truth) == list(range(n))
    src = [truth[k].command_source for k in range(n)]
    assert set(src[:kill_step]) == {FRESH}
    gap = [k for k in range(kill_step, n) if src[k] != FRESH]
    assert len(gap) >= 3 and all(src[k] == FALLBACK for k in gap)
    resumed = gap[-1] + 1
    assert resumed < n and set(src[resumed:]) == {FRESH}  # control resumed and stayed
    # Control resumes within a few steps of the new controller's first command reaching the plant
    # (that command answers a state published while the plant stepped on passively).
    arrived = int(status['controller_back_at_step'])
    assert 0 <= resumed - arrived <= 3
    cmd_steps = sorted(m.step for t, _, m in msgs if t == BAG_COMMAND and m.step > gap[0])
    # Resumed from the last estimates, not from theta_hat(0) = 1/1200.
    est = [(m.header.stamp.sec * 1000 + m.header.stamp.nanosec // 10**6, m.mass_hat) for t, _, m in msgs
           if t == BAG_ESTIMATES]
    resumed_ms, before = round(float(resumed_from['resumed_from_s']) * 1000), float(resumed_from['resumed_mass_kg'])
    # (the very last estimates before the kill may not have reached the recorder: SIGKILL)
    after = [mh for k, mh in est if k >= cmd_steps[0]]
    # The monitor keeps the estimates it received last; under load it may lag the controller a
    # little, so the resumed ones are from before the kill, not necessarily the very last.
    assert resumed_ms <= gap[0] and abs(before / 1590 - 1) < 0.01
    assert after[0] == before                            # resumed exactly, and held while P, Q refill
    assert abs(after[-1] / 1590 - 1) < 0.01              # and right at the end
    # /diagnostics said so: the monitor ERROR on actuation, the plant ERROR 'controller lost'.
    diag = [s for t, _, m in msgs if t == BAG_DIAGNOSTICS for s in m.status]
    assert any(s.name == 'suspension_monitor: actuation' and s.level == 2 and 'fallback' in s.message for s in diag)
    assert any(s.name == 'halfcar_sim: plant' and s.level == 2 and 'controller lost' in s.message for s in diag)


def test_recorder_killed_others_run_on_and_bag_is_recovered(ros_env, tmp_path):
    n = 6000
    w = start_stack(ros_env, tmp_path, n / 1000)
    procs = w.procs
    try:
        assert w.spin_until(lambda: len(w.truths) >= 3000, 60)
        procs['recorder'].send_signal(signal.SIGKILL)
        procs['recorder'].wait()
        assert w.wait_exit('plant', 120) == 0      # the others keep running
        w.spin_until(lambda: len(w.truths) >= n, 10)
    finally:
        codes = w.close()
    assert len(w.truths) == n and codes['controller'] == 0 and codes['monitor'] == 0
    assert not (tmp_path / 'bag' / 'metadata.yaml').exists()      # the killed writer could not close it
    counts = recover(tmp_path / 'bag', tmp_path / 'recovered')
    assert counts['truncated']
    assert counts[BAG_TRUTH] > 100                               # all complete chunks before the kill
    steps = [s.step for _, _, m in read_messages(tmp_path / 'recovered', [BAG_TRUTH]) for s in truth_samples(m)]
    assert steps == list(range(len(steps))) and len(steps) > 1000   # a clean prefix, readable again
    assert topic_counts(tmp_path / 'recovered')[BAG_TRUTH] == counts[BAG_TRUTH]


def test_road_publisher_dies_plant_holds_then_stops(ros_env, tmp_path):
    w = start_stack(ros_env, tmp_path, 10.0, plant_extra={'road_timeout': 0.2, 'max_held_road_steps': 50},
                    recorder=False)
    procs = w.procs
    try:
        assert w.spin_until(lambda: len(w.truths) >= 1000, 60)
        procs['road'].send_signal(signal.SIGKILL)
        procs['road'].wait()
        code = w.wait_exit('plant', 60)
        w.spin_until(lambda: False, 0.5)
        status = plant_status(w, w.truths[-1].step + 1)
    finally:
        w.close()
    assert code == 3, (w.logs / 'plant.log').read_text()           # stopped rather than invent road data
    held = [t for t in w.truths if t.road_held]
    assert len(held) == 50 == int(status['road_held_steps'])        # the window, not one step more
    assert status['level'] == 2 and 'road' in status['message']
    last = w.truths[-1]
    assert last.road_held and last.step == held[-1].step
    assert all(t.front_road_elevation == held[0].front_road_elevation for t in held[1:])


def _run_pids(run_dir: Path) -> dict:
    """{node: pid} as the stack wrote them into the run's logs/<node>.pid."""
    return {f.stem: int(f.read_text()) for f in (run_dir / 'logs').glob('*.pid')}


def _run_processes(run_dir: Path):
    """The run's node processes still alive (not exited, not a zombie)."""
    pids = []
    for pid in _run_pids(run_dir).values():
        try:
            state = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0]
        except OSError:
            continue
        if state != 'Z':
            pids.append(pid)
    return pids


def _cmdline(proc_dir: Path) -> str:
    try:
        return (proc_dir / 'cmdline').read_bytes().replace(b'\0', b' ').decode().replace(sys.executable, 'python')
    except OSError:
        return ''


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
    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) >= 2:      # --pin auto: the loop on the first CPU; the observers, the runner among them, elsewhere
        runner = [int(d.name) for d in Path('/proc').iterdir() if d.name.isdigit() and _cmdline(d).startswith(
            'python -m suspension_bringup.run_cli') and str(out) in _cmdline(d)]
        assert len(runner) == 1 and os.sched_getaffinity(runner[0]) == set(cpus[1:])
        pids = _run_pids(out)
        placed = {kind: os.sched_getaffinity(pid) for kind, pid in pids.items()}
        assert placed['plant'] == placed['controller'] == {cpus[0]} and placed['monitor'] == set(cpus[1:])
        # what ps shows of a node is its own command (setproctitle), whichever way it was started
        assert _cmdline(Path(f"/proc/{pids['plant']}")).startswith('python -m halfcar_sim.sim_node --ros-args')
    os.killpg(proc.pid, signal.SIGINT)                               # what Ctrl-C in the terminal sends
    rest, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130, rest
    assert 'interrupted' in rest and '| M_hat (true M)' in rest
    import json
    s = json.loads((out / 'summary.json').read_text())
    assert s['interrupted'] is True and 0 < s['steps'] < 10000
    blocks = [m for _, _, m in read_messages(out / 'bag', [BAG_TRUTH])]
    assert topic_counts(out / 'bag')[BAG_TRUTH] == len(blocks)     # closed cleanly: metadata agrees
    # every step taken is in the bag: the plant flushed its last, partial block when it was stopped
    assert [s.step for m in blocks for s in truth_samples(m)] == list(range(s['steps']))
    time.sleep(0.5)
    assert _run_processes(out) == []                                 # no node left behind


@pytest.mark.parametrize('unused', [None])
def test_intruding_command_publisher_is_refused(ros_env, tmp_path, unused):
    from suspension_msgs.msg import ActuatorCommand
    # Long enough that the plant sees the intruder come and go (graph updates take seconds under
    # load) well before its last step; the test waits for each of those conditions, not for the end.
    w = start_stack(ros_env, tmp_path, 20.0, recorder=False)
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
        assert w.spin_until(resumed, 60), (w.logs / 'plant.log').read_text()
        assert w.wait_exit('plant', 120) == 0
        status = plant_status(w, 20000)
    finally:
        w.close()
    assert status['refused_publishers'] == '/stack_watcher'          # the intruder, named
    assert int(status['refused_steps']) == sum(t.command_source == PlantTruth.COMMAND_REFUSED for t in w.truths)
    src = [t.command_source for t in w.truths]
    first = src.index(PlantTruth.COMMAND_REFUSED)
    assert first > k0 and all(t.u1_applied == 0.0 for t in w.truths if t.command_source == PlantTruth.COMMAND_REFUSED)
    assert src[-1] == FRESH                                          # after the intruder left, control resumed


def test_saturated_commands_reach_the_monitor_through_the_ground_truth(ros_env, tmp_path):
    """The monitor counts saturation from the truth's flags (no command subscription): exactly
    the number of saturated commands the controller published, which the bag holds."""
    n = 1500
    w = start_stack(ros_env, tmp_path, n / 1000, controller_extra={'force_limit': 300.0})
    try:
        assert w.wait_exit('plant', 120) == 0
        assert w.wait_recorded(n)
        w.spin_until(lambda: False, 1.0)        # the monitor's last performance message
    finally:
        w.close()
    msgs = list(read_messages(tmp_path / 'bag'))
    # per step: a state the plant resent (its command late under load) is answered twice, one step
    saturated = {m.step for t, _, m in msgs if t == BAG_COMMAND and m.step < n and m.saturated}
    truths = [s for t, _, m in msgs if t == BAG_TRUTH for s in truth_samples(m)]
    assert [s.step for s in truths] == list(range(n))       # every step's truth is in the bag
    truth_flags = sum(s.command_saturated for s in truths)
    perf = [m for t, _, m in msgs if t == BAG_PERFORMANCE]
    assert 0 < len(saturated) < n                  # the 300 N limit binds part of the time
    # What the monitor counts is what the plant applied: a saturated command that came after its step had
    # gone passive (command_timeout) was published, never applied. Under a CPU hog a run once showed 648
    # flags for 649 published: the published count is the wrong reference, not the monitor's count.
    applied = {s.step for s in truths if s.command_fresh}
    assert len(saturated - applied) <= n - len(applied)
    assert truth_flags == len(saturated & applied)
    assert perf[-1].saturated_steps == truth_flags


def test_spoofed_states_are_refused_and_the_estimates_never_move(ros_env, tmp_path):
    """An outside node publishes plausible states on the state topic for 3 s of a lockstep bump run.
    The controller takes no message of that topic while anyone but the plant publishes on it (the
    plant's retries, on their own topic, carry the run on), names the intruder on diagnostics and
    counts what it refused; the run then equals the unattacked in-process run bit for bit."""
    from suspension_bringup.analysis import load_run
    from suspension_bringup.closedloop import LoopSpec, run_closed_loop
    from suspension_common.blocks import STATE_FIELDS
    from suspension_msgs.msg import HalfCarState
    n = 4000
    w = start_stack(ros_env, tmp_path, n / 1000, plant_extra={'command_timeout': 30.0})
    try:
        assert w.spin_until(lambda: len(w.truths) >= 1000, 60), (w.logs / 'plant.log').read_text()
        spoof = w.node.create_publisher(HalfCarState, topics.STATE, topics.LATEST_QOS)
        end = time.monotonic() + 3.0
        while time.monotonic() < end:            # plausible: the last true state, nudged, next step, right stamp
            t = w.truths[-1]
            m = HalfCarState(**{f: getattr(t.state, f) for f in STATE_FIELDS}, step=t.step + 1)
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(m.step * 1_000_000, 1_000_000_000)
            m.y_c_dot += 0.01
            spoof.publish(m)
            w.spin(0.001)
        w.node.destroy_publisher(spoof)
        assert w.wait_exit('plant', 300) == 0
        assert w.wait_recorded(n)
        assert w.spin_until(lambda: int(w.values(': controller').get('refused_untrusted /halfcar/state', 0)) > 0, 10)
        status = w.values(': controller')
    finally:
        w.close()
    assert status['intruders /halfcar/state'] == '/stack_watcher' and status['level'] == 2
    # The source check refuses the topic; the gates behind it refuse what might still pass: a spoofed state
    # taken before the subscription counts its second publisher (a race of Fast DDS's matching and data
    # threads: the likely cause of refused_sequence 1 once under a CPU hog, not reproduced) is older than
    # the true stream and refused for its sequence. Either way nothing reaches the estimates (the
    # bit-for-bit comparison below).
    assert int(status['refused_sequence']) <= 3 and int(status['refused_stamp']) == int(status['refused_jump']) == 0
    run = load_run(tmp_path / 'bag')
    ref = run_closed_loop(LoopSpec(road={'type': 'bump'}, duration=n / 1000))
    assert np.array_equal(run.state, ref.x)                        # never moved by the spoofed states
    est_steps = np.round(run.est_t * 1000).astype(int)
    np.testing.assert_allclose(run.mass_hat, ref.mass_hat[est_steps], rtol=1e-9, atol=0)
    np.testing.assert_allclose(run.inertia_hat, ref.inertia_hat[est_steps], rtol=1e-9, atol=0)


def test_an_impostor_of_the_plants_node_name_is_refused_and_the_true_stream_goes_on(ros_env, tmp_path):
    """The held-out attack: a node named like the plant (halfcar_sim) publishes states from step 1,000,000 for 3 s,
    a stamp matching its step once in 1000. The controller counts two endpoints claiming the plant's name and
    refuses the topic (both named by GID on diagnostics); the plant sees a second publisher on its state topic and
    sends each state on its retry topic at once too, so the run is never passive and equals the unattacked
    in-process run bit for bit."""
    from suspension_bringup.analysis import load_run
    from suspension_bringup.closedloop import LoopSpec, run_closed_loop
    n = 6000
    w = start_stack(ros_env, tmp_path, n / 1000, plant_extra={'command_timeout': 30.0})
    try:
        assert w.spin_until(lambda: len(w.truths) >= 1000, 60), (w.logs / 'plant.log').read_text()
        impostor = subprocess.Popen([sys.executable, '-m', 'suspension_bringup.intruder', '--name', 'halfcar_sim',
                                     '--kind', 'far', '--seconds', '3'], env=w.env, stdout=subprocess.PIPE, text=True)
        assert w.spin_until(lambda: 'x 2' in w.values(': controller').get('intruders /halfcar/state', ''), 60), \
            w.values(': controller')
        out = impostor.communicate(timeout=60)[0]
        assert w.wait_exit('plant', 300) == 0
        assert w.wait_recorded(n)
        status = plant_status(w, n)
        ctrl = w.values(': controller')
    finally:
        w.close()
    assert json.loads(out.splitlines()[-1])['sent'] > 100
    intruders = ctrl['intruders /halfcar/state']
    assert intruders.startswith('/halfcar_sim x 2 (') and len(intruders.split(', ')) == 2, intruders
    assert int(ctrl['refused_untrusted /halfcar/state']) > 0 and int(ctrl['refused_ahead']) <= 1
    assert int(status['states_doubled']) > 0 and int(status['fallback_steps']) == 0
    run = load_run(tmp_path / 'bag')
    ref = run_closed_loop(LoopSpec(road={'type': 'bump'}, duration=n / 1000))
    assert np.array_equal(run.state, ref.x)                        # no false state reached the loop
    est_steps = np.round(run.est_t * 1000).astype(int)
    np.testing.assert_allclose(run.mass_hat, ref.mass_hat[est_steps], rtol=1e-9, atol=0)


def test_intruding_road_publisher_is_refused_and_the_plant_stops_rather_than_use_it(ros_env, tmp_path):
    """Road samples count only while the road node alone publishes them: with another publisher on
    the road topic every sample is refused (named, counted); samples missed then never come again,
    so the plant holds the last one for its window and stops (exit 3) rather than step on road it
    cannot trust."""
    from suspension_msgs.msg import RoadProfileBlock
    w = start_stack(ros_env, tmp_path, 20.0, plant_extra={'road_timeout': 0.2, 'max_held_road_steps': 50},
                    recorder=False)
    try:
        assert w.spin_until(lambda: len(w.truths) >= 500, 60)
        intruder = w.node.create_publisher(RoadProfileBlock, topics.ROAD, topics.road_qos(10))
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            intruder.publish(RoadProfileBlock())
            w.spin(0.01)
        code = w.wait_exit('plant', 60)
        status = plant_status(w, w.truths[-1].step + 1)
    finally:
        w.close()
    assert code == 3, (w.logs / 'plant.log').read_text()
    assert int(status['refused_untrusted /road/profile_block']) > 0
    assert status['intruders /road/profile_block'] == '/stack_watcher'
    assert sum(t.road_held for t in w.truths) == 50
