"""The estimator that runs beside any control law: the body accelerometer regression, its force entry
instrumented by the command (pure Python/numpy, no ROS).

Why (docs/estimation.md, "One estimator for every condition"): the paper's regression (eq. 12-14)
takes the body acceleration as the filtered derivative of the measured s. With real sensors that
derivative carries the velocity noise of sample k divided by dt, and the force u_k was computed from
the same sample (the sliding-mode feedback has a gain of about k1 M on it): the regression then
finds the controller, not the body, and M_hat runs to a bound. A body accelerometer measures what
the regression needs with a noise of its own, which no command has seen. Per channel and state k:

  row          y_k = a_k (measured heave [m/s^2] or pitch [rad/s^2] acceleration at t_k, the force of
               the step before still acting), X_k = [phi(x_k); F_k], F_k the lumped force applied over
               [t_k-1, t_k] (the force sensors' reading, else the command)
  model        y_k = W' X_k (+ the NN error epsilon of Lemma 1), W = [w; theta] as in eq. (10)/(25)
  moments      P <- beta P + dt X_k X_k', q_w <- beta q_w + dt phi_k y_k (least squares: the feature
               rows), and the instrument's row r <- beta r + dt c_k X_k', q_c <- beta q_c + dt c_k y_k,
               c_k the force this controller commanded for [t_k-1, t_k]: the force sensors' noise does
               not enter it, and neither does the state noise of sample k (the command was computed from
               sample k-1). The system is P's feature rows with r in theta's row, the structure of
               proposed_iv with the command for the probe.
  memory       beta = exp(-l dt), l = l_slow (default 0.1/s: 10 s, the variance of the estimate) unless
               the residual e_k = y_k - W_hat' X_k says the body changed: its mean square over TAU_FAST
               exceeds change_ratio times its reference (which follows a falling level at once and a
               rising one over 1/l_slow) for PERSIST_S. Then the old body's moments keep the weight RESET,
               W_hat is held for HOLD_AFTER_S while the new body's rows accumulate, and l = l_fast (1.2/s)
               until the residual is back under the threshold or ALARM_MAX_S passed (the reference then
               takes the new level). The first WARMUP_FAST / l_fast seconds run at l_fast; W_hat is held
               over the first HOLD_AFTER_S as after a reset (from a car at rest the first rows are mostly
               noise: the weights of the first 50 rows put 10 kN into the actuators in one of three
               sweep runs with typical sensors).
  step         W <- W + h/(1+h) D (D A D + eps I)^-1 D (q - A W), A = P with r in its last row,
               h = dt sigma, D = diag(A_ii)^-1/2: the normalised leakage of proposed_normalized (W relaxes
               at the rate sigma towards the solution A^-1 q; eps = IV_RIDGE keeps the directions the data
               hardly see, the cubic springs, where they are), then theta_hat projected onto its bounds.

No filter and no derivative: the row is exact at the sample (noise-free, where the regressor spans the
forces, the solution is the truth). Tried and not kept (numbers in docs/estimation.md): the features
instrumented by those of the sample before (unbiased, but the square non-symmetric system diverges
after a body change and with the nn basis), plain least squares (the force sensors' noise biases theta),
filtered rows (the filter carries the command's noise into the features again).
"""
from __future__ import annotations

import math

import numpy as np
from suspension_common import jit

from .adaptive import _HOLD, _solve

ESTIMATORS = ('auto', 'law', 'accel_iv')
IV_RIDGE = 1e-10      # regularisation of the unit-diagonal-scaled R (as AdaptiveChannel.information)
RESET = 1e-3          # at a change seen, what was learnt of the old body keeps this weight
PERSIST_S = 0.3       # [s] the residual above the threshold this long is a change (shorter: a bump)
HOLD_AFTER_S = 0.5    # [s] W_hat held after a reset while the new body's rows accumulate
TAU_FAST = 0.2        # [s] the residual's short mean square (the change detector)
ALARM_MAX_S = 3.0     # [s] longest run at the fast memory before the residual's reference is renewed
WARMUP_FAST = 2.0     # the first 2/l_fast seconds run at the fast memory (the reference forms)
# The detector's scalar state: mean squares (fast, reference), steps left at the fast memory, rows seen,
# steps the residual has been above the threshold.
_E2F, _E2S, _FAST_LEFT, _ROWS, _ABOVE = range(5)


class AccelIV:
    """One channel's accelerometer regression (see the module docstring); ``W`` and ``P`` are the
    channel's own arrays (``AdaptiveChannel``), updated in place, so the control law, the excitation
    gate and the published estimates read them as they read the paper's law."""

    def __init__(self, channel, memory=(0.1, 1.2), change_ratio: float = 2.0):
        n = channel.n
        self.channel = channel
        self.r = np.zeros(n)            # the instrument's row: int F_cmd X'
        self.q = np.zeros(n)            # int phi y (the feature rows), int F_cmd y (the instrument's)
        self.X = np.zeros(n)            # the row
        self.N = np.zeros((n - 1, n - 1))       # the features' noise covariance, accumulated as P
        self.N_row = np.zeros((n - 1, n - 1))   # ... of the last row (zero: no compensation)
        self.have_z = False             # False until a first sample (and after a gap)
        g, dt = channel.g, channel.dt
        l_slow, l_fast = memory
        self.par = np.array([dt, math.exp(-l_slow * dt), dt * g.sigma, g.theta_min, g.theta_max,
                             math.exp(-l_fast * dt), 1.0 - math.exp(-dt / TAU_FAST), 1.0 - math.exp(-l_slow * dt),
                             change_ratio, round(ALARM_MAX_S / dt), round(WARMUP_FAST / l_fast / dt), RESET,
                             IV_RIDGE, max(1, round(PERSIST_S / dt))])
        self.det = np.zeros(5)
        self.changes = 0            # alarms raised (a body change seen)
        self._last_excitation = 0.0     # at the last gate check (``recent``)
        self.hold_after = round(HOLD_AFTER_S / dt)
        # W_hat held over the first rows as after a reset: from a car at rest they are mostly noise
        channel.hold(self.hold_after)
        # compile (or load the cache) now, not in the first control step
        _iv_step(self.par, self.det.copy(), self.r.copy(), self.q.copy(), np.zeros((n, n)), channel.W.copy(),
                 self.X.copy(), 0.0, 0.0, True, self.N.copy(), self.N_row.copy())

    def update(self, phi, force: float, command: float, acc: float, noise=None):
        """Absorb the row of this state: the features ``phi`` of the measured state, the lumped ``force``
        applied over the step before it, the ``command`` this controller gave for that step, the measured
        acceleration ``acc``; then step W_hat unless the channel holds it. ``noise``: the expected covariance
        (m x m) of the features' measurement noise in this row (bias compensation), or None."""
        ch = self.channel
        n = ch.n
        X = self.X
        X[:n - 1] = phi
        X[n - 1] = force
        if self.have_z:
            hold = ch.st[_HOLD] > 0.0
            if hold:
                ch.st[_HOLD] -= 1.0
            if noise is not None:
                self.N_row[:, :] = noise
            raised = _iv_step(self.par, self.det, self.r, self.q, ch.P, ch.W, X, command, acc, hold, self.N,
                              self.N_row)
            if raised:
                self.changes += 1
                ch.hold(self.hold_after)
        self.have_z = True

    def recent(self, excitation: float, every: int) -> float:
        """The excitation the rows of the last ``every`` steps brought, on the scale of the fast memory: the
        growth of ``excitation`` (the memory's, AdaptiveChannel.excitation) beyond what the slow forgetting
        left of its last value, over (1 - beta_fast^every). The excitation gate compares this with its
        minimum, as it compares the paper's 0.8 s memory: a flat road is "not excited" as soon, although
        the 10 s memory still knows M."""
        grown = max(0.0, excitation - float(self.par[1]) ** every * self._last_excitation)
        self._last_excitation = excitation
        return float(grown / (1.0 - float(self.par[5]) ** every))

    @property
    def residual_ms(self) -> float:
        """The residual's reference mean square [(m/s^2)^2 or (rad/s^2)^2]: what one row cannot explain."""
        return float(self.det[_E2S])

    @property
    def warming(self) -> bool:
        """True during the first WARMUP_FAST / l_fast seconds of rows."""
        return self.det[_ROWS] <= self.par[10]

    def forget_previous(self):
        """A gap (a rejected or missing state, no accelerometer reading): the next row is dropped."""
        self.have_z = False


@jit.kernel
def _memory(par, det, e):
    """The change detector on the residual e: the forgetting factor of this row, and 1 if an alarm rose."""
    e2 = e * e
    det[_E2F] += par[6] * (e2 - det[_E2F])
    det[_ROWS] += 1.0
    raised = 0
    if det[_ROWS] <= par[10]:           # warm-up: the reference follows, the memory is fast
        det[_E2S] = det[_E2F]
        det[_FAST_LEFT] = 1.0
    elif det[_E2F] < det[_E2S]:         # the reference follows a falling residual at once
        det[_E2S] = det[_E2F]
        det[_FAST_LEFT] = 0.0
    elif det[_FAST_LEFT] > 0.0:         # alarmed: stays fast until the residual is back (or too long)
        det[_FAST_LEFT] -= 1.0
        if det[_E2F] <= par[8] * det[_E2S]:
            det[_FAST_LEFT] = 0.0
        elif det[_FAST_LEFT] <= 0.0:
            det[_E2S] = det[_E2F]
    elif det[_E2F] > par[8] * det[_E2S]:
        det[_ABOVE] += 1.0
        if det[_ABOVE] >= par[13]:      # above the threshold for PERSIST_S: a change, not a bump
            det[_FAST_LEFT] = par[9]
            det[_ABOVE] = 0.0
            raised = 1
    else:
        det[_ABOVE] = 0.0
        det[_E2S] += par[7] * (e2 - det[_E2S])
    return (par[5] if det[_FAST_LEFT] > 0.0 else par[1]), raised


@jit.kernel
def _accumulate(par, r, q, P, X, command, y, beta, raised, N, N_row):
    """Forget (at a change first keep only the weight RESET of the old body) and add the row."""
    n = X.shape[0]
    m = n - 1
    dt = par[0]
    if raised:
        for i in range(n):
            for j in range(n):
                P[i, j] *= par[11]
            r[i] *= par[11]
            q[i] *= par[11]
        for i in range(m):
            for j in range(m):
                N[i, j] *= par[11]
    for i in range(m):
        for j in range(m):
            N[i, j] = beta * N[i, j] + dt * N_row[i, j]
    for i in range(n):
        xi = dt * X[i]
        for j in range(n):
            P[i, j] = beta * P[i, j] + xi * X[j]
        r[i] = beta * r[i] + dt * command * X[i]
    for i in range(m):
        q[i] = beta * q[i] + dt * X[i] * y
    q[m] = beta * q[m] + dt * command * y


@jit.kernel
def _iv_step(par, det, r, q, P, W, X, command, y, hold, N, N_row):
    """The detector; then forget and add the row to P, to the instrument's row r and to q; unless ``hold``,
    the relaxed step of W towards the solution of P's feature rows with the instrument's row. Returns 1 if
    the detector raised an alarm (the old body's P, r, q then keep the weight RESET)."""
    n = W.shape[0]
    m = n - 1
    e = y
    for j in range(n):
        e -= W[j] * X[j]
    beta, raised = _memory(par, det, e)
    _accumulate(par, r, q, P, X, command, y, beta, raised, N, N_row)
    if hold or raised:      # at a reset the estimates are held from this row on (the caller holds the next)
        return raised
    h = par[2]
    d = np.empty(n)
    for i in range(n):
        v = abs(P[i, i]) if i < m else abs(r[m])
        d[i] = 1.0 / math.sqrt(v) if v > 0.0 else 1.0
    A = np.empty((n, n))
    b = np.empty(n)
    for i in range(n):
        acc = q[i]
        for j in range(n):
            rij = (P[i, j] - N[i, j] if j < m else P[i, j]) if i < m else r[j]
            acc -= rij * W[j]
            A[i, j] = d[i] * rij * d[j]
        A[i, i] += par[12]
        b[i] = d[i] * acc
    _solve(A, b)
    f = h / (1.0 + h)
    for i in range(n):
        if not math.isfinite(b[i]):     # a singular system: no step (the estimates stay)
            return raised
    for i in range(n):
        W[i] += f * d[i] * b[i]
    th = W[m]
    if not math.isfinite(th) or th < par[3]:
        W[m] = par[3]
    elif th > par[4]:
        W[m] = par[4]
    return raised
