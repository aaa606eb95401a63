"""The plant node's two ways of stepping, thin drivers over the stepper, supervisor and road buffer.

``LockstepDriver``  each step publishes the state of t_k and advances once the supervisor has a
                    decision for it (the answering command, a time-out, a refusal) and road
                    sample k+1 is there (or held); a watchdog timer handles the time-outs.
``RealtimeDriver``  a thread steps on the wall clock with absolute deadlines and applies what the
                    supervisor's real-time rule makes of the newest command.

The node (``sim_node.HalfCarSimNode``) owns parameters, topics and messages; the drivers call its
``publish_state``, ``publish_truth``, ``ready`` and ``finish``.
"""
from __future__ import annotations

import threading
import time

from suspension_common import rt, topics
from suspension_common.status import ExitCode

from .messages import latency_stats
from .stepper import COMMAND_FRESH
from .supervisor import NO_FLAGS, RoadSilent

LEAD_IN = 1.0     # [s] real time: the longest wait for the command of step 0 before the clock starts
SILENT = ('road publisher silent: the last sample was held for {held} steps, the preview window; '
          'stopping{where}')


def ready(n) -> bool:
    """Road samples 0 and 1 are there, the controller and observers are connected to node n and the
    recorder, if waited for, hears every node."""
    if not n.recorder_ready:
        return False
    with n.lock:
        have_road = n.road.has(0) and n.road.has(1)
    if not have_road:
        return False
    if n.pub_truth.get_subscription_count() < n.p['min_truth_subscribers']:
        return False
    if not n.p['wait_for_command']:
        return True
    return n.pub_state.get_subscription_count() >= max(1, n.p['min_state_subscribers']) and \
        n.count_publishers(topics.COMMAND) > 0


class LockstepDriver:
    def __init__(self, node):
        self.node = node
        self.started = False
        self.road_wait_start = None     # since when road sample k+1 is awaited
        self.watchdog = node.create_timer(node.watchdog_period(), self.on_tick)

    def on_tick(self):
        n = self.node
        if n.done:
            return
        now = time.monotonic()
        if not self.started:
            if ready(n):
                self.started = True
                n.t_start = now
                self.begin_step()
                self.try_advance()
            elif now - n.t_start > n.p['startup_timeout']:
                n.get_logger().error('no road samples or no controller within startup_timeout; stopping')
                n.exit_code = ExitCode.STARTUP_TIMEOUT
                self.finish()
            return
        resend, timed_out = n.sup.tick(now, n.stepper.k)
        if resend:
            n.pub_retry.publish(n.last_state_msg)
        if timed_out:
            self.try_advance()
        elif due := n.sup.passive_due(now, n.stepper.k):
            for _ in range(min(due, 1000)):      # passive steps at lost_pace while no controller answers
                if n.done or n.sup.passive_due(now, n.stepper.k) == 0:
                    break
                n.sup.step_passive()
                self.try_advance()
        elif self.road_wait_start is not None and now - self.road_wait_start > n.p['road_timeout']:
            if not n.road_lost:
                n.road_lost = True
                n.get_logger().error(f'no road sample for step {n.stepper.k + 1} within {n.p["road_timeout"]} s: '
                                     'holding the last one')
            self.try_advance()

    def begin_step(self):
        """Publish the state of step k, then wait for its command (or decide at once)."""
        n = self.node
        if n.n_steps is not None and n.stepper.k >= n.n_steps:
            self.finish()
            return
        n.publish_state(n.stepper.k)
        n.sup.begin(time.monotonic())

    def try_advance(self):
        """Step once a force is decided and road k+1 is there; then begin the next step."""
        n = self.node
        while n.sup.pending is not None and not n.done:
            k = n.stepper.k
            try:
                pair = n.road.take(k, hold=n.road_lost)
            except RoadSilent as held:
                n.get_logger().error(SILENT.format(held=held, where=f' at step {k} rather than stepping on '
                                                                   'invented road data'))
                n.exit_code = ExitCode.ROAD_SILENT
                self.finish()
                return
            if pair is None:
                n.held_now = False
                if self.road_wait_start is None:
                    self.road_wait_start = time.monotonic()
                    n.counters['road_waits'] += 1       # the step waits for the road (it should be ahead)
                    n.pub_clock.publish(n.stamp(k))     # the road publishes ahead of /clock
                return      # wait for the road publisher; on_road or on_tick calls back
            r0, r1, n.held_now = pair
            self.road_wait_start = None
            d = n.sup.take()
            rec = n.stepper.advance(d.u1, d.u2, d.source, r0, r1)
            flags = d.flags if d.source == COMMAND_FRESH else NO_FLAGS
            if n.n_steps is not None and n.stepper.k >= n.n_steps:
                n.publish_truth(rec, flags)
                self.begin_step()       # finishes
            else:
                # The next state goes out first: the controller works on it while the
                # ground truth of this step is published (off the critical path).
                self.begin_step()
                n.publish_truth(rec, flags)

    def finish(self):
        n = self.node
        if n.done:
            return
        n.done = True
        n.flush_truth()                 # the last, partial block of ground truth
        n.publish_diagnostics()         # the final counters, for the bag and the summary
        wall = time.monotonic() - n.t_start
        sim = n.stepper.k * n.dt_ns * 1e-9
        n.get_logger().info(f'done: {n.stepper.k} steps, {sim:.3f} s simulated in {wall:.3f} s wall '
                            f'({sim / wall if wall > 0 else float("inf"):.2f}x real time); {n.counters}')
        if n.p['exit_when_done']:
            n.finished = True


class RealtimeDriver:
    def __init__(self, node):
        self.node = node
        self.watchdog = None
        self.thread = threading.Thread(target=self.loop, daemon=True)

    def start(self):
        self.thread.start()

    def try_advance(self):
        """Nothing waits for a decision in real time: the thread applies the newest command."""

    def wait_until_ready(self) -> bool:
        n = self.node
        t_wait = time.monotonic()
        while not ready(n):
            if time.monotonic() - t_wait > n.p['startup_timeout']:
                n.get_logger().error('no road samples or no controller within startup_timeout; stopping')
                n.exit_code = ExitCode.STARTUP_TIMEOUT
                n.done = n.finished = True
                return False
            time.sleep(0.01)
        return True

    def loop(self):
        n = self.node
        prio = n.p['stepping_priority']
        why = rt.set_fifo(prio) if prio else None
        if why:
            n.get_logger().warn(f'stepping thread: {why}; it runs as the process ({rt.describe()})')
        n.stepping_scheduling = rt.describe()
        if not self.wait_until_ready():
            return
        # Lead-in: state 0 goes out and the clock starts once its command is here (or after LEAD_IN):
        # the controller's first-message costs (graph lookups, the first publish) fall before the run,
        # not on its first steps. Step 0's latency is not counted.
        n.cmd_arrived.clear()
        n.publish_state(0)
        if n.p['wait_for_command']:
            n.cmd_arrived.wait(LEAD_IN)
        deadline = time.monotonic_ns()
        n.t_start = time.monotonic()
        pending_truth = None
        while not n.done:
            k = n.stepper.k
            if n.n_steps is not None and k >= n.n_steps:
                break
            if k > 0:
                with n.lock:
                    n.sent_at[k] = time.monotonic()
                    n.sent_at.pop(k - 1000, None)
                    n.cmd_arrived.clear()
                n.publish_state(k)
            deadline += n.dt_ns
            if pending_truth is not None:
                # The previous step's ground truth once this step's command is in (or at the
                # deadline): publishing it must not compete with the controller for the CPU.
                n.cmd_arrived.wait(max(0.0, (deadline - time.monotonic_ns()) * 1e-9))
                n.publish_truth(*pending_truth)
                pending_truth = None
            while (remaining := deadline - time.monotonic_ns()) > 0:
                # Sleep to the deadline (no busy wait: the controller may share this CPU);
                # Linux wakes a sleeper some 50-100 us late, well inside a 1 ms step.
                time.sleep(remaining * 1e-9)
            try:
                with n.lock:
                    cmd = n.latest_cmd
                    r0, r1, n.held_now = n.road.take(k, hold=True)
            except RoadSilent as held:
                n.get_logger().error(SILENT.format(held=held, where=''))
                n.exit_code = ExitCode.ROAD_SILENT
                break
            d = n.sup.realtime(cmd, k, time.monotonic())
            pending_truth = (n.stepper.advance(d.u1, d.u2, d.source, r0, r1), d.flags)
        if pending_truth is not None:
            n.publish_truth(*pending_truth)
        n.done = True
        n.flush_truth()
        n.publish_diagnostics()         # the final counters, for the bag and the summary
        self.report()
        if n.p['exit_when_done']:
            n.finished = True

    def report(self):
        n = self.node
        wall = time.monotonic() - n.t_start
        log = n.get_logger()
        log.info(f'done: {n.stepper.k} steps in {wall:.3f} s wall; {n.counters}')
        if n.latencies:
            lat = latency_stats(n.latencies)
            on_time = n.counters['on_time_commands'] / max(n.stepper.k, 1)
            log.info(f'command latency [us]: median {lat["latency_median_us"]:.0f}, p99 {lat["latency_p99_us"]:.0f}, '
                     f'max {lat["latency_max_us"]:.0f} over {len(n.latencies)} commands; on time (before the next '
                     f'step) {100 * on_time:.2f} % of {n.stepper.k} steps')
