"""The in-process closed loop: the nodes' own components (plant, controller, road, monitor) over the
synchronous bus of ``bus.py``.

No ROS graph: it runs a scenario as fast as the machine allows and returns the time series. The
components are those the nodes adapt to topics, with the plant's command supervisor and road buffer
and the controller's gates, so the same scenario gives the same numbers here and over DDS, also where
a command is late or missing (``answers``).
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Sequence

import numpy as np
from adaptive_suspension_controller.component import CommandOut, ControllerComponent
from adaptive_suspension_controller.controller import ControllerConfig, SuspensionController
from adaptive_suspension_controller.monitor import PerformanceMonitor
from halfcar_sim.component import PlantComponent, RunSettings, StateOut, TruthOut
from halfcar_sim.components import PAPER, PlantComponents
from halfcar_sim.fmu_as_plant import make_plant
from halfcar_sim.noise import SensorNoise
from halfcar_sim.plant import HalfCarParams, PlantOutputs
from halfcar_sim.stepper import ActuatorLimits, PlantEvent, PlantStepper
from halfcar_sim.supervisor import Limits
from road_profile_publisher.config import build_road
from road_profile_publisher.sampler import RoadSampler

from .bus import Bus

PAPER_X0 = (0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0)


@dataclass
class LoopSpec:
    plant: HalfCarParams = field(default_factory=HalfCarParams)
    components: PlantComponents = PAPER        # one-sided tyres, curves, bump stops (default: the paper's model)
    road: dict = field(default_factory=lambda: {'type': 'bump'})
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    x0: Sequence[float] = PAPER_X0
    rate: float = 1000.0
    duration: float = 10.0
    noise: SensorNoise | None = None
    actuators: ActuatorLimits | None = None    # the plant's actuators (default: ideal, 20 kN, no slew limit)
    plant_events: Sequence[PlantEvent] = ()    # parameter changes during the run (a payload)
    measured_force: bool = True                # the controller regresses on the forces applied (force sensors)
    deflection_limit: float = 0.1              # [m] the monitor's suspension-space limit, eq. (8)
    warn_fraction: float = 0.8                 # the monitor's WARN threshold (fraction of a limit)
    command_timeout: float = Limits.command_timeout   # [s] (simulated time here) the plant's wait for a command
    lost_pace: float = Limits.lost_pace        # passive steps while the controller is lost, x (simulated) real time


class ThetaSeries:
    """M_hat and I_hat [kg, kg m^2] of a run's theta_hat columns (``theta``: theta1_hat, theta2_hat per step)."""

    @property
    def mass_hat(self):
        return 1.0 / self.theta[:, 0]

    @property
    def inertia_hat(self):
        return 1.0 / self.theta[:, 1]


@dataclass
class LoopResult(ThetaSeries):
    t: np.ndarray            # [s] t_k
    x: np.ndarray            # true states (n, 8)
    y: np.ndarray            # measured states (n, 8)
    u: np.ndarray            # applied u1, u2 (n, 2) [N]
    lumped: np.ndarray       # u_y, u_phi (n, 2)
    s: np.ndarray            # s1, s2 (n, 2)
    saturated: np.ndarray    # (n,) bool
    outputs: np.ndarray      # PlantOutputs per step (n, 16): the columns in halfcar_sim.plant.PlantOutputs' order
    road: np.ndarray         # yo1, yo1', yo2, yo2' (n, 4)
    theta: np.ndarray        # theta1_hat, theta2_hat after each step (n, 2)
    w1: np.ndarray
    w2: np.ndarray
    wall_time: float
    controller: SuspensionController
    static_loads: tuple
    monitor: PerformanceMonitor     # fed every step, as the monitor node is fed the ground truth


class _Series:
    """The time series a run keeps, one row per step (no rows with keep=False)."""

    def __init__(self, n: int, nw: int):
        self.X, self.Y, self.O = np.empty((n, 8)), np.empty((n, 8)), np.empty((n, len(PlantOutputs._fields)))
        self.U, self.L, self.S, self.TH = (np.empty((n, 2)) for _ in range(4))
        self.SAT = np.zeros(n, dtype=bool)
        self.R = np.empty((n, 4))
        self.W1, self.W2 = np.empty((n, nw)), np.empty((n, nw))

    def record(self, k, y, out, rec, r_k, ctrl):
        self.X[k], self.Y[k], self.O[k], self.R[k] = rec.state, y, rec.outputs, r_k
        self.U[k] = rec.u1, rec.u2
        self.L[k] = out.u_y, out.u_phi
        self.S[k] = out.s1, out.s2
        self.SAT[k] = out.saturated
        self.TH[k] = ctrl.heave.theta_hat, ctrl.pitch.theta_hat
        self.W1[k], self.W2[k] = ctrl.heave.w_hat, ctrl.pitch.w_hat

    def result(self, rate, wall, ctrl, static_loads, mon) -> LoopResult:
        return LoopResult(np.arange(len(self.X)) / rate, self.X, self.Y, self.U, self.L, self.S, self.SAT, self.O,
                          self.R, self.TH, self.W1, self.W2, wall, ctrl, static_loads, mon)


_PASSIVE = SimpleNamespace(step=-1, u1=0.0, u2=0.0, u_y=0.0, u_phi=0.0, s1=0.0, s2=0.0, saturated=False, rejected=False)


class _Listener:
    """The records of the bus as the time series of one step each (and the caller's observer)."""

    def __init__(self, series, ctrl, observer, keep, forward):
        self.series, self.ctrl, self.observer, self.keep, self.forward = series, ctrl, observer, keep, forward
        self.measured = {}          # step -> measured state, until its ground truth arrives
        self.command = _PASSIVE

    def __call__(self, rec):
        kind = type(rec)
        if kind is StateOut:
            self.measured[rec.step] = rec.x
        elif kind is CommandOut:
            self.command = rec
        elif kind is TruthOut:
            k, step = rec.step, rec.rec
            out = self.command if self.command.step == k else _PASSIVE
            y = self.measured.pop(k)
            if self.observer is not None:
                self.observer(k, y, out, step, step.road, self.ctrl)
            if self.keep:
                self.series.record(k, y, out, step, step.road, self.ctrl)
        if self.forward is not None:
            self.forward(rec)


def build_bus(spec: LoopSpec, listen=None, answers=None) -> Bus:
    """The in-process stack of ``spec``: the nodes' components (plant with its supervisor and road buffer,
    controller with its gates, road, monitor) over the bus."""
    model = make_plant(spec.plant, spec.components)
    stepper = PlantStepper(model, spec.rate, getattr(model, 'initial_state', spec.x0), spec.noise, spec.actuators,
                           spec.plant_events)
    n = int(round(spec.duration * spec.rate))
    plant = PlantComponent(stepper, Limits(command_timeout=spec.command_timeout, lost_pace=spec.lost_pace),
                           RunSettings(n_steps=n), 0.0)
    ctrl = ControllerComponent(dataclasses.replace(spec.controller, rate=spec.rate), stepper.dt_ns)
    road = RoadSampler(build_road(spec.road), stepper.dt_ns)
    mon = PerformanceMonitor(spec.deflection_limit, spec.warn_fraction)
    return Bus(plant, ctrl, road, mon, listen, answers, spec.measured_force)


def run_closed_loop(spec: LoopSpec, observer=None, keep: bool = True, listen=None, answers=None) -> LoopResult:
    """Run the scenario on the bus; ``observer(k, y, out, rec, r_k, ctrl)`` is called after every step (the
    controller as it was right after it answered step k), ``listen(record)`` with every record of the bus
    (offline_bag writes the bag from them); ``answers(step)``: see ``bus.Bus``.

    With ``keep=False`` no time series is kept (memory stays flat for long runs); the
    result then holds empty arrays and the final controller.
    """
    bus = build_bus(spec, answers=answers)
    bus.controller.publish_estimates = listen is not None      # only a listener (a bag) reads them
    ctrl = bus.controller.ctrl
    series = _Series(bus.plant.run.n_steps if keep else 0, ctrl.regressor.size)
    # Nobody to hear the time series: the records go to the caller's listener only (or nowhere).
    bus.listen = _Listener(series, ctrl, observer, keep, listen) if keep or observer is not None else listen
    t0 = time.perf_counter()
    try:
        bus.run()
    finally:
        bus.plant.stepper.close()
    return series.result(spec.rate, time.perf_counter() - t0, ctrl, bus.plant.stepper.static_loads, bus.monitor)
