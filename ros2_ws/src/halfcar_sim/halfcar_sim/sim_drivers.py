"""Real-time stepping of the plant node: a thread steps on the wall clock with absolute deadlines.

The thread owns the timing and what is measured of the exchange (when each state went out, the
command latencies, the newest command); the pure ``component.PlantComponent`` decides what each step
applies (``realtime_step``: the supervisor's real-time rule on the newest command) and the node
delivers the records. Lockstep needs no thread: the node's watchdog timer calls ``tick``.
"""
from __future__ import annotations

import threading
import time
import traceback

from suspension_common import rt

from .component import ClockOut, RetryOut, StateOut
from .messages import CHECK_AFTER, LatencyLog, latency_stats, rate_verdict

LEAD_IN = 1.0     # [s] the longest wait for the command of step 0 before the clock starts


class RealtimeDriver:
    """The stepping thread over ``plant``: publishes through ``topics``, hands records to ``deliver``, starts
    once ``graph_ready()`` and the road are ready; ``lock`` guards the plant against the executor's callbacks.
    ``params``: the node's stepping_priority, wait_for_command and startup_timeout."""

    def __init__(self, plant, topics, deliver, graph_ready, lock, logger, params, fail):
        self.plant, self.topics, self.deliver, self.graph_ready, self.fail = plant, topics, deliver, graph_ready, fail
        self.lock, self.log = lock, logger
        self.priority = params['stepping_priority']
        self.wait_for_command = params['wait_for_command']
        self.startup_timeout = params['startup_timeout']
        self.hold_cpu_latency = params['cpu_latency_request']
        self.cmd_arrived = threading.Event()   # the command of the current step is here
        self.sent_at: dict[int, float] = {}    # wall time each recent state was published
        self.latencies = LatencyLog()          # command latency of each answered step [s]
        self.woken_late = LatencyLog()         # how late the stepping thread woke after each deadline [s]
        self.latest_cmd = None                 # (step, u1, u2, wall time received, (saturated, rejected))
        self.scheduling = None                 # what the stepping thread obtained (it says)
        self.cpu_latency = None                # the CPU latency request held while stepping (rt.CpuLatency)
        self.thread = threading.Thread(target=self.run, daemon=True)

    def start(self):
        self.thread.start()

    def run(self):
        """The thread's body: an error in it is reported as what it is and ends the node (``fail``),
        rather than leaving a node that no longer steps."""
        try:
            self.loop()
        except Exception:
            self.fail(traceback.format_exc())

    def on_command(self, step: int, u1: float, u2: float, flags: tuple):
        """A trusted command (executor thread): the newest one is what the next deadline applies. One for an
        older step than the newest taken (a retried answer overtaken) is dropped; the steps between two taken
        commands that got none of their own (the controller answered a newer state, or the subscription kept
        only the newest command) are counted ``superseded_commands``: a late step costs one step, not a queue."""
        now = time.monotonic()
        with self.lock:
            last = self.latest_cmd
            if last is not None:
                if step <= last[0]:
                    return
                self.plant.counters['superseded_commands'] += step - last[0] - 1
            self.latest_cmd = (step, u1, u2, now, flags)
            sent = self.sent_at.get(step)
            if sent is not None:       # command latency: state published -> its command here
                self.latencies.append(now - sent)
            if step == self.plant.stepper.k:
                self.cmd_arrived.set()

    def wait_until_ready(self) -> bool:
        t_wait = time.monotonic()
        while not (self.graph_ready() and self.plant.road_ready()):
            if time.monotonic() - t_wait > self.startup_timeout:
                with self.lock:
                    self.plant.fail_startup(time.monotonic())
                    records = self.plant.realtime_end(time.monotonic())
                self.deliver(records)
                return False
            time.sleep(0.01)
        return True

    def loop(self):
        why = rt.set_fifo(self.priority) if self.priority else None
        if why:
            self.log.warn(f'stepping thread: {why}; it runs as the process ({rt.describe()})')
        self.scheduling = rt.describe()
        # The CPUs kept out of deep idle while the plant steps on the wall clock (rt.CpuLatency: a halted
        # virtual CPU woke the stepping thread up to 5 ms late); released when the node ends.
        self.cpu_latency = rt.CpuLatency(0) if self.hold_cpu_latency else None
        if self.cpu_latency is not None and not self.cpu_latency.held:
            self.log.warn(f'stepping thread: {self.cpu_latency.why}')
        if not self.wait_until_ready():
            return
        # Lead-in: state 0 goes out and the clock starts once its command is here (or after LEAD_IN):
        # the controller's first-message costs (graph lookups, the first publish) fall before the run,
        # not on its first steps. Step 0's latency is not counted.
        self.cmd_arrived.clear()
        self._publish_state(self.plant.measured_state(0))
        if self.wait_for_command:
            self.cmd_arrived.wait(LEAD_IN)
        self.plant.t_start = time.monotonic()
        self._steps(time.monotonic_ns())
        if self.cpu_latency is not None:
            self.cpu_latency.close()
        with self.lock:
            records = self.plant.realtime_end(time.monotonic())
        self.deliver(records)

    def _publish_state(self, rec: StateOut):
        self.topics.publish(rec)
        if self.plant.double_states:       # another publisher on the state topic: the retry topic carries it
            self.topics.publish(RetryOut(rec.step))
            self.plant.counters['states_doubled'] += 1
        if rec.step % self.plant.run.clock_every == 0:
            self.topics.publish(ClockOut(rec.step))

    def _steps(self, deadline: int):
        plant = self.plant
        n, dt_ns = plant.run.n_steps, plant.stepper.dt_ns
        pending = None
        check_at = round(CHECK_AFTER * 1e9 / dt_ns)
        while not plant.done:
            k = plant.stepper.k
            if n is not None and k >= n:
                break
            if k > 0:
                with self.lock:
                    self.sent_at[k] = time.monotonic()
                    self.sent_at.pop(k - 1000, None)
                    self.cmd_arrived.clear()
                self._publish_state(plant.measured_state(k))
            if k == check_at:       # after the state went out: said while the controller works on it
                self.say_verdict(k, 'after the first second')
            deadline += dt_ns
            if pending is not None:
                # The previous step's ground truth once this step's command is in (or at the
                # deadline): publishing it must not compete with the controller for the CPU.
                self.cmd_arrived.wait(max(0.0, (deadline - time.monotonic_ns()) * 1e-9))
                self.deliver(pending)
                pending = None
            while (remaining := deadline - time.monotonic_ns()) > 0:
                # Sleep to the deadline (no busy wait: the controller may share this CPU, and at a higher
                # priority a spinning stepping thread would keep it from answering); how late the sleeper
                # wakes is measured (woken_late, in the final log line).
                time.sleep(remaining * 1e-9)
            self.woken_late.append((time.monotonic_ns() - deadline) * 1e-9)
            with self.lock:     # what another thread writes: the newest command, the road buffer
                latest, road = self.latest_cmd, plant.realtime_road(time.monotonic())
            pending = plant.realtime_step(road, latest, time.monotonic())
        if pending is not None:
            self.deliver(pending)

    def say_verdict(self, k: int, when: str):
        """One WARN line if the commands so far were not on time (rate_verdict): said after the first second
        of stepping, so that a run on a machine too slow for its rate is never silently late."""
        with self.lock:
            on_time, p99 = self.plant.counters['on_time_commands'], latency_stats(self.latencies).get('latency_p99_us')
        verdict = rate_verdict(on_time, k, p99, 1e9 / self.plant.stepper.dt_ns)
        if verdict:
            self.log.warn(f'real time {when}: {verdict}')

    def report(self):
        """The command latencies, once the run is over."""
        if not self.latencies:
            return
        k = self.plant.stepper.k
        lat = latency_stats(self.latencies)
        on_time = self.plant.counters['on_time_commands'] / max(k, 1)
        self.log.info(f'command latency [us]: median {lat["latency_median_us"]:.0f}, p99 {lat["latency_p99_us"]:.0f}, '
                      f'max {lat["latency_max_us"]:.0f} over {len(self.latencies)} commands; on time (before the next '
                      f'step) {100 * on_time:.2f} % of {k} steps')
        wake = latency_stats(self.woken_late)
        if wake:
            self.log.info(f'stepping thread woken after its deadline [us]: median {wake["latency_median_us"]:.0f}, '
                          f'p99 {wake["latency_p99_us"]:.0f}, max {wake["latency_max_us"]:.0f}')
