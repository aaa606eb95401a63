"""The in-process stack: the nodes' own pure components over a synchronous in-memory bus (pure, no ROS).

The plant (``halfcar_sim.component.PlantComponent``, with its command supervisor and road buffer), the
controller (``adaptive_suspension_controller.component.ControllerComponent``, with its state gates),
the road sampler and the performance monitor exchange the records the ROS nodes turn into messages:
a StateOut goes to the controller, a CommandOut to the plant, a ClockOut paces the road, and the
ground truth, estimates and road samples go to the monitor and the listeners (a bag writer, the
time series of ``closedloop``). Time is simulated: ``now`` advances only while the plant waits (a
controller that does not answer), by ``TICK`` per watchdog tick, as the node's watchdog would see it.

Delivery order: records that only observe (truth, estimates, clock, logs) are handed out as they are
produced; those that move the loop (state, command, retry) wait in a queue. The numbers do not
depend on that order (no observer feeds back), and it lets a listener see the controller as it was
right after it answered step k when the ground truth of step k arrives.
"""
from __future__ import annotations

import collections
import operator
from typing import Callable

from adaptive_suspension_controller.component import CommandOut, ControllerComponent, EstimatesOut
from adaptive_suspension_controller.monitor import MONITORED, PerformanceMonitor
from halfcar_sim.component import ClockOut, DoneOut, PlantComponent, StateOut, TruthOut
from halfcar_sim.sources import COMMAND_FALLBACK
from road_profile_publisher.sampler import RoadSampler
from suspension_common.blocks import TRUTH_COLUMNS
from suspension_common.status import LogOut

TICK = 0.001            # [s] simulated time per watchdog tick while the plant waits
PREVIEW_STEPS = 100     # road samples offered ahead of the clock (the road node's preview, 0.1 s at 1 kHz)

_MONITORED = operator.itemgetter(*(TRUTH_COLUMNS.index(c) for c in MONITORED))
_OBSERVING = frozenset((TruthOut, EstimatesOut, ClockOut, LogOut, DoneOut))


def monitor_row(mon: PerformanceMonitor, stamp_ns: int, row: tuple):
    """Check one ground-truth row, as the monitor node checks each row of a block."""
    mon.update_monitored(stamp_ns * 1e-9, _MONITORED(row), COMMAND_FALLBACK)


class Bus:
    """One in-process run: ``run()`` steps until the plant is done and returns its exit code.

    ``listen(record)`` receives every record (the road's samples as ('road', step, sample) tuples);
    ``answers(step)`` says whether the controller answers the state of that step (a fault study: False
    for a controller that does not, so the plant times out and runs passive as it would over DDS).
    """

    def __init__(self, plant: PlantComponent, controller: ControllerComponent, road: RoadSampler,
                 monitor: PerformanceMonitor, listen: Callable | None = None,
                 answers: Callable[[int], bool] | None = None, measured_force: bool = True):
        self.plant, self.controller, self.road, self.monitor = plant, controller, road, monitor
        self.dt_ns = plant.stepper.dt_ns
        monitor.period_s = self.dt_ns * 1e-9
        self.listen = listen
        self.answers = answers
        self.measured_force = measured_force
        self.queue: collections.deque = collections.deque()
        self.now = 0.0
        self.road_until = -1
        self.logs: list[LogOut] = []
        self.exit_code = None

    def run(self) -> int:
        self._offer_road(PREVIEW_STEPS)
        plant = self.plant
        while self.exit_code is None:
            if not self.queue:
                self._deliver(plant.tick(self.now, True))
                if not self.queue and self.exit_code is None:
                    self.now += TICK
                continue
            self._move(self.queue.popleft())
        return self.exit_code

    def _move(self, rec):
        kind = type(rec)
        if kind is CommandOut:
            self._deliver(self.plant.on_command(rec.step, rec.stamp_ns, rec.u1, rec.u2,
                                                (rec.saturated, rec.measurement_rejected), self.now))
        elif self.answers is None or self.answers(rec.step):
            if kind is StateOut:
                applied = rec.forces if self.measured_force else None
                self._deliver(self.controller.on_state(rec.step, rec.step * self.dt_ns, rec.x, applied, rec.accel))
            # a RetryOut: in process nothing is lost, the state itself was delivered

    def _deliver(self, records):
        listen, queue = self.listen, self.queue
        for rec in records:
            kind = type(rec)
            if kind is TruthOut:
                monitor_row(self.monitor, rec.step * self.dt_ns, rec.row)
            elif kind not in _OBSERVING:
                queue.append(rec)
            elif kind is ClockOut:
                self._offer_road(rec.step + PREVIEW_STEPS)
            elif kind is LogOut:
                self.logs.append(rec)
            elif kind is DoneOut:
                self.exit_code = rec.exit_code
            if listen is not None:
                listen(rec)

    def _offer_road(self, k_end: int):
        """Road samples up to k_end (and no further than the run's last step + 1), as the road node publishes
        them ahead of the clock."""
        n = self.plant.run.n_steps
        k_end = k_end if n is None else min(k_end, n)
        if k_end <= self.road_until:
            return
        dt_ns = self.dt_ns
        samples = []
        for k in range(self.road_until + 1, k_end + 1):
            s = self.road.sample(k)
            samples.append((k * dt_ns, s[1:]))
            if self.listen is not None:
                self.listen(('road', k, s))
        self.road_until = k_end
        self._deliver(self.plant.on_road(samples, self.now))
