"""Bad input over the real nodes and property tests over the pure cores."""
import math
import time

import numpy as np
import pytest
import rclpy
from adaptive_suspension_controller.controller import ControllerConfig, SuspensionController
from diagnostic_msgs.msg import DiagnosticArray
from halfcar_sim.plant import HalfCar, HalfCarParams
from hypothesis import given, settings
from hypothesis import strategies as st
from suspension_common import topics
from suspension_common.blocks import truth_samples
from suspension_common.launching import start_node, stop_nodes
from suspension_msgs.msg import ActuatorCommand, HalfCarState, ParameterEstimates, PlantTruthBlock, RoadProfileBlock

X0 = (0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0)


def _state(k, x):
    m = HalfCarState()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(k * 1_000_000, 1_000_000_000)
    m.step = k
    (m.y_c, m.y_c_dot, m.phi, m.phi_dot, m.y_1, m.y_1_dot, m.y_2, m.y_2_dot) = x
    return m


def test_controller_node_neither_acts_nor_adapts_on_bad_states(ros_env, tmp_path):
    """NaN, Inf and 1e30 states: zero force, flagged, estimates as the pure core has them."""
    seq = [tuple(v * (1 + 0.1 * k) for v in X0) for k in range(30)]
    bad = {10: (math.nan,) + X0[1:], 17: X0[:3] + (math.inf,) + X0[4:], 20: (1e30,) + X0[1:]}
    for k, x in bad.items():
        seq[k] = x
    # This test's node stands in for the plant: the controller takes states from it only.
    proc = start_node('controller', {'estimates_every': 10, 'plant_node': 'bad_state_source'}, ros_env,
                      str(tmp_path / 'controller.log'))
    cmds, ests = {}, {}
    rclpy.init()
    try:
        node = rclpy.create_node('bad_state_source')
        pub = node.create_publisher(HalfCarState, topics.STATE, topics.STREAM_QOS)
        node.create_subscription(ActuatorCommand, topics.COMMAND, lambda m: cmds.__setitem__(m.step, m),
                                 topics.STREAM_QOS)
        node.create_subscription(ParameterEstimates, topics.ESTIMATES,
                                 lambda m: ests.__setitem__(m.header.stamp.nanosec // 10**6, m), topics.STREAM_QOS)
        deadline = time.monotonic() + 30
        while (pub.get_subscription_count() == 0 or node.count_publishers(topics.ESTIMATES) == 0) and \
                time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        time.sleep(0.5)
        for k, x in enumerate(seq):          # lockstep by hand: one state, wait for its command
            pub.publish(_state(k, x))
            deadline = time.monotonic() + 10
            while k not in cmds and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.02)
        for _ in range(20):
            rclpy.spin_once(node, timeout_sec=0.02)
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
        stop_nodes([proc])
    assert sorted(cmds) == list(range(30))
    ref = SuspensionController(ControllerConfig())
    ref_w = {}
    for k, x in enumerate(seq):
        out = ref.step(x, (0.0, 0.0))
        ref_w[k] = (ref.heave.W.copy(), ref.pitch.W.copy())
        c = cmds[k]
        if k in bad:
            assert c.measurement_rejected and (c.u1, c.u2) == (0.0, 0.0), k
        else:
            assert not c.measurement_rejected and math.isfinite(c.u1) and c.u1 == out.u1, k
    # Estimates at step 10 and 20 (both bad states) are those after steps 9 and 19: not touched.
    for k in (10, 20):
        e = ests[k]
        np.testing.assert_array_equal(list(e.w1_hat) + [e.theta1_hat], ref_w[k - 1][0])
        np.testing.assert_array_equal(list(e.w1_hat) + [e.theta1_hat], ref_w[k][0])
    log = (tmp_path / 'controller.log').read_text()
    assert 'non-finite or out of bounds: zero force, no adaptation' in log


def test_plant_refuses_bad_road_samples_and_counts_them(ros_env, tmp_path):
    """Non-finite, duplicated and stale road samples, a block on another time grid and a malformed block
    are refused and counted; every good sample of the same blocks is taken."""
    # This test's node stands in for the road node: the plant takes road samples from it only.
    proc = start_node('plant', {'duration': 0.05, 'wait_for_command': False, 'min_truth_subscribers': 1,
                                'road_node': 'bad_road_source'},
                      ros_env, str(tmp_path / 'plant.log'))
    truths = []
    rclpy.init()
    try:
        node = rclpy.create_node('bad_road_source')
        pub = node.create_publisher(RoadProfileBlock, topics.ROAD, topics.road_qos(1000))
        node.create_subscription(PlantTruthBlock, topics.TRUTH, lambda b: truths.extend(truth_samples(b)),
                                 topics.STREAM_QOS)
        plant_status = {}                   # the plant's counters on diagnostics (its final ones at the end)
        node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, lambda m: plant_status.update(
            {kv.key: kv.value for st in m.status if st.name.endswith(': plant') for kv in st.values}), 10)

        def road(k0, z, period_ns=1_000_000, count=None):
            m = RoadProfileBlock(first_step=k0, period_ns=period_ns, count=len(z) if count is None else count)
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(k0 * period_ns, 1_000_000_000)
            m.front_elevation = m.rear_elevation = m.distance = m.front_velocity = m.rear_velocity = list(z)
            return m
        deadline = time.monotonic() + 30
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        pub.publish(road(0, [0.0, 0.001]))
        pub.publish(road(1, [0.5, 0.002]))           # sample 1 again (refused), sample 2 (taken)
        pub.publish(road(3, [math.nan]))             # non-finite
        pub.publish(road(5, [0.3], period_ns=500_000))   # another time grid: the whole block
        pub.publish(road(3, [0.3], count=2))         # malformed: count 2, arrays of 1: the whole block (2)
        pub.publish(road(3, [0.001 * k for k in range(3, 21)]))
        deadline = time.monotonic() + 20
        while len(truths) < 10 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.02)
        pub.publish(road(0, [0.2]))                   # stale: the plant is past it
        time.sleep(0.2)
        # The plant waits at step 20 for sample 21; a block that repeats sample 20 (refused) brings it,
        # and the samples taken from it count (as sample 2 of the block that repeated sample 1).
        pub.publish(road(20, [0.5] + [0.001 * k for k in range(21, 52)]))
        deadline = time.monotonic() + 20
        while len(truths) < 50 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.02)
        deadline = time.monotonic() + 20
        while plant_status.get('step') != '50' and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.02)
        proc.wait(timeout=20)
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
        stop_nodes([proc])
    log = (tmp_path / 'plant.log').read_text()
    assert [t.front_road_elevation for t in truths] == [0.001 * k if k else 0.0 for k in range(50)]
    assert 'road sample at 1000000 ns refused: a duplicate stamp (1 of this block, 1 so far)' in log
    assert plant_status['road_refused'] == '7'       # 2 repeated, NaN, other grid, malformed (2), stale
    assert plant_status['road_held_steps'] == '0'
    assert int(plant_status['road_waits']) >= 1      # step 20 waited for samples 21.. (sent 0.2 s later)


# --- property tests over the pure cores -------------------------------------------------------
finite = st.floats(min_value=-1e3, max_value=1e3, allow_nan=False, allow_infinity=False)
state = st.tuples(*[st.floats(min_value=-0.5, max_value=0.5, allow_nan=False)] * 8)


@settings(max_examples=300, deadline=None)
@given(x=state, u1=finite, u2=finite, road=st.tuples(finite, finite, finite, finite))
def test_any_finite_state_and_road_give_finite_forces(x, u1, u2, road):
    plant = HalfCar()
    d = plant.derivative(x, u1, u2, road)
    o = plant.outputs(x, u1, u2, road)
    assert all(math.isfinite(v) for v in d) and all(math.isfinite(v) for v in o)
    nxt = plant.step(x, u1, u2, road, road, 1e-3)
    assert all(math.isfinite(v) for v in nxt)


@settings(max_examples=200, deadline=None)
@given(xs=st.lists(st.tuples(*[st.floats(min_value=-1.0, max_value=1.0, allow_nan=False)] * 8),
                   min_size=1, max_size=30),
       law=st.sampled_from(['proposed', 'proposed_normalized', 'gradient', 'sigma_modification', 'e_modification']))
def test_any_finite_state_sequence_gives_finite_bounded_commands(xs, law):
    ctrl = SuspensionController(ControllerConfig(law=law, force_limit=10000.0))
    for x in xs:
        out = ctrl.step(x)
        assert math.isfinite(out.u1) and math.isfinite(out.u2)
        assert abs(out.u1) <= 10000.0 and abs(out.u2) <= 10000.0
        assert 500.0 <= ctrl.mass_hat <= 5000.0 and 100.0 <= ctrl.inertia_hat <= 5000.0


@settings(max_examples=200, deadline=None)
@given(field=st.sampled_from(HalfCarParams.field_names()),
       value=st.one_of(st.floats(max_value=0.0), st.just(math.nan), st.just(math.inf), st.just(-math.inf)))
def test_any_invalid_parameter_raises_naming_the_field(field, value):
    if field in ('k_nf1', 'k_nr1') and value == 0.0:
        return                                   # cubic springs may be zero (a linear spring)
    with pytest.raises(ValueError, match=rf'HalfCarParams\.{field}\b'):
        HalfCarParams(**{field: value})
