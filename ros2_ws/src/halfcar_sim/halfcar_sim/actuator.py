"""The plant's actuators (pure, no ROS): what becomes of a commanded force before it acts on the body.

In order, per axle: a transport delay of ``delay_steps`` whole steps (the command answering step k acts
over step k + delay_steps; zero force before the first arrives), the force limit |u| <= ``force_limit``,
a first-order lag of corner frequency ``bandwidth_hz`` (time constant tau = 1 / (2 pi f_c)), and the slew
limit |du/dt| <= ``slew_limit``. With the defaults (no delay, bandwidth 0: no lag, slew 0: off) the
command acts in full over the next step, clipped to the force limit: the paper's ideal actuator.

The lag is discretised exactly for a command held over the step: its state F moves from F_k to
F_k+1 = u + (F_k - u) e^(-dt/tau), and the force applied over [t_k, t_k+1) is the mean of the exact response
over the step, u + (F_k - u) (tau/dt) (1 - e^(-dt/tau)), so the body receives the exact impulse.
"""
from __future__ import annotations

import collections
import math


class ActuatorLimits:
    """The actuator's settings: force limit [N], slew limit [N/s] (0: off), bandwidth [Hz] (0: ideal),
    delay [steps]. ``start(dt)`` gives the state one run steps."""

    FORCE_LIMIT = 20000.0   # [N] the default of the node, of scenarios and of the in-process loop

    def __init__(self, force_limit: float = FORCE_LIMIT, slew_limit: float = 0.0, bandwidth_hz: float = 0.0,
                 delay_steps: int = 0):
        for name, v, ok, want in (('force_limit', force_limit, lambda v: v > 0.0, '> 0 N'),
                                  ('slew_limit', slew_limit, lambda v: v >= 0.0, '>= 0 N/s (0: off)'),
                                  ('bandwidth_hz', bandwidth_hz, lambda v: v >= 0.0, '>= 0 Hz (0: ideal)')):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and ok(v)):
                raise ValueError(f'actuator.{name} must be a finite number {want}, got {v!r}')
        if isinstance(delay_steps, bool) or not isinstance(delay_steps, int) or not 0 <= delay_steps <= 10000:
            raise ValueError(f'actuator.delay_steps must be a whole number of steps in [0, 10000], got {delay_steps!r}')
        self.force_limit = float(force_limit)
        self.slew_limit = float(slew_limit)
        self.bandwidth_hz = float(bandwidth_hz)
        self.delay_steps = int(delay_steps)

    def __repr__(self):
        return (f'ActuatorLimits(force_limit={self.force_limit!r}, slew_limit={self.slew_limit!r}, '
                f'bandwidth_hz={self.bandwidth_hz!r}, delay_steps={self.delay_steps!r})')

    @property
    def is_ideal(self) -> bool:
        return self.bandwidth_hz == 0.0 and self.delay_steps == 0

    def apply(self, u: float, u_prev: float, dt: float) -> float:
        """The force limit, then the slew limit against the force of the previous step."""
        lim = self.force_limit
        u = min(lim, max(-lim, u))
        if self.slew_limit > 0.0:
            du = self.slew_limit * dt
            u = min(u_prev + du, max(u_prev - du, u))
        return u

    def start(self, dt: float) -> 'ActuatorState':
        return ActuatorState(self, dt)


class ActuatorState:
    """One run's actuators: the delay line and the lag's state of both axles."""

    def __init__(self, act: ActuatorLimits, dt: float):
        self.act, self.dt = act, dt
        self.ideal = act.is_ideal
        self.queue = collections.deque([(0.0, 0.0)] * act.delay_steps)
        if act.bandwidth_hz > 0.0:
            tau = 1.0 / (2.0 * math.pi * act.bandwidth_hz)
            self.decay = math.exp(-dt / tau)                 # e^(-dt/tau)
            self.mean_gain = tau / dt * -math.expm1(-dt / tau)   # (tau/dt)(1 - e^(-dt/tau))
        else:
            self.decay = self.mean_gain = 0.0
        self.lag = [0.0, 0.0]           # F_k of each axle [N]

    def step(self, u1: float, u2: float, u_prev: tuple) -> tuple[float, float, bool]:
        """(force 1, force 2) [N] applied over this step for the command (u1, u2), and whether the force or
        slew limit changed it (the delay and the lag are the actuator's dynamics, not a limit)."""
        a, dt = self.act, self.dt
        if self.ideal:
            if a.slew_limit > 0.0:
                v1, v2 = a.apply(u1, u_prev[0], dt), a.apply(u2, u_prev[1], dt)
            else:       # the force limit alone (ActuatorLimits.apply's first line), inline: the common case
                lim = a.force_limit
                v1, v2 = min(lim, max(-lim, u1)), min(lim, max(-lim, u2))
            return v1, v2, v1 != u1 or v2 != u2
        if a.delay_steps:
            self.queue.append((u1, u2))
            u1, u2 = self.queue.popleft()
        lim = a.force_limit
        out, limited = [], False
        for i, u in enumerate((u1, u2)):
            c = min(lim, max(-lim, u))
            limited = limited or c != u
            if self.decay:
                f = self.lag[i]
                v = c + (f - c) * self.mean_gain
                self.lag[i] = c + (f - c) * self.decay
            else:
                v = c
            w = a.apply(v, u_prev[i], dt) if a.slew_limit > 0.0 else v
            limited = limited or w != v
            out.append(w)
        return out[0], out[1], limited
