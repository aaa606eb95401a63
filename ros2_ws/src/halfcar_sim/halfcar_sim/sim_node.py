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
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from suspension_common import topics
from suspension_common.node_main import run
from suspension_common.params import Param, declare
from suspension_common.timegrid import ns_to_stamp_fields, stamp_to_ns
from suspension_msgs.msg import ActuatorCommand, HalfCarState, PlantTruth, RoadProfile

from .noise import FIELDS as NOISE_FIELDS
from .noise import SensorNoise
from .plant import STATE_NAMES, HalfCar, HalfCarParams
from .stepper import (
    COMMAND_FALLBACK,
    COMMAND_FRESH,
    COMMAND_REFUSED,
    COMMAND_STALE,
    ActuatorLimits,
    PlantEvent,
    PlantStepper,
)

NO_FLAGS = (False, False)   # (saturated, measurement_rejected) when no fresh command was applied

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
    Param('plant_events', '', 'changes of plant parameters during the run (a payload), YAML list of mappings '
          'with a simulation time t [s] and plant fields, e.g. "[{t: 10.0, M: 1890.0, I: 937.5}]"',
          read_only=True),
    Param('exit_when_done', True, 'shut the node down after the last step', read_only=True),
    Param('controller_node', 'adaptive_suspension_controller', 'the only node allowed to publish commands '
          '(a command topic with another publisher is refused: passive)', read_only=True),
    Param('lost_after', 3, 'lockstep: after this many consecutive time-outs the controller counts as lost and '
          'steps run passive without waiting, until a command arrives again', '', 1, 100000),
    Param('resend_after', 0.05, 'lockstep: publish the state of step k again on /halfcar/state/retry when its '
          'command has not come after this wall time (a lost sample is otherwise repaired only by the next '
          'DDS heartbeat)', 's', 1e-3, 60.0),
    Param('lost_pace', 1.0, 'lockstep, controller lost: passive steps run at this multiple of real time, so a '
          'restarted controller finds the run still going (0: as fast as possible)', '', 0.0, 1000.0),
    Param('road_timeout', 1.0, 'wall time to wait for road sample k+1 before holding the last one', 's',
          1e-3, 3600.0),
    Param('max_held_road_steps', 100, 'stop after holding the last road sample for this many steps '
          '(the road preview window)', '', 0, 10**9, read_only=True),
    Param('actuator.force_limit', 20000.0, 'plant actuator force limit |u1|, |u2|', 'N', 1.0, 1e7, read_only=True),
    Param('actuator.slew_limit', 0.0, 'plant actuator slew-rate limit (0: off)', 'N/s', 0.0, 1e12, read_only=True),
    Param('clock_every', 0, 'publish /clock every this many steps (0: 10 in lockstep, fewer wake-ups; 1 in real '
          'time, where the road node then publishes one sample per tick instead of bursts)', '', 0, 100000,
          read_only=True),
    Param('diagnostics_period', 0.5, 'wall time between plant status messages on /diagnostics', 's', 0.01, 3600.0,
          read_only=True),
] + [Param(f'noise_{name}', default, desc, unit, lo, hi, read_only=True)
     for name, default, desc, unit, lo, hi in NOISE_FIELDS] + [
    Param(f'plant.{name}', float(getattr(_DEFAULTS, name)), f'plant parameter {name} (Table 2)',
          _PLANT_UNITS[name], 0.0, 1e9, read_only=True) for name in HalfCarParams.field_names()]


def parse_events(text: str) -> list[PlantEvent]:
    """The ``plant_events`` parameter: a YAML list of {t, FIELD: value} mappings ('' for none)."""
    if not text.strip():
        return []
    import yaml
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ValueError(f'plant_events is not valid YAML: {exc}') from None
    if not isinstance(data, list):
        raise ValueError(f'plant_events must be a list of mappings, got {data!r}')
    return PlantEvent.parse(data)


def _fill_state(msg, k, stamp_fields, x, u_last=(0.0, 0.0), accel=None):
    """Fill a HalfCarState in place; ``stamp_fields`` = (sec, nanosec) of t_k."""
    st = msg.header.stamp
    st.sec, st.nanosec = stamp_fields
    msg.step = k
    (msg.y_c, msg.y_c_dot, msg.phi, msg.phi_dot, msg.y_1, msg.y_1_dot, msg.y_2, msg.y_2_dot) = x
    msg.u1_applied_last, msg.u2_applied_last = u_last
    msg.accel_valid = accel is not None
    msg.heave_accel, msg.pitch_accel = accel if accel is not None else (0.0, 0.0)
    return msg


class HalfCarSimNode(Node):
    def __init__(self):
        super().__init__('halfcar_sim')
        p = declare(self, PARAMS)
        self.p = p
        if len(p['initial_state']) != 8:
            raise ValueError(f'initial_state needs 8 values, one per state ({", ".join(STATE_NAMES)})')
        params = HalfCarParams(**{n: p[f'plant.{n}'] for n in HalfCarParams.field_names()})
        self.static_loads = params.static_loads()
        noise = SensorNoise.from_mapping({f[0]: p[f'noise_{f[0]}'] for f in NOISE_FIELDS})
        actuators = ActuatorLimits(p['actuator.force_limit'], p['actuator.slew_limit'])
        self.stepper = PlantStepper(HalfCar(params), p['rate'], p['initial_state'], noise, actuators,
                                    parse_events(p['plant_events']))
        self.events_logged = 0
        self.dt_ns = self.stepper.dt_ns
        self.n_steps = round(p['duration'] * 1e9 / self.dt_ns) if p['duration'] > 0 else None
        self.command_timeout = p['command_timeout']
        self.add_on_set_parameters_callback(self._on_set)

        self.road: dict[int, tuple] = {}
        self.last_road = None
        self.counters = {'fallback_steps': 0, 'stale_commands': 0, 'late_commands': 0, 'on_time_commands': 0,
                         'refused_steps': 0, 'road_held_steps': 0, 'road_refused': 0, 'controller_lost': 0,
                         'actuator_limited_steps': 0, 'state_resends': 0}
        self.last_send = 0.0
        self.consecutive_timeouts = 0
        self.lost = False               # lockstep: controller lost, passive without waiting
        self.lost_since = (0.0, 0)      # (wall time, step) when it was lost
        self.intruders: list[str] = []  # other nodes publishing on the command topic
        self.road_wait_start = None     # lockstep: since when road sample k+1 is awaited
        self.road_lost = False          # the road stopped: holding the last sample
        self.held_in_a_row = 0
        self.held_now = False
        self.exit_code = 0
        self.done = False
        self.finished = False

        self.pub_clock = self.create_publisher(Clock, topics.CLOCK, topics.CLOCK_QOS)
        self.pub_state = self.create_publisher(HalfCarState, topics.STATE, topics.STREAM_QOS)
        self.pub_retry = self.create_publisher(HalfCarState, topics.STATE_RETRY, topics.LATEST_QOS)
        self.last_state_msg = None
        self.clock_every = p['clock_every'] or (10 if p['mode'] == 'lockstep' else 1)
        self.cmd_arrived = threading.Event()   # realtime: the command of the current step is here
        self._state_msg, self._truth_msg, self._clock_msg = HalfCarState(), PlantTruth(), Clock()
        self.pub_truth = self.create_publisher(PlantTruth, topics.TRUTH, topics.STREAM_QOS)
        self.create_subscription(RoadProfile, topics.ROAD, self.on_road, topics.road_qos(1000))
        self.create_subscription(ActuatorCommand, topics.COMMAND, self.on_command, topics.STREAM_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        self.create_timer(0.2, self.check_command_publishers)
        self.create_timer(p['diagnostics_period'], self.publish_diagnostics)

        self.lock = threading.Lock()
        self.sent_at: dict[int, float] = {}   # realtime: wall time each recent state was published
        self.latencies: list[float] = []      # realtime: command latency of each answered step [s]
        self.latest_cmd = None          # realtime: (step, u1, u2, wall time received, (saturated, rejected))
        self.awaiting = False           # lockstep: state k published, command not yet applied
        self.pending = None             # lockstep: (u1, u2, source) decided, waiting for road k+1
        self.pending_flags = NO_FLAGS   # (saturated, measurement_rejected) of the fresh command pending
        self.wait_start = 0.0
        self.t_start = time.monotonic()
        self.started = False
        if p['mode'] == 'lockstep':
            self.watchdog = self.create_timer(self.watchdog_period(), self.on_tick)
        else:
            # The stepping thread shares the GIL with the executor's callbacks: ask for the
            # GIL to change hands after 0.1 ms rather than Python's default 5 ms, or a
            # deadline can be missed by up to 5 ms while a callback runs.
            sys.setswitchinterval(1e-4)
            self.thread = threading.Thread(target=self.realtime_loop, daemon=True)
        self.get_logger().info(f'half-car plant {p["mode"]} at {p["rate"]:g} Hz, '
                               f'{self.n_steps if self.n_steps is not None else "unbounded"} steps')

    def watchdog_period(self) -> float:
        """Lockstep watchdog period [s] (time-outs, state resends, road waits, the pace of passive
        steps while the controller is lost, which catches up on elapsed time): a tenth of the
        shortest time-out, within 1-10 ms, so that it wakes the plant's CPU rarely."""
        p = self.p
        return max(0.001, min(0.01, p['command_timeout'] / 10, p['resend_after'] / 5, p['road_timeout'] / 10))

    def _on_set(self, params):
        from rcl_interfaces.msg import SetParametersResult
        for prm in params:
            if prm.name in ('command_timeout', 'lost_after', 'road_timeout', 'lost_pace', 'resend_after'):
                self.p[prm.name] = prm.value
                if prm.name == 'command_timeout':
                    self.command_timeout = float(prm.value)
        if getattr(self, 'watchdog', None) is not None:
            self.watchdog.timer_period_ns = round(self.watchdog_period() * 1e9)
        return SetParametersResult(successful=True)

    # --- interlocks and status ---------------------------------------------------------------
    def check_command_publishers(self):
        """Refuse the command topic while a node other than the configured controller publishes on it."""
        # A just-discovered endpoint may not have its node name yet: judge it on the next check.
        names = sorted({f'{i.node_namespace.rstrip("/")}/{i.node_name}'
                        for i in self.get_publishers_info_by_topic(topics.COMMAND)
                        if i.node_name not in (self.p['controller_node'], '_NODE_NAME_UNKNOWN_')})
        if names != self.intruders:
            if names:
                self.get_logger().error(f'refusing {topics.COMMAND}: published by {", ".join(names)}, not only by '
                                        f'{self.p["controller_node"]}; the plant runs passive')
            else:
                self.get_logger().info(f'{topics.COMMAND} published by {self.p["controller_node"]} only again')
            self.intruders = names
            if names and self.awaiting:
                self.awaiting = False
                self.pending = (0.0, 0.0, COMMAND_REFUSED)
                self.try_advance()

    def status(self) -> tuple[int, str]:
        if self.intruders:
            return DiagnosticStatus.ERROR, f'command topic refused: also published by {", ".join(self.intruders)}'
        if self.road_lost:
            return DiagnosticStatus.ERROR, (f'road samples missing: holding the last one ({self.held_in_a_row} '
                                            f'of at most {self.p["max_held_road_steps"]} steps)')
        if self.lost:
            return DiagnosticStatus.ERROR, (f'controller lost: no command for {self.consecutive_timeouts} '
                                            'consecutive steps, running passive')
        if self.counters['fallback_steps']:
            return DiagnosticStatus.WARN, f'{self.counters["fallback_steps"]} passive fallback step(s) so far'
        return DiagnosticStatus.OK, 'stepping on fresh commands'

    def publish_diagnostics(self):
        level, text = self.status()
        st = DiagnosticStatus(level=level, name=f'{self.get_name()}: plant', message=text, hardware_id='halfcar')
        st.values = [KeyValue(key='step', value=str(self.stepper.k))] + \
            [KeyValue(key=k, value=str(v)) for k, v in self.counters.items()]
        arr = DiagnosticArray()
        arr.header.stamp = self._stamp(self.stepper.k).clock
        arr.status = [st]
        self.pub_diag.publish(arr)

    # --- messages ---------------------------------------------------------------------
    def _stamp(self, k):
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = ns_to_stamp_fields(k * self.dt_ns)
        return msg

    def publish_state(self, k):
        """The state of step k first (the controller waits for it), then /clock every clock_every steps.

        The message objects are filled in place and reused (publish serialises at once):
        constructing rclpy messages costs more than filling them.
        """
        fields = ns_to_stamp_fields(k * self.dt_ns)
        st = self.stepper
        msg = _fill_state(self._state_msg, k, fields, st.measured(), st.measured_forces(), st.measured_accelerations())
        self.last_state_msg = msg
        self.last_send = time.monotonic()
        self.pub_state.publish(msg)
        if k % self.clock_every == 0:
            c = self._clock_msg.clock
            c.sec, c.nanosec = fields
            self.pub_clock.publish(self._clock_msg)

    def publish_truth(self, rec, flags=NO_FLAGS):
        """The ground truth of step k; ``flags``: (saturated, measurement_rejected) of the command applied."""
        m = self._truth_msg
        fields = ns_to_stamp_fields(rec.stamp_ns)
        m.header.stamp.sec, m.header.stamp.nanosec = fields
        m.step = rec.step
        _fill_state(m.state, rec.step, fields, rec.state, rec.u_last)
        o = rec.outputs
        (m.heave_accel, m.pitch_accel, m.front_deflection, m.rear_deflection, m.front_deflection_rate,
         m.rear_deflection_rate, m.front_tyre_load, m.rear_tyre_load) = o
        if len(self.stepper.applied) > self.events_logged:
            for k, ev in self.stepper.applied[self.events_logged:]:
                self.get_logger().info(f'plant event at step {k} (t = {ev.t:g} s): {ev.overrides}')
            self.events_logged = len(self.stepper.applied)
            self.static_loads = self.stepper.plant.params.static_loads()
        m.front_static_load, m.rear_static_load = self.static_loads
        m.body_mass, m.body_inertia = self.stepper.plant.params.M, self.stepper.plant.params.I
        m.front_road_elevation, m.rear_road_elevation = rec.road[0], rec.road[2]
        m.u1_applied, m.u2_applied = rec.u1, rec.u2
        m.command_fresh = rec.source == COMMAND_FRESH
        m.command_source = rec.source
        m.actuator_limited = rec.limited
        m.road_held = self.held_now
        m.command_saturated, m.command_measurement_rejected = flags
        if rec.limited:
            self.counters['actuator_limited_steps'] += 1
        self.pub_truth.publish(m)

    def on_road(self, msg: RoadProfile):
        ns = stamp_to_ns(msg.header.stamp)
        values = (msg.front_elevation, msg.front_velocity, msg.rear_elevation, msg.rear_velocity)
        k = ns // self.dt_ns
        reason = None
        if ns % self.dt_ns:
            reason = f'off the {self.dt_ns} ns grid'
        elif not all(math.isfinite(v) for v in values):
            reason = 'non-finite'
        elif k < self.stepper.k:
            reason = f'stale (the plant is at step {self.stepper.k})'
        elif k in self.road:
            reason = 'a duplicate stamp'
        if reason:
            self.counters['road_refused'] += 1
            self.get_logger().error(f'road sample at {ns} ns refused: {reason} '
                                    f'({self.counters["road_refused"]} refused so far)', throttle_duration_sec=2.0)
            return
        with self.lock:
            self.road[k] = values
        if self.road_lost:
            self.road_lost = False
            self.get_logger().info('road samples arrive again')
        if self.pending is not None:
            self.try_advance()

    def on_command(self, msg: ActuatorCommand):
        if self.p['mode'] == 'realtime':
            now = time.monotonic()
            with self.lock:
                self.latest_cmd = (msg.step, msg.u1, msg.u2, now, (msg.saturated, msg.measurement_rejected))
                sent = self.sent_at.get(msg.step)
                if sent is not None:       # command latency: state published -> its command here
                    self.latencies.append(now - sent)
                if msg.step == self.stepper.k:
                    self.cmd_arrived.set()
            return
        if self.intruders:
            return
        k = self.stepper.k
        if self.lost:
            # The controller answers again: lockstep resumes with the current step.
            self.lost = False
            self.consecutive_timeouts = 0
            self.get_logger().info(f'controller back (command for step {msg.step} arrived at step {k}); '
                                   'lockstep resumes')
            if self.pending is None and not self.done:
                self.awaiting = True
                self.wait_start = time.monotonic()
        if not self.awaiting or msg.step != k or stamp_to_ns(msg.header.stamp) != k * self.dt_ns:
            self.counters['stale_commands'] += 1
            return
        self.awaiting = False
        self.consecutive_timeouts = 0
        self.pending = (msg.u1, msg.u2, COMMAND_FRESH)
        self.pending_flags = (msg.saturated, msg.measurement_rejected)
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
        if self.awaiting and now - self.last_send > self.p['resend_after'] and \
                now - self.wait_start <= self.command_timeout:
            self.counters['state_resends'] += 1
            self.last_send = now
            self.pub_retry.publish(self.last_state_msg)
        if self.awaiting and now - self.wait_start > self.command_timeout:
            self.awaiting = False
            self.consecutive_timeouts += 1
            self.get_logger().warn(f'no command for step {self.stepper.k} within {self.command_timeout} s: '
                                   'passive step', throttle_duration_sec=2.0)
            if self.consecutive_timeouts >= self.p['lost_after'] and not self.lost:
                self.lost = True
                self.lost_since = (now, self.stepper.k + 1)
                self.counters['controller_lost'] += 1
                self.get_logger().error(f'controller lost: no command for {self.consecutive_timeouts} consecutive '
                                        'steps; stepping passive without waiting until a command arrives')
            self.pending = (0.0, 0.0, COMMAND_FALLBACK)
            self.try_advance()
        elif self.lost and not self.awaiting and self.pending is None:
            self.step_while_lost(now)
        elif self.road_wait_start is not None and now - self.road_wait_start > self.p['road_timeout']:
            if not self.road_lost:
                self.road_lost = True
                self.get_logger().error(f'no road sample for step {self.stepper.k + 1} within '
                                        f'{self.p["road_timeout"]} s: holding the last one')
            self.try_advance()

    def step_while_lost(self, now):
        """Passive steps at lost_pace times real time while no controller answers."""
        t0, k0 = self.lost_since
        pace = self.p['lost_pace']
        due = 10**9 if pace <= 0 else int((now - t0) * pace * 1e9 / self.dt_ns) - (self.stepper.k - k0)
        for _ in range(min(due, 1000)):
            if not self.lost or self.done or self.awaiting or self.pending is not None:
                break
            self.pending = (0.0, 0.0, COMMAND_FALLBACK)
            self.try_advance()

    def begin_step(self):
        """Publish the state of step k, then wait for its command (or, open loop, go passive)."""
        k = self.stepper.k
        if self.n_steps is not None and k >= self.n_steps:
            self.finish()
            return
        self.publish_state(k)
        if self.intruders:
            self.pending = (0.0, 0.0, COMMAND_REFUSED)
        elif self.lost:
            pass            # on_tick steps on, paced by step_while_lost
        elif self.p['wait_for_command']:
            self.awaiting = True
            self.wait_start = time.monotonic()
        else:
            self.pending = (0.0, 0.0, COMMAND_FALLBACK)

    def try_advance(self):
        """Step once a force is decided and road k+1 is there; then begin the next step."""
        while self.pending is not None and not self.done:
            k = self.stepper.k
            r0 = self.road.get(k, self.last_road)
            r1 = self.road.get(k + 1)
            self.held_now = False
            if r1 is None:
                if not self.road_lost:
                    if self.road_wait_start is None:
                        self.road_wait_start = time.monotonic()
                        self.pub_clock.publish(self._stamp(k))   # the road publishes ahead of /clock
                    return      # wait for the road publisher; on_road or on_tick calls back
                if self.held_in_a_row >= self.p['max_held_road_steps']:
                    self.get_logger().error(f'road publisher silent: the last sample was held for '
                                            f'{self.held_in_a_row} steps, the preview window; stopping at step {k} '
                                            'rather than stepping on invented road data')
                    self.exit_code = 3
                    self.finish()
                    return
                r1 = r0
                self.held_now = True
                self.held_in_a_row += 1
                self.counters['road_held_steps'] += 1
            else:
                self.held_in_a_row = 0
            self.road_wait_start = None
            u1, u2, source = self.pending
            self.pending = None
            if source == COMMAND_FALLBACK and self.p['wait_for_command']:
                self.counters['fallback_steps'] += 1
            elif source == COMMAND_REFUSED:
                self.counters['refused_steps'] += 1
            flags = self.pending_flags if source == COMMAND_FRESH else NO_FLAGS
            rec = self.stepper.advance(u1, u2, source, r0, r1)
            self.road.pop(k, None)
            self.last_road = r1
            if self.n_steps is not None and self.stepper.k >= self.n_steps:
                self.publish_truth(rec, flags)
                self.begin_step()       # finishes
            else:
                # The next state goes out first: the controller works on it while the
                # ground truth of this step is published (off the critical path).
                self.begin_step()
                self.publish_truth(rec, flags)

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
        pending_truth = None
        while not self.done:
            k = self.stepper.k
            if self.n_steps is not None and k >= self.n_steps:
                break
            with self.lock:
                self.sent_at[k] = time.monotonic()
                self.sent_at.pop(k - 1000, None)
                self.cmd_arrived.clear()
            self.publish_state(k)
            deadline += self.dt_ns
            if pending_truth is not None:
                # The previous step's ground truth once this step's command is in (or at the
                # deadline): publishing it must not compete with the controller for the CPU.
                self.cmd_arrived.wait(max(0.0, (deadline - time.monotonic_ns()) * 1e-9))
                self.publish_truth(*pending_truth)
                pending_truth = None
            while True:
                remaining = deadline - time.monotonic_ns()
                if remaining <= 0:
                    break
                # Sleep to the deadline (no busy wait: the controller may share this CPU);
                # Linux wakes a sleeper some 50-100 us late, well inside a 1 ms step.
                time.sleep(remaining * 1e-9)
            with self.lock:
                cmd = self.latest_cmd
                road0 = self.road.get(k) or self.last_road
                road1 = self.road.get(k + 1)
                self.road.pop(k, None)
            self.held_now = road1 is None
            if road1 is None:
                road1 = road0
                self.counters['road_held_steps'] += 1
                self.held_in_a_row += 1
                if self.held_in_a_row > self.p['max_held_road_steps']:
                    self.get_logger().error(f'road publisher silent: the last sample was held for '
                                            f'{self.held_in_a_row - 1} steps, the preview window; stopping')
                    self.exit_code = 3
                    break
            else:
                self.held_in_a_row = 0
            if road0 is None:
                road0 = road1 = (0.0, 0.0, 0.0, 0.0)
            self.last_road = road1
            now = time.monotonic()
            flags = NO_FLAGS
            if self.intruders:
                u1 = u2 = 0.0
                source = COMMAND_REFUSED
                self.counters['refused_steps'] += 1
            elif cmd is not None and now - cmd[3] <= self.command_timeout:
                u1, u2 = cmd[1], cmd[2]
                source = COMMAND_FRESH if cmd[0] == k else COMMAND_STALE
                if cmd[0] == k:
                    flags = cmd[4]
                    self.counters['on_time_commands'] += 1
                else:
                    self.counters['late_commands'] += 1
            else:
                u1 = u2 = 0.0
                source = COMMAND_FALLBACK
                self.counters['fallback_steps'] += 1
            pending_truth = (self.stepper.advance(u1, u2, source, road0, road1), flags)
        if pending_truth is not None:
            self.publish_truth(*pending_truth)
        self.done = True
        wall = time.monotonic() - self.t_start
        self.get_logger().info(f'done: {self.stepper.k} steps in {wall:.3f} s wall; {self.counters}')
        if self.latencies:
            import numpy as np
            lat = np.array(self.latencies) * 1e6
            on_time = self.counters['on_time_commands'] / max(self.stepper.k, 1)
            self.get_logger().info(f'command latency [us]: median {np.median(lat):.0f}, p99 '
                                   f'{np.percentile(lat, 99):.0f}, max {lat.max():.0f} over {lat.size} commands; '
                                   f'on time (before the next step) {100 * on_time:.2f} % of {self.stepper.k} steps')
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
