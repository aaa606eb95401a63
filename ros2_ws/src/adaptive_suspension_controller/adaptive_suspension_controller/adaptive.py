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
  proposed_normalized  W' = Gamma s Phi - sigma (P + delta I)^-1 H   (NOTES.md: leakage normalised by P)
  gradient             W' = Gamma s Phi                                        eq. (20)
  sigma_modification   W' = Gamma s Phi - Gamma sigma W                        eq. (22)
  e_modification       W' = Gamma (s Phi - sigma |s| W)                        Remark 3

Discretisation (step dt, the plant holds u over the step):
  * The filtered derivative (s - s_f)/k with s_f(0) = s(0) is the filtered s_dot. It is
    formed here as the filter applied to d_n = (s_{n+1} - s_n)/dt, which is exactly the
    mean of s_dot over the step; x_dot and phi enter the filters as their trapezoidal step
    means, u as the value held. All three filters share one exact first-order update
    (alpha = exp(-dt/k)), so the filtered identity d_f - Lambda*x2f = W' Phi_f holds up to
    the trapezoidal error of the smooth signals. The regression of step n is therefore
    available at step n+1 (a delay of one step in the estimator, none in the control).
  * P, Q: exact exponential forgetting, P <- exp(-l dt) P + dt Phi_f Phi_f'.
  * The leakage terms are stiff (P's u entry is of order 1e6-1e7 N^2 s) and are taken
    implicitly: e.g. proposed (I + dt sigma Gamma P) W+ = W + dt Gamma (s Phi + sigma Q).
  * theta_hat is projected onto [1/M_max, 1/M_min] (or the inertia bounds) after each
    update, so the control never divides by a vanishing estimate.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

LAWS = ('proposed', 'proposed_normalized', 'gradient', 'sigma_modification', 'e_modification', 'passive')


@dataclass
class ChannelGains:
    """Gains of one channel (SI units); see the module docstring for the symbols."""

    Lambda: float = 10.0         # [1/s] sliding-surface slope, eq. (9)
    k1: float = 150.0            # [1/s] feedback gain k1 (k2 for pitch), eq. (11)
    filter_k: float = 0.005      # [s] filter constant k, eq. (12)
    l: float = 1.0               # [1/s] forgetting of P and Q, eq. (13)
    sigma: float = 100.0         # leakage gain sigma, eq. (15)/(22)
    Gamma: Sequence[float] = field(default_factory=lambda: [1.0])  # diagonal of Gamma (one value: all)
    delta: float = 1e-9          # regularisation of (P + delta I)^-1, proposed_normalized
    theta_min: float = 1.0 / 5000.0   # projection bounds of theta_hat [1/kg] or [1/(kg m^2)]
    theta_max: float = 1.0 / 500.0

    def validate(self, size: int, name: str = 'channel'):
        for attr in ('Lambda', 'k1', 'filter_k', 'l', 'sigma', 'delta', 'theta_min', 'theta_max'):
            v = getattr(self, attr)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ValueError(f'{name}.{attr} must be a finite number > 0, got {v!r}')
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
                 w0: Sequence[float], theta0: float, name: str = 'channel'):
        if law not in LAWS:
            raise ValueError(f'law {law!r} is not valid; valid laws: {", ".join(LAWS)}')
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f'dt must be > 0, got {dt}')
        gains.validate(n_features + 1, name)
        if not gains.theta_min <= theta0 <= gains.theta_max:
            raise ValueError(f'{name}: theta_hat(0) = {theta0} lies outside [{gains.theta_min}, {gains.theta_max}]')
        self.law = law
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
        self.d_f = 0.0        # filtered s_dot = (s - s_f)/k with s_f(0) = s(0)
        self.x2f = 0.0
        self._prev = None     # (s, x_dot, phi, u_applied) of the previous step
        self._eye = np.eye(self.n)
        self.hold_steps = 0   # steps left during which W_hat is held (P, Q still accumulate)

    # -- estimates --------------------------------------------------------------------
    @property
    def theta_hat(self) -> float:
        return float(self.W[-1])

    @property
    def w_hat(self) -> np.ndarray:
        return self.W[:-1]

    def H(self) -> np.ndarray:
        """The leakage vector H = P W_hat - Q, eq. (14)."""
        return self.P @ self.W - self.Q

    def min_eigenvalue_P(self) -> float:
        return float(np.linalg.eigvalsh(self.P)[0])

    def reset_estimates(self, w: Sequence[float], theta: float, hold_steps: int = 0):
        """Start from given estimates (a warm restart); hold them for ``hold_steps`` steps.

        P and Q start empty, so for a while the leakage knows nothing and the gradient term
        alone would move W_hat; holding it until P and Q have seen some excitation keeps a
        resumed estimate where it was.
        """
        self.W = np.array(list(w) + [theta], dtype=float)
        self._project()
        self.hold_steps = int(hold_steps)

    # -- one step -----------------------------------------------------------------------
    def sliding(self, x: float, x_dot: float) -> float:
        return self.g.Lambda * x + x_dot      # eq. (9)

    def control(self, s: float, x_dot: float, phi: np.ndarray) -> float:
        """u of eq. (11)/(25) with the current estimates."""
        if self.law == 'passive':
            return 0.0
        return (-(self.W[:-1] @ phi) - self.g.k1 * s - self.g.Lambda * x_dot) / self.W[-1]

    def update(self, s: float, x_dot: float, phi: np.ndarray):
        """Absorb the measurement of this step (the regression of the previous step)."""
        prev = self._prev
        if prev is None or self.law == 'passive':
            return
        s0, xd0, phi0, u0 = prev
        dt, a = self.dt, self.alpha
        d = (s - s0) / dt                          # mean of s_dot over the step
        Phi_mean = np.empty(self.n)
        Phi_mean[:-1] = 0.5 * (phi0 + phi)
        Phi_mean[-1] = u0
        self.Phi_f = a * self.Phi_f + (1.0 - a) * Phi_mean
        self.d_f = a * self.d_f + (1.0 - a) * d
        self.x2f = a * self.x2f + (1.0 - a) * 0.5 * (xd0 + x_dot)
        y = self.d_f - self.g.Lambda * self.x2f   # = W' Phi_f (+ filtered NN error)
        self.P = self.beta * self.P + dt * np.outer(self.Phi_f, self.Phi_f)
        self.Q = self.beta * self.Q + dt * self.Phi_f * y
        if self.hold_steps > 0:
            self.hold_steps -= 1
            return
        self._adapt(0.5 * (s0 + s), Phi_mean)

    def _adapt(self, s: float, Phi: np.ndarray):
        g, dt, W, G = self.g, self.dt, self.W, self.Gamma
        grad = dt * G * (s * Phi)
        law = self.law
        if law == 'gradient':
            W = W + grad
        elif law == 'sigma_modification':
            W = (W + grad) / (1.0 + dt * g.sigma * G)
        elif law == 'e_modification':
            W = (W + grad) / (1.0 + dt * g.sigma * abs(s) * G)
        elif law == 'proposed':
            A = self._eye + (dt * g.sigma) * (G[:, None] * self.P)
            W = np.linalg.solve(A, W + grad + (dt * g.sigma) * G * self.Q)
        elif law == 'proposed_normalized':
            Pd = self.P + g.delta * self._eye
            A = Pd + (dt * g.sigma) * self.P
            W = np.linalg.solve(A, Pd @ (W + grad) + (dt * g.sigma) * self.Q)
        self.W = W
        self._project()

    def _project(self):
        th = self.W[-1]
        if not math.isfinite(th) or th < self.g.theta_min:
            self.W[-1] = self.g.theta_min
        elif th > self.g.theta_max:
            self.W[-1] = self.g.theta_max

    def remember(self, s: float, x_dot: float, phi: np.ndarray, u_applied: float):
        self._prev = (s, x_dot, phi, u_applied)

    def use_applied(self, u_applied: float):
        """The force really applied over the last step replaces the one remembered (force sensors)."""
        if self._prev is not None:
            self._prev = self._prev[:3] + (u_applied,)

    def forget_previous(self):
        """Break the regression chain (after a rejected measurement)."""
        self._prev = None
