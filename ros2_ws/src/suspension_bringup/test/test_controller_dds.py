"""Over DDS between separate processes, a lockstep run equals the in-process closed loop."""
import time

import numpy as np
import rclpy
from adaptive_suspension_controller.controller import ControllerConfig
from suspension_bringup.closedloop import LoopSpec, run_closed_loop
from suspension_common import topics
from suspension_common.launching import start_node, stop_nodes
from suspension_msgs.msg import ActuatorCommand, ParameterEstimates, PlantTruth

DURATION = 3.0


def test_lockstep_graph_equals_in_process_loop(ros_env, tmp_path):
    procs = [start_node('road', {'duration': DURATION}, ros_env, str(tmp_path / 'road.log')),
             start_node('controller', {}, ros_env, str(tmp_path / 'controller.log'))]
    cmds, ests, truths = [], [], []
    rclpy.init()
    try:
        node = rclpy.create_node('observer')
        subs = [node.create_subscription(ActuatorCommand, topics.COMMAND, cmds.append, topics.STREAM_QOS),
                node.create_subscription(ParameterEstimates, topics.ESTIMATES, ests.append, topics.STREAM_QOS)]
        node.create_subscription(PlantTruth, topics.TRUTH, truths.append, topics.STREAM_QOS)
        # The plant starts once the observer sees the controller's publishers: nothing is missed.
        deadline = time.monotonic() + 30
        while not all(s.get_publisher_count() for s in subs) and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        procs.insert(1, start_node('plant', {'duration': DURATION, 'command_timeout': 5.0, 'min_truth_subscribers': 1},
                                   ros_env, str(tmp_path / 'plant.log')))
        n = int(DURATION * 1000)
        deadline = time.monotonic() + 120
        while len(truths) < n and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        for _ in range(40):
            rclpy.spin_once(node, timeout_sec=0.01)
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
        try:
            procs[1].wait(timeout=30)   # the plant ends by itself after the last step
        finally:
            stop_nodes(procs)
    log = (tmp_path / 'plant.log').read_text() + (tmp_path / 'controller.log').read_text()
    assert len(truths) == n, log
    assert "'fallback_steps': 0" in log
    ref = run_closed_loop(LoopSpec(road={'type': 'bump'}, controller=ControllerConfig(), duration=DURATION))
    # Commands received by the observer: one per step (the controller may also answer the
    # state of the last step after the plant stopped, which the plant never applies).
    cmds = [c for c in cmds if c.step < n]
    assert [c.step for c in cmds] == list(range(n))
    u = np.array([(c.u1, c.u2) for c in cmds])
    np.testing.assert_allclose(u, ref.u, rtol=1e-9, atol=1e-9)
    applied = np.array([(t.u1_applied, t.u2_applied) for t in truths])
    np.testing.assert_allclose(applied, ref.u, rtol=1e-9, atol=1e-9)
    steps = [round((e.header.stamp.sec * 1e9 + e.header.stamp.nanosec) / 1e6) for e in ests]
    assert steps == list(range(0, n, 10))
    theta = np.array([(e.theta1_hat, e.theta2_hat) for e in ests])
    np.testing.assert_allclose(theta, ref.theta[steps], rtol=1e-9)
    assert abs(ests[-1].mass_hat / 1590.0 - 1) < 0.01 and abs(ests[-1].inertia_hat / 750.0 - 1) < 0.01
    assert ests[-1].law == 'proposed_normalized' and ests[-1].regressor == 'piecewise'
    assert len(ests[-1].w1_hat) == 8 and ests[-1].p1_min_eigenvalue >= -1e-9
