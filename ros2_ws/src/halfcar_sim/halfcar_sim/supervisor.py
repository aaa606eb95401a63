"""What the plant applies at each step, and why (pure: no ROS, the clock is passed in).

``CommandSupervisor`` owns the command side of the plant's protocol: in lockstep it waits for
the command answering state k (step and stamp must match), resends the state when the command
is late, goes passive after ``command_timeout``, counts the controller as lost after
``lost_after`` time-outs in a row (then steps passive at ``lost_pace`` times real time without
waiting) and takes it back when a command arrives; in real time it applies the newest command
while it is younger than ``command_timeout``. While another node publishes on the command topic
every step is refused (passive). ``RoadBuffer`` owns the road side: it accepts a sample or says why
not, hands out the pair of samples a step needs and holds the last one, at most ``max_held``
steps in a row, when the road publisher falls silent.

Times are seconds of a monotonic clock given by the caller; a ``log(level, text)`` callable
receives what an operator should read (levels INFO, WARN, ERROR below).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, NamedTuple, Sequence

from .sources import COMMAND_FALLBACK, COMMAND_FRESH, COMMAND_REFUSED, COMMAND_STALE

INFO, WARN, ERROR = 'info', 'warn', 'error'
OK_LEVEL, WARN_LEVEL, ERROR_LEVEL = 0, 1, 2      # diagnostic_msgs/DiagnosticStatus levels
NO_FLAGS = (False, False)
ZERO_ROAD = (0.0, 0.0, 0.0, 0.0)
COUNTERS = ('fallback_steps', 'stale_commands', 'late_commands', 'on_time_commands', 'refused_steps',
            'road_held_steps', 'road_refused', 'road_waits', 'controller_lost', 'actuator_limited_steps',
            'state_resends', 'superseded_commands', 'states_doubled')


def new_counters() -> dict:
    """The plant's counters (diagnostics and its final log line), all zero, in their usual order."""
    return {name: 0 for name in COUNTERS}


class Decision(NamedTuple):
    """The force to apply over one step and where it came from (a COMMAND_* source)."""

    u1: float
    u2: float
    source: int
    flags: tuple = NO_FLAGS    # (saturated, measurement_rejected) of the fresh command applied


PASSIVE = Decision(0.0, 0.0, COMMAND_FALLBACK)
REFUSED = Decision(0.0, 0.0, COMMAND_REFUSED)


@dataclass
class Limits:
    """The supervisor's parameters (the node updates them when its parameters change)."""

    command_timeout: float = 0.5    # [s]
    lost_after: int = 3             # time-outs in a row
    resend_after: float = 0.05      # [s]
    lost_pace: float = 1.0          # multiple of real time (0: as fast as possible)
    wait_for_command: bool = True   # false: open loop, every step passive


class CommandSupervisor:
    def __init__(self, limits: Limits, dt_ns: int, counters: dict | None = None,
                 log: Callable[[str, str], None] = lambda level, text: None):
        self.limits = limits
        self.dt_ns = dt_ns
        self.counters = counters if counters is not None else new_counters()
        self.log = log
        self.awaiting = False           # lockstep: state k published, its command not yet here
        self.wait_start = 0.0           # when the wait for the command of step k began
        self.last_send = 0.0            # when state k was last (re)sent
        self.consecutive_timeouts = 0
        self.lost = False               # lockstep: passive without waiting until a command arrives
        self.lost_since = (0.0, 0)      # (time, step) when the controller was lost
        self.intruders: list[str] = []  # other publishers on the command topic
        self.refused_from: list[str] = []   # the last intruders there were (kept after they left)
        self.back_at = -1               # the plant step at which a lost controller's command last came back
        self.pending: Decision | None = None   # decided for the current step, not yet applied

    # --- lockstep ---------------------------------------------------------------------------
    def begin(self, now: float):
        """State k was just published: wait for its command, or decide at once."""
        self.last_send = now
        if self.intruders:
            self.pending = REFUSED
        elif self.lost:
            pass            # passive steps at lost_pace: passive_due
        elif self.limits.wait_for_command:
            self.awaiting = True
            self.wait_start = now
        else:
            self.pending = PASSIVE

    def command(self, step: int, stamp_ns: int, k: int, u1: float, u2: float, flags: tuple, now: float,
                done: bool = False):
        """A command arrived while the plant is at step k."""
        if self.intruders:
            return
        if self.lost:
            self.lost = False
            self.consecutive_timeouts = 0
            self.back_at = k
            self.log(INFO, f'controller back (command for step {step} arrived at step {k}); lockstep resumes')
            if self.pending is None and not done:
                self.awaiting = True
                self.wait_start = now
        if not self.awaiting or step != k or stamp_ns != k * self.dt_ns:
            self.counters['stale_commands'] += 1
            return
        self.awaiting = False
        self.consecutive_timeouts = 0
        self.pending = Decision(u1, u2, COMMAND_FRESH, tuple(flags))

    def tick(self, now: float, k: int) -> tuple[bool, bool]:
        """(resend state k now, the wait for its command just timed out: a passive step is pending)."""
        lim = self.limits
        waited = now - self.wait_start
        resend = self.awaiting and now - self.last_send > lim.resend_after and waited <= lim.command_timeout
        if resend:
            self.counters['state_resends'] += 1
            self.last_send = now
        if not (self.awaiting and waited > lim.command_timeout):
            return resend, False
        self.awaiting = False
        self.consecutive_timeouts += 1
        self.log(WARN, f'no command for step {k} within {lim.command_timeout} s: passive step')
        if self.consecutive_timeouts >= lim.lost_after and not self.lost:
            self.lost = True
            self.lost_since = (now, k + 1)
            self.counters['controller_lost'] += 1
            self.log(ERROR, f'controller lost: no command for {self.consecutive_timeouts} consecutive steps; '
                            'stepping passive without waiting until a command arrives')
        self.pending = PASSIVE
        return resend, True

    def passive_due(self, now: float, k: int) -> int:
        """How many passive steps are due while the controller is lost (lost_pace x real time)."""
        if not self.lost or self.awaiting or self.pending is not None:
            return 0
        t0, k0 = self.lost_since
        pace = self.limits.lost_pace
        if pace <= 0:
            return 10**9
        return max(0, int((now - t0) * pace * 1e9 / self.dt_ns) - (k - k0))

    def step_passive(self):
        """Decide a passive step now (one of those passive_due counted)."""
        self.pending = PASSIVE

    def take(self) -> Decision:
        """The decision of the current step, to apply now (counted)."""
        d, self.pending = self.pending, None
        if d.source == COMMAND_FALLBACK and self.limits.wait_for_command:
            self.counters['fallback_steps'] += 1
        elif d.source == COMMAND_REFUSED:
            self.counters['refused_steps'] += 1
        return d

    # --- both modes -------------------------------------------------------------------------
    def set_intruders(self, names: Sequence[str], topic: str, controller: str):
        """The publishers on the command topic other than ``controller`` (sorted names)."""
        names = list(names)
        if names == self.intruders:
            return
        if names:
            self.refused_from = names
            self.log(ERROR, f'refusing {topic}: published by {", ".join(names)}, not only by {controller}; '
                            'the plant runs passive')
        else:
            self.log(INFO, f'{topic} published by {controller} only again')
        self.intruders = names
        if names and self.awaiting:
            self.awaiting = False
            self.pending = REFUSED

    # --- real time --------------------------------------------------------------------------
    def realtime(self, latest, k: int, now: float) -> Decision:
        """Step k's force from the newest command ``latest`` = (step, u1, u2, arrival time, flags) or None."""
        if self.intruders:
            self.counters['refused_steps'] += 1
            return REFUSED
        if latest is not None and now - latest[3] <= self.limits.command_timeout:
            if self.lost:
                self.lost = False
                self.back_at = k
                self.log(INFO, f'controller back (command for step {latest[0]} applied at step {k})')
            if latest[0] == k:
                self.counters['on_time_commands'] += 1
                return Decision(latest[1], latest[2], COMMAND_FRESH, tuple(latest[4]))
            self.counters['late_commands'] += 1
            return Decision(latest[1], latest[2], COMMAND_STALE)
        self.counters['fallback_steps'] += 1
        if latest is not None and not self.lost:
            # A controller that answered before and then fell silent for command_timeout: lost (counted once
            # until it is back), as in lockstep; the steps meanwhile are passive.
            self.lost = True
            self.lost_since = (now, k)
            self.counters['controller_lost'] += 1
            self.log(ERROR, f'controller lost: no command for {self.limits.command_timeout} s (step {k}); '
                            'passive until a command arrives')
        return PASSIVE


class RoadSilent(Exception):
    """The last road sample was held for the whole preview window: stop rather than invent road."""


class RoadBuffer:
    def __init__(self, dt_ns: int, max_held: int, counters: dict | None = None):
        self.dt_ns = dt_ns
        self.max_held = max_held
        self.counters = counters if counters is not None else new_counters()
        self.samples: dict[int, tuple] = {}
        self.last: tuple | None = None     # the sample the last step ended on
        self.held_in_a_row = 0

    def offer(self, ns: int, values: Sequence[float], plant_step: int) -> str | None:
        """Keep the sample stamped ``ns``; or say why not (and count it) while the plant is at plant_step."""
        k = ns // self.dt_ns
        reason = None
        if ns % self.dt_ns:
            reason = f'off the {self.dt_ns} ns grid'
        elif not all(math.isfinite(v) for v in values):
            reason = 'non-finite'
        elif k < plant_step:
            reason = f'stale (the plant is at step {plant_step})'
        elif k in self.samples:
            reason = 'a duplicate stamp'
        if reason:
            self.counters['road_refused'] += 1
            return reason
        self.samples[k] = tuple(values)
        return None

    def has(self, k: int) -> bool:
        return k in self.samples

    def take(self, k: int, hold: bool) -> tuple | None:
        """(road at t_k, road at t_k+1, held) for step k, or None to wait for sample k+1.

        With ``hold`` a missing sample k+1 is replaced by the last one, at most ``max_held`` steps
        in a row (then ``RoadSilent``).
        """
        r0 = self.samples.get(k, self.last)
        r1 = self.samples.get(k + 1)
        held = r1 is None
        if held:
            if not hold:
                return None
            if self.held_in_a_row >= self.max_held:
                raise RoadSilent(self.held_in_a_row)
            r1 = r0
            self.held_in_a_row += 1
            self.counters['road_held_steps'] += 1
        else:
            self.held_in_a_row = 0
        if r0 is None:
            r0 = r1 if r1 is not None else ZERO_ROAD
            r1 = r1 if r1 is not None else ZERO_ROAD
        self.samples.pop(k, None)
        self.last = r1
        return r0, r1, held


def plant_status(sup: CommandSupervisor, road: RoadBuffer, road_lost: bool) -> tuple[int, str]:
    """The plant's diagnostic level and message."""
    if sup.intruders:
        return ERROR_LEVEL, f'command topic refused: also published by {", ".join(sup.intruders)}'
    if road_lost:
        return ERROR_LEVEL, (f'road samples missing: holding the last one ({road.held_in_a_row} of at most '
                             f'{road.max_held} steps)')
    if sup.lost:
        return ERROR_LEVEL, (f'controller lost: no command for {sup.consecutive_timeouts} consecutive steps, '
                             'running passive')
    if sup.counters['fallback_steps']:
        return WARN_LEVEL, f'{sup.counters["fallback_steps"]} passive fallback step(s) so far'
    return OK_LEVEL, 'stepping on fresh commands'
