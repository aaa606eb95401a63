"""NN regressors phi_1(Z_1), phi_2(Z_2) of the heave and pitch channels (pure, no ROS).

A regressor maps the measured state x = [x1..x8] to the feature vectors of both channels,
so that theta1*(-F_df - F_dr - F_sf - F_sr) ~ w1' phi1 (eq. 10) and
theta2*(-a(F_df + F_sf) + b(F_dr + F_sr)) ~ w2' phi2 (eq. 25).

``paper``      exactly as printed in the simulation section (lever arms 1.2 and 1.5, one
               damper feature per wheel, phi_24 with the printed x4 coefficient of 1);
               the lumped force is then not exactly linear in the weights (biased).
``piecewise``  built with the configured a, b and separate extension/compression damper
               features: the lumped force of eq. (31) is exactly w' phi.
"""
from __future__ import annotations

import math
from typing import Sequence

from suspension_common.vehicle import PHI, PHI_DOT, TABLE2, Y_2_DOT, Y_C_DOT, deflections


class PaperRegressor:
    name = 'paper'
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
    name = 'piecewise'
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

    @staticmethod
    def true_weights(p):
        """Weights that make w' phi equal the lumped forces of eq. (31) exactly."""
        w = (-p.b_e, -p.b_c, -p.b_e, -p.b_c, -p.k_f1, -p.k_nf1, -p.k_r1, -p.k_nr1)
        return tuple(v / p.M for v in w), tuple(v / p.I for v in w)


REGRESSORS = {'paper': PaperRegressor, 'piecewise': PiecewiseRegressor}


def make_regressor(name: str, a: float, b: float):
    try:
        return REGRESSORS[name](a, b)
    except KeyError:
        raise ValueError(f'regressor {name!r} is not valid; valid regressors: {", ".join(REGRESSORS)}') from None
