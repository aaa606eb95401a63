"""ROS node: the half-car plant at a fixed rate, publishing /clock, the state and the truth.

A thin adapter over the pure ``component.PlantComponent``, which owns the whole per-step protocol:
the node declares the parameters (node_params.py), turns messages into the component's calls and
the records it returns into messages (``PlantTopics``), and owns the timers. Real time: the
stepping thread of sim_drivers.py keeps the deadlines.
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
from suspension_common.node_main import log_record, run
from suspension_common.params import declare
from suspension_common.source_guard import UNKNOWN
from suspension_common.status import ExitCode, LogOut
from suspension_common.timegrid import ns_to_stamp_fields, stamp_to_ns
from suspension_common.trust import TopicSource, publisher_endpoints
from suspension_msgs.msg import ActuatorCommand, HalfCarState, PlantTruthBlock, RoadProfileBlock

from .component import ClockOut, DoneOut, RetryOut, StateOut, TruthOut, plant_from_params
from .messages import PLANT_STATUS, fill_state, latency_stats
from .node_params import PARAMS
from .sim_drivers import RealtimeDriver

LIMIT_PARAMS = ('command_timeout', 'lost_after', 'resend_after', 'lost_pace')


class PlantTopics:
    """The plant's outgoing topics: the component's records as messages (each message object is filled
    in place and reused: publish serialises at once, and constructing rclpy messages costs more than
    filling them)."""

    def __init__(self, node: Node, dt_ns: int, truth_block: int):
        self.dt_ns = dt_ns
        self.clock = node.create_publisher(Clock, topics.CLOCK, topics.CLOCK_QOS)
        self.state = node.create_publisher(HalfCarState, topics.STATE, topics.STREAM_QOS)
        self.retry = node.create_publisher(HalfCarState, topics.STATE_RETRY, topics.LATEST_QOS)
        self.truth = node.create_publisher(PlantTruthBlock, topics.TRUTH, topics.TRUTH_QOS)
        self.diag = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        self._state_msg, self._clock_msg = HalfCarState(), Clock()
        self.truth_block = BlockFiller(TRUTH_COLUMNS, truth_block, dt_ns)
        self.truth_lock = threading.Lock()      # real time: the stepping thread adds, close() may flush
        self.handlers = {StateOut: self.publish_state, TruthOut: self.publish_truth, ClockOut: self.publish_clock,
                         RetryOut: self.publish_retry}

    def publish(self, rec):
        """One record of the component that is a message (StateOut, RetryOut, ClockOut, TruthOut)."""
        self.handlers[type(rec)](rec)

    def publish_state(self, rec: StateOut):
        fields = ns_to_stamp_fields(rec.step * self.dt_ns)
        self.state.publish(fill_state(self._state_msg, rec.step, fields, rec.x, rec.forces, rec.accel))

    def publish_truth(self, rec: TruthOut):
        with self.truth_lock:
            if self.truth_block.add(rec.step, rec.row):
                self.truth.publish(self.truth_block.fill(PlantTruthBlock()))

    def publish_clock(self, rec: ClockOut):
        c = self._clock_msg.clock
        c.sec, c.nanosec = ns_to_stamp_fields(rec.step * self.dt_ns)
        self.clock.publish(self._clock_msg)

    def publish_retry(self, rec: RetryOut):
        self.retry.publish(self._state_msg)

    def flush_truth(self):
        """Publish the ground truth gathered so far as one PlantTruthBlock (nothing if none): at the end of
        the run, or when the node is stopped, so that the bag has every step that was taken."""
        with self.truth_lock:
            if len(self.truth_block):
                self.truth.publish(self.truth_block.fill(PlantTruthBlock()))


class HalfCarSimNode(Node):
    """Parameters, topics, timers and messages around the pure PlantComponent."""

    def __init__(self):
        super().__init__('halfcar_sim')
        p = self.p = declare(self, PARAMS)
        self.plant = plant_from_params(p, time.monotonic())
        self.exit_code = ExitCode.OK
        self.finished = False
        self.lock = threading.Lock()    # real time: the executor's callbacks and the stepping thread
        self.out = PlantTopics(self, self.plant.stepper.dt_ns, p['truth_block'])
        self.sources = {t: TopicSource(self, self.create_subscription(m, t, cb, q), p[who]) for t, m, cb, q, who in (
            (topics.ROAD, RoadProfileBlock, self.on_road, topics.road_qos(1000), 'road_node'),
            (topics.COMMAND, ActuatorCommand, self.on_command, self.command_qos(p['mode']), 'controller_node'))}
        self.recorder_ready = not p['wait_for_recorder']
        if p['wait_for_recorder']:
            self.create_subscription(Empty, topics.RECORDER_READY, lambda _: setattr(self, 'recorder_ready', True),
                                     topics.LATCHED_QOS)
        self.create_timer(0.2, self.check_command_publishers)
        self.create_timer(p['diagnostics_period'], self.publish_diagnostics)
        self.memory_locked = False                      # node_main locks it where asked
        self.watchdog = self.driver = None
        if p['mode'] == 'lockstep':
            self.watchdog = self.create_timer(self.watchdog_period(), self.on_tick)
        else:
            # The stepping thread shares the GIL with the executor's callbacks: ask for the
            # GIL to change hands after 0.1 ms rather than Python's default 5 ms, or a
            # deadline can be missed by up to 5 ms while a callback runs.
            sys.setswitchinterval(1e-4)
            self.driver = RealtimeDriver(self.plant, self.out, self.deliver, self.graph_ready, self.lock,
                                         self.get_logger(), p, self._thread_failed)
        self.add_on_set_parameters_callback(self._on_set)
        n = self.plant.run.n_steps
        self.get_logger().info(f'half-car plant {p["mode"]} at {p["rate"]:g} Hz, '
                               f'{n if n is not None else "unbounded"} steps')

    @staticmethod
    def command_qos(mode: str):
        """Lockstep waits for one command at a time (the stream's depth keeps retried answers); real time
        applies the newest only, so the subscription keeps only the newest (depth 1): an executor that fell
        behind takes the present command, not a queue of old ones."""
        return topics.STREAM_QOS if mode == 'lockstep' else topics.LATEST_QOS

    # --- the component's records ------------------------------------------------------------------
    def deliver(self, records):
        """Publish, log and finish as the component's records say, in their order."""
        handlers = self.out.handlers
        for rec in records:
            handler = handlers.get(type(rec))
            if handler is not None:
                handler(rec)
            elif type(rec) is LogOut:
                self._log(rec)
            else:
                self._done(rec)

    def _done(self, rec: DoneOut):
        self.out.flush_truth()          # the last, partial block of ground truth
        self.publish_diagnostics()      # the final counters, for the bag and the summary
        if self.driver is not None:
            self.driver.report()
        self.exit_code = ExitCode(rec.exit_code)
        if self.p['exit_when_done'] or self.exit_code != ExitCode.OK:    # a failed run ends the node
            self.finished = True

    def _thread_failed(self, text: str):
        print(f'error in the stepping thread of {self.get_name()}:\n{text}', file=sys.stderr, flush=True)
        self.exit_code = ExitCode.CALLBACK_ERROR
        self.finished = True

    def _log(self, rec: LogOut):
        log_record(self.get_logger(), rec)

    def graph_ready(self) -> bool:
        """The controller and observers are connected and the recorder, if waited for, hears every node."""
        p = self.p
        if not self.recorder_ready or self.out.truth.get_subscription_count() < p['min_truth_subscribers']:
            return False
        if not p['wait_for_command']:
            return True
        return self.out.state.get_subscription_count() >= max(1, p['min_state_subscribers']) and \
            self.count_publishers(topics.COMMAND) > 0

    def on_tick(self):
        # the graph is asked only until the run starts (each question is an rmw graph query)
        self.deliver(self.plant.tick(time.monotonic(), self.plant.started or self.graph_ready()))

    def watchdog_period(self) -> float:
        """Lockstep watchdog period [s] (time-outs, state resends, road waits, the pace of passive
        steps while the controller is lost, which catches up on elapsed time): a tenth of the
        shortest time-out, within 1-10 ms, so that it wakes the plant's CPU rarely."""
        lim = self.plant.sup.limits
        return max(0.001, min(0.01, lim.command_timeout / 10, lim.resend_after / 5, self.plant.run.road_timeout / 10))

    def _on_set(self, params):
        import dataclasses

        from rcl_interfaces.msg import SetParametersResult
        for prm in params:
            if prm.name in LIMIT_PARAMS:
                setattr(self.plant.sup.limits, prm.name, prm.value)
            elif prm.name == 'road_timeout':
                self.plant.run = dataclasses.replace(self.plant.run, road_timeout=prm.value)
            if prm.name in LIMIT_PARAMS + ('road_timeout',):
                self.p[prm.name] = prm.value
        if self.watchdog is not None:
            self.watchdog.timer_period_ns = round(self.watchdog_period() * 1e9)
        return SetParametersResult(successful=True)

    # --- interlocks and status ---------------------------------------------------------------
    def check_command_publishers(self):
        """Every 0.2 s: the graph again; the command topic is refused (passive) while a node other than
        the configured controller publishes on it (a node the graph does not name yet: next time), and each
        state goes out on the retry topic too while anyone else publishes on the state topic."""
        for m in self.sources[topics.ROAD].flush():
            self.take_road(m)
        src = self.sources[topics.COMMAND]
        with self.lock:
            records = self.plant.on_intruders([n for n in src.intruders() if n != 'unidentified'], src.guard.topic,
                                              src.guard.source, time.monotonic())
        self.deliver(records)
        # One endpoint on the state topic is ours (named as this node); any other is someone else's, whatever
        # name it gives (an impostor claiming this node's name is the second endpoint of that name).
        names, gids = publisher_endpoints(self, topics.STATE)
        me = f'{self.get_namespace().rstrip("/")}/{self.get_name()}'
        mine = names.index(me) if me in names else names.index(UNKNOWN) if UNKNOWN in names else None
        others = [f'{n} ({g[:16]})' for i, (n, g) in enumerate(zip(names, gids)) if i != mine] if len(names) > 1 else []
        with self.lock:
            records = self.plant.on_state_publishers(others)
        self.deliver(records)

    def scheduling(self) -> str:
        """The policies the threads obtained (sched_getscheduler), e.g. 'stepping thread SCHED_FIFO 80,
        executor thread SCHED_FIFO 70'."""
        executor = f'executor thread {rt.describe(os.getpid())}'     # the main thread's id is the pid
        stepping = self.driver.scheduling if self.driver is not None else None
        return executor if stepping is None else f'stepping thread {stepping}, {executor}'

    def publish_diagnostics(self):
        level, text, values = self.plant.status(time.monotonic())
        values.update({'truth_block': self.out.truth_block.size, 'scheduling': self.scheduling(),
                       'memory_locked': self.memory_locked,
                       **{k: v for src in self.sources.values() for k, v in src.status_values().items()}})
        if self.plant.done and self.driver is not None:    # sorting the latencies: once, at the end
            values.update(latency_stats(self.driver.latencies))
        st = DiagnosticStatus(level=bytes([level]), name=f'{self.get_name()}: plant', message=text,
                              hardware_id='halfcar')
        st.values = [KeyValue(key=k, value=v) for k, v in PLANT_STATUS.encode(values)]
        arr = DiagnosticArray()
        arr.header.stamp.sec, arr.header.stamp.nanosec = ns_to_stamp_fields(self.plant.stepper.stamp_ns)
        arr.status = [st]
        self.out.diag.publish(arr)

    def close(self):
        """node_main calls it once before the publishers are flushed and the node destroyed (Ctrl-C too)."""
        self.out.flush_truth()
        if self.plant.done:         # an FMU plant: terminated and its unpacked files removed (not while a
            self.plant.stepper.close()     # real-time thread may still step it: after Ctrl-C they stay)

    # --- inputs -------------------------------------------------------------------------------
    def on_road(self, msg: RoadProfileBlock):
        for m in self.sources[topics.ROAD].admit(msg):     # the preview comes once: kept while pending
            self.take_road(m)

    def take_road(self, msg: RoadProfileBlock):
        """Offer each sample of a road block to the plant (a malformed block is refused whole)."""
        why = check(msg, ROAD_COLUMNS)
        if why is None and msg.period_ns != self.plant.stepper.dt_ns:
            why = f'period {msg.period_ns} ns, not the plant\'s {self.plant.stepper.dt_ns} ns'
        if why is None:
            samples = [(ns, (zf, vf, zr, vr)) for _, ns, _, zf, vf, zr, vr in rows(msg, ROAD_COLUMNS)]
            refused = ()
        else:
            samples, refused = [], [(stamp_to_ns(msg.header.stamp), why, int(msg.count))]
        with self.lock:
            records = self.plant.on_road(samples, time.monotonic(), refused)
        self.deliver(records)

    def on_command(self, msg: ActuatorCommand):
        if not self.sources[topics.COMMAND].trusted():   # from the first message on, not only the 0.2 s check
            return
        if self.driver is not None:
            self.driver.on_command(msg.step, msg.u1, msg.u2, (msg.saturated, msg.measurement_rejected))
            return
        self.deliver(self.plant.on_command(msg.step, stamp_to_ns(msg.header.stamp), msg.u1, msg.u2,
                                           (msg.saturated, msg.measurement_rejected), time.monotonic()))


def prewarm():
    """For the fork server (suspension_common/forkserver.py): the plant's kernels loaded before the fork (about
    0.5 s of numba's cache a node otherwise loads itself at start-up)."""
    from .plant import HalfCar, HalfCarParams
    HalfCar(HalfCarParams())


def main(args=None):
    def factory():
        node = HalfCarSimNode()
        if node.driver is not None:
            node.driver.start()
        return node
    return run(factory, args)


if __name__ == '__main__':
    raise SystemExit(main())
