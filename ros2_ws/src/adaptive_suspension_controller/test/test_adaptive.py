"""The adaptive channel, the laws and the regressors against independent expectations."""
import math

import numpy as np
import pytest
from adaptive_suspension_controller.adaptive import LAWS, AdaptiveChannel, ChannelGains
from adaptive_suspension_controller.controller import ControllerConfig, SuspensionController
from adaptive_suspension_controller.regressors import PaperRegressor, PiecewiseRegressor, make_regressor
from halfcar_sim.plant import HalfCar, HalfCarParams

RNG = np.random.default_rng(1)


def random_states(n):
    scale = np.array([0.03, 0.3, 0.02, 0.3, 0.02, 0.5, 0.02, 0.5])
    return RNG.standard_normal((n, 8)) * scale


def test_piecewise_regressor_is_exact_for_eq31_forces():
    """w' phi equals theta*(lumped suspension forces) computed by the plant, for any state."""
    p = HalfCarParams()
    plant = HalfCar(p)
    reg = PiecewiseRegressor(p.a, p.b)
    w1, w2 = (np.array(w) for w in reg.true_weights(p))
    for x in random_states(200):
        # The plant's body accelerations without actuator force and with the road at the wheels
        # (tyre forces do not act on the body): M*x2' = -(F_f + F_r), I*x4' = -a F_f + b F_r.
        d = plant.derivative(tuple(x), 0.0, 0.0, (0.0, 0.0, 0.0, 0.0))
        phi1, phi2 = reg(tuple(x))
        assert w1 @ np.array(phi1) == pytest.approx(d[1], rel=1e-12, abs=1e-15)
        assert w2 @ np.array(phi2) == pytest.approx(d[3], rel=1e-12, abs=1e-15)


def test_paper_regressor_is_biased_by_construction():
    """With a = 1.18, b = 1.77 and b_e != b_c the printed regressor cannot be exact (docs/paper-notes.md)."""
    p = HalfCarParams()
    plant = HalfCar(p)
    reg = PaperRegressor()
    w1 = np.array(reg.true_weights(p)[0])
    errs = []
    for x in random_states(200):
        d = plant.derivative(tuple(x), 0.0, 0.0, (0.0, 0.0, 0.0, 0.0))
        errs.append(abs(w1 @ np.array(reg(tuple(x))[0]) - d[1]) / (abs(d[1]) + 1e-9))
    assert np.median(errs) > 0.01
    # ...but with the printed lever arms and equal dampers it is exact.
    q = HalfCarParams(a=1.2, b=1.5, b_e=1500.0, b_c=1500.0)
    plant_q = HalfCar(q)
    w1q = np.array(reg.true_weights(q)[0])
    for x in random_states(50):
        d = plant_q.derivative(tuple(x), 0.0, 0.0, (0.0, 0.0, 0.0, 0.0))
        assert w1q @ np.array(reg(tuple(x))[0]) == pytest.approx(d[1], rel=1e-10, abs=1e-14)


def test_unknown_names_are_refused_with_the_valid_list():
    with pytest.raises(ValueError, match='valid regressors: paper, piecewise'):
        make_regressor('rbf', 1.18, 1.77)
    with pytest.raises(ValueError, match='valid laws: proposed, proposed_normalized, gradient'):
        SuspensionController(ControllerConfig(law='lms'))


def channel(law, n=3, sigma=2.0, Gamma=(0.5, 2.0, 1.5, 3.0), dt=1e-3):
    g = ChannelGains(Lambda=4.0, k1=10.0, filter_k=0.01, l=0.5, sigma=sigma, Gamma=list(Gamma),
                     theta_min=1e-6, theta_max=1e3)
    return AdaptiveChannel(law, n, g, dt, [0.1, -0.2, 0.3], 0.5)


@pytest.mark.parametrize('law', [lw for lw in LAWS if lw not in ('passive', 'proposed_iv')])
def test_one_update_solves_its_implicit_equation(law):
    """The discrete update is the backward-Euler step of the law's ODE (leakage implicit)."""
    ch = channel(law)
    P = RNG.standard_normal((4, 4))
    ch.P = P @ P.T + np.diag([1e-3, 1.0, 10.0, 1e5])
    ch.Q = RNG.standard_normal(4)
    W0 = ch.W.copy()
    s, Phi = 0.7, np.array([0.2, -0.1, 0.05, 300.0])
    ch._adapt(s, Phi)
    W1 = ch.W
    G, sig, dt, P, Q = ch.Gamma, ch.g.sigma, ch.dt, ch.P, ch.Q
    rhs = {
        'gradient': G * s * Phi,
        'sigma_modification': G * s * Phi - G * sig * W1,
        'e_modification': G * (s * Phi - sig * abs(s) * W1),
        'proposed': G * s * Phi - G * sig * (P @ W1 - Q),
        'proposed_normalized': G * s * Phi - sig * np.linalg.solve(P + ch.g.delta * np.eye(4), P @ W1 - Q),
    }[law]
    np.testing.assert_allclose((W1 - W0) / dt, rhs, rtol=1e-9, atol=1e-9)


def test_instrumented_update_steps_theta_to_the_instrument_solution():
    """proposed_iv with the instrument z = u itself is least squares: theta steps by h/(1+h) of the way
    to the solution of P W = Q (plus its gradient term); w then solves the normalised equation of its
    rows given the new theta. With no instrument theta moves by its gradient term only."""
    ch = channel('proposed_iv')
    P = RNG.standard_normal((4, 4))
    ch.P = P @ P.T + np.diag([1e-3, 1.0, 10.0, 1e5])
    ch.Q = RNG.standard_normal(4)
    ch.iv[:] = np.append(ch.P[-1], [ch.P[-1, -1], ch.Q[-1]])     # R = P's u row, int z^2, q_z = Q_u
    ch.st[5] = 1e9                                                  # long past the warm-up
    W0 = ch.W.copy()
    s, Phi = 0.7, np.array([0.2, -0.1, 0.05, 300.0])
    ch._adapt(s, Phi)
    G, dt, P, Q = ch.Gamma, ch.dt, ch.P, ch.Q
    h, grad = dt * ch.g.sigma, dt * G * s * Phi
    theta = W0[-1] + (grad[-1] + h * np.linalg.solve(P, Q - P @ W0)[-1]) / (1 + h)
    assert ch.W[-1] == pytest.approx(theta, rel=1e-8)
    A, Ad = P[:3, :3], P[:3, :3] + ch.g.delta * np.eye(3)
    w = np.linalg.solve(Ad + h * A, Ad @ (W0[:3] + grad[:3]) + h * (Q[:3] - P[:3, 3] * theta))
    np.testing.assert_allclose(ch.W[:3], w, rtol=1e-9)
    ch.iv[:] = 0.0                                                   # no instrument: theta by its gradient
    W0 = ch.W.copy()
    ch._adapt(s, Phi)
    assert ch.W[-1] == pytest.approx(W0[-1] + dt * G[-1] * s * Phi[-1] / (1 + h), rel=1e-12)


def test_proposed_law_converges_to_P_inverse_Q_without_gradient_term():
    """With s = 0 the leakage alone drives W to the stationary point P W = Q (eq. 15)."""
    ch = channel('proposed', sigma=50.0, Gamma=(1.0, 1.0, 1.0, 1.0))
    A = RNG.standard_normal((4, 4))
    ch.P = A @ A.T + np.eye(4)
    truth = np.array([1.0, -2.0, 0.5, 0.25])
    ch.Q = ch.P @ truth
    for _ in range(20000):
        ch._adapt(0.0, np.zeros(4))
    np.testing.assert_allclose(ch.W, truth, rtol=1e-6)


def test_projection_keeps_theta_inside_bounds():
    ch = channel('gradient', Gamma=(1.0, 1.0, 1.0, 1e6))
    ch._adapt(-10.0, np.array([0.0, 0.0, 0.0, 1e3]))     # a huge push towards theta < 0
    assert ch.theta_hat == ch.g.theta_min
    ch._adapt(10.0, np.array([0.0, 0.0, 0.0, 1e3]))
    assert ch.theta_hat == ch.g.theta_max


def test_frozen_estimator_filtered_identity_recovers_mass_and_inertia():
    """P^-1 Q of a closed-loop run (estimates frozen) equals the true W: eq. (12)-(13) consistency.

    Controller: the paper's u with fixed theta_hat(0) (law 'gradient' with Gamma ~ 0), plant
    Table 2, bump road. The filtered regression must identify theta1 = 1/1590, theta2 = 1/750.
    """
    from halfcar_sim.stepper import PlantStepper
    from road_profile_publisher.config import build_road
    from road_profile_publisher.sampler import RoadSampler
    p = HalfCarParams()
    g = ChannelGains(Gamma=[1e-30], sigma=1.0)
    ctrl = SuspensionController(ControllerConfig(law='gradient', heave=g, pitch=ChannelGains(Gamma=[1e-30])))
    st = PlantStepper(HalfCar(p), 1000.0, (0.01, 0, 0.01, 0, 0.01, 0, 0.01, 0))
    road = RoadSampler(build_road({'type': 'bump', 'bump_position': 2.0}), st.dt_ns)
    for k in range(1500):
        out = ctrl.step(st.measured())
        st.advance(out.u1, out.u2, 0, road.wheels(k), road.wheels(k + 1))
    for chan, truth in ((ctrl.heave, 1 / p.M), (ctrl.pitch, 1 / p.I)):
        W = np.linalg.lstsq(chan.P, chan.Q, rcond=1e-14)[0]
        assert W[-1] == pytest.approx(truth, rel=5e-3)
    w1 = np.array(PiecewiseRegressor.true_weights(p)[0])
    W = np.linalg.lstsq(ctrl.heave.P, ctrl.heave.Q, rcond=1e-14)[0]
    # The well-excited linear damper and spring weights come out too (not the cubic ones).
    np.testing.assert_allclose(W[[0, 1, 4]], w1[[0, 1, 4]], rtol=0.05)


def test_bad_measurement_gives_zero_force_and_leaves_estimates():
    ctrl = SuspensionController()
    x = (0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0)
    ctrl.step(x)
    ctrl.step(x)
    W1, W2, P1 = ctrl.heave.W.copy(), ctrl.pitch.W.copy(), ctrl.heave.P.copy()
    for bad in ((math.nan,) + x[1:], x[:3] + (math.inf,) + x[4:], (1e30,) + x[1:]):
        out = ctrl.step(bad)
        assert out.rejected and (out.u1, out.u2) == (0.0, 0.0)
        assert np.array_equal(ctrl.heave.W, W1) and np.array_equal(ctrl.pitch.W, W2)
        assert np.array_equal(ctrl.heave.P, P1)
    assert ctrl.rejected_count == 3
    out = ctrl.step(x)
    assert not out.rejected and math.isfinite(out.u1)
    assert np.array_equal(ctrl.heave.P, P1)     # the chain restarted: no regression across the gap


def test_control_law_eq11_and_split_eq2():
    """u_y = (-w'phi - k1 s - Lambda x2)/theta, u1/u2 by eq. (2), recombining to u_y, u_phi."""
    c = ControllerConfig(law='gradient', force_limit=1e9)
    ctrl = SuspensionController(c)
    x = (0.02, -0.1, 0.01, 0.2, 0.0, 0.0, 0.0, 0.0)
    out = ctrl.step(x)
    s1 = 10.0 * 0.02 - 0.1
    assert out.s1 == pytest.approx(s1, rel=1e-12)
    assert out.u_y == pytest.approx((-150.0 * s1 - 10.0 * -0.1) * 1200.0, rel=1e-12)
    s2 = 10.0 * 0.01 + 0.2
    assert out.u_phi == pytest.approx((-150.0 * s2 - 10.0 * 0.2) * 500.0, rel=1e-12)
    assert out.u1 + out.u2 == pytest.approx(out.u_y, rel=1e-12)
    assert 1.18 * out.u1 - 1.77 * out.u2 == pytest.approx(out.u_phi, rel=1e-12)


def test_saturation_clips_and_regressor_sees_applied_force():
    ctrl = SuspensionController(ControllerConfig(force_limit=100.0))
    out = ctrl.step((0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    assert out.saturated and max(abs(out.u1), abs(out.u2)) == 100.0
    assert out.u_y == pytest.approx(out.u1 + out.u2)
    assert ctrl.heave.applied_previous == out.u_y
    assert ctrl.saturated_count == 1
