"""ISO 2631-1:1997 frequency weightings Wk (vertical) and We (rotational), Annex A (pure).

Each weighting is the product of a band limitation (second-order Butterworth high pass at
f1 and low pass at f2), an acceleration-velocity transition and an upward step:

  H_h(p) = 1 / (1 + sqrt(2) w1/p + (w1/p)^2)
  H_l(p) = 1 / (1 + sqrt(2) p/w2 + (p/w2)^2)
  H_t(p) = (1 + p/w3) / (1 + p/(Q4 w4) + (p/w4)^2)
  H_s(p) = (1 + p/(Q5 w5) + (p/w5)^2) / (1 + p/(Q6 w6) + (p/w6)^2) * (w5/w6)^2

with w_i = 2 pi f_i and the constants of Annex A, Table A.1 (We has no upward step).
Time-domain filtering uses the bilinear transform with pre-warping at 1 Hz.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import signal

# Table A.1: f1, f2, f3, f4, Q4, f5, Q5, f6, Q6 [Hz or 1]
PARAMETERS = {
    'Wk': dict(f1=0.4, f2=100.0, f3=12.5, f4=12.5, Q4=0.63, f5=2.37, Q5=0.91, f6=3.35, Q6=0.91),
    'We': dict(f1=0.4, f2=100.0, f3=1.0, f4=1.0, Q4=0.63, f5=None, Q5=None, f6=None, Q6=None),
}


def analog(weighting: str):
    """(numerator, denominator) polynomial coefficients in p of the weighting, highest first."""
    try:
        c = PARAMETERS[weighting]
    except KeyError:
        raise ValueError(f'weighting {weighting!r} is not valid; valid: {", ".join(PARAMETERS)}') from None
    w1, w2, w3, w4 = (2 * math.pi * c[k] for k in ('f1', 'f2', 'f3', 'f4'))
    # H_h = p^2 / (p^2 + sqrt2 w1 p + w1^2); H_l = w2^2 / (p^2 + sqrt2 w2 p + w2^2)
    num = np.polymul([1.0, 0.0, 0.0], [w2 * w2])
    den = np.polymul([1.0, math.sqrt(2) * w1, w1 * w1], [1.0, math.sqrt(2) * w2, w2 * w2])
    # H_t = (w4^2/w3) (p + w3) / (p^2 + w4/Q4 p + w4^2)
    num = np.polymul(num, [w4 * w4 / w3, w4 * w4])
    den = np.polymul(den, [1.0, w4 / c['Q4'], w4 * w4])
    if c['f5'] is not None:
        w5, w6 = 2 * math.pi * c['f5'], 2 * math.pi * c['f6']
        # H_s = (w6^2/w5^2)(p^2 + w5/Q5 p + w5^2)/(p^2 + w6/Q6 p + w6^2) * (w5/w6)^2
        num = np.polymul(num, [1.0, w5 / c['Q5'], w5 * w5])
        den = np.polymul(den, [1.0, w6 / c['Q6'], w6 * w6])
    return num, den


def magnitude(weighting: str, f) -> np.ndarray:
    """|W(j 2 pi f)| at frequencies f [Hz]."""
    num, den = analog(weighting)
    p = 2j * math.pi * np.asarray(f, dtype=float)
    return np.abs(np.polyval(num, p) / np.polyval(den, p))


def weight(x, fs: float, weighting: str) -> np.ndarray:
    """The weighted signal of x sampled at fs [Hz] (bilinear transform, pre-warped at 1 Hz)."""
    num, den = analog(weighting)
    b, a = _bilinear(num, den, fs)
    return signal.lfilter(b, a, np.asarray(x, dtype=float))


def _bilinear(num, den, fs):
    # Pre-warp so the digital filter matches the analog one exactly at 1 Hz.
    f0 = 1.0
    k = 2 * math.pi * f0 / math.tan(math.pi * f0 / fs)
    return signal.bilinear(num, den, fs=k / 2.0)


def weighted_rms(x, fs: float, weighting: str) -> float:
    y = weight(x, fs, weighting)
    return float(np.sqrt(np.mean(y * y))) if y.size else 0.0
