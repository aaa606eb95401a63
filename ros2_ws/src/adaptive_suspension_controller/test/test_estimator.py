"""The accelerometer estimator (estimator.AccelIV) on synthetic rows with known answers."""
import math

import numpy as np
import pytest
from adaptive_suspension_controller.adaptive import AdaptiveChannel, ChannelGains
from adaptive_suspension_controller.estimator import AccelIV

DT = 1e-3


def make(n_features=3, theta0=1.0 / 1200.0, memory=(0.1, 1.2)):
    g = ChannelGains(sigma=100.0, Gamma=[1.0], theta_min=1.0 / 5000.0, theta_max=1.0 / 500.0)
    ch = AdaptiveChannel('proposed_normalized', n_features, g, DT, [0.0] * n_features, theta0, 'test', 'kernel')
    return ch, AccelIV(ch, memory)


def rows(rng, k, w, theta, force_sigma=0.0, acc_sigma=0.0):
    """Features (three smooth signals), the true force, its measured value and the acceleration."""
    t = np.arange(k) * DT
    phi = np.column_stack([np.sin(2 * np.pi * 1.3 * t), np.cos(2 * np.pi * 2.9 * t), np.sin(2 * np.pi * 7.1 * t) ** 3])
    force = 800.0 * np.sin(2 * np.pi * 0.9 * t + 0.4) + 300.0 * rng.standard_normal(k)
    acc = phi @ w + theta * force + acc_sigma * rng.standard_normal(k)
    return phi, force, force + force_sigma * rng.standard_normal(k), acc


def feed(est, phi, force, measured, acc):
    for p, c, f, a in zip(phi, force, measured, acc):
        est.update(tuple(p), f, c, a)


def test_exact_rows_give_the_true_weights():
    """Noise-free rows y = w' phi + theta F: W_hat reaches [w; theta] (the analytic answer) to 1e-7."""
    w, theta = np.array([-2.0, 0.7, 0.3]), 1.0 / 1590.0
    ch, est = make()
    phi, force, _, acc = rows(np.random.default_rng(1), 8000, w, theta)
    feed(est, phi, force, force, acc)
    np.testing.assert_allclose(ch.W, np.append(w, theta), rtol=1e-7)
    assert est.changes == 0


def test_force_sensor_noise_does_not_bias_theta():
    """Force sensors with 300 N of white noise: the command as theta's instrument keeps 1/theta_hat within
    1 % of the truth; least squares on the same measured rows is attenuated by var(F) / (var(F) + s^2), the
    errors-in-variables factor (computed from the data), to within 2 % of it."""
    w, theta, s = np.array([-2.0, 0.7, 0.3]), 1.0 / 1590.0, 300.0
    rng = np.random.default_rng(2)
    ch, est = make()
    phi, force, measured, acc = rows(rng, 20000, w, theta, force_sigma=s, acc_sigma=0.02)
    feed(est, phi, force, measured, acc)
    assert 1.0 / ch.theta_hat == pytest.approx(1590.0, rel=0.01)
    ls = np.linalg.lstsq(np.column_stack([phi, measured]), acc, rcond=None)[0][-1]
    resid = force - phi @ np.linalg.lstsq(phi, force, rcond=None)[0]      # F's part the features do not explain
    attenuation = np.var(resid) / (np.var(resid) + s ** 2)
    assert ls / theta == pytest.approx(attenuation, rel=0.02)
    assert attenuation < 0.85       # least squares at least 15 % off


def test_a_body_change_is_seen_once_and_followed():
    """theta -16 % and the weights with it at 10 s (a payload), 0.02 m/s^2 accelerometer noise: no alarm in
    the first 10 s, one after the change, and 1/theta_hat within 1 % of the new body 2 s after it; with the
    detector off (change ratio 1e6) the 10 s memory is still 5 % off then."""
    w, theta = np.array([-2.0, 0.7, 0.3]), 1.0 / 1590.0
    out = {}
    for ratio in (2.0, 1e6):
        rng = np.random.default_rng(3)
        g = ChannelGains(sigma=100.0, Gamma=[1.0], theta_min=1.0 / 5000.0, theta_max=1.0 / 500.0)
        ch = AdaptiveChannel('proposed_normalized', 3, g, DT, [0.0] * 3, 1.0 / 1200.0, 'test', 'kernel')
        est = AccelIV(ch, (0.1, 1.2), ratio)
        phi, force, _, acc = rows(rng, 10000, w, theta, acc_sigma=0.02)
        feed(est, phi, force, force, acc)
        before = est.changes
        k = 1590.0 / 1890.0
        phi, force, _, acc = rows(rng, 2000, w * k, theta * k, acc_sigma=0.02)
        feed(est, phi, force, force, acc)
        out[ratio] = (before, est.changes, 1.0 / ch.theta_hat)
    assert out[2.0][:2] == (0, 1)
    assert out[2.0][2] == pytest.approx(1890.0, rel=0.01)
    assert abs(out[1e6][2] / 1890.0 - 1.0) > 0.05


def test_held_estimates_do_not_move_but_information_grows():
    """While the channel holds W_hat (the excitation gate), rows still enter P but W_hat stays."""
    w, theta = np.array([-2.0, 0.7, 0.3]), 1.0 / 1590.0
    ch, est = make()
    phi, force, _, acc = rows(np.random.default_rng(4), 3000, w, theta)
    ch.hold(5000)
    W0 = ch.W.copy()
    feed(est, phi, force, force, acc)
    np.testing.assert_array_equal(ch.W, W0)
    assert ch.P[-1, -1] > 0.0 and math.isfinite(ch.information()) and ch.information() > 0.0
