"""Real-time mode over DDS: wall-clock stepping, newest command applied, passive fallback."""
import gc
import time

import rclpy
from suspension_common import topics
from suspension_common.blocks import truth_samples
from suspension_common.launching import start_node, stop_nodes
from suspension_msgs.msg import ActuatorCommand, HalfCarState, PlantTruth, PlantTruthBlock

DURATION = 1.0


def run(ros_env, tmp_path, answer: bool):
    procs = [start_node('road', {'duration': DURATION + 0.2}, ros_env, str(tmp_path / 'road.log')),
             start_node('plant', {'duration': DURATION, 'mode': 'realtime', 'command_timeout': 0.05,
                                  'controller_node': 'rt_controller',
                         'wait_for_command': answer, 'min_truth_subscribers': 1},
                        ros_env, str(tmp_path / 'plant.log'))]
    states, truths = [], []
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
            if answer:
                cmd = ActuatorCommand()
                cmd.header.stamp, cmd.step = msg.header.stamp, msg.step
                cmd.u1, cmd.u2 = 100.0 + msg.step, -50.0
                pub.publish(cmd)

        node.create_subscription(HalfCarState, topics.STATE, on_state, topics.STREAM_QOS)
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
    return states, truths, wall, (tmp_path / 'plant.log').read_text()


def test_realtime_applies_commands_and_follows_wall_clock(ros_env, tmp_path):
    states, truths, wall, log = run(ros_env, tmp_path, answer=True)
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


def test_realtime_without_controller_runs_passive(ros_env, tmp_path):
    states, truths, wall, log = run(ros_env, tmp_path, answer=False)
    assert len(truths) == int(DURATION * 1000)
    sources = {(m.command_source, m.u1_applied) for m in truths}
    assert sources == {(PlantTruth.COMMAND_FALLBACK, 0.0)}, (sources, log)
    assert "'fallback_steps': 1000" in log
