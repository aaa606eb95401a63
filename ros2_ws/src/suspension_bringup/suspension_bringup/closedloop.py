"""The in-process closed loop: plant + road + controller + monitor, the classes the nodes use.

No ROS graph: it runs a scenario as fast as the machine allows and returns the time
series. It follows the lockstep protocol of the nodes step for step (state k measured,
command computed from it, force held over [t_k, t_k+1)), so the same scenario gives the
same numbers here and over DDS.
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from adaptive_suspension_controller.controller import ControllerConfig, SuspensionController
from adaptive_suspension_controller.monitor import PerformanceMonitor
from halfcar_sim.noise import SensorNoise
from halfcar_sim.plant import HalfCar, HalfCarParams
from halfcar_sim.stepper import COMMAND_FALLBACK, COMMAND_FRESH, ActuatorLimits, PlantEvent, PlantStepper
from road_profile_publisher.config import build_road
from road_profile_publisher.sampler import RoadSampler
from suspension_common.vehicle import PHI, Y_C

PAPER_X0 = (0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0)


@dataclass
class LoopSpec:
    plant: HalfCarParams = field(default_factory=HalfCarParams)
    road: dict = field(default_factory=lambda: {'type': 'bump'})
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    x0: Sequence[float] = PAPER_X0
    rate: float = 1000.0
    duration: float = 10.0
    noise: SensorNoise | None = None
    actuators: ActuatorLimits | None = None    # the plant's own force/slew limits (default: 20 kN, no slew limit)
    plant_events: Sequence[PlantEvent] = ()    # parameter changes during the run (a payload)
    measured_force: bool = True                # the controller regresses on the forces applied (force sensors)
    deflection_limit: float = 0.1              # [m] the monitor's suspension-space limit, eq. (8)
    warn_fraction: float = 0.8                 # the monitor's WARN threshold (fraction of a limit)


@dataclass
class LoopResult:
    t: np.ndarray            # [s] t_k
    x: np.ndarray            # true states (n, 8)
    y: np.ndarray            # measured states (n, 8)
    u: np.ndarray            # applied u1, u2 (n, 2) [N]
    lumped: np.ndarray       # u_y, u_phi (n, 2)
    s: np.ndarray            # s1, s2 (n, 2)
    saturated: np.ndarray    # (n,) bool
    outputs: np.ndarray      # PlantOutputs per step (n, 8)
    road: np.ndarray         # yo1, yo1', yo2, yo2' (n, 4)
    theta: np.ndarray        # theta1_hat, theta2_hat after each step (n, 2)
    w1: np.ndarray
    w2: np.ndarray
    wall_time: float
    controller: SuspensionController
    static_loads: tuple
    monitor: PerformanceMonitor     # fed every step, as the monitor node is fed the ground truth

    @property
    def mass_hat(self):
        return 1.0 / self.theta[:, 0]

    @property
    def inertia_hat(self):
        return 1.0 / self.theta[:, 1]


class _Series:
    """The time series a run keeps, one row per step (no rows with keep=False)."""

    def __init__(self, n: int, nw: int):
        self.X, self.Y, self.O = np.empty((n, 8)), np.empty((n, 8)), np.empty((n, 8))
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


def _monitor_step(mon: PerformanceMonitor, rec, out):
    """Feed the monitor one step, as the monitor node is fed the ground truth."""
    o = rec.outputs
    mon.update(rec.stamp_ns * 1e-9, rec.state[Y_C], rec.state[PHI], o.heave_accel, o.pitch_accel, o.front_deflection,
               o.rear_deflection, o.front_tyre_load, o.rear_tyre_load, *rec.static_loads,
               rec.source == COMMAND_FALLBACK, out.saturated, out.rejected)


def run_closed_loop(spec: LoopSpec, observer=None, keep: bool = True) -> LoopResult:
    """Run the scenario; ``observer(k, y, out, rec, r_k, ctrl)`` is called after every step.

    With ``keep=False`` no time series is kept (memory stays flat for long runs); the
    result then holds empty arrays and the final controller.
    """
    stepper = PlantStepper(HalfCar(spec.plant), spec.rate, spec.x0, spec.noise, spec.actuators, spec.plant_events)
    road = RoadSampler(build_road(spec.road), stepper.dt_ns)
    ctrl = SuspensionController(dataclasses.replace(spec.controller, rate=spec.rate))
    mon = PerformanceMonitor(spec.deflection_limit, spec.warn_fraction)
    n = int(round(spec.duration * spec.rate))
    series = _Series(n if keep else 0, ctrl.regressor.size)
    t0 = time.perf_counter()
    r_k = road.wheels(0)
    for k in range(n):
        y = stepper.measured()
        forces = stepper.measured_forces()
        stepper.measured_accelerations()        # drawn every step, as the node does (kept in the record)
        out = ctrl.step(y, forces if spec.measured_force else None)
        r_k1 = road.wheels(k + 1)
        rec = stepper.advance(out.u1, out.u2, COMMAND_FRESH, r_k, r_k1)
        _monitor_step(mon, rec, out)
        if observer is not None:
            observer(k, y, out, rec, r_k, ctrl)
        if keep:
            series.record(k, y, out, rec, r_k, ctrl)
        r_k = r_k1
    return series.result(spec.rate, time.perf_counter() - t0, ctrl, stepper.static_loads, mon)
