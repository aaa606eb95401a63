#!/usr/bin/env python3
"""Where measurement noise biases the estimate: batch least-squares fits of the regression on one run.

The controller runs with its estimates frozen at the truth (so every fit sees the same data), under
a sensor noise level; the discrete identity of each channel (the estimator's own: cubic step means,
the step difference of s, the u held over the step) is then fitted by batch least squares, both sides
low-passed (4th-order Butterworth, zero phase), with the left-hand side y and the features phi taken
from the measured or from the true states. Printed: the M and I errors of each fit [%].

    python scripts/tools/noise_diagnosis.py [--noise 0,1,3] [--cutoffs 20,5,2] [--duration 20]

Read: with true y and phi the noisy run is fitted exactly (the noise-driven force is an excitation);
with measured ones the bias is large; comparing the mixed columns says which side carries it.
"""
from __future__ import annotations

import argparse

import numpy as np
from adaptive_suspension_controller.controller import ControllerConfig, SuspensionController
from adaptive_suspension_controller.regressors import PiecewiseRegressor
from halfcar_sim.noise import SensorNoise
from halfcar_sim.plant import HalfCar, HalfCarParams
from halfcar_sim.stepper import COMMAND_FRESH, PlantStepper
from road_profile_publisher.config import build_road
from road_profile_publisher.sampler import RoadSampler
from scipy.signal import butter, sosfiltfilt

WHITE = (1e-4, 1e-3, 1e-4, 1e-3, 1e-4, 1e-3, 1e-4, 1e-3)
ROAD = {'type': 'iso8608', 'iso_class': 'C', 'speed': 60.0 / 3.6, 'seed': 7}
X0 = (0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0)


def collect(scale: float, duration: float, seed: int = 1):
    """True states, measured states and applied forces of one run with frozen, true estimates."""
    p = HalfCarParams()
    ctrl = SuspensionController(ControllerConfig(backend='numpy'))
    w1, w2 = PiecewiseRegressor.true_weights(p)
    n = int(round(duration * 1000))
    ctrl.heave.reset_estimates(list(w1), 1.0 / p.M, hold_steps=n + 10)
    ctrl.pitch.reset_estimates(list(w2), 1.0 / p.I, hold_steps=n + 10)
    noise = SensorNoise([scale * v for v in WHITE], seed=seed) if scale > 0 else None
    st = PlantStepper(HalfCar(p), 1000.0, X0, noise)
    road = RoadSampler(build_road(ROAD), st.dt_ns)
    X, Y, U = np.empty((n, 8)), np.empty((n, 8)), np.empty((n, 2))
    for k in range(n):
        y = st.measured()
        out = ctrl.step(y, st.measured_forces())
        rec = st.advance(out.u1, out.u2, COMMAND_FRESH, road.wheels(k), road.wheels(k + 1))
        X[k], Y[k], U[k] = rec.state, y, (rec.u1, rec.u2)
    return p, X, Y, U


def cubic_means(f):
    """Step means over [t_k, t_k+1] from the cubic through f_k-1 .. f_k+2 (trapezoid at the ends)."""
    m = 0.5 * (f[:-1] + f[1:])
    m[1:-1] = (13.0 * (f[1:-2] + f[2:-1]) - f[:-3] - f[3:]) / 24.0
    return m


def fit(p, Sy, Sphi, U, cutoff, lam=10.0):
    """(M error, I error) [%] of the batch fit with y from states Sy and the features from Sphi."""
    reg = PiecewiseRegressor(p.a, p.b)
    ph = np.array([np.concatenate(reg(tuple(x))) for x in Sphi])
    n, m = len(Sy) - 1, reg.size
    sos = butter(4, cutoff, fs=1000.0, output='sos')
    lumped = (U[:n, 0] + U[:n, 1], p.a * U[:n, 0] - p.b * U[:n, 1])
    out = []
    for ch, (ix, iv) in enumerate(((0, 1), (2, 3))):
        s = lam * Sy[:, ix] + Sy[:, iv]
        y = np.diff(s) / 1e-3 - lam * cubic_means(Sy[:, iv])
        A = sosfiltfilt(sos, np.c_[lumped[ch], cubic_means(ph[:, ch * m:(ch + 1) * m])], axis=0)[1000:-2]
        theta = np.linalg.lstsq(A, sosfiltfilt(sos, y)[1000:-2], rcond=None)[0][0]
        out.append(100.0 * (1.0 / theta / (p.M, p.I)[ch] - 1.0))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--noise', default='0,1,3', help='multiples of the typical white sensor noise')
    ap.add_argument('--cutoffs', default='20,5,2', help='low-pass cut-offs of the fits [Hz]')
    ap.add_argument('--duration', type=float, default=20.0)
    args = ap.parse_args(argv)
    print('ISO 8608 class C at 60 km/h, Table 2 body; errors of M / I [%]\n')
    print('| noise | cut-off [Hz] | y, phi true | y, phi measured | y true, phi measured | y measured, phi true |')
    print('|---|---:|---:|---:|---:|---:|')
    for scale in (float(v) for v in args.noise.split(',')):
        p, X, Y, U = collect(scale, args.duration)
        for fc in (float(v) for v in args.cutoffs.split(',')):
            cells = [fit(p, X, X, U, fc), fit(p, Y, Y, U, fc), fit(p, X, Y, U, fc), fit(p, Y, X, U, fc)]
            print(f'| {scale:g}x | {fc:g} | ' + ' | '.join(f'{a:+.2f} / {b:+.2f}' for a, b in cells) + ' |',
                  flush=True)


if __name__ == '__main__':
    main()
