"""Real-time mode over DDS: wall-clock stepping, newest command applied, passive fallback."""
import gc
import time

import rclpy
from suspension_common import topics
from suspension_common.blocks import truth_samples
from suspension_common.launching import start_node, stop_nodes
from suspension_msgs.msg import ActuatorCommand, HalfCarState, PlantTruth, PlantTruthBlock

DURATION = 1.0
STALL_S = 0.020     # [s] the injected stall of the answering controller


def run(ros_env, tmp_path, answer: bool, stall_at: int | None = None):
    """A 1 s real-time run answered by this process (``answer``): it reads the states as the controller
    node does (the newest only) and, with ``stall_at``, sleeps STALL_S once when it takes that state (or the
    first after it): (states, truths, wall time [s], the plant's log, [the step it stalled at])."""
    procs = [start_node('road', {'duration': DURATION + 0.2}, ros_env, str(tmp_path / 'road.log')),
             start_node('plant', {'duration': DURATION, 'mode': 'realtime', 'command_timeout': 0.05,
                                  'controller_node': 'rt_controller',
                         'wait_for_command': answer, 'min_truth_subscribers': 1},
                        ros_env, str(tmp_path / 'plant.log'))]
    states, truths, stalled = [], [], []
    rclpy.init()
    t0 = None
    # This process stands in for the controller: what the test session built up before is kept out of
    # the garbage collector's walks during the 1 s run, as node_main does for the nodes. Once in a full
    # suite here a 162 ms pause of this controller cost 112 passive steps (the cause was not seen; a
    # full collection over the session's objects is the likely one, and this removes it).
    gc.collect()
    gc.freeze()
    try:
        node = rclpy.create_node('rt_controller')
        pub = node.create_publisher(ActuatorCommand, topics.COMMAND, topics.STREAM_QOS)

        def on_state(msg):
            states.append(msg)
            if stall_at is not None and msg.step >= stall_at and not stalled:   # the first taken at or after it
                stalled.append(msg.step)
                time.sleep(STALL_S)
            if answer:
                cmd = ActuatorCommand()
                cmd.header.stamp, cmd.step = msg.header.stamp, msg.step
                cmd.u1, cmd.u2 = 100.0 + msg.step, -50.0
                pub.publish(cmd)

        node.create_subscription(HalfCarState, topics.STATE, on_state, topics.LATEST_QOS)
        node.create_subscription(PlantTruthBlock, topics.TRUTH, lambda b: truths.extend(truth_samples(b)),
                                 topics.STREAM_QOS)
        deadline = time.monotonic() + 30
        while procs[1].poll() is None and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.01)
            if t0 is None and states:
                t0 = time.monotonic()
        wall = time.monotonic() - t0
        for _ in range(20):
            rclpy.spin_once(node, timeout_sec=0.01)
        node.destroy_node()
    finally:
        gc.unfreeze()
        rclpy.try_shutdown()
        stop_nodes(procs)
    return states, truths, wall, (tmp_path / 'plant.log').read_text(), stalled


def test_realtime_applies_commands_and_follows_wall_clock(ros_env, tmp_path):
    states, truths, wall, log, _ = run(ros_env, tmp_path, answer=True)
    n = int(DURATION * 1000)
    assert [m.step for m in truths] == list(range(n)), log
    # It ran on the wall clock: 1 s of simulated time took about 1 s (its own count, from the first
    # step to the last; the process may linger afterwards until every sample is acknowledged).
    import re
    plant_wall = float(re.search(r'done: 1000 steps, [0-9.]+ s simulated in ([0-9.]+) s wall', log).group(1))
    assert 0.95 < plant_wall < 1.2, plant_wall
    assert 0.8 < wall, wall
    # The Python test controller here is slow; the share on time is a benchmark figure, not a
    # test (on a loaded 2-core VM 36 of 1000 were fresh). What must hold: commands are applied
    # (some fresh, most steps with a command), a fresh command is the one answering this step,
    # a stale one is an older answer, never a newer one.
    fresh = [m for m in truths if m.command_fresh]
    stale = [m for m in truths if m.command_source == PlantTruth.COMMAND_STALE]
    assert len(fresh) >= 10 and len(fresh) + len(stale) > n * 0.5, log
    for m in fresh:
        assert (m.u1_applied, m.u2_applied) == (100.0 + m.step, -50.0)
    for m in stale:
        assert m.u1_applied < 100.0 + m.step and m.u2_applied == -50.0


def staleness(truths) -> dict:
    """Steps between each step and the state its applied command answered (the test's command carries
    u1 = 100 + the step it answers): 0 fresh, 1 the previous step's answer, ..."""
    return {m.step: m.step - round(m.u1_applied - 100.0) for m in truths if m.command_source in (
        PlantTruth.COMMAND_FRESH, PlantTruth.COMMAND_STALE)}


def test_a_stalled_controller_is_on_time_again_within_a_few_steps(ros_env, tmp_path):
    """One 20 ms stall of the controller costs the steps of the stall, not the rest of the run: both sides
    act on the newest message (the plant applies the newest command, the controller answers the newest
    state), the commands skipped are counted, and the answers after it are as recent as before it."""
    import re

    import numpy as np
    states, truths, wall, log, stalled = run(ros_env, tmp_path, answer=True, stall_at=300)
    assert stalled, log
    stall_at, lag = stalled[0], staleness(truths)
    # The plant stepped on: the stall's 20 steps took the last command the controller answered before it.
    during = [lag[k] for k in range(stall_at + 2, stall_at + 18) if k in lag]
    assert during and max(during) >= 10, (during, log)
    # After it the controller answers the newest state, not the queue of those it missed: within a few
    # steps its answers are as recent as before the stall, and stay so (a queue would hold them some 20
    # steps old). As recent as before: the median lag before it, or one step (the Python controller of this
    # test is slow, and on a loaded machine it lags a few steps with or without the stall).
    before = max(1.0, np.median([lag[k] for k in range(50, stall_at) if k in lag]))
    back = next(k for k in sorted(lag) if k > stall_at + 20 and lag[k] <= before)
    assert back <= stall_at + 20 + 50, (back, before, log)     # quiet machine: within 10 steps
    after = np.median([lag[k] for k in range(back, 1000) if k in lag])
    assert after <= before + 3, (before, after, log)
    # The commands the plant never got (the stall's, answered by none) are counted, at least the stall's
    # steps that the last answer before it covered.
    superseded = int(re.search(r"'superseded_commands': (\d+)", log).group(1))
    assert superseded >= 10, log


def test_realtime_without_controller_runs_passive(ros_env, tmp_path):
    states, truths, wall, log, _ = run(ros_env, tmp_path, answer=False)
    assert len(truths) == int(DURATION * 1000)
    sources = {(m.command_source, m.u1_applied) for m in truths}
    assert sources == {(PlantTruth.COMMAND_FALLBACK, 0.0)}, (sources, log)
    assert "'fallback_steps': 1000" in log
