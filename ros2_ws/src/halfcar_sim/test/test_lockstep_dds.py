"""Over DDS between processes: a lockstep run equals the same run stepped in-process."""
import os
import time

import rclpy
from halfcar_sim.plant import HalfCar, HalfCarParams
from halfcar_sim.stepper import COMMAND_FRESH, PlantStepper
from road_profile_publisher.config import build_road
from road_profile_publisher.sampler import RoadSampler
from suspension_common import topics
from suspension_common.blocks import truth_samples
from suspension_common.launching import start_node, stop_nodes
from suspension_msgs.msg import ActuatorCommand, HalfCarState, PlantTruthBlock

DURATION = 2.0
RATE = 1000.0
ROAD = {'type': 'bump', 'bump_position': 3.0}


def control_law(x):
    """A deterministic stand-in controller (skyhook-like), the same in both runs."""
    return -900.0 * x[1] - 2000.0 * x[0] + 300.0 * x[3], -700.0 * x[1] + 1500.0 * x[2]


def state_tuple(m):
    return (m.y_c, m.y_c_dot, m.phi, m.phi_dot, m.y_1, m.y_1_dot, m.y_2, m.y_2_dot)


def in_process_run():
    stepper = PlantStepper(HalfCar(HalfCarParams()), RATE, (0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0))
    road = RoadSampler(build_road(ROAD), stepper.dt_ns)
    states, truths = [], []
    for k in range(int(DURATION * RATE)):
        x = stepper.measured()
        states.append(x)
        u1, u2 = control_law(x)
        truths.append(stepper.advance(u1, u2, COMMAND_FRESH, road.wheels(k), road.wheels(k + 1)))
    return states, truths


def drive_plant(ros_env, tmp_path, duration, plant_params, flags=lambda step: (False, False)):
    """Start road and plant nodes, answer every state with ``control_law`` (and ``flags(step)`` as
    (saturated, measurement_rejected)) from a test controller node until every truth has come;
    return the states, the truths, the plant's log and the nodes' exit codes."""
    procs = [start_node('road', {'duration': duration, **ROAD}, ros_env, str(tmp_path / 'road.log')),
             start_node('plant', {'duration': duration, 'command_timeout': 5.0, 'controller_node': 'test_controller',
                                  'min_truth_subscribers': 1, **plant_params}, ros_env,
                        str(tmp_path / 'plant.log'))]
    states, truths = [], []
    rclpy.init()
    try:
        node = rclpy.create_node('test_controller')
        pub = node.create_publisher(ActuatorCommand, topics.COMMAND, topics.STREAM_QOS)

        def on_state(msg):
            states.append(msg)
            cmd = ActuatorCommand()
            cmd.header.stamp = msg.header.stamp
            cmd.step = msg.step
            cmd.u1, cmd.u2 = control_law(state_tuple(msg))
            cmd.saturated, cmd.measurement_rejected = flags(msg.step)
            pub.publish(cmd)

        node.create_subscription(HalfCarState, topics.STATE, on_state, topics.STREAM_QOS)
        node.create_subscription(PlantTruthBlock, topics.TRUTH, lambda b: truths.extend(truth_samples(b)),
                                 topics.STREAM_QOS)
        n = int(duration * RATE)
        deadline = time.monotonic() + 60.0
        while len(truths) < n and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
        try:
            procs[1].wait(timeout=20.0)   # the plant ends by itself after the last step
        finally:
            codes = stop_nodes(procs)
    return states, truths, (tmp_path / 'plant.log').read_text(), codes


def test_lockstep_over_dds_equals_in_process(ros_env, tmp_path):
    """Also: /clock only every 1000 steps, far beyond the road's 100-step preview (the plant
    publishes /clock when it waits for a road sample), and the command's flags reach the truth."""
    states, truths, log, codes = drive_plant(ros_env, tmp_path, DURATION, {'clock_every': 1000},
                                             lambda step: (step % 7 == 0, step % 11 == 0))
    n = int(DURATION * RATE)
    assert len(truths) == n, log
    assert codes[1] == 0, log
    # Exactly one state per step, consecutive stamps, no gap.
    assert [m.step for m in states] == list(range(n))
    assert [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in states] == \
        [k * 1_000_000 for k in range(n)]
    ref_states, ref_truths = in_process_run()
    # Bit for bit: the same floats, not merely close ones.
    assert [state_tuple(m) for m in states] == ref_states
    assert [state_tuple(m.state) for m in truths] == [r.state for r in ref_truths]
    assert [(m.u1_applied, m.u2_applied, m.front_tyre_load, m.rear_deflection) for m in truths] == \
        [(r.u1, r.u2, r.outputs.front_tyre_load, r.outputs.rear_deflection) for r in ref_truths]
    assert all(m.command_fresh for m in truths)          # no passive (fallback) step, from the truth itself
    assert [(m.command_saturated, m.command_measurement_rejected) for m in truths] == \
        [(k % 7 == 0, k % 11 == 0) for k in range(n)]
    assert max(abs(s[0]) for s in ref_states) > 0.005   # the run did something
    assert os.path.exists(tmp_path / 'road.log')


SENSORS = {'sigma': [1e-4, 1e-3, 1e-4, 1e-3, 1e-4, 1e-3, 1e-4, 1e-3], 'bias': [0.0, 0.002] + [0.0] * 6,
           'scale': [1.0, 1.05] + [1.0] * 6, 'quantum': [1e-5] * 8, 'delay': 2, 'sine_amplitude': 0.01,
           'sine_frequency': 50.0, 'seed': 5, 'force_sigma': 10.0, 'accelerometers': True,
           'accel_sigma': [0.02, 0.03]}
EVENTS = '[{t: 0.5, M: 1890.0, I: 937.5}]'


def test_sensor_model_and_plant_event_over_dds_equal_in_process(ros_env, tmp_path):
    """The node measures with the same sensor model as the in-process stepper (state, force sensors,
    accelerometers, all seeded) and applies the plant event at the same step: bit for bit."""
    from halfcar_sim.node_params import parse_events
    from halfcar_sim.noise import SensorNoise
    duration = 1.0
    states, truths, log, codes = drive_plant(ros_env, tmp_path, duration, {
        'plant_events': EVENTS, **{f'noise_{k}': v for k, v in SENSORS.items()}})
    n = int(duration * RATE)
    assert len(truths) == n and codes[1] == 0, log
    stepper = PlantStepper(HalfCar(HalfCarParams()), RATE, (0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0),
                           SensorNoise.from_mapping(SENSORS), events=parse_events(EVENTS))
    road = RoadSampler(build_road(ROAD), stepper.dt_ns)
    ref = []
    for k in range(n):
        x = stepper.measured()
        ref.append((x, stepper.measured_forces(), stepper.measured_accelerations()))
        u1, u2 = control_law(x)
        stepper.advance(u1, u2, COMMAND_FRESH, road.wheels(k), road.wheels(k + 1))
    assert [state_tuple(m) for m in states] == [r[0] for r in ref]
    assert [(m.u1_applied_last, m.u2_applied_last) for m in states] == [r[1] for r in ref]
    assert [(m.heave_accel, m.pitch_accel) for m in states] == [r[2] for r in ref]
    assert all(m.accel_valid for m in states)
    assert [m.body_mass for m in truths] == [1590.0] * 500 + [1890.0] * 500   # the event at step 500
    # the measurement differs from the truth by what the model adds (noise, 5 % gain, bias, delay)
    err = [s.y_c_dot - t.state.y_c_dot for s, t in zip(states[10:], truths[8:])]
    assert max(abs(e) for e in err) > 0.005
