"""Sequence and plausibility gates of the measured state (pure, no ROS).

A state reaches control and adaptation only when it comes later in the plant's sequence than the
last one accepted (a replayed, repeated or reordered step is refused; a gap is legitimate: passive
steps in lockstep, missed samples in real time), its stamp is step * dt, and no state moved further
since the last accepted one than the plant can move in that many steps. Anything else is refused
with its reason and counted; the estimates never see it. A state with non-finite or absurd values
passes the jump gate (the controller rejects it itself, with a zero-force command, as before) and
restarts the jump reference. After
RESTART_AFTER jump refusals in a row the next state is taken as a new start, so that a real
discontinuity (a plant restarted at another state) does not stop control for ever.

Once the plant's clock is heard (``hear_clock``: the node feeds it /clock, taken from the plant only), a
state further ahead of it than ``lead`` steps is refused as 'ahead' and becomes no reference: no plant can
be ahead of its own clock, so a false state with a step far in the future (one that passed every other
check) cannot make the true stream look out of sequence. The jump counter does not count it either.
"""
from __future__ import annotations

import math
from typing import Sequence

# The largest rate of change of each state the half car can have [SI per s]: positions by the
# fastest velocity (x1, x3, x5, x7 in m/s or rad/s), velocities by the largest acceleration (body
# 100 m/s^2 and 100 rad/s^2, wheels 1000 m/s^2: a tyre on a 10 cm step at speed); with the sensor
# noise on top that JUMP_MARGIN allows for.
MAX_RATE = (5.0, 100.0, 5.0, 100.0, 10.0, 1000.0, 10.0, 1000.0)
JUMP_MARGIN = (0.002, 0.05, 0.002, 0.05, 0.002, 0.05, 0.002, 0.05)   # [m, m/s, rad, rad/s, ...]
RESTART_AFTER = 100
CLOCK_LEAD = 100     # [steps] how far a state may be ahead of the clock heard last (the plant publishes
                     # the state before its clock, every 1-10 steps; /clock is best effort)


class StateGate:
    def __init__(self, dt_ns: int, max_rate: Sequence[float] = MAX_RATE, margin: Sequence[float] = JUMP_MARGIN,
                 lead: int = CLOCK_LEAD):
        self.dt_ns = int(dt_ns)
        self.lead = int(lead)
        self.clock_step: int | None = None   # the plant's clock as last heard [steps]; None: not checked
        self.max_jump = [r * dt_ns * 1e-9 + m for r, m in zip(max_rate, margin)]
        self.last_step: int | None = None
        self.last_x: list[float] | None = None
        self.refused = {'sequence': 0, 'stamp': 0, 'jump': 0, 'ahead': 0}
        self.jumps_in_a_row = 0
        self.restarts = 0

    def check(self, step: int, stamp_ns: int, x: Sequence[float], values_ok: bool | None = None) -> str | None:
        """None when the state may be used (it becomes the last accepted one), else why not.
        ``values_ok`` False: the controller refuses the values itself (absurd, non-finite); the gates
        then judge only step and stamp, and the jump reference restarts; True: the values are finite
        (the controller's own check passed); None: look here whether they are finite."""
        if stamp_ns != step * self.dt_ns:
            reason = 'stamp'
        elif self.clock_step is not None and step > self.clock_step + self.lead:
            reason = 'ahead'
        elif self.last_step is not None and step <= self.last_step:
            reason = 'sequence'
        elif not values_ok if values_ok is not None else not all(math.isfinite(v) for v in x):
            self.last_step, self.last_x = step, None
            return None
        elif self.last_x is not None and self._jumped(step, x):
            reason = 'jump'
        else:
            self.last_step, self.last_x, self.jumps_in_a_row = step, list(x), 0
            return None
        self.refused[reason] += 1
        if reason == 'jump':
            self.jumps_in_a_row += 1
            if self.jumps_in_a_row >= RESTART_AFTER:
                self.restarts += 1
                self.restart()
        return reason

    def _jumped(self, step: int, x: Sequence[float]) -> bool:
        n = step - self.last_step
        for a, b, j in zip(x, self.last_x, self.max_jump):
            if not abs(a - b) <= j * n:
                return True
        return False

    def hear_clock(self, step: int) -> bool:
        """The plant's clock at ``step`` (its newest /clock): states more than ``lead`` steps ahead are refused
        from now on. True when the state taken last was that far ahead (taken before any clock was heard):
        it was not the plant's, and the sequence starts again."""
        self.clock_step = int(step)
        if self.last_step is not None and self.last_step > self.clock_step + self.lead:
            self.restart()
            return True
        return False

    def restart(self):
        """Take the next state as a new start."""
        self.last_step = self.last_x = None
        self.jumps_in_a_row = 0

    def describe(self, step: int, stamp_ns: int, x: Sequence[float], reason: str) -> str:
        if reason == 'stamp':
            return f'stamp {stamp_ns} ns is not step {step} x {self.dt_ns} ns'
        if reason == 'sequence':
            return f'step {step} does not come after step {self.last_step}'
        if reason == 'ahead':
            return f'step {step} is ahead of the plant\'s clock (step {self.clock_step}) by more than {self.lead} steps'
        if self.last_x is None:
            return 'a jump (the reference was restarted)'
        worst = max(range(len(x)), key=lambda i: abs(x[i] - self.last_x[i]) / self.max_jump[i])
        return (f'x{worst + 1} moved {x[worst] - self.last_x[worst]:+.4g} since step {self.last_step} '
                f'(at most {self.max_jump[worst]:.4g} per step)')
