"""ROS node: the half-car plant at a fixed rate, publishing /clock, the state and the truth.

Modes
  lockstep  each step publishes the state for t_k and advances only when the command that
            answers t_k (same step index and stamp) has arrived, or after ``command_timeout``
            of wall time, in which case the step runs passive (u = 0) and is counted.
            The message stream is then the same, bit for bit, on any machine.
  realtime  a dedicated thread steps on the wall clock with absolute deadlines and applies
            the newest command; a command older than ``command_timeout`` is not applied
            (passive fallback). Late commands are counted.
"""
from __future__ import annotations

import math
import threading
import time

from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from suspension_common import topics
from suspension_common.node_main import run
from suspension_common.params import Param, declare
from suspension_common.timegrid import ns_to_stamp_fields, stamp_to_ns
from suspension_msgs.msg import ActuatorCommand, HalfCarState, PlantTruth, RoadProfile

from .noise import SensorNoise
from .plant import STATE_NAMES, HalfCar, HalfCarParams
from .stepper import COMMAND_FALLBACK, COMMAND_FRESH, COMMAND_STALE, PlantStepper

_PLANT_UNITS = {'M': 'kg', 'I': 'kg m^2', 'm_f': 'kg', 'm_r': 'kg', 'k_f1': 'N/m', 'k_r1': 'N/m',
                'k_nf1': 'N/m^3', 'k_nr1': 'N/m^3', 'k_f2': 'N/m', 'k_r2': 'N/m', 'b_f2': 'N s/m',
                'b_r2': 'N s/m', 'b_e': 'N s/m', 'b_c': 'N s/m', 'a': 'm', 'b': 'm', 'g': 'm/s^2'}
_DEFAULTS = HalfCarParams()

PARAMS = [
    Param('mode', 'lockstep', 'stepping mode', choices=('lockstep', 'realtime'), read_only=True),
    Param('rate', 1000.0, 'plant step rate', 'Hz', 1.0, 100000.0, read_only=True),
    Param('duration', 10.0, 'simulated time to run (0: forever)', 's', 0.0, 1e7, read_only=True),
    Param('command_timeout', 0.5, 'wait for a command before the step runs passive', 's', 1e-4, 60.0),
    Param('wait_for_command', True, 'lockstep: wait for a controller (false: passive open loop)',
          read_only=True),
    Param('startup_timeout', 30.0, 'how long to wait for road, controller and subscribers', 's',
          0.0, 3600.0, read_only=True),
    Param('min_truth_subscribers', 0, 'start only once this many subscribers (monitor, recorder) '
          'are matched on the ground truth', '', 0, 100, read_only=True),
    Param('min_state_subscribers', 1, 'lockstep: start only once this many subscribers (controller, '
          'recorder) are matched on the state', '', 0, 100, read_only=True),
    Param('initial_state', [0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0],
          'x(0) = [y_c, y_c_dot, phi, phi_dot, y_1, y_1_dot, y_2, y_2_dot]', 'SI', read_only=True),
    Param('noise_sigma', [0.0] * 8, 'Gaussian measurement noise per state (state units)', 'SI',
          read_only=True),
    Param('noise_sine_amplitude', 0.0, 'sinusoid added to measured y_c_dot (Fig. 10)', 'm/s', 0.0, 10.0,
          read_only=True),
    Param('noise_sine_frequency', 50.0, 'frequency of that sinusoid', 'Hz', 0.01, 10000.0, read_only=True),
    Param('noise_seed', 0, 'seed of the Gaussian noise', '', 0, 2**31 - 1, read_only=True),
    Param('exit_when_done', True, 'shut the node down after the last step', read_only=True),
] + [Param(f'plant.{name}', float(getattr(_DEFAULTS, name)), f'plant parameter {name} (Table 2)',
           _PLANT_UNITS[name], 0.0, 1e9, read_only=True) for name in HalfCarParams.field_names()]


def _fill_state(msg, k, stamp, x):
    msg.header.stamp = stamp
    msg.step = k
    (msg.y_c, msg.y_c_dot, msg.phi, msg.phi_dot, msg.y_1, msg.y_1_dot, msg.y_2, msg.y_2_dot) = x
    return msg


class HalfCarSimNode(Node):
    def __init__(self):
        super().__init__('halfcar_sim')
        p = declare(self, PARAMS)
        self.p = p
        if len(p['initial_state']) != 8 or len(p['noise_sigma']) != 8:
            raise ValueError('initial_state and noise_sigma need 8 values, one per state '
                             f'({", ".join(STATE_NAMES)})')
        params = HalfCarParams(**{n: p[f'plant.{n}'] for n in HalfCarParams.field_names()})
        self.static_loads = params.static_loads()
        noise = SensorNoise(p['noise_sigma'], p['noise_sine_amplitude'], p['noise_sine_frequency'],
                            p['noise_seed'])
        self.stepper = PlantStepper(HalfCar(params), p['rate'], p['initial_state'], noise)
        self.dt_ns = self.stepper.dt_ns
        self.n_steps = round(p['duration'] * 1e9 / self.dt_ns) if p['duration'] > 0 else None
        self.command_timeout = p['command_timeout']
        self.add_on_set_parameters_callback(self._on_set)

        self.road: dict[int, tuple] = {}
        self.last_road = None
        self.counters = {'fallback_steps': 0, 'stale_commands': 0, 'late_commands': 0,
                         'road_held_steps': 0, 'on_time_commands': 0}
        self.exit_code = 0
        self.done = False
        self.finished = False

        self.pub_clock = self.create_publisher(Clock, topics.CLOCK, topics.CLOCK_QOS)
        self.pub_state = self.create_publisher(HalfCarState, topics.STATE, topics.STREAM_QOS)
        self.pub_truth = self.create_publisher(PlantTruth, topics.TRUTH, topics.STREAM_QOS)
        self.create_subscription(RoadProfile, topics.ROAD, self.on_road, topics.road_qos(1000))
        self.create_subscription(ActuatorCommand, topics.COMMAND, self.on_command, topics.STREAM_QOS)

        self.lock = threading.Lock()
        self.latest_cmd = None          # realtime: (step, u1, u2, wall time received)
        self.awaiting = False           # lockstep: state k published, command not yet applied
        self.pending = None             # lockstep: (u1, u2, source) decided, waiting for road k+1
        self.wait_start = 0.0
        self.t_start = time.monotonic()
        self.started = False
        if p['mode'] == 'lockstep':
            self.create_timer(0.002, self.on_tick)
        else:
            self.thread = threading.Thread(target=self.realtime_loop, daemon=True)
        self.get_logger().info(f'half-car plant {p["mode"]} at {p["rate"]:g} Hz, '
                               f'{self.n_steps if self.n_steps is not None else "unbounded"} steps')

    def _on_set(self, params):
        from rcl_interfaces.msg import SetParametersResult
        for prm in params:
            if prm.name == 'command_timeout':
                self.command_timeout = float(prm.value)
        return SetParametersResult(successful=True)

    # --- messages ---------------------------------------------------------------------
    def _stamp(self, k):
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = ns_to_stamp_fields(k * self.dt_ns)
        return msg

    def publish_state(self, k):
        clock = self._stamp(k)
        self.pub_clock.publish(clock)
        self.pub_state.publish(_fill_state(HalfCarState(), k, clock.clock, self.stepper.measured()))

    def publish_truth(self, rec):
        m = PlantTruth()
        m.header.stamp = self._stamp(rec.step).clock
        m.step = rec.step
        _fill_state(m.state, rec.step, m.header.stamp, rec.state)
        o = rec.outputs
        (m.heave_accel, m.pitch_accel, m.front_deflection, m.rear_deflection, m.front_deflection_rate,
         m.rear_deflection_rate, m.front_tyre_load, m.rear_tyre_load) = o
        m.front_static_load, m.rear_static_load = self.static_loads
        m.front_road_elevation, m.rear_road_elevation = rec.road[0], rec.road[2]
        m.u1_applied, m.u2_applied = rec.u1, rec.u2
        m.command_fresh = rec.source == COMMAND_FRESH
        m.command_source = rec.source
        self.pub_truth.publish(m)

    def on_road(self, msg: RoadProfile):
        ns = stamp_to_ns(msg.header.stamp)
        if ns % self.dt_ns:
            self.get_logger().warn(f'road sample at {ns} ns is off the {self.dt_ns} ns grid; dropped',
                                   throttle_duration_sec=5.0)
            return
        values = (msg.front_elevation, msg.front_velocity, msg.rear_elevation, msg.rear_velocity)
        if not all(math.isfinite(v) for v in values):
            self.get_logger().error(f'non-finite road sample at {ns} ns dropped', throttle_duration_sec=5.0)
            return
        with self.lock:
            self.road[ns // self.dt_ns] = values
        if self.pending is not None:
            self.try_advance()

    def on_command(self, msg: ActuatorCommand):
        if self.p['mode'] == 'realtime':
            with self.lock:
                self.latest_cmd = (msg.step, msg.u1, msg.u2, time.monotonic())
            return
        k = self.stepper.k
        if not self.awaiting or msg.step != k or stamp_to_ns(msg.header.stamp) != k * self.dt_ns:
            self.counters['stale_commands'] += 1
            return
        self.awaiting = False
        self.pending = (msg.u1, msg.u2, COMMAND_FRESH)
        self.try_advance()

    # --- lockstep -----------------------------------------------------------------------
    def ready(self) -> bool:
        """Road samples 0 and 1 are there, and the controller and observers are connected."""
        with self.lock:
            have_road = 0 in self.road and 1 in self.road
        if not have_road:
            return False
        if self.pub_truth.get_subscription_count() < self.p['min_truth_subscribers']:
            return False
        if not self.p['wait_for_command']:
            return True
        return self.pub_state.get_subscription_count() >= max(1, self.p['min_state_subscribers']) and \
            self.count_publishers(topics.COMMAND) > 0

    def on_tick(self):
        if self.done:
            return
        now = time.monotonic()
        if not self.started:
            if self.ready():
                self.started = True
                self.t_start = now
                self.begin_step()
                self.try_advance()
            elif now - self.t_start > self.p['startup_timeout']:
                self.get_logger().error('no road samples or no controller within startup_timeout; stopping')
                self.exit_code = 1
                self.finish()
            return
        if self.awaiting and now - self.wait_start > self.command_timeout:
            self.awaiting = False
            self.counters['fallback_steps'] += 1
            self.get_logger().warn(f'no command for step {self.stepper.k} within {self.command_timeout} s: '
                                   'passive step', throttle_duration_sec=2.0)
            self.pending = (0.0, 0.0, COMMAND_FALLBACK)
            self.try_advance()

    def begin_step(self):
        """Publish the state of step k, then wait for its command (or, open loop, go passive)."""
        k = self.stepper.k
        if self.n_steps is not None and k >= self.n_steps:
            self.finish()
            return
        self.publish_state(k)
        if self.p['wait_for_command']:
            self.awaiting = True
            self.wait_start = time.monotonic()
        else:
            self.pending = (0.0, 0.0, COMMAND_FALLBACK)

    def try_advance(self):
        """Step once a force is decided and road k+1 is there; then begin the next step."""
        while self.pending is not None and not self.done:
            k = self.stepper.k
            r1 = self.road.get(k + 1)
            if r1 is None:
                return      # wait for the road publisher; on_road calls back
            u1, u2, source = self.pending
            self.pending = None
            rec = self.stepper.advance(u1, u2, source, self.road[k], r1)
            self.road.pop(k, None)
            self.publish_truth(rec)
            self.begin_step()

    def finish(self):
        if self.done:
            return
        self.done = True
        wall = time.monotonic() - self.t_start
        sim = self.stepper.k * self.dt_ns * 1e-9
        self.get_logger().info(f'done: {self.stepper.k} steps, {sim:.3f} s simulated in {wall:.3f} s wall '
                               f'({sim / wall if wall > 0 else float("inf"):.2f}x real time); {self.counters}')
        if self.p['exit_when_done']:
            self.finished = True

    # --- realtime -------------------------------------------------------------------------
    def start_realtime(self):
        self.thread.start()

    def realtime_loop(self):
        t_wait = time.monotonic()
        while not self.ready():
            if time.monotonic() - t_wait > self.p['startup_timeout']:
                self.get_logger().error('no road samples or no controller within startup_timeout; stopping')
                self.exit_code = 1
                self.done = self.finished = True
                return
            time.sleep(0.01)
        deadline = time.monotonic_ns()
        self.t_start = time.monotonic()
        while not self.done:
            k = self.stepper.k
            if self.n_steps is not None and k >= self.n_steps:
                break
            self.publish_state(k)
            deadline += self.dt_ns
            while True:
                remaining = deadline - time.monotonic_ns()
                if remaining <= 0:
                    break
                time.sleep(remaining * 1e-9 if remaining > 200_000 else 0.0)
            with self.lock:
                cmd = self.latest_cmd
                road0 = self.road.get(k) or self.last_road
                road1 = self.road.get(k + 1)
                self.road.pop(k, None)
            if road1 is None:
                road1 = road0
                self.counters['road_held_steps'] += 1
            if road0 is None:
                road0 = road1 = (0.0, 0.0, 0.0, 0.0)
            self.last_road = road1
            now = time.monotonic()
            if cmd is not None and now - cmd[3] <= self.command_timeout:
                u1, u2 = cmd[1], cmd[2]
                source = COMMAND_FRESH if cmd[0] == k else COMMAND_STALE
                if cmd[0] == k:
                    self.counters['on_time_commands'] += 1
                else:
                    self.counters['late_commands'] += 1
            else:
                u1 = u2 = 0.0
                source = COMMAND_FALLBACK
                self.counters['fallback_steps'] += 1
            self.publish_truth(self.stepper.advance(u1, u2, source, road0, road1))
        self.done = True
        wall = time.monotonic() - self.t_start
        self.get_logger().info(f'done: {self.stepper.k} steps in {wall:.3f} s wall; {self.counters}')
        if self.p['exit_when_done']:
            self.finished = True


def main(args=None):
    def factory():
        node = HalfCarSimNode()
        if node.p['mode'] == 'realtime':
            node.start_realtime()
        return node
    return run(factory, args)


if __name__ == '__main__':
    raise SystemExit(main())
