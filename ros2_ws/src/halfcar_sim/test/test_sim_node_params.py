"""The simulator node refuses bad parameters with the reason, at start-up and at run time."""
import subprocess
import time
from pathlib import Path

import rclpy
from ament_index_python.packages import get_package_share_directory
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from suspension_common.launching import node_command, start_node, stop_nodes


def run_plant(params, ros_env, timeout=30):
    return subprocess.run(node_command('halfcar_sim.sim_node', params), env=ros_env, capture_output=True,
                          text=True, timeout=timeout)


def test_out_of_range_start_up_value_is_refused(ros_env):
    res = run_plant({'rate': -5.0}, ros_env)
    assert res.returncode != 0
    assert 'rate' in res.stderr + res.stdout
    res = run_plant({'mode': 'turbo'}, ros_env)
    assert res.returncode == 2
    assert "mode='turbo' is not valid; valid values: lockstep, realtime" in res.stderr
    res = run_plant({'plant.M': -3.0}, ros_env)
    assert res.returncode != 0 and 'plant.M' in res.stderr + res.stdout


def test_invalid_physical_parameters_are_refused_by_the_core(ros_env):
    res = run_plant({'plant.b_e': 0.0}, ros_env)
    assert res.returncode == 2
    assert 'HalfCarParams.b_e must be > 0' in res.stderr


def test_bad_component_parameters_are_refused_with_the_key(ros_env):
    res = run_plant({'plant.damper_curve': '{velocity: [0.0, -1.0, 1.0], front: [0.0, -1.0, 1.0], '
                                           'rear: [0.0, -1.0, 1.0]}'}, ros_env)
    assert res.returncode == 2
    assert 'plant.damper_curve.velocity must be strictly increasing' in res.stderr
    res = run_plant({'plant.tyre_contact': 'sticky'}, ros_env)
    assert res.returncode == 2 and "plant.tyre_contact='sticky' is not valid" in res.stderr
    res = run_plant({'plant.bump_stop': '{clearance: 0.05, stiffness: nan}'}, ros_env)
    assert res.returncode == 2 and 'plant.bump_stop.stiffness must be a finite number > 0' in res.stderr


def test_shipped_parameter_file_loads(ros_env):
    cfg = Path(get_package_share_directory('halfcar_sim')) / 'config' / 'halfcar_sim.yaml'
    cmd = node_command('halfcar_sim.sim_node', {'duration': 0.05, 'wait_for_command': False,
                                                'startup_timeout': 5.0}, params_file=str(cfg))
    res = subprocess.run(cmd, env=ros_env, capture_output=True, text=True, timeout=30)
    # No road publisher: it stops after the start-up time-out, having read the file.
    assert 'half-car plant lockstep at 1000 Hz, 50 steps' in res.stderr + res.stdout


def test_run_time_set_out_of_range_is_refused_and_value_kept(ros_env, tmp_path):
    proc = start_node('plant', {'duration': 0.0, 'startup_timeout': 120.0}, ros_env, str(tmp_path / 'p.log'))
    rclpy.init()
    try:
        node = rclpy.create_node('param_tester')
        client = AsyncParameterClient(node, 'halfcar_sim')
        assert client.wait_for_services(timeout_sec=20.0)

        def call(request):
            """The service call's answer; asked again if none came within 10 s (a request sent while the
            service's endpoint was briefly unmatched on a loaded machine is lost, not late), for up to 60 s."""
            end = time.monotonic() + 60
            while time.monotonic() < end:
                future, deadline = request(), time.monotonic() + 10
                while not future.done() and time.monotonic() < deadline:
                    rclpy.spin_once(node, timeout_sec=0.05)
                if future.done():
                    return future.result()
            raise AssertionError('no answer from the plant\'s parameter service within 60 s')
        res = call(lambda: client.set_parameters([Parameter('command_timeout', value=1000.0)]))
        assert not res.results[0].successful
        assert 'command_timeout' in res.results[0].reason or 'range' in res.results[0].reason
        res = call(lambda: client.set_parameters([Parameter('rate', value=500.0)]))
        assert not res.results[0].successful and 'read-only' in res.results[0].reason
        got = call(lambda: client.get_parameters(['command_timeout', 'rate']))
        assert [v.double_value for v in got.values] == [0.5, 1000.0]
        res = call(lambda: client.set_parameters([Parameter('command_timeout', value=2.0)]))
        assert res.results[0].successful
        got = call(lambda: client.get_parameters(['command_timeout']))
        assert got.values[0].double_value == 2.0
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
        stop_nodes([proc])




def test_shipped_controller_parameter_file_loads(ros_env, tmp_path):
    """The tuned controller.yaml starts the controller with its law, regressor and Gamma."""
    cfg = Path(get_package_share_directory('adaptive_suspension_controller')) / 'config' / 'controller.yaml'
    proc = start_node('controller', None, ros_env, str(tmp_path / 'c.log'), params_file=str(cfg))
    rclpy.init()
    try:
        node = rclpy.create_node('controller_param_reader')
        client = AsyncParameterClient(node, 'adaptive_suspension_controller')
        assert client.wait_for_services(timeout_sec=20.0)
        future = client.get_parameters(['law', 'regressor', 'heave.Gamma', 'heave.sigma', 'heave.k1'])
        deadline = time.monotonic() + 10
        while not future.done() and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        v = future.result().values
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
        stop_nodes([proc])
    assert (v[0].string_value, v[1].string_value) == ('proposed_normalized', 'piecewise')
    assert list(v[2].double_array_value)[-1] == 2e-06 and len(v[2].double_array_value) == 9
    assert (v[3].double_value, v[4].double_value) == (100.0, 150.0)


def test_lockstep_watchdog_follows_the_time_outs(ros_env):
    """The watchdog ticks at a tenth of the shortest time-out, within 1-10 ms, also after a change."""
    from halfcar_sim.sim_node import HalfCarSimNode
    rclpy.init()
    try:
        node = HalfCarSimNode()
        # defaults: command_timeout 0.5 s, resend_after 0.05 s, road_timeout 1 s -> min(10 ms, 50, 10, 100)
        assert node.watchdog.timer_period_ns == 10_000_000
        assert node.set_parameters([Parameter('command_timeout', value=0.02)])[0].successful
        assert node.watchdog.timer_period_ns == 2_000_000           # 0.02 s / 10
        assert node.set_parameters([Parameter('command_timeout', value=0.001)])[0].successful
        assert node.watchdog.timer_period_ns == 1_000_000           # never below 1 ms
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
