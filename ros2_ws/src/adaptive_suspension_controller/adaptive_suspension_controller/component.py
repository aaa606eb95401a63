"""The controller as one component that owns its per-step protocol (pure, no ROS).

``ControllerComponent`` takes each measured state (step, stamp, x, the forces the sensors read) and
returns the records to deliver, in order: the command answering it (``CommandOut``), every
``estimates_every`` steps the estimates (``EstimatesOut``) and what an operator should read
(``LogOut``). The gates (sequence, stamp, jump), the answer to a repeated state (its retry), the
regression restart after a gap and the resume from kept estimates are inside. The node converts
messages to calls and records to messages; the in-process run delivers the same records.
"""
from __future__ import annotations

import math
from collections import deque
from typing import NamedTuple, Sequence

from suspension_common.status import ERROR, INFO, WARN, LogOut

from .controller import ControllerConfig, SuspensionController
from .gates import StateGate

ANSWERED_KEPT = 64      # how many of the last answered steps a repeated state is looked up in


class CommandOut(NamedTuple):
    """ActuatorCommand's fields (SI): the command for the state of ``step``, stamped as that state."""

    step: int
    stamp_ns: int
    u1: float          # [N]
    u2: float          # [N]
    u_y: float         # [N]
    u_phi: float       # [N m]
    s1: float          # [m/s] (0 for a rejected state)
    s2: float          # [rad/s]
    saturated: bool
    measurement_rejected: bool

    @property
    def rejected(self) -> bool:
        return self.measurement_rejected


class EstimatesOut(NamedTuple):
    """ParameterEstimates' fields (SI) after the state stamped ``stamp_ns``."""

    stamp_ns: int
    law: str
    regressor: str
    theta1_hat: float
    theta2_hat: float
    mass_hat: float
    inertia_hat: float
    w1_hat: tuple
    w2_hat: tuple
    p1_min_eigenvalue: float
    p2_min_eigenvalue: float
    heave_excitation: float
    pitch_excitation: float
    heave_excited: bool
    pitch_excited: bool


class EstimatesDue(NamedTuple):
    """The estimates of the state stamped ``stamp_ns`` are due: the node computes them (``estimates``)
    only once the command before this record is published (with 49 weights a channel, P's two smallest
    eigenvalues alone take 0.3 ms, which must not delay the command)."""

    stamp_ns: int


class WorkDue(NamedTuple):
    """The controller has work that must not delay a command (a gain update of lqr_adaptive): the node calls
    ``work`` once the command before this record is published; in process it is done at once."""


class ControllerComponent:
    """SuspensionController behind the state gates, with the continuity and resume rules."""

    def __init__(self, config: ControllerConfig, dt_ns: int):
        self.ctrl = SuspensionController(config)
        self.gate = StateGate(dt_ns)
        self.estimates_every = config.estimates_every
        self.last_step: int | None = None
        self.last_cmd: CommandOut | None = None
        self.resumed: dict = {}     # t [s] and M_hat, I_hat of the estimates resumed from, for the status
        self.publish_estimates = True   # an in-process run that keeps no bag needs none
        self.defer_estimates = False    # True: EstimatesDue / WorkDue records (the node, after the command)
        self.silent = tuple(int(v) for v in config.silent_steps)     # [first, end): states not answered
        self.reference_resets = 0       # the plant's retry of a step before the last one taken (on_retry)
        self.answered = deque(maxlen=ANSWERED_KEPT)     # the steps of the last states answered (on_retry)

    def on_state(self, step: int, stamp_ns: int, x: Sequence[float], applied: Sequence[float],
                 accel: Sequence[float] | None = None) -> list:
        """A measured state (eight values, SI), the forces applied over the last step [N] and the body
        accelerometers' reading (heave [m/s^2], pitch [rad/s^2]) or None."""
        out = []
        if self.silent[0] <= step < self.silent[1] or (self.last_step is not None and step == self.last_step):
            return out              # a silence of a fault study, or already answered (its retry came first)
        c = self.ctrl
        ok = c.measurement_ok(x)
        reason = self.gate.check(step, stamp_ns, x, ok)
        if reason is not None:
            out.append(LogOut(ERROR, f'state refused ({reason}): {self.gate.describe(step, stamp_ns, x, reason)}',
                              1.0, 'state_refused'))
            return out
        if self.last_step is not None and step != self.last_step + 1:
            # A missing or repeated sample: the regression over that interval is not valid.
            c.forget_previous()
            out.append(LogOut(WARN, f'state step {step} after {self.last_step}: regression restarted', 2.0,
                              'regression_restarted'))
        self.last_step = step
        r = c.step(x, applied, ok, accel)
        if r.rejected:
            out.append(LogOut(ERROR, f'state at step {step} is non-finite or out of bounds: zero force, '
                                     f'no adaptation ({c.rejected_count} so far)', 1.0, 'state_rejected'))
        self.last_cmd = CommandOut(step, stamp_ns, r.u1, r.u2, r.u_y, r.u_phi, r.s1 if math.isfinite(r.s1) else 0.0,
                                   r.s2 if math.isfinite(r.s2) else 0.0, r.saturated, r.rejected)
        self.answered.append(step)
        out.append(self.last_cmd)
        if c.has_work:
            if self.defer_estimates:
                out.append(WorkDue())
            else:
                c.work()
        if step % self.estimates_every == 0 and self.publish_estimates:
            out.append(EstimatesDue(stamp_ns) if self.defer_estimates else self.estimates(stamp_ns))
        return out

    def on_retry(self, step: int, stamp_ns: int, x: Sequence[float], applied: Sequence[float],
                 accel: Sequence[float] | None = None) -> list:
        """The plant asks again for step k: the command already computed for it, or (the original never
        arrived) the state taken now."""
        if self.silent[0] <= step < self.silent[1]:
            return []
        if self.last_cmd is not None and self.last_cmd.step == step:
            return [self.last_cmd]
        if self.last_step is None or step > self.last_step:
            return self.on_state(step, stamp_ns, x, applied, accel)
        if step in self.answered:
            # Answered already, and a newer state taken since, which the plant sends only once it has this
            # answer: a copy that came late (the plant doubles its states onto the retry topic while another
            # node publishes on the state topic, and the two topics do not keep each other's order).
            return []
        clock = self.gate.clock_step
        if self.gate.last_step is not None and step < self.gate.last_step and (clock is None or step >= clock):
            # The plant waits for a step the gates think is past: the state they took last was not the plant's
            # (one slipped through before its publisher was counted), or the plant started again. The plant's
            # own retry topic is the authority: the sequence starts again at this step, so that a false state
            # costs one retry, never the true stream. Not a retry older than the plant's clock: one delayed on
            # a cut link arrives after newer states (the plant retries only the step it is at, and its clock
            # never runs ahead of that step).
            last = self.gate.last_step
            self.gate.restart()
            self.last_step = None
            self.reference_resets += 1
            return [LogOut(WARN, f'the plant asks again for step {step}, before step {last} taken last: the '
                                 f'sequence starts again here ({self.reference_resets} so far)', 1.0,
                           'sequence_reset')] + self.on_state(step, stamp_ns, x, applied, accel)
        return []

    def on_clock(self, step: int) -> list:
        """The plant's clock at ``step`` (/clock, from the plant only): states far ahead of it are refused, and
        a state taken that far ahead before the first clock was heard stops being the sequence's reference."""
        last = self.gate.last_step
        if not self.gate.hear_clock(step):
            return []
        self.last_step = None
        self.reference_resets += 1
        return [LogOut(WARN, f'the state taken last (step {last}) is ahead of the plant\'s clock (step {step}): '
                             f'the sequence starts again ({self.reference_resets} so far)', 1.0, 'sequence_reset')]

    def estimates(self, stamp_ns: int) -> EstimatesOut:
        c = self.ctrl
        return EstimatesOut(stamp_ns, c.config.law, c.regressor.label, c.heave.theta_hat, c.pitch.theta_hat,
                            c.mass_hat, c.inertia_hat, tuple(c.heave.w_hat.tolist()), tuple(c.pitch.w_hat.tolist()),
                            c.heave.min_eigenvalue_P(), c.pitch.min_eigenvalue_P(), *c.excitation, *c.excited)

    def resume(self, est, hold_s: float) -> LogOut:
        """Start from kept estimates ``est`` (w1_hat, w2_hat, theta1_hat, theta2_hat, regressor, t [s]), holding
        them ``hold_s`` while P and Q fill again; refused (initial values kept) for another regressor (for nn:
        another basis, its label names the knots)."""
        c = self.ctrl
        n = c.regressor.size
        if est.regressor != c.regressor.label or len(est.w1_hat) != n or len(est.w2_hat) != n:
            return LogOut(ERROR, f'last estimates are for regressor {est.regressor!r} ({len(est.w1_hat)} weights), '
                                 f'not {c.regressor.label!r}: starting from the initial values')
        hold = round(hold_s * c.config.rate)
        c.heave.reset_estimates(list(est.w1_hat), est.theta1_hat, hold)
        c.pitch.reset_estimates(list(est.w2_hat), est.theta2_hat, hold)
        self.resumed = {'resumed_from_s': est.t, 'resumed_mass_kg': c.mass_hat, 'resumed_inertia_kgm2': c.inertia_hat}
        return LogOut(INFO, f'resumed from the estimates of t = {est.t:.3f} s: '
                            f'M_hat {c.mass_hat!r} kg, I_hat {c.inertia_hat!r} kg m^2')

    def status(self, refused_elsewhere: int = 0) -> tuple[str, int, str, dict]:
        """(level name, refused count, message, values) of the controller's status; ``refused_elsewhere``:
        what the topic guards refused before the gates."""
        c, g = self.ctrl, self.gate
        values = {'last_step': -1 if self.last_step is None else self.last_step, 'steps': c.steps,
                  'rejected_states': c.rejected_count, 'saturated_commands': c.saturated_count, **self.resumed,
                  **{f'refused_{k}': v for k, v in g.refused.items()}, 'gate_restarts': g.restarts,
                  'sequence_resets': self.reference_resets}
        refused = refused_elsewhere + sum(g.refused.values())
        level = ERROR if refused else WARN if c.rejected_count else INFO
        return level, refused, f'law {c.config.law}: {c.rejected_count} state(s) rejected, {refused} refused', values
