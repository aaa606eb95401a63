"""The adaptive channel of the paper and the comparison laws (pure Python/numpy, no ROS).

One ``AdaptiveChannel`` is used twice: heave (x1, x2, u_y; theta1 = 1/M) and pitch
(x3, x4, u_phi; theta2 = 1/I). Per step, with W = [w; theta] and Phi = [phi; u]:

  sliding variable     s = Lambda*x + x_dot                                   eq. (9)
  control              u = (-w_hat' phi - k1*s - Lambda*x_dot) / theta_hat     eq. (11)/(25)
  filters              k*s_f' + s_f = s, k*Phi_f' + Phi_f = Phi, k*x2f' + x2f = x_dot   eq. (12)
  P, Q                 P' = -l P + Phi_f Phi_f',  Q' = -l Q + Phi_f ((s - s_f)/k - Lambda*x2f)   eq. (13)
  H                    H = P W_hat - Q                                          eq. (14)

and the laws (Gamma a positive diagonal matrix, sigma > 0):

  proposed             W' = Gamma s Phi - Gamma sigma H                         eq. (15)
  proposed_normalized  W' = Gamma s Phi - sigma (P + delta I)^-1 H   (docs/paper-notes.md: leakage normalised by P)
  gradient             W' = Gamma s Phi                                        eq. (20)
  sigma_modification   W' = Gamma s Phi - Gamma sigma W                        eq. (22)
  e_modification       W' = Gamma (s Phi - sigma |s| W)                        Remark 3
  proposed_iv          instrumental variables on a known probe z that the controller adds to u:
                       P, Q as above, and R' = -l R + z_f Phi_f', q_z' = -l q_z + z_f y (z_f: z
                       through the same filter). theta steps towards the solution of P's feature
                       rows together with R W = q_z (no sensor noise correlates with z), w then
                       takes the proposed_normalized step given theta (``_iv_theta_step``;
                       docs/estimation.md)

Discretisation (step dt, the plant holds u over the step):
  * The filtered derivative (s - s_f)/k with s_f(0) = s(0) is the filtered s_dot. It is
    formed here as the filter applied to d_n = (s_{n+1} - s_n)/dt, which is exactly the
    mean of s_dot over the step; u enters as the value held over the step, x_dot and phi
    as their step means. All three filters share one exact first-order update
    (alpha = exp(-dt/k)), so the filtered identity d_f - Lambda*x2f = W' Phi_f holds up to
    the quadrature error of the step means.
  * Step means (``quadrature``). In closed loop u cancels the suspension force to within
    a few per cent, and 1/M rests on that residual: an error of 1e-4 in a feature's step
    mean is an error of per cents in M. The trapezoid (f_n + f_n+1)/2 is off by
    +dt^2 f''/12, which at the wheel-hop frequencies is that large: on rough roads it
    biased M and I by +2.5 % (proposed_normalized) whatever sigma or k. ``cubic`` (the
    default) takes the mean of the cubic through f_n-1 .. f_n+2,
    (-f_n-1 + 13 f_n + 13 f_n+1 - f_n+2)/24, error O(dt^4 f''''), which brings the bias
    under 0.1 % (docs/estimation.md). The regression of the step [t_n, t_n+1] is then
    available at step n+2 (two steps of delay in the estimator, none in the control);
    ``trapezoid`` keeps the earlier one-step scheme for comparison.
  * P, Q: exact exponential forgetting, P <- exp(-l dt) P + dt Phi_f Phi_f'.
  * The leakage terms are stiff (P's u entry is of order 1e6-1e7 N^2 s) and are taken
    implicitly: e.g. proposed (I + dt sigma Gamma P) W+ = W + dt Gamma (s Phi + sigma Q).
  * theta_hat is projected onto [1/M_max, 1/M_min] (or the inertia bounds) after each
    update, so the control never divides by a vanishing estimate.

Per channel the last four samples (phi, x_dot, s, the force held after each and the probe
in it) are kept in ``hist``, oldest first; a rejected measurement empties it (``forget_previous``).

Two implementations of one step, the same equations: ``backend='numpy'`` (the reference,
vector code as written above) and ``backend='kernel'`` (scalar loops in ``_channel_step``,
compiled by numba through ``suspension_common.jit``, with its own small linear solver).
The default is the kernel when numba is in use, numpy otherwise (the kernel uncompiled is
slower than numpy). Tests hold the two to 1e-9 over closed-loop runs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from suspension_common import jit
from suspension_common.schema import spec

LAWS = ('proposed', 'proposed_normalized', 'gradient', 'sigma_modification', 'e_modification', 'passive',
        'proposed_iv')
# The law ids the kernel dispatches on: the index of each name in LAWS.
PROPOSED, PROPOSED_NORMALIZED, GRADIENT, SIGMA_MODIFICATION, E_MODIFICATION, PASSIVE, PROPOSED_IV = range(len(LAWS))
BACKENDS = ('numpy', 'kernel')
DEFAULT_BACKEND = 'kernel' if jit.BACKEND == 'numba' else 'numpy'

# Flush to zero (see halfcar_sim.plant.FLUSH_BELOW): the filtered regressor decays
# geometrically once the excitation stops and P, Q exponentially; values below these
# bounds are set to zero so that no subnormal float (slow on x86) enters P's products.
FLUSH_PHI = 1e-150      # Phi_f, d_f, x2f: their products stay above 1e-300
FLUSH_PQ = 1e-300       # P, Q

QUADRATURES = ('cubic', 'trapezoid')
# proposed_iv: below this correlation of the instrument with u (both with the features projected
# out) the instrument is taken as weak and theta_hat is held.
IV_MIN_CORRELATION = 0.05
IV_WARMUP = 1.5      # [s] theta_hat held while the instrument has seen less (the probe's longest period)
IV_RIDGE = 1e-10     # regularisation of the unit-diagonal feature block in the instrumented theta step

# Layout of the kernel's parameter vector ``par`` and scalar state ``st``.
_DT, _ALPHA, _BETA, _LAMBDA, _K1, _SIGMA, _DELTA, _TH_MIN, _TH_MAX, _LAW, _QUAD = range(11)
_DF, _X2F, _NH, _HOLD, _ZF, _NIV = range(6)
_HIST = 4          # samples kept for the step means


@dataclass
class ChannelGains:
    """Gains of one channel (SI units); see the module docstring for the symbols."""

    Lambda: float = spec(10.0, description='sliding-surface slope Lambda, eq. (9)', unit='1/s', min=1e-3, max=1e4)
    k1: float = spec(150.0, description='feedback gain (k1 heave, k2 pitch), eq. (11)/(25)', unit='1/s', min=1e-3,
                     max=1e5)
    filter_k: float = spec(0.005, description='filter constant k, eq. (12)', unit='s', min=1e-5, max=10.0)
    quadrature: str = spec('cubic', description='step means of x_dot and the features in the regression',
                           choices=QUADRATURES)
    # forgetting of P and Q, eq. (13): a payload step is found in ~2 s
    l: float = spec(1.2, description='forgetting l of P and Q, eq. (13)', unit='1/s', min=1e-6, max=1e4)
    sigma: float = spec(100.0, description='leakage gain sigma, eq. (15)/(22)', min=1e-9, max=1e9)
    # the diagonal of Gamma, one value per regressor entry (theta last), or one value for all
    Gamma: Sequence[float] = spec(default_factory=lambda: [1.0], min=1e-300, description='diagonal of Gamma (one '
                                  'value per regressor entry, theta last; or one value for all)')
    delta: float = spec(1e-9, description='regularisation delta of (P + delta I)^-1 (proposed_normalized)',
                        min=1e-300, max=1e9)
    theta_min: float = 1.0 / 5000.0   # projection bounds of theta_hat [1/kg] or [1/(kg m^2)] (from the ranges)
    theta_max: float = 1.0 / 500.0

    def validate(self, size: int, name: str = 'channel'):
        for attr in ('Lambda', 'k1', 'filter_k', 'l', 'sigma', 'delta', 'theta_min', 'theta_max'):
            v = getattr(self, attr)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ValueError(f'{name}.{attr} must be a finite number > 0, got {v!r}')
        if self.quadrature not in QUADRATURES:
            raise ValueError(f'{name}.quadrature {self.quadrature!r} is not valid; valid: {", ".join(QUADRATURES)}')
        if self.theta_min >= self.theta_max:
            raise ValueError(f'{name}.theta_min ({self.theta_min}) must be below theta_max ({self.theta_max})')
        g = list(self.Gamma)
        if len(g) not in (1, size):
            raise ValueError(f'{name}.Gamma needs 1 or {size} values, got {len(g)}')
        if not all(isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0 for v in g):
            raise ValueError(f'{name}.Gamma entries must be finite and > 0, got {g}')


class AdaptiveChannel:
    """One channel: sliding variable, control, filters, P/Q/H and the adaptive law."""

    def __init__(self, law: str, n_features: int, gains: ChannelGains, dt: float,
                 w0: Sequence[float], theta0: float, name: str = 'channel', backend: str | None = None):
        if law not in LAWS:
            raise ValueError(f'law {law!r} is not valid; valid laws: {", ".join(LAWS)}')
        backend = DEFAULT_BACKEND if backend is None else backend
        if backend not in BACKENDS:
            raise ValueError(f'backend {backend!r} is not valid; valid backends: {", ".join(BACKENDS)}')
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f'dt must be > 0, got {dt}')
        gains.validate(n_features + 1, name)
        if not gains.theta_min <= theta0 <= gains.theta_max:
            raise ValueError(f'{name}: theta_hat(0) = {theta0} lies outside [{gains.theta_min}, {gains.theta_max}]')
        self.law = law
        self.law_id = LAWS.index(law)       # the id both implementations dispatch on
        self.backend = backend
        self.g = gains
        self.dt = dt
        self.n = n_features + 1
        self.name = name
        w0 = list(w0)
        if len(w0) != n_features:
            raise ValueError(f'{name}: w_hat(0) needs {n_features} values, got {len(w0)}')
        self.W = np.array(w0 + [theta0], dtype=float)    # W_hat = [w_hat; theta_hat]
        gam = np.asarray(gains.Gamma, dtype=float)
        self.Gamma = np.full(self.n, gam[0]) if gam.size == 1 else gam.copy()
        self.alpha = math.exp(-dt / gains.filter_k)      # exact first-order filter step
        self.beta = math.exp(-gains.l * dt)              # exact forgetting of P and Q
        self.P = np.zeros((self.n, self.n))
        self.Q = np.zeros(self.n)
        self.Phi_f = np.zeros(self.n)
        self.iv = np.zeros(self.n + 2)    # proposed_iv: R = int z_f Phi_f', int z_f^2, q_z = int z_f y
        # Scalar state (d_f: filtered s_dot = (s - s_f)/k with s_f(0) = s(0); x2f; samples in
        # hist; hold steps left; z_f; steps the instrument has seen) and the last samples, rows
        # [phi..., x_dot, s, u held after it, the probe in u], oldest first: arrays the kernel
        # updates in place.
        self.st = np.zeros(6)
        self.hist = np.zeros((_HIST, n_features + 4))
        self.par = np.array([dt, self.alpha, self.beta, gains.Lambda, gains.k1, gains.sigma, gains.delta,
                             gains.theta_min, gains.theta_max, float(self.law_id),
                             float(QUADRATURES.index(gains.quadrature))])
        self._eye = np.eye(self.n)
        if backend == 'kernel':    # compile (or load the cache) now, not in the first control step
            _channel_step(self.par.copy(), np.zeros(6), self.W.copy(), self.P.copy(), self.Q.copy(),
                          self.Phi_f.copy(), self.Gamma.copy(), self.hist.copy(), self.iv.copy(),
                          (0.0,) * n_features, 0.0, 0.0, (0.0,) * n_features, 0.0, 0.0)

    # -- estimates and state --------------------------------------------------------------
    @property
    def theta_hat(self) -> float:
        return float(self.W[-1])

    @property
    def w_hat(self) -> np.ndarray:
        return self.W[:-1]

    @property
    def hold_steps(self) -> int:
        """Steps left during which W_hat is held (P and Q still accumulate)."""
        return int(self.st[_HOLD])

    @property
    def applied_previous(self) -> float | None:
        """The lumped force [N or N m] the regression takes as applied over the last step."""
        nh = int(self.st[_NH])
        return float(self.hist[nh - 1, -2]) if nh else None

    def hold(self, steps: int):
        """Hold W_hat for at least ``steps`` more steps (P and Q still accumulate)."""
        self.st[_HOLD] = max(self.st[_HOLD], float(steps))

    def min_eigenvalue_P(self) -> float:
        return float(np.linalg.eigvalsh(self.P)[0])

    def information(self) -> float:
        """What P knows of theta alone: the Schur complement P_tt - P_tw P_ww^+ P_wt [force^2 s].

        It is the curvature of the filtered least-squares cost in the theta direction once the
        weights have taken their best values, so 1/information scales the variance of theta's
        estimate. The smallest eigenvalue of P is no measure of it (the cubic-spring directions
        keep that near zero always). Computed on P scaled to a unit diagonal and regularised by
        1e-10: a direction P sees less than that adds nothing, as with a pseudo-inverse, at a
        quarter of its cost (one solve, no eigendecomposition).
        """
        if self.backend == 'kernel':
            return float(_information_kernel(self.P))
        d = np.sqrt(np.diag(self.P))
        if d[-1] == 0.0:
            return 0.0
        keep = d > 0.0
        Pk = self.P[np.ix_(keep, keep)] / np.outer(d[keep], d[keep])
        Pk[np.diag_indices_from(Pk)] += 1e-10
        e = np.zeros(len(Pk))
        e[-1] = 1.0
        return float(d[-1] ** 2 / np.linalg.solve(Pk, e)[-1])

    def excitation(self) -> float:
        """theta_hat^2 times ``information``: the filtered body acceleration [(m/s^2)^2 s] (heave;
        (rad/s^2)^2 s pitch) through which P sees theta, comparable across vehicles."""
        return self.information() * self.theta_hat ** 2

    def reset_estimates(self, w: Sequence[float], theta: float, hold_steps: int = 0):
        """Start from given estimates (a warm restart); hold them for ``hold_steps`` steps.

        P and Q start empty, so for a while the leakage knows nothing and the gradient term
        alone would move W_hat; holding it until P and Q have seen some excitation keeps a
        resumed estimate where it was.
        """
        self.W = np.array(list(w) + [theta], dtype=float)
        self._project()
        self.st[_HOLD] = int(hold_steps)

    # -- one step -------------------------------------------------------------------------
    def sliding(self, x: float, x_dot: float) -> float:
        return self.g.Lambda * x + x_dot      # eq. (9)

    def step(self, s: float, x_dot: float, phi: Sequence[float], control=None) -> float:
        """Absorb this step's measurement (``update``), then return u for it (``control``).

        ``phi``: the regressor's features, a tuple of floats (the type the kernel is
        compiled for at construction; another type would compile again on first use).
        ``control``: (s, x_dot, phi) for the control law when it sees other (filtered) states
        than the regression; None: the same.

        The caller passes the lumped force finally commanded to ``remember`` (after the
        actuator clip), which closes the regression interval of the next step.
        """
        s_c, x_dot_c, phi_c = (s, x_dot, phi) if control is None else control
        if self.backend == 'kernel':
            return _channel_step(self.par, self.st, self.W, self.P, self.Q, self.Phi_f, self.Gamma,
                                 self.hist, self.iv, phi, s, x_dot, phi_c, s_c, x_dot_c)
        self.update(s, x_dot, phi)
        u = self.control(s_c, x_dot_c, np.asarray(phi_c))
        self.hist[int(self.st[_NH]) - 1, -2] = u
        return u

    def control_only(self, s: float, x_dot: float, phi: Sequence[float], control=None) -> float:
        """u of eq. (11)/(25) with W_hat as an external estimator (estimator.AccelIV) left it: no regression
        of this channel's own (its samples are dropped, so a return to its law starts a new interval)."""
        self.st[_NH] = 0.0
        s_c, x_dot_c, phi_c = (s, x_dot, phi) if control is None else control
        return self.control(s_c, x_dot_c, np.asarray(phi_c))

    def control(self, s: float, x_dot: float, phi: np.ndarray) -> float:
        """u of eq. (11)/(25) with the current estimates (numpy reference)."""
        if self.law_id == PASSIVE:
            return 0.0
        return float((-(self.W[:-1] @ phi) - self.g.k1 * s - self.g.Lambda * x_dot) / self.W[-1])

    def update(self, s: float, x_dot: float, phi: np.ndarray):
        """Take this step's sample into ``hist``; absorb the regression of the newest complete
        step interval (the last one, or the one before with cubic step means; numpy reference)."""
        st, h, m = self.st, self.hist, self.n - 1
        nh = int(st[_NH])
        if nh == _HIST:
            h[:-1] = h[1:]
            nh -= 1
        h[nh, :m] = phi
        h[nh, m:] = x_dot, s, 0.0, 0.0
        st[_NH] = nh = nh + 1
        cubic = self.g.quadrature == 'cubic'
        if nh < (_HIST if cubic else 2) or self.law_id == PASSIVE:
            return
        if cubic:       # the interval between rows 1 and 2
            r0, r1 = h[1], h[2]
            mean = (13.0 * (r0 + r1) - h[0] - h[3]) / 24.0
        else:           # between the last two rows
            r0, r1 = h[nh - 2], h[nh - 1]
            mean = 0.5 * (r0 + r1)
        dt, a = self.dt, self.alpha
        d = (r1[m + 1] - r0[m + 1]) / dt             # mean of s_dot over the step
        Phi_mean = np.empty(self.n)
        Phi_mean[:-1] = mean[:m]
        Phi_mean[-1] = r0[m + 2]                     # u held over the step
        self.Phi_f = _flushed(a * self.Phi_f + (1.0 - a) * Phi_mean, FLUSH_PHI)
        st[_DF] = _flushed(a * st[_DF] + (1.0 - a) * d, FLUSH_PHI)
        st[_X2F] = _flushed(a * st[_X2F] + (1.0 - a) * mean[m], FLUSH_PHI)
        y = st[_DF] - self.g.Lambda * st[_X2F]    # = W' Phi_f (+ filtered NN error)
        self.P = _flushed(self.beta * self.P + dt * np.outer(self.Phi_f, self.Phi_f), FLUSH_PQ)
        self.Q = _flushed(self.beta * self.Q + dt * self.Phi_f * y, FLUSH_PQ)
        if self.law_id == PROPOSED_IV:       # the probe held over the step, filtered: the instrument z_f
            st[_ZF] = zf = _flushed(a * st[_ZF] + (1.0 - a) * r0[m + 3], FLUSH_PHI)
            iv, n = self.iv, self.n
            iv[:n] = _flushed(self.beta * iv[:n] + dt * zf * self.Phi_f, FLUSH_PQ)
            iv[n] = _flushed(self.beta * iv[n] + dt * zf * zf, FLUSH_PQ)
            iv[n + 1] = _flushed(self.beta * iv[n + 1] + dt * zf * y, FLUSH_PQ)
            st[_NIV] += 1.0
        if st[_HOLD] > 0:
            st[_HOLD] -= 1
            return
        self._adapt(0.5 * (r0[m + 1] + r1[m + 1]), Phi_mean)

    def _adapt(self, s: float, Phi: np.ndarray):
        g, dt, W, G = self.g, self.dt, self.W, self.Gamma
        grad = dt * G * (s * Phi)
        law = self.law_id
        if law == GRADIENT:
            W = W + grad
        elif law == SIGMA_MODIFICATION:
            W = (W + grad) / (1.0 + dt * g.sigma * G)
        elif law == E_MODIFICATION:
            W = (W + grad) / (1.0 + dt * g.sigma * abs(s) * G)
        elif law == PROPOSED:
            A = self._eye + (dt * g.sigma) * (G[:, None] * self.P)
            W = np.linalg.solve(A, W + grad + (dt * g.sigma) * G * self.Q)
        elif law == PROPOSED_NORMALIZED:
            Pd = self.P + g.delta * self._eye
            A = Pd + (dt * g.sigma) * self.P
            W = np.linalg.solve(A, Pd @ (W + grad) + (dt * g.sigma) * self.Q)
        elif law == PROPOSED_IV:     # theta by the instrument, then w as proposed_normalized given theta
            h, m = dt * g.sigma, self.n - 1
            theta = W[m] + (grad[m] + h * self._iv_theta_step()) / (1.0 + h)
            A, Ad = self.P[:m, :m], self.P[:m, :m] + g.delta * np.eye(m)
            w = np.linalg.solve(Ad + h * A, Ad @ (W[:m] + grad[:m]) + h * (self.Q[:m] - self.P[:m, m] * theta))
            W = np.append(w, theta)
        self.W = W
        self._project()

    def _iv_theta_step(self) -> float:
        """proposed_iv: the step of theta_hat to the solution of the feature rows of P W = Q together
        with the instrument's row R W = q_z (R = int z_f Phi_f', q_z = int z_f y, forgotten like P, Q).

        With A = P_ww, b = P_wt, c = R_w, d = R_t and the residuals r_w = Q_w - P_w W,
        r_z = q_z - R W: d_theta = (r_z - c' A^-1 r_w) / S, S = d - c' A^-1 b. A^-1 is taken on A
        scaled to a unit diagonal plus IV_RIDGE (a direction the features hardly see adds nothing,
        as in ``information``). The instrument is weak (0: theta held) while |S| / sqrt(S_uu S_zz)
        < IV_MIN_CORRELATION, S_uu and S_zz the same complements of u and z, and for the first
        IV_WARMUP seconds.
        """
        n, m = self.n, self.n - 1
        P, iv, W = self.P, self.iv, self.W
        if self.st[_NIV] * self.dt < IV_WARMUP:
            return 0.0
        dg = np.sqrt(np.diag(P)[:m])
        dg[dg == 0.0] = 1.0
        A = P[:m, :m] / np.outer(dg, dg) + IV_RIDGE * np.eye(m)
        r_w, b, c = (self.Q[:m] - P[:m] @ W) / dg, P[:m, m] / dg, iv[:m] / dg
        x = np.linalg.solve(A, np.column_stack((r_w, b, c)))
        S = iv[m] - c @ x[:, 1]
        S_uu = P[m, m] - b @ x[:, 1]
        S_zz = iv[n] - c @ x[:, 2]
        if not (S_uu > 0.0 and S_zz > 0.0 and abs(S) >= IV_MIN_CORRELATION * math.sqrt(S_uu * S_zz)):
            return 0.0
        return (iv[n + 1] - iv[:n] @ W - c @ x[:, 0]) / S

    def _project(self):
        th = self.W[-1]
        if not math.isfinite(th) or th < self.g.theta_min:
            self.W[-1] = self.g.theta_min
        elif th > self.g.theta_max:
            self.W[-1] = self.g.theta_max

    def remember(self, u_applied: float, probe: float = 0.0):
        """The lumped force finally commanded for this step (after the clip), and the known probe
        it contains (the instrument of ``proposed_iv``)."""
        nh = int(self.st[_NH])
        if nh:
            self.hist[nh - 1, -2] = u_applied
            self.hist[nh - 1, -1] = probe

    def use_applied(self, u_applied: float):
        """The force really applied over the last step replaces the one remembered (force sensors)."""
        nh = int(self.st[_NH])
        if nh:
            self.hist[nh - 1, -2] = u_applied

    def forget_previous(self):
        """Break the regression chain (after a rejected measurement): the samples are dropped."""
        self.st[_NH] = 0.0


def _flushed(v, tiny):
    """v with every entry of magnitude below ``tiny`` set to zero (numpy reference)."""
    if np.ndim(v) == 0:
        return v if abs(v) >= tiny else 0.0
    return np.where(np.abs(v) < tiny, 0.0, v)


# --- the kernel: the same step as scalar loops (numba-compilable) ----------------------------

@jit.kernel
def _ftz(v, tiny):
    return v if (v >= tiny or v <= -tiny) else 0.0


@jit.kernel
def _solve(A, b):
    """Solve A x = b in place (x returned in b) by Gaussian elimination with partial pivoting."""
    n = b.shape[0]
    for k in range(n):
        p = k
        best = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > best:
                best = abs(A[i, k])
                p = i
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
            b[k], b[p] = b[p], b[k]
        piv = A[k, k]
        for i in range(k + 1, n):
            f = A[i, k] / piv
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
                b[i] -= f * b[k]
    for k in range(n - 1, -1, -1):
        acc = b[k]
        for j in range(k + 1, n):
            acc -= A[k, j] * b[j]
        b[k] = acc / A[k, k]


@jit.kernel(fastmath={'reassoc', 'contract'})
def _solve_spd(A, b):
    """Solve A x = b in place (x in b) for a symmetric positive definite A: Cholesky on A scaled to a
    unit diagonal (half the work of ``_solve``); if a pivot is not positive (A singular to rounding),
    Gaussian elimination with partial pivoting on the unscaled A instead (which overwrites A; the Cholesky
    only reads it)."""
    n = b.shape[0]
    d = np.empty(n)
    L = np.empty((n, n))
    ok = True
    for i in range(n):
        if not A[i, i] > 0.0:
            ok = False
            break
        d[i] = 1.0 / math.sqrt(A[i, i])
    if ok:
        for j in range(n):
            acc = A[j, j] * d[j] * d[j]
            for k in range(j):
                acc -= L[j, k] * L[j, k]
            if not acc > 0.0:
                ok = False
                break
            ljj = math.sqrt(acc)
            L[j, j] = ljj
            for i in range(j + 1, n):
                acc = A[i, j] * d[i] * d[j]
                for k in range(j):
                    acc -= L[i, k] * L[j, k]
                L[i, j] = acc / ljj
    if not ok:
        _solve(A, b)
        return
    y = np.empty(n)
    for i in range(n):          # L y = D b
        acc = b[i] * d[i]
        for k in range(i):
            acc -= L[i, k] * y[k]
        y[i] = acc / L[i, i]
    for i in range(n - 1, -1, -1):      # L' z = y, x = D z
        acc = y[i]
        for k in range(i + 1, n):
            acc -= L[k, i] * y[k]
        y[i] = acc / L[i, i]
    for i in range(n):
        b[i] = y[i] * d[i]


@jit.kernel
def _information_kernel(P):
    """``AdaptiveChannel.information`` as loops (P scaled to a unit diagonal, ridge 1e-10, one SPD solve)."""
    n = P.shape[0]
    if not P[n - 1, n - 1] > 0.0:
        return 0.0
    idx = np.empty(n, dtype=np.int64)
    m = 0
    for i in range(n):
        if P[i, i] > 0.0:
            idx[m] = i
            m += 1
    d = np.empty(m)
    for i in range(m):
        d[i] = math.sqrt(P[idx[i], idx[i]])
    A = np.empty((m, m))
    e = np.zeros(m)
    for i in range(m):
        for j in range(m):
            A[i, j] = P[idx[i], idx[j]] / (d[i] * d[j])
        A[i, i] += 1e-10
    e[m - 1] = 1.0
    _solve_spd(A, e)
    return d[m - 1] * d[m - 1] / e[m - 1]


@jit.kernel
def _iv_theta_kernel(par, st, W, P, Q, iv):
    """``AdaptiveChannel._iv_theta_step`` as loops."""
    n = W.shape[0]
    m = n - 1
    if st[_NIV] * par[_DT] < IV_WARMUP:
        return 0.0
    dg = np.empty(m)
    for i in range(m):
        dg[i] = math.sqrt(P[i, i]) if P[i, i] > 0.0 else 1.0
    v = np.empty((3, m))            # r_w, b, c scaled; then A^-1 of each
    for i in range(m):
        acc = Q[i]
        for j in range(n):
            acc -= P[i, j] * W[j]
        v[0, i] = acc / dg[i]
        v[1, i] = P[i, m] / dg[i]
        v[2, i] = iv[i] / dg[i]
    x = np.empty((3, m))
    for k in range(3):
        A = np.empty((m, m))
        for i in range(m):
            for j in range(m):
                A[i, j] = P[i, j] / (dg[i] * dg[j])
            A[i, i] += IV_RIDGE
            x[k, i] = v[k, i]
        _solve(A, x[k])
    S, S_uu, S_zz, cx = iv[m], P[m, m], iv[n], 0.0
    for i in range(m):
        S -= v[2, i] * x[1, i]
        S_uu -= v[1, i] * x[1, i]
        S_zz -= v[2, i] * x[2, i]
        cx += v[2, i] * x[0, i]
    if not (S_uu > 0.0 and S_zz > 0.0 and abs(S) >= IV_MIN_CORRELATION * math.sqrt(S_uu * S_zz)):
        return 0.0
    r_z = iv[n + 1]
    for j in range(n):
        r_z -= iv[j] * W[j]
    return (r_z - cx) / S


@jit.kernel
def _adapt_iv(par, st, W, P, Q, G, iv, s, Phi):
    """proposed_iv: theta by the instrument, then w as proposed_normalized given theta."""
    n = W.shape[0]
    dt, sig = par[_DT], par[_SIGMA]
    m = n - 1
    h = dt * sig
    theta = W[m] + (dt * G[m] * (s * Phi[m]) + h * _iv_theta_kernel(par, st, W, P, Q, iv)) / (1.0 + h)
    A = np.empty((m, m))
    rhs = np.empty(m)
    delta = par[_DELTA]
    for i in range(m):
        acc = 0.0
        for j in range(m):
            A[i, j] = P[i, j] + h * P[i, j]
            acc += P[i, j] * (W[j] + dt * G[j] * (s * Phi[j]))
        A[i, i] += delta
        rhs[i] = acc + delta * (W[i] + dt * G[i] * (s * Phi[i])) + h * (Q[i] - P[i, m] * theta)
    _solve(A, rhs)
    for i in range(m):
        W[i] = rhs[i]
    W[m] = theta


@jit.kernel
def _adapt_solve(law, par, W, P, Q, G, s, Phi):
    """proposed and proposed_normalized: the implicit leakage step, a linear solve."""
    n = W.shape[0]
    dt, sig = par[_DT], par[_SIGMA]
    A = np.empty((n, n))
    rhs = np.empty(n)
    if law == PROPOSED:         # (I + dt sigma Gamma P) W+ = W + grad + dt sigma Gamma Q
        for i in range(n):
            for j in range(n):
                A[i, j] = (dt * sig) * (G[i] * P[i, j])
            A[i, i] += 1.0
            rhs[i] = W[i] + dt * G[i] * (s * Phi[i]) + (dt * sig) * G[i] * Q[i]
    else:           # (Pd + dt sigma P) W+ = Pd (W + grad) + dt sigma Q, Pd = P + delta I
        delta = par[_DELTA]
        v = np.empty(n)
        for j in range(n):
            v[j] = W[j] + dt * G[j] * (s * Phi[j])
        for i in range(n):
            acc = 0.0
            for j in range(n):
                A[i, j] = P[i, j] + (dt * sig) * P[i, j]
                acc += P[i, j] * v[j]
            A[i, i] += delta
            rhs[i] = acc + delta * v[i] + (dt * sig) * Q[i]
    if law == PROPOSED:
        _solve(A, rhs)          # I + dt sigma Gamma P is not symmetric
    else:
        _solve_spd(A, rhs)      # P + delta I + dt sigma P: symmetric positive definite
    for i in range(n):
        W[i] = rhs[i]


@jit.kernel
def _adapt_kernel(law, par, st, W, P, Q, G, iv, s, Phi):
    """W_hat update of the law (index into LAWS), leakage implicit, then the projection of theta."""
    n = W.shape[0]
    dt, sig = par[_DT], par[_SIGMA]
    if law == PROPOSED_IV:          # theta by the instrument, then w as proposed_normalized given theta
        _adapt_iv(par, st, W, P, Q, G, iv, s, Phi)
    elif law == PROPOSED or law == PROPOSED_NORMALIZED:     # a linear solve
        _adapt_solve(law, par, W, P, Q, G, s, Phi)
    else:
        for i in range(n):
            w = W[i] + dt * G[i] * (s * Phi[i])
            if law == SIGMA_MODIFICATION:
                w = w / (1.0 + dt * sig * G[i])
            elif law == E_MODIFICATION:
                w = w / (1.0 + dt * sig * abs(s) * G[i])
            W[i] = w                # GRADIENT: no leakage
    th = W[n - 1]
    if not math.isfinite(th) or th < par[_TH_MIN]:
        W[n - 1] = par[_TH_MIN]
    elif th > par[_TH_MAX]:
        W[n - 1] = par[_TH_MAX]


@jit.kernel
def _iv_accumulate(par, st, iv, Phi_f, z, y):
    """proposed_iv: filter the probe z held over the step (the instrument z_f); forget and add to R, int z_f^2, q_z."""
    n = Phi_f.shape[0]
    a, beta, dt = par[_ALPHA], par[_BETA], par[_DT]
    zf = _ftz(a * st[_ZF] + (1.0 - a) * z, FLUSH_PHI)
    st[_ZF] = zf
    for i in range(n):
        iv[i] = _ftz(beta * iv[i] + dt * zf * Phi_f[i], FLUSH_PQ)
    iv[n] = _ftz(beta * iv[n] + dt * zf * zf, FLUSH_PQ)
    iv[n + 1] = _ftz(beta * iv[n + 1] + dt * zf * y, FLUSH_PQ)
    st[_NIV] += 1.0


@jit.kernel
def _push_history(st, hist, phi, s, x_dot, m):
    """Sample (phi, x_dot, s) into the newest row of hist (the oldest dropped when full); the rows held."""
    cols = m + 4
    nh = int(st[_NH])
    if nh == _HIST:
        for r in range(_HIST - 1):
            for j in range(cols):
                hist[r, j] = hist[r + 1, j]
        nh -= 1
    for j in range(m):
        hist[nh, j] = phi[j]
    hist[nh, m] = x_dot
    hist[nh, m + 1] = s
    hist[nh, m + 2] = hist[nh, m + 3] = 0.0      # u and the probe: set after the control
    nh += 1
    st[_NH] = nh
    return nh


@jit.kernel
def _regress(law, par, st, W, P, Q, Phi_f, G, hist, iv, i0, cubic):
    """The newest complete step interval (from row i0) into the filters, P, Q and the adaptive law."""
    n = W.shape[0]
    m = n - 1
    Lam = par[_LAMBDA]
    dt, a, beta = par[_DT], par[_ALPHA], par[_BETA]
    Phi_mean = np.empty(n)
    for i in range(m + 1):      # the step means of phi and (in slot m) of x_dot
        if cubic:
            Phi_mean[i] = (13.0 * (hist[1, i] + hist[2, i]) - hist[0, i] - hist[3, i]) / 24.0
        else:
            Phi_mean[i] = 0.5 * (hist[i0, i] + hist[i0 + 1, i])
    xd_mean = Phi_mean[m]
    Phi_mean[m] = hist[i0, m + 2]
    s0 = hist[i0, m + 1]
    s1 = hist[i0 + 1, m + 1]
    d = (s1 - s0) / dt
    for i in range(n):
        Phi_f[i] = _ftz(a * Phi_f[i] + (1.0 - a) * Phi_mean[i], FLUSH_PHI)
    st[_DF] = _ftz(a * st[_DF] + (1.0 - a) * d, FLUSH_PHI)
    st[_X2F] = _ftz(a * st[_X2F] + (1.0 - a) * xd_mean, FLUSH_PHI)
    y = st[_DF] - Lam * st[_X2F]
    for i in range(n):
        for j in range(n):
            P[i, j] = _ftz(beta * P[i, j] + dt * (Phi_f[i] * Phi_f[j]), FLUSH_PQ)
        Q[i] = _ftz(beta * Q[i] + dt * Phi_f[i] * y, FLUSH_PQ)
    if law == PROPOSED_IV:
        _iv_accumulate(par, st, iv, Phi_f, hist[i0, m + 3], y)
    if st[_HOLD] > 0.0:
        st[_HOLD] -= 1.0
    else:
        _adapt_kernel(law, par, st, W, P, Q, G, iv, 0.5 * (s0 + s1), Phi_mean)


@jit.kernel
def _channel_step(par, st, W, P, Q, Phi_f, G, hist, iv, phi, s, x_dot, phi_c, s_c, x_dot_c):
    """``AdaptiveChannel.step`` in one call: sample (phi, s, x_dot) into hist, update on the newest
    complete step interval, then u from (phi_c, s_c, x_dot_c)."""
    n = W.shape[0]
    m = n - 1
    law = int(par[_LAW])
    passive = law == PASSIVE
    Lam = par[_LAMBDA]
    nh = _push_history(st, hist, phi, s, x_dot, m)
    cubic = par[_QUAD] == 0.0
    if not passive and nh >= (_HIST if cubic else 2):
        _regress(law, par, st, W, P, Q, Phi_f, G, hist, iv, 1 if cubic else nh - 2, cubic)
    u = acc = 0.0
    if not passive:
        for i in range(m):
            acc += W[i] * phi_c[i]
        u = (-acc - par[_K1] * s_c - Lam * x_dot_c) / W[m]
    hist[nh - 1, m + 2] = u
    return u
