"""ROS node: the half-car plant at a fixed rate, publishing /clock, the state and the truth.

Parameters (node_params.py), topics and messages around the pure PlantStepper, CommandSupervisor
and RoadBuffer; lockstep or real-time stepping by the drivers of sim_drivers.py.
"""
from __future__ import annotations

import os
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Empty
from suspension_common import rt, topics
from suspension_common.blocks import ROAD_COLUMNS, TRUTH_COLUMNS, BlockFiller, check, rows
from suspension_common.node_main import run
from suspension_common.params import declare
from suspension_common.timegrid import ns_to_stamp_fields, stamp_to_ns
from suspension_common.trust import TopicSource
from suspension_msgs.msg import ActuatorCommand, HalfCarState, PlantTruthBlock, RoadProfileBlock

from .messages import PLANT_STATUS, fill_state, latency_stats, truth_row
from .node_params import NOISE_FIELDS, PARAMS, parse_events
from .noise import SensorNoise
from .plant import STATE_NAMES, HalfCar, HalfCarParams
from .sim_drivers import LockstepDriver, RealtimeDriver
from .stepper import ActuatorLimits, PlantStepper
from .supervisor import ERROR, INFO, NO_FLAGS, CommandSupervisor, Limits, RoadBuffer, new_counters, plant_status


class HalfCarSimNode(Node):
    """Parameters, topics and messages around PlantStepper, CommandSupervisor and RoadBuffer."""

    def __init__(self):
        super().__init__('halfcar_sim')
        p = self.p = declare(self, PARAMS)
        if len(p['initial_state']) != 8:
            raise ValueError(f'initial_state needs 8 values, one per state ({", ".join(STATE_NAMES)})')
        params = HalfCarParams(**{n: p[f'plant.{n}'] for n in HalfCarParams.field_names()})
        noise = SensorNoise.from_mapping({f[0]: p[f'noise_{f[0]}'] for f in NOISE_FIELDS})
        actuators = ActuatorLimits(p['actuator.force_limit'], p['actuator.slew_limit'])
        self.stepper = PlantStepper(HalfCar(params), p['rate'], p['initial_state'], noise, actuators,
                                    parse_events(p['plant_events']))
        self.events_logged = 0
        self.dt_ns = self.stepper.dt_ns
        self.n_steps = round(p['duration'] * 1e9 / self.dt_ns) if p['duration'] > 0 else None
        self.counters = new_counters()
        self.limits = Limits(p['command_timeout'], p['lost_after'], p['resend_after'], p['lost_pace'],
                             p['wait_for_command'])
        self.sup = CommandSupervisor(self.limits, self.dt_ns, self.counters, self._log)
        self.road = RoadBuffer(self.dt_ns, p['max_held_road_steps'], self.counters)
        self.add_on_set_parameters_callback(self._on_set)
        self.road_lost = self.held_now = False      # the road stopped: holding the last sample; this step
        self.exit_code = 0
        self.done = self.finished = False
        self.pub_clock = self.create_publisher(Clock, topics.CLOCK, topics.CLOCK_QOS)
        self.pub_state = self.create_publisher(HalfCarState, topics.STATE, topics.STREAM_QOS)
        self.pub_retry = self.create_publisher(HalfCarState, topics.STATE_RETRY, topics.LATEST_QOS)
        self.last_state_msg = None
        self.clock_every = p['clock_every'] or (10 if p['mode'] == 'lockstep' else 1)
        self.cmd_arrived = threading.Event()   # realtime: the command of the current step is here
        self._state_msg, self._clock_msg = HalfCarState(), Clock()
        self.truth_block = BlockFiller(TRUTH_COLUMNS, p['truth_block'], self.dt_ns)
        self.truth_lock = threading.Lock()      # real time: the stepping thread adds, close() may flush
        self.pub_truth = self.create_publisher(PlantTruthBlock, topics.TRUTH, topics.STREAM_QOS)
        self.sources = {t: TopicSource(self, self.create_subscription(m, t, cb, q), p[who]) for t, m, cb, q, who in (
            (topics.ROAD, RoadProfileBlock, self.on_road, topics.road_qos(1000), 'road_node'),
            (topics.COMMAND, ActuatorCommand, self.on_command, topics.STREAM_QOS, 'controller_node'))}
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        self.recorder_ready = not p['wait_for_recorder']
        if p['wait_for_recorder']:
            self.create_subscription(Empty, topics.RECORDER_READY, lambda _: setattr(self, 'recorder_ready', True),
                                     topics.LATCHED_QOS)
        self.create_timer(0.2, self.check_command_publishers)
        self.create_timer(p['diagnostics_period'], self.publish_diagnostics)
        self.lock = threading.Lock()
        self.sent_at: dict[int, float] = {}   # realtime: wall time each recent state was published
        self.latencies: list[float] = []      # realtime: command latency of each answered step [s]
        self.latest_cmd = None          # realtime: (step, u1, u2, wall time received, (saturated, rejected))
        self.t_start = time.monotonic()
        self.stepping_scheduling = None     # real time: what the stepping thread obtained (it says)
        self.memory_locked = False                      # node_main locks it where asked
        if p['mode'] == 'lockstep':
            self.driver = LockstepDriver(self)
        else:
            # The stepping thread shares the GIL with the executor's callbacks: ask for the
            # GIL to change hands after 0.1 ms rather than Python's default 5 ms, or a
            # deadline can be missed by up to 5 ms while a callback runs.
            sys.setswitchinterval(1e-4)
            self.driver = RealtimeDriver(self)
        self.get_logger().info(f'half-car plant {p["mode"]} at {p["rate"]:g} Hz, '
                               f'{self.n_steps if self.n_steps is not None else "unbounded"} steps')

    def scheduling(self) -> str:
        """The policies the threads obtained (sched_getscheduler), e.g. 'stepping thread SCHED_FIFO 80,
        executor thread SCHED_FIFO 70'."""
        executor = f'executor thread {rt.describe(os.getpid())}'     # the main thread's id is the pid
        return executor if self.stepping_scheduling is None else \
            f'stepping thread {self.stepping_scheduling}, {executor}'

    def _log(self, level, text):
        log = self.get_logger()
        log.error(text) if level == ERROR else log.info(text) if level == INFO else \
            log.warn(text, throttle_duration_sec=2.0)

    @property
    def watchdog(self):
        """The lockstep driver's timer (None in real time)."""
        return self.driver.watchdog

    def try_advance(self):
        self.driver.try_advance()

    def watchdog_period(self) -> float:
        """Lockstep watchdog period [s] (time-outs, state resends, road waits, the pace of passive
        steps while the controller is lost, which catches up on elapsed time): a tenth of the
        shortest time-out, within 1-10 ms, so that it wakes the plant's CPU rarely."""
        lim = self.limits
        return max(0.001, min(0.01, lim.command_timeout / 10, lim.resend_after / 5, self.p['road_timeout'] / 10))

    def _on_set(self, params):
        from rcl_interfaces.msg import SetParametersResult
        for prm in params:
            if prm.name in ('command_timeout', 'lost_after', 'road_timeout', 'lost_pace', 'resend_after'):
                self.p[prm.name] = prm.value
                if hasattr(self.limits, prm.name):
                    setattr(self.limits, prm.name, prm.value)
        if getattr(self, 'watchdog', None) is not None:      # parameters may change before it exists
            self.watchdog.timer_period_ns = round(self.watchdog_period() * 1e9)
        return SetParametersResult(successful=True)

    # --- interlocks and status ---------------------------------------------------------------
    def check_command_publishers(self):
        """Every 0.2 s: the graph again; the command topic is refused (passive) while a node other than
        the configured controller publishes on it (a node the graph does not name yet: next time)."""
        for m in self.sources[topics.ROAD].flush():
            self.take_road(m)
        src = self.sources[topics.COMMAND]
        self.sup.set_intruders([n for n in src.intruders() if n != 'unidentified'], src.guard.topic, src.guard.source)
        if self.sup.pending is not None:
            self.try_advance()

    def publish_diagnostics(self):
        level, text = plant_status(self.sup, self.road, self.road_lost)
        st = DiagnosticStatus(level=bytes([level]), name=f'{self.get_name()}: plant', message=text,
                              hardware_id='halfcar')
        extra = {'step': self.stepper.k, **self.counters, 'controller_back_at_step': self.sup.back_at,
                 'controller_is_lost': self.sup.lost, 'road_is_held': self.road_lost,
                 'intruders_refused': bool(self.sup.intruders), 'truth_block': self.truth_block.size,
                 'stepping_wall_s': round(time.monotonic() - self.t_start, 6) if self.stepper.k else 0.0,
                 **(latency_stats(self.latencies) if self.done else {}),    # sorting them: once, at the end
                 'refused_publishers': ' '.join(self.sup.refused_from),
                 'scheduling': self.scheduling(), 'memory_locked': self.memory_locked,
                 **{k: v for src in self.sources.values() for k, v in src.status_values().items()}}
        st.values = [KeyValue(key=k, value=v) for k, v in PLANT_STATUS.encode(extra)]
        arr = DiagnosticArray()
        arr.header.stamp = self.stamp(self.stepper.k).clock
        arr.status = [st]
        self.pub_diag.publish(arr)

    # --- messages ---------------------------------------------------------------------
    def stamp(self, k):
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
        msg = fill_state(self._state_msg, k, fields, st.measured(), st.measured_forces(), st.measured_accelerations())
        self.last_state_msg = msg
        self.pub_state.publish(msg)
        if k % self.clock_every == 0:
            c = self._clock_msg.clock
            c.sec, c.nanosec = fields
            self.pub_clock.publish(self._clock_msg)

    def publish_truth(self, rec, flags=NO_FLAGS):
        """Add the ground truth of step k to the block; publish the block once it is full (or at the end:
        ``flush_truth``). ``flags``: (saturated, measurement_rejected) of the command applied."""
        if len(self.stepper.applied) > self.events_logged:
            for k, ev in self.stepper.applied[self.events_logged:]:
                self.get_logger().info(f'plant event at step {k} (t = {ev.t:g} s): {ev.overrides}')
            self.events_logged = len(self.stepper.applied)
        if rec.limited:
            self.counters['actuator_limited_steps'] += 1
        with self.truth_lock:
            if self.truth_block.add(rec.step, truth_row(rec, flags, self.held_now)):
                self.pub_truth.publish(self.truth_block.fill(PlantTruthBlock()))

    def flush_truth(self):
        """Publish the ground truth gathered so far as one PlantTruthBlock (nothing if none): at the end of
        the run, or when the node is stopped, so that the bag has every step that was taken."""
        with self.truth_lock:
            if len(self.truth_block):
                self.pub_truth.publish(self.truth_block.fill(PlantTruthBlock()))

    def close(self):
        """node_main calls it once before the publishers are flushed and the node destroyed (Ctrl-C too)."""
        self.flush_truth()

    def on_road(self, msg: RoadProfileBlock):
        for m in self.sources[topics.ROAD].admit(msg):     # the preview comes once: kept while pending
            self.take_road(m)

    def take_road(self, msg: RoadProfileBlock):
        """Offer each sample of a road block to the buffer (a malformed block is refused whole); the
        samples it takes count even when others of the block are refused."""
        why = check(msg, ROAD_COLUMNS)
        if why is None and msg.period_ns != self.dt_ns:
            why = f'period {msg.period_ns} ns, not the plant\'s {self.dt_ns} ns'
        refused, taken = [], 0
        with self.lock:
            if why is not None:
                self.counters['road_refused'] += int(msg.count)
                refused.append((stamp_to_ns(msg.header.stamp), why))
            else:
                for _, ns, _, zf, vf, zr, vr in rows(msg, ROAD_COLUMNS):
                    reason = self.road.offer(ns, (zf, vf, zr, vr), self.stepper.k)
                    if reason:
                        refused.append((ns, reason))
                    else:
                        taken += 1
        for ns, reason in refused[:1]:
            self.get_logger().error(f'road sample at {ns} ns refused: {reason} ({len(refused)} of this block, '
                                    f'{self.counters["road_refused"]} so far)', throttle_duration_sec=2.0)
        if not taken:
            return
        if self.road_lost:
            self.road_lost = False
            self.get_logger().info('road samples arrive again')
        if self.sup.pending is not None:
            self.try_advance()

    def on_command(self, msg: ActuatorCommand):
        if not self.sources[topics.COMMAND].trusted():   # from the first message on, not only the 0.2 s check
            return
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
        self.sup.command(msg.step, stamp_to_ns(msg.header.stamp), self.stepper.k, msg.u1, msg.u2,
                         (msg.saturated, msg.measurement_rejected), time.monotonic(), self.done)
        if self.sup.pending is not None:
            self.try_advance()

    # --- lockstep -----------------------------------------------------------------------


def main(args=None):
    def factory():
        node = HalfCarSimNode()
        if node.p['mode'] == 'realtime':
            node.driver.start()
        return node
    return run(factory, args)


if __name__ == '__main__':
    raise SystemExit(main())
