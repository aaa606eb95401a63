"""Over DDS between separate processes, a lockstep run equals the in-process closed loop."""
import numpy as np
from adaptive_suspension_controller.controller import ControllerConfig
from suspension_bringup.closedloop import LoopSpec, run_closed_loop
from suspension_bringup.stack import Stack
from suspension_common import topics
from suspension_msgs.msg import ActuatorCommand, ParameterEstimates

DURATION = 3.0


def test_lockstep_graph_equals_in_process_loop(ros_env, tmp_path):
    cmds, ests = [], []
    w = Stack(tmp_path, ros_env, watch_truth=True)
    try:
        subs = [w.node.create_subscription(ActuatorCommand, topics.COMMAND, cmds.append, topics.STREAM_QOS),
                w.node.create_subscription(ParameterEstimates, topics.ESTIMATES, ests.append, topics.STREAM_QOS)]
        # The plant starts once this test's subscriptions match the controller: nothing is missed.
        w.start({'road': {'duration': DURATION}, 'plant': {'duration': DURATION, 'command_timeout': 5.0}},
                recorder=False, ready=lambda: all(s.get_publisher_count() for s in subs))
        n = int(DURATION * 1000)
        assert w.wait_exit('plant', 120) == 0      # the plant ends by itself after the last step
        w.spin_until(lambda: len(w.truths) >= n and len(ests) >= n // 10 and w.counter(': plant', 'step') >= n
                     and any(c.step == n - 1 for c in cmds[-3:]), 30)
        status = w.values(': plant')
    finally:
        w.close()
    truths = w.truths
    assert len(truths) == n, (w.logs / 'plant.log').read_text()
    assert int(status['fallback_steps']) == 0 and int(status['step']) == n     # the plant's final counters
    ref = run_closed_loop(LoopSpec(road={'type': 'bump'}, controller=ControllerConfig(), duration=DURATION))
    # Commands received by the observer: one per step (the controller may also answer the
    # state of the last step after the plant stopped, which the plant never applies).
    cmds = [c for c in cmds if c.step < n]
    # A state the plant asked for again (its retry, under load) is answered with the same command again
    # (ControllerComponent.on_retry): it is counted once (CI, 2026-12-19: step 923 twice).
    cmds = [c for i, c in enumerate(cmds) if i == 0 or c.step != cmds[i - 1].step]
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
