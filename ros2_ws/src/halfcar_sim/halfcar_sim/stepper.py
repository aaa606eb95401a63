"""Fixed-rate stepping of the plant on an integer-nanosecond time grid (pure, no ROS).

The same ``PlantStepper`` runs inside the ROS node and in the in-process closed loop, so
both produce the same numbers. Step k is at t_k = k * dt_ns nanoseconds; the road is
needed at t_k and t_k+1 (see ``HalfCar.step``).
"""
from __future__ import annotations

import math
from typing import NamedTuple, Sequence

from suspension_common.timegrid import step_period_ns

from .actuator import ActuatorLimits
from .events import PlantEvent, parse_events  # noqa: F401 (re-exported)
from .noise import SensorNoise
from .plant import HalfCar, HalfCarParams, PlantOutputs
from .sources import COMMAND_FALLBACK, COMMAND_FRESH, COMMAND_REFUSED, COMMAND_STALE  # noqa: F401


class StepRecord(NamedTuple):
    """What happened at step k: the state at t_k, the force applied over [t_k, t_k+1)."""

    step: int
    stamp_ns: int
    state: tuple          # true state at t_k
    outputs: PlantOutputs  # ground truth at t_k with the applied force
    u1: float
    u2: float
    source: int
    road: tuple           # (yo1, yo1', yo2, yo2') at t_k
    limited: bool = False  # the actuator model changed the commanded force
    u_last: tuple = (0.0, 0.0)  # forces applied over the previous step [N]
    params: HalfCarParams | None = None  # the plant's parameters over this step (plant events change them)
    measured_u_last: tuple | None = None  # u_last as the force sensors read it at t_k (None: not read)
    measured_accel: tuple | None = None   # body accelerations as the accelerometers read them at t_k
    static_loads: tuple = ()    # (front, rear) [N] static tyre loads eq. (6) of ``params``


class PlantStepper:
    """Holds the plant state and steps it on the time grid of ``rate_hz``."""

    def __init__(self, plant: HalfCar, rate_hz: float, x0: Sequence[float],
                 noise: SensorNoise | None = None, actuators: ActuatorLimits | None = None,
                 events: Sequence[PlantEvent] = ()):
        self.plant = plant
        self.dt_ns = step_period_ns(rate_hz)
        self.dt = self.dt_ns * 1e-9
        x0 = tuple(float(v) for v in x0)
        if len(x0) != 8 or not all(math.isfinite(v) for v in x0):
            raise ValueError(f'initial state must be 8 finite values, got {x0}')
        self.x = x0
        self.k = 0
        self.noise = noise
        self.actuators = actuators if actuators is not None else ActuatorLimits()
        self._act = self.actuators.start(self.dt)
        self.u_prev = (0.0, 0.0)
        # Each event applies from the first step k with t_k >= t (on the integer time grid).
        self.pending = sorted(((math.ceil(ev.t * 1e9 / self.dt_ns - 1e-9), ev) for ev in events),
                              key=lambda e: e[0])
        self.applied: list[tuple[int, PlantEvent]] = []     # (step, event), in order
        self.static_loads = plant.params.static_loads()     # of the parameters now (events change them)
        self._forces = self._accel = None
        if self.pending and not isinstance(plant, HalfCar):
            raise ValueError('plant_events change the project\'s plant model; an FMU plant takes none (set its '
                             'parameters in plant.fmu_parameters)')

    def close(self):
        """Free the plant's resources (an FMU instance; nothing for the project's model)."""
        close = getattr(self.plant, 'close', None)
        if close is not None:
            close()

    @property
    def stamp_ns(self) -> int:
        return self.k * self.dt_ns

    def measured(self) -> tuple:
        """The measured state at t_k (noise drawn once per call: call once per step)."""
        n = self.noise
        if n is None or not (n.active or n.accelerometers):
            return self.x
        accel = None
        if n.accelerometers:    # body accelerations at t_k with the force held until t_k (no road needed)
            d = self.plant.derivative(self.x, self.u_prev[0], self.u_prev[1], (0.0, 0.0, 0.0, 0.0))
            accel = (d[1], d[3])
        return n.measure(self.x, self.stamp_ns * 1e-9, accel)

    def measured_forces(self) -> tuple:
        """The forces (u1, u2) [N] applied over the last step as the force sensors read them
        (once per step; the step's record keeps them)."""
        self._forces = self.u_prev if self.noise is None else self.noise.forces(self.u_prev)
        return self._forces

    def measured_accelerations(self) -> tuple | None:
        """(heave [m/s^2], pitch [rad/s^2]) of the sample ``measured`` returned last, or None
        (once per step; the step's record keeps them)."""
        self._accel = None if self.noise is None else self.noise.accelerations()
        return self._accel

    def advance(self, u1: float, u2: float, source: int, road_k: Sequence[float],
                road_k1: Sequence[float]) -> StepRecord:
        """Apply (u1, u2) over [t_k, t_k+1), return the record of step k, move to k+1.

        A plant event due at step k changes the plant's parameters before this step.
        """
        while self.pending and self.pending[0][0] <= self.k:
            _, ev = self.pending.pop(0)
            self.plant = HalfCar(self.plant.params.with_overrides(**ev.overrides), self.plant.components)
            self.static_loads = self.plant.params.static_loads()
            self.applied.append((self.k, ev))
        if not (math.isfinite(u1) and math.isfinite(u2)):
            u1, u2, source = 0.0, 0.0, COMMAND_FALLBACK
        u_last = self.u_prev
        u1, u2, limited = self._act.step(u1, u2, u_last)
        self.u_prev = (u1, u2)
        rec = StepRecord(self.k, self.stamp_ns, self.x, self.plant.outputs(self.x, u1, u2, road_k),
                         u1, u2, source, tuple(road_k), limited, u_last, self.plant.params, self._forces,
                         self._accel, self.static_loads)
        self._forces = self._accel = None
        self.x = self.plant.step(self.x, u1, u2, road_k, road_k1, self.dt)
        self.k += 1
        return rec
