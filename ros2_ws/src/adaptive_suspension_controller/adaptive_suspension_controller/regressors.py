"""NN regressors phi_1(Z_1), phi_2(Z_2) of the heave and pitch channels (pure, no ROS).

A regressor maps the measured state x = [x1..x8] to the feature vectors of both channels,
so that theta1*(-F_df - F_dr - F_sf - F_sr) ~ w1' phi1 (eq. 10) and
theta2*(-a(F_df + F_sf) + b(F_dr + F_sr)) ~ w2' phi2 (eq. 25).

``paper``      exactly as printed in the simulation section (lever arms 1.2 and 1.5, one
               damper feature per wheel, phi_24 with the printed x4 coefficient of 1);
               the lumped force is then not exactly linear in the weights (biased).
``piecewise``  built with the configured a, b and separate extension/compression damper
               features: the lumped force of eq. (31) is exactly w' phi.
``nn``         a generic basis that knows only which signals drive the suspension forces (each
               axle's deflection and deflection rate, eq. (7) with the configured a, b) and their
               ranges, not the forms: per axle, linear B-spline ("hat") functions of the deflection
               and of the rate on knots graded towards zero (``NNBasis``). Their span is every
               continuous piecewise-linear spring and damper curve through (0, 0) on those knots,
               continued linearly beyond the range: the curves of a real car, its bump stops and
               anything else that is a function of an axle's deflection plus one of its rate, to
               within the knots' resolution. The lumped force is then w' phi up to the
               approximation error epsilon of Lemma 1.
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from suspension_common.schema import spec
from suspension_common.vehicle import PHI, PHI_DOT, TABLE2, Y_2_DOT, Y_C_DOT, deflections


def _phi(v: float) -> float:
    """The standard normal distribution function."""
    return 0.5 * math.erfc(-v / math.sqrt(2.0))


def z_covariance(sigma: Sequence[float], a: float, b: float) -> np.ndarray:
    """The covariance (4 x 4) of the noise on z = (dy_f, dy_r, dy_f_dot, dy_r_dot), eq. (7) at small pitch,
    from independent white noise of standard deviations ``sigma`` on the eight measured states."""
    s2 = np.asarray(sigma, dtype=float) ** 2
    S = np.zeros((4, 4))
    S[0, 0] = s2[0] + a * a * s2[2] + s2[4]
    S[1, 1] = s2[0] + b * b * s2[2] + s2[6]
    S[0, 1] = S[1, 0] = s2[0] - a * b * s2[2]
    S[2, 2] = s2[1] + a * a * s2[3] + s2[5]
    S[3, 3] = s2[1] + b * b * s2[3] + s2[7]
    S[2, 3] = S[3, 2] = s2[1] - a * b * s2[3]
    return S


class PaperRegressor:
    name = label = 'paper'      # label: what the estimates message names (resume refuses another)
    size = 6
    labels1 = ('phi11 damper f', 'phi12 damper r', 'phi13 spring f', 'phi14 spring f^3',
               'phi15 spring r', 'phi16 spring r^3')
    labels2 = ('phi21', 'phi22', 'phi23', 'phi24', 'phi25', 'phi26')

    def __init__(self, a: float = TABLE2.a, b: float = TABLE2.b):
        pass    # the printed regressor ignores the configured geometry on purpose

    def __call__(self, x: Sequence[float]):
        df, dr, vf, vr = deflections(x, 1.2, 1.5)     # eq. (7) with the printed lever arms
        phi1 = (vf, vr, df, df ** 3, dr, dr ** 3)
        # phi_24 as printed: the rear rate with a lever arm of 1 on x4
        phi24 = x[Y_C_DOT] - x[PHI_DOT] * math.cos(x[PHI]) - x[Y_2_DOT]
        phi2 = (1.2 * vf, 1.2 * df, 1.2 * df ** 3, 1.5 * phi24, 1.5 * dr, 1.5 * dr ** 3)
        return phi1, phi2

    @staticmethod
    def true_weights(p):
        """The weights the paper states (w11 = w12 = -b_e/M, ...; w22 is -k_f1/I, printed 1500/750)."""
        M, I = p.M, p.I
        w1 = (-p.b_e / M, -p.b_e / M, -p.k_f1 / M, -p.k_nf1 / M, -p.k_r1 / M, -p.k_nr1 / M)
        w2 = (-p.b_e / I, -p.k_f1 / I, -p.k_nf1 / I, p.b_e / I, p.k_r1 / I, p.k_nr1 / I)
        return w1, w2


class PiecewiseRegressor:
    name = label = 'piecewise'
    size = 8
    labels1 = ('damper f ext', 'damper f comp', 'damper r ext', 'damper r comp',
               'spring f', 'spring f^3', 'spring r', 'spring r^3')
    labels2 = labels1

    def __init__(self, a: float = TABLE2.a, b: float = TABLE2.b):
        self.a = float(a)
        self.b = float(b)

    def __call__(self, x: Sequence[float]):
        a, b = self.a, self.b
        df, dr, vf, vr = deflections(x, a, b)     # eq. (7)
        vfe, vfc = (vf, 0.0) if vf > 0.0 else (0.0, vf)
        vre, vrc = (vr, 0.0) if vr > 0.0 else (0.0, vr)
        df3, dr3 = df * df * df, dr * dr * dr
        phi1 = (vfe, vfc, vre, vrc, df, df3, dr, dr3)
        phi2 = (a * vfe, a * vfc, -b * vre, -b * vrc, a * df, a * df3, -b * dr, -b * dr3)
        return phi1, phi2

    def feature_jacobians(self, x: Sequence[float], sz: Sequence[float]):
        """(J1, J2): the features' expected slopes (m x 4) w.r.t. z = (dy_f, dy_r, dy_f_dot, dy_r_dot) under
        measurement noise of standard deviations ``sz`` (> 0) on z: the split damper features' slope is the
        chance Phi(v / s_v) that the rate is of their sign; the springs' 1 and 3 d^2."""
        a, b = self.a, self.b
        df, dr, vf, vr = deflections(x, a, b)
        pf, pr = _phi(vf / sz[2]), _phi(vr / sz[3])
        J1 = np.zeros((8, 4))
        J1[0, 2], J1[1, 2], J1[2, 3], J1[3, 3] = pf, 1.0 - pf, pr, 1.0 - pr
        J1[4, 0], J1[5, 0], J1[6, 1], J1[7, 1] = 1.0, 3.0 * df * df, 1.0, 3.0 * dr * dr
        return J1, J1 * self._lever

    @property
    def _lever(self):
        a, b = self.a, self.b
        return np.array([a, a, -b, -b, a, a, -b, -b])[:, None]

    @staticmethod
    def true_weights(p):
        """Weights that make w' phi equal the lumped forces of eq. (31) exactly."""
        w = (-p.b_e, -p.b_c, -p.b_e, -p.b_c, -p.k_f1, -p.k_nf1, -p.k_r1, -p.k_nr1)
        return tuple(v / p.M for v in w), tuple(v / p.I for v in w)


@dataclass
class NNBasis:
    """The ``nn`` regressor's basis (a group of ``ControllerConfig``, parameters ``nn.*``): per axle,
    ``deflection_size`` hat functions on each side of zero over +-``deflection_range`` and
    ``rate_size`` over +-``rate_range``, the i-th knot of a side at range * (i/size)^grading."""

    deflection_range: float = spec(0.1, unit='m', min=1e-4, max=1.0, description='nn: deflections the basis '
                                   'spans, +-value (the travel); beyond it the outermost pieces continue linearly')
    deflection_size: int = spec(4, min=1, max=16, description='nn: hat functions of the deflection on each side '
                                'of zero, per axle')
    deflection_grading: float = spec(1.0, min=1.0, max=4.0, description='nn: knot i of size at range*(i/size)^'
                                     'grading (1: even; more: finer near zero)')
    rate_range: float = spec(2.0, unit='m/s', min=1e-3, max=50.0, description='nn: deflection rates the basis '
                             'spans, +-value; beyond it the outermost pieces continue linearly')
    rate_size: int = spec(8, min=1, max=16, description='nn: hat functions of the deflection rate on each side of '
                          'zero, per axle')
    rate_grading: float = spec(3.0, min=1.0, max=4.0, description='nn: knot i of size at range*(i/size)^grading '
                               '(1: even; more: finer near zero)')

    def knots(self, which: str) -> tuple:
        """The positive knots (k_1 .. k_size) of 'deflection' or 'rate' [m or m/s]; the negative side mirrors them."""
        r, n, g = ((self.deflection_range, self.deflection_size, self.deflection_grading) if which == 'deflection'
                   else (self.rate_range, self.rate_size, self.rate_grading))
        return tuple(r * (i / n) ** g for i in range(1, n + 1))

    @property
    def per_axle(self) -> int:
        return 2 * (self.deflection_size + self.rate_size)


def hat_features(x: float, knots: Sequence[float], out: list, at: int, out2: list | None = None, scale: float = 1.0):
    """The 2*len(knots) hat functions of x written into out[at:] (and times ``scale`` into out2[at:]): the
    negative side's (knot -k_size first ... -k_1), then the positive side's (k_1 ... k_size). Hat j is 1 at
    its knot and falls linearly to 0 at its neighbours (0 is a knot without a function: every function is
    0 there); beyond the outermost knot the last piece continues linearly. At most two are non-zero; the
    others are left as they are (zeros)."""
    n = len(knots)
    v = x if x >= 0.0 else -x
    i = bisect.bisect_right(knots, v)       # knots[i-1] <= v < knots[i]
    if i >= n:
        i = n - 1                           # the last piece, continued
    lo = knots[i - 1] if i > 0 else 0.0
    t = (v - lo) / (knots[i] - lo)
    j, step = (at + n + i, -1) if x >= 0.0 else (at + n - 1 - i, 1)
    out[j] = t
    if out2 is not None:
        out2[j] = scale * t
    if i > 0:
        out[j + step] = 1.0 - t
        if out2 is not None:
            out2[j + step] = scale * (1.0 - t)


class NNRegressor:
    """The generic basis (module docstring): per axle [hats of the deflection, hats of the rate], front
    then rear; phi2 the same with the lever arms a (front) and -b (rear), as eq. (25) weighs the forces."""

    name = 'nn'

    def __init__(self, a: float = TABLE2.a, b: float = TABLE2.b, basis: NNBasis | None = None):
        self.a = float(a)
        self.b = float(b)
        self.basis = basis if basis is not None else NNBasis()
        self.kd = self.basis.knots('deflection')
        self.kv = self.basis.knots('rate')
        nd, nv = 2 * len(self.kd), 2 * len(self.kv)
        self.axle = nd + nv
        self.size = 2 * self.axle
        self._zeros = [0.0] * self.size
        self.labels1 = tuple(f'{axle} {sig} {k:+.4g}' for axle in ('front', 'rear')
                             for sig, ks in (('spring', self.kd), ('damper', self.kv))
                             for k in [-v for v in reversed(ks)] + list(ks))
        self.labels2 = self.labels1
        g = self.basis
        # The estimates message's name: weights of another basis (same count, other knots) are refused on resume.
        self.label = (f'nn d{g.deflection_size}x{g.deflection_range:g}^{g.deflection_grading:g} '
                      f'r{g.rate_size}x{g.rate_range:g}^{g.rate_grading:g}')

    def __call__(self, x: Sequence[float]):
        df, dr, vf, vr = deflections(x, self.a, self.b)     # eq. (7)
        phi1, phi2 = list(self._zeros), list(self._zeros)
        nd, ax, a, mb = 2 * len(self.kd), self.axle, self.a, -self.b
        hat_features(df, self.kd, phi1, 0, phi2, a)
        hat_features(vf, self.kv, phi1, nd, phi2, a)
        hat_features(dr, self.kd, phi1, ax, phi2, mb)
        hat_features(vr, self.kv, phi1, ax + nd, phi2, mb)
        return tuple(phi1), tuple(phi2)

    def feature_jacobians(self, x: Sequence[float], sz: Sequence[float]):
        """(J1, J2): the hats' slopes (m x 4) w.r.t. z = (dy_f, dy_r, dy_f_dot, dy_r_dot), each the central
        difference over +-sz (the noise's own scale: the mean slope over the values the noise reaches)."""
        z = deflections(x, self.a, self.b)
        nd, ax = 2 * len(self.kd), self.axle
        J1 = np.zeros((self.size, 4))
        for col, (at, knots) in enumerate(((0, self.kd), (ax, self.kd), (nd, self.kv), (ax + nd, self.kv))):
            h = sz[col]
            hi, lo = [0.0] * (2 * len(knots)), [0.0] * (2 * len(knots))
            hat_features(z[col] + h, knots, hi, 0)
            hat_features(z[col] - h, knots, lo, 0)
            J1[at:at + len(hi), col] = (np.array(hi) - np.array(lo)) / (2.0 * h)
        lever = np.where(np.arange(self.size) < ax, self.a, -self.b)[:, None]
        return J1, J1 * lever

    def axle_force(self, w: Sequence[float], theta: float, axle: str, which: str, values: Sequence[float]) -> list:
        """The learned curve: the force [N] that a channel's weights w (theta its estimate) give the
        ``axle``'s ('front', 'rear') spring (``which`` 'deflection') or damper ('rate') at each of
        ``values`` [m or m/s]. The lumped force w' phi / theta is -(F_f + F_r) in heave and
        -(a F_f - b F_r) in pitch, and phi2 carries the lever arms, so in either channel
        F = -sum_j w_j h_j / theta over that axle's hats h_j (unscaled)."""
        ks = self.kd if which == 'deflection' else self.kv
        start = (0 if axle == 'front' else self.axle) + (0 if which == 'deflection' else 2 * len(self.kd))
        part = list(w[start:start + 2 * len(ks)])
        out = []
        for v in values:
            h = [0.0] * len(part)
            hat_features(float(v), ks, h, 0)
            out.append(-sum(wj * hj for wj, hj in zip(part, h)) / theta)
        return out


REGRESSORS = {'paper': PaperRegressor, 'piecewise': PiecewiseRegressor, 'nn': NNRegressor}


def make_regressor(name: str, a: float, b: float, nn: NNBasis | None = None):
    if name == 'nn':
        return NNRegressor(a, b, nn)
    try:
        return REGRESSORS[name](a, b)
    except KeyError:
        raise ValueError(f'regressor {name!r} is not valid; valid regressors: {", ".join(REGRESSORS)}') from None
