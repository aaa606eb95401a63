"""Baselines: the linear model against the plant's own derivative, the LQR gain against the Riccati
equation, the closed-loop eigenvalues and a second stabilising gain; skyhook and hybrid against their
formulas on recorded states; lqr_adaptive follows M_hat, I_hat."""
import dataclasses

import numpy as np
import pytest
import scipy.linalg
from adaptive_suspension_controller.baselines import (
    LQR_UPDATE_EVERY,
    NK_EXTRA,
    NK_ITERATIONS,
    BaselineGains,
    LqrWeights,
    NominalModel,
    lqr_gain,
    lqr_matrices,
    lqr_solution,
    newton_kleinman_step,
    state_space,
)
from adaptive_suspension_controller.controller import ControllerConfig, SuspensionController
from halfcar_sim.plant import HalfCar, HalfCarParams
from suspension_bringup.closedloop import LoopSpec, run_closed_loop


def test_nominal_model_is_table_2_and_state_space_is_the_plants_jacobian():
    p = HalfCarParams()
    m = NominalModel()
    assert (m.M, m.I, m.m_f, m.m_r, m.k_f, m.k_r, m.kt_f, m.kt_r, m.ct_f, m.ct_r, m.a, m.b) == (
        p.M, p.I, p.m_f, p.m_r, p.k_f1, p.k_r1, p.k_f2, p.k_r2, p.b_f2, p.b_r2, p.a, p.b)
    assert m.c_f == m.c_r == 0.5 * (p.b_e + p.b_c)
    # Central differences of the plant's own derivative, with linear dampers at that mean and no cubic term.
    plant = HalfCar(dataclasses.replace(p, b_e=m.c_f, b_c=m.c_f, k_nf1=0.0, k_nr1=0.0))
    A, B = state_space(m)
    h, zero = 1e-6, np.zeros(8)
    for j in range(8):
        e = np.eye(8)[j] * h
        col = (np.array(plant.derivative(zero + e, 0.0, 0.0, (0.0,) * 4)) -
               np.array(plant.derivative(zero - e, 0.0, 0.0, (0.0,) * 4))) / (2 * h)
        np.testing.assert_allclose(A[:, j], col, rtol=1e-6, atol=1e-6)
    for j, (u1, u2) in enumerate(((1.0, 0.0), (0.0, 1.0))):
        np.testing.assert_allclose(B[:, j], plant.derivative(zero, u1, u2, (0.0,) * 4), rtol=1e-12, atol=1e-15)


def cost_matrix(A, B, Q, R, N, K):
    """P_K of the cost x0' P_K x0 of u = -K x: (A-BK)' P + P (A-BK) + Q - N K - K' N' + K' R K = 0."""
    Acl = A - B @ K
    return scipy.linalg.solve_continuous_lyapunov(Acl.T, -(Q - N @ K - K.T @ N.T + K.T @ R @ K))


def test_lqr_gain_solves_the_riccati_equation_stabilises_and_beats_skyhook():
    m, w = NominalModel(), LqrWeights()
    A, B, Q, R, N = lqr_matrices(m, w)
    K = lqr_gain(m, w)
    P = scipy.linalg.solve_continuous_are(A, B, Q, R, s=N)
    residual = A.T @ P + P @ A - (P @ B + N) @ np.linalg.solve(R, B.T @ P + N.T) + Q
    assert np.abs(residual).max() < 1e-8 * np.abs(Q).max()
    assert np.linalg.eigvals(A - B @ K).real.max() < -0.1          # every mode decays
    # Optimality: the LQR's cost from any initial state is below that of skyhook as a state feedback.
    K_sky = np.zeros((2, 8))
    K_sky[0, [1, 3]] = 5000.0, 5000.0 * m.a
    K_sky[1, [1, 3]] = 5000.0, -5000.0 * m.b
    assert np.linalg.eigvals(A - B @ K_sky).real.max() < 0
    P_lqr, P_sky = cost_matrix(A, B, Q, R, N, K), cost_matrix(A, B, Q, R, N, K_sky)
    np.testing.assert_allclose(P_lqr, P, rtol=1e-6, atol=1e-9 * np.abs(P).max())
    assert np.linalg.eigvalsh(P_sky - P_lqr).min() > -1e-9 * np.abs(P).max()


@pytest.fixture(scope='module')
def recorded_states():
    return run_closed_loop(LoopSpec(road={'type': 'bump'}, duration=2.0)).y[::97]


def test_skyhook_and_hybrid_forces_follow_their_formulas_on_recorded_states(recorded_states):
    a, b = 1.18, 1.77
    sky = SuspensionController(ControllerConfig(law='skyhook', force_limit=1e9))
    hyb = SuspensionController(ControllerConfig(law='hybrid', force_limit=1e9,
                                                baseline=BaselineGains(c_sky=4000.0, c_ground=3000.0, alpha=0.3)))
    for x in recorded_states:
        out = sky.step(tuple(x))
        assert out.u1 == pytest.approx(-5000.0 * (x[1] + a * x[3]), rel=1e-12, abs=1e-9)
        assert out.u2 == pytest.approx(-5000.0 * (x[1] - b * x[3]), rel=1e-12, abs=1e-9)
        out = hyb.step(tuple(x))
        assert out.u1 == pytest.approx(0.3 * -4000.0 * (x[1] + a * x[3]) + 0.7 * 3000.0 * x[5], rel=1e-12, abs=1e-9)
        assert out.u2 == pytest.approx(0.3 * -4000.0 * (x[1] - b * x[3]) + 0.7 * 3000.0 * x[7], rel=1e-12, abs=1e-9)
    assert sky.mass_hat == pytest.approx(1200.0)       # a baseline estimates nothing: theta(0) held


def test_baseline_forces_pass_the_same_saturation(recorded_states):
    c = SuspensionController(ControllerConfig(law='skyhook', force_limit=50.0,
                                              baseline=BaselineGains(c_sky=1e6)))
    outs = [c.step(tuple(x)) for x in recorded_states]
    assert max(max(abs(o.u1), abs(o.u2)) for o in outs) == pytest.approx(50.0)
    assert c.saturated_count == sum(o.saturated for o in outs) > 0


def test_bad_baseline_settings_are_refused():
    with pytest.raises(ValueError, match=r'controller hybrid_alpha must be finite and in \[0, 1\], got 1.5'):
        SuspensionController(ControllerConfig(law='hybrid', baseline=BaselineGains(alpha=1.5)))
    with pytest.raises(ValueError, match='lqr_weights needs 5 values'):
        ControllerConfig.from_params({'lqr_weights': [1.0, 1.0, 1.0, 1.0]})
    with pytest.raises(ValueError, match='valid laws: .*skyhook, hybrid, lqr, lqr_adaptive'):
        SuspensionController(ControllerConfig(law='h_infinity'))


def test_lqr_adaptive_estimates_and_its_gain_follows_the_estimates():
    # A loaded car (the heavy_payload values): the nominal LQR does not know it, lqr_adaptive learns it.
    heavy = HalfCarParams(M=1890.0, I=937.5)
    r = run_closed_loop(LoopSpec(plant=heavy, road={'type': 'bump'}, controller=ControllerConfig(law='lqr_adaptive'),
                                 duration=10.0))
    c = r.controller
    assert c.mass_hat == pytest.approx(1890.0, rel=0.01) and c.inertia_hat == pytest.approx(937.5, rel=0.01)
    # The last update was at step 9500 from the estimates after step 9500 (1 / theta then).
    theta = r.theta[9500 - 1]
    expect = lqr_gain(dataclasses.replace(NominalModel(), M=1 / theta[0], I=1 / theta[1]), LqrWeights())
    assert 10000 % LQR_UPDATE_EVERY == 0
    np.testing.assert_allclose(c.baseline.K, expect, rtol=1e-9)
    assert np.abs(expect - lqr_gain(NominalModel(), LqrWeights())).max() > 0.01 * np.abs(expect).max()


def test_newton_kleinman_from_the_last_gain_reaches_the_riccati_solution():
    """From the nominal car's Riccati solution (its gain taken on the new model), NK_ITERATIONS Newton-Kleinman
    steps for a car of 1890 kg / 937.5 kg m^2 give scipy's solution to 1e-7 (quadratic convergence: the
    first step within 1e-3)."""
    heavy = dataclasses.replace(NominalModel(), M=1890.0, I=937.5)
    K_true, P_true = lqr_solution(heavy, LqrWeights())
    A, B, Q, R, N = mats = lqr_matrices(heavy, LqrWeights())
    K = np.linalg.solve(R, B.T @ lqr_solution(NominalModel(), LqrWeights())[1] + N.T)
    errs = []
    for _ in range(NK_ITERATIONS):
        K, P = newton_kleinman_step(mats, K)
        errs.append(np.abs(P - P_true).max() / np.abs(P_true).max())
    assert errs[0] < 1e-3 and errs[-1] < 1e-7, errs
    np.testing.assert_allclose(K, K_true, rtol=1e-6, atol=1e-9 * np.abs(K_true).max())


def test_lqr_adaptive_updates_its_gain_after_the_command_and_the_node_path_gives_the_same_gains():
    """The step that takes the new estimates does not change K; the work after it does (a share per step):
    the gain changes NK_ITERATIONS (to NK_ITERATIONS + NK_EXTRA, until it converges) steps later. The node's
    path (WorkDue records, work after the command) and the in-process path (work at once) give the same
    gains bit for bit."""
    from adaptive_suspension_controller.component import ControllerComponent, WorkDue
    r = run_closed_loop(LoopSpec(plant=HalfCarParams(M=1890.0, I=937.5), duration=1.2,
                                 controller=ControllerConfig(law='lqr_adaptive')))
    gains = {}
    for deferred in (False, True):
        comp = ControllerComponent(dataclasses.replace(ControllerConfig(law='lqr_adaptive'), rate=1000.0), 1000000)
        comp.defer_estimates = deferred
        comp.publish_estimates = False
        seq = []
        for k, x in enumerate(r.y):
            out = comp.on_state(k, k * 1000000, tuple(x), None)
            for rec in out:
                if type(rec) is WorkDue:
                    comp.ctrl.work()
            seq.append(comp.ctrl.baseline.K.copy())
        gains[deferred] = np.array(seq)
        assert comp.ctrl.baseline.updates == 2 and comp.ctrl.baseline.fallbacks == 0
    np.testing.assert_array_equal(gains[False], gains[True])
    K = gains[False]
    changed = [k for k in range(1, len(K)) if not np.array_equal(K[k], K[k - 1])]
    # the updates are scheduled by the steps of index 500 and 1000 (forces() counts from 0): the matrices, then
    # NK_ITERATIONS shares, and up to NK_EXTRA more while the gain still moves (the first, from theta(0), does)
    assert len(changed) == 2, changed
    for update, k in zip((LQR_UPDATE_EVERY, 2 * LQR_UPDATE_EVERY), changed):
        assert update + NK_ITERATIONS <= k <= update + NK_ITERATIONS + NK_EXTRA, changed
