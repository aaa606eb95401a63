"""Sensor noise on the measured state (pure, seeded, deterministic per step)."""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np


class SensorNoise:
    """Measured state = true state + Gaussian noise per state + a sinusoid on x2.

    The sinusoid is the paper's Fig. 10 "high-frequency sinusoid" on the vertical body
    velocity x2 (amplitude [m/s], frequency [Hz]; the paper gives neither). The Gaussian
    standard deviations are per state in the state's unit; the stream is reproducible from
    the seed, one draw of eight values per step.
    """

    def __init__(self, sigma: Sequence[float] = (0.0,) * 8, sine_amplitude: float = 0.0,
                 sine_frequency: float = 50.0, seed: int = 0):
        sigma = [float(s) for s in sigma]
        if len(sigma) != 8 or any(not (math.isfinite(s) and s >= 0.0) for s in sigma):
            raise ValueError(f'noise sigma must be 8 finite values >= 0, got {sigma}')
        if not (math.isfinite(sine_amplitude) and sine_amplitude >= 0.0):
            raise ValueError(f'noise sine_amplitude must be >= 0, got {sine_amplitude}')
        if not (math.isfinite(sine_frequency) and sine_frequency > 0.0):
            raise ValueError(f'noise sine_frequency must be > 0, got {sine_frequency}')
        self.sigma = np.array(sigma)
        self.sine_amplitude = float(sine_amplitude)
        self.sine_frequency = float(sine_frequency)
        self._gauss = bool(np.any(self.sigma > 0.0))
        self._rng = np.random.default_rng(seed)

    @property
    def active(self) -> bool:
        return self._gauss or self.sine_amplitude > 0.0

    def measure(self, x: Sequence[float], t: float) -> tuple:
        """The measured state at time t [s] for the true state x."""
        y = list(x)
        if self._gauss:
            y = [xi + ni for xi, ni in zip(y, (self._rng.standard_normal(8) * self.sigma).tolist())]
        if self.sine_amplitude > 0.0:
            y[1] += self.sine_amplitude * math.sin(2.0 * math.pi * self.sine_frequency * t)
        return tuple(y)
