"""The sensor model: what the controller measures of the true state (pure, seeded, deterministic).

Per state i (x1..x8, in the state's unit), the measured value at step k is

    y_i = Q_i( scale_i * x_i(k - delay) + bias_i + sigma_i * N(0, 1) [+ the Fig. 10 sinusoid on x2] )

with Q_i rounding to a multiple of ``quantum_i`` (0: no quantisation) and ``delay`` whole steps
(the first ``delay`` steps measure the initial state). The sinusoid is the paper's Fig. 10
"high-frequency sinusoid" on the vertical body velocity x2 (amplitude [m/s], frequency [Hz]; the
paper gives neither), evaluated at the time of the sample measured.

Besides the state, the model measures the forces the actuators applied over the last step
(force sensors: + ``force_sigma`` [N] white noise each) and, when ``accelerometers`` is set, the
body's heave [m/s^2] and pitch [rad/s^2] accelerations at t_k (with the force held until t_k,
the same delay, + ``accel_sigma`` white noise). Each of the three streams has its own random
generator, derived from ``seed``: the state noise is the same whatever the other two do.
"""
from __future__ import annotations

import math
from collections import deque
from typing import Sequence

import numpy as np

# Every key of the sensor model: (name, default, description, unit, min, max). The scenario's
# ``noise:`` mapping takes these keys, the plant node the parameters ``noise_<key>``.
FIELDS = (
    ('sigma', [0.0] * 8, 'white measurement noise per state x1..x8 (standard deviation, state units)', 'SI',
     None, None),
    ('bias', [0.0] * 8, 'constant offset per measured state', 'SI', None, None),
    ('scale', [1.0] * 8, 'gain per measured state (1: exact; 1.05: reads 5 % high)', '', None, None),
    ('quantum', [0.0] * 8, 'quantisation step per measured state (0: none)', 'SI', None, None),
    ('delay', 0, 'measurement delay in whole steps', 'steps', 0, 1000),
    ('sine_amplitude', 0.0, 'sinusoid added to measured y_c_dot (Fig. 10)', 'm/s', 0.0, 10.0),
    ('sine_frequency', 50.0, 'frequency of that sinusoid', 'Hz', 0.01, 10000.0),
    ('seed', 0, 'seed of the random streams', '', 0, 2**31 - 1),
    ('force_sigma', 0.0, 'white noise on each measured actuator force', 'N', 0.0, 1e6),
    ('accelerometers', False, 'measure the body heave and pitch accelerations (HalfCarState.heave_accel, '
     'pitch_accel)', '', None, None),
    ('accel_sigma', [0.0, 0.0], 'white noise of the heave [m/s^2] and pitch [rad/s^2] accelerometers', 'SI',
     None, None),
)
DEFAULTS = {f[0]: f[1] for f in FIELDS}


def _vector(name: str, v, n: int, lo: float, default: float, strict: bool = False) -> np.ndarray:
    v = [default] * n if v is None else [float(e) for e in v]
    if len(v) != n or any(not math.isfinite(e) or e < lo or (strict and e == lo) for e in v):
        rel = '>' if strict else '>='
        raise ValueError(f'noise {name} must be {n} finite values {rel} {lo:g}, got {v}')
    return np.array(v)


class SensorNoise:
    """Measured state, measured forces and (optional) body accelerations from the true ones."""

    def __init__(self, sigma: Sequence[float] = (0.0,) * 8, sine_amplitude: float = 0.0,
                 sine_frequency: float = 50.0, seed: int = 0, bias: Sequence[float] | None = None,
                 scale: Sequence[float] | None = None, quantum: Sequence[float] | None = None,
                 delay: int = 0, force_sigma: float = 0.0, accelerometers: bool = False,
                 accel_sigma: Sequence[float] = (0.0, 0.0)):
        self.sigma = _vector('sigma', sigma, 8, 0.0, 0.0)
        self.bias = _vector('bias', bias, 8, -math.inf, 0.0)
        self.scale = _vector('scale', scale, 8, 0.0, 1.0, strict=True)
        self.quantum = _vector('quantum', quantum, 8, 0.0, 0.0)
        self.accel_sigma = _vector('accel_sigma', accel_sigma, 2, 0.0, 0.0)
        if not (math.isfinite(sine_amplitude) and sine_amplitude >= 0.0):
            raise ValueError(f'noise sine_amplitude must be >= 0, got {sine_amplitude}')
        if not (math.isfinite(sine_frequency) and sine_frequency > 0.0):
            raise ValueError(f'noise sine_frequency must be > 0, got {sine_frequency}')
        if isinstance(delay, bool) or not isinstance(delay, int) or delay < 0:
            raise ValueError(f'noise delay must be a whole number of steps >= 0, got {delay!r}')
        if not (math.isfinite(force_sigma) and force_sigma >= 0.0):
            raise ValueError(f'noise force_sigma must be >= 0 N, got {force_sigma}')
        self.sine_amplitude = float(sine_amplitude)
        self.sine_frequency = float(sine_frequency)
        self.delay = int(delay)
        self.force_sigma = float(force_sigma)
        self.accelerometers = bool(accelerometers)
        self._gauss = bool(np.any(self.sigma > 0.0))
        self._static = bool(np.any(self.bias != 0.0) or np.any(self.scale != 1.0) or np.any(self.quantum > 0.0))
        self._rng = np.random.default_rng(seed)          # the state noise: as before the model grew
        self._rng_force = np.random.default_rng([seed, 1])
        self._rng_accel = np.random.default_rng([seed, 2])
        self._past: deque = deque(maxlen=self.delay + 1)  # (t, x, accel) of the last delay + 1 steps

    @classmethod
    def from_mapping(cls, m) -> 'SensorNoise':
        """From a mapping with keys of ``FIELDS`` (missing: the default); unknown keys are refused."""
        unknown = sorted(set(m) - set(DEFAULTS))
        if unknown:
            raise ValueError(f'unknown noise key(s) {unknown}; valid: {sorted(DEFAULTS)}')
        return cls(**{**DEFAULTS, **m})

    @property
    def active(self) -> bool:
        """Whether the measured state differs from the true one at all."""
        return self._gauss or self._static or self.sine_amplitude > 0.0 or self.delay > 0

    def measure(self, x: Sequence[float], t: float, accel: Sequence[float] | None = None) -> tuple:
        """The measured state at time t [s] for the true state x (call once per step, in order).

        ``accel`` (heave, pitch), the true body accelerations at t, is kept for ``accelerations``.
        """
        self._past.append((t, tuple(x), accel))
        t_m, x_m, _ = self._past[0]
        y = list(x_m)
        if self._static:
            y = [s * v + b for v, s, b in zip(y, self.scale.tolist(), self.bias.tolist())]
        if self._gauss:
            y = [xi + ni for xi, ni in zip(y, (self._rng.standard_normal(8) * self.sigma).tolist())]
        if self.sine_amplitude > 0.0:
            y[1] += self.sine_amplitude * math.sin(2.0 * math.pi * self.sine_frequency * t_m)
        if self._static:
            y = [round(v / q) * q if q > 0.0 else v for v, q in zip(y, self.quantum.tolist())]
        return tuple(y)

    def forces(self, u: Sequence[float]) -> tuple:
        """The measured actuator forces (u1, u2) [N] for the applied ones."""
        if self.force_sigma == 0.0:
            return tuple(u)
        n = self._rng_force.standard_normal(2) * self.force_sigma
        return (u[0] + float(n[0]), u[1] + float(n[1]))

    def accelerations(self) -> tuple | None:
        """Measured (heave, pitch) accelerations of the sample ``measure`` returned last, or None."""
        if not self.accelerometers or not self._past or self._past[0][2] is None:
            return None
        a = self._past[0][2]
        n = self._rng_accel.standard_normal(2) * self.accel_sigma
        return (a[0] + float(n[0]), a[1] + float(n[1]))
