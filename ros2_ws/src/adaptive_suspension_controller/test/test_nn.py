"""The nn regressor's basis (pure): what it spans, how its weights read as curves, its settings, and the
kernels it made necessary (the SPD solve, the excitation measure) against their numpy references."""
import numpy as np
import pytest
from adaptive_suspension_controller.adaptive import (
    AdaptiveChannel,
    ChannelGains,
    _information_kernel,
    _solve_spd,
)
from adaptive_suspension_controller.controller import (
    NN_GAMMA,
    ControllerConfig,
    EstimationSettings,
    SuspensionController,
    default_gamma,
)
from adaptive_suspension_controller.regressors import NNBasis, NNRegressor, hat_features
from suspension_common.vehicle import deflections


def _curve(knots, values, x):
    """The continuous piecewise-linear curve through (0, 0) and (k_i, v_i), straight past the ends."""
    k = np.concatenate([[0.0], knots])
    v = np.concatenate([[0.0], values])
    if x <= k[-1]:
        return float(np.interp(x, k, v))
    return float(v[-1] + (v[-1] - v[-2]) / (k[-1] - k[-2]) * (x - k[-1]))


def test_hats_span_every_piecewise_linear_curve_through_zero_on_their_knots():
    """Weights = the curve's values at the knots reproduce it everywhere, past the range too."""
    basis = NNBasis(rate_size=5, rate_grading=2.0, rate_range=2.0)
    kv = basis.knots('rate')
    assert kv == pytest.approx([2.0 * (i / 5) ** 2 for i in range(1, 6)])
    rng = np.random.default_rng(3)
    pos, neg = rng.normal(0, 1000, 5).cumsum(), rng.normal(0, 1000, 5).cumsum()
    w = np.concatenate([neg[::-1], pos])          # order: -k_size .. -k_1, k_1 .. k_size
    for x in np.concatenate([rng.uniform(-3.0, 3.0, 200), [0.0, 2.0, -2.0, kv[0], -kv[2], 5.0, -7.0]]):
        h = [0.0] * 10
        hat_features(float(x), kv, h, 0)
        expect = _curve(kv, pos, x) if x >= 0 else _curve(kv, neg, -x)
        assert np.dot(w, h) == pytest.approx(expect, rel=1e-12, abs=1e-9)
        assert sum(1 for v in h if v != 0.0) <= 2
    # at a knot exactly one function is 1; at 0 every one is 0
    h = [0.0] * 10
    hat_features(kv[2], kv, h, 0)
    assert h == [0.0] * 7 + [1.0, 0.0, 0.0]


def test_features_are_eq7_deflections_through_the_hats_and_pitch_carries_the_lever_arms():
    a, b = 1.18, 1.62
    reg = NNRegressor(a, b, NNBasis(deflection_size=3, rate_size=4))
    x = (0.012, 0.31, -0.004, 0.2, 0.003, -0.5, -0.002, 0.4)
    phi1, phi2 = reg(x)
    assert reg.size == len(phi1) == len(phi2) == 2 * (6 + 8) == 2 * reg.basis.per_axle
    df, dr, vf, vr = deflections(x, a, b)
    expect = [0.0] * reg.size
    hat_features(df, reg.kd, expect, 0)
    hat_features(vf, reg.kv, expect, 6)
    hat_features(dr, reg.kd, expect, 14)
    hat_features(vr, reg.kv, expect, 20)
    assert list(phi1) == expect
    assert np.allclose(phi2, np.array(expect) * np.array([a] * 14 + [-b] * 14), rtol=1e-15)


def test_learned_curve_reads_the_weights_back_as_forces():
    """Weights made from a known curve (w = -F(k_i) theta on an axle's features) read back as F, in
    heave (phi1) and pitch (phi2: the lever arm is in the features, not in w)."""
    reg = NNRegressor(1.2, 1.5)
    theta = 1.0 / 1400.0
    kv = reg.kv
    nv = len(kv)
    w = np.zeros(reg.size)
    start = reg.axle + 2 * len(reg.kd)          # the rear damper's hats
    rear_vals = np.random.default_rng(8).normal(0.0, 1000.0, 2 * nv)    # F at -k_nv .. -k_1, k_1 .. k_nv
    w[start:start + 2 * nv] = -rear_vals * theta
    got = reg.axle_force(w, theta, 'rear', 'rate', list(kv) + [-k for k in kv])
    assert got == pytest.approx(list(rear_vals[nv:]) + list(rear_vals[:nv][::-1]), rel=1e-12)
    assert reg.axle_force(w, theta, 'front', 'rate', [0.3, -0.2]) == [0.0, 0.0]
    # the lumped force w' phi / theta of a state with only a rear deflection rate is -F_r (heave)
    x = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -kv[3])     # rate dy_r_dot = -x8 = +k_4
    phi1, _ = reg(x)
    assert np.dot(w, phi1) / theta == pytest.approx(-rear_vals[nv + 3], rel=1e-12)


def test_nn_settings_are_checked_and_size_the_gamma():
    c = ControllerConfig(regressor='nn')
    ctrl = SuspensionController(c)
    n = 2 * NNBasis().per_axle
    assert ctrl.regressor.size == n == 48 and len(ctrl.heave.W) == n + 1
    assert ctrl.config.heave.Gamma == [NN_GAMMA[0][0]] * n + [NN_GAMMA[0][1]]
    assert default_gamma('nn', NNBasis(rate_size=2))[1] == tuple([NN_GAMMA[1][0]] * 24 + [NN_GAMMA[1][1]])
    flat = ControllerConfig(regressor='nn', estimation=EstimationSettings(nn=NNBasis(deflection_size=2))).to_params()
    assert flat['nn.deflection_size'] == 2 and len(flat['pitch.Gamma']) == 2 * 2 * (2 + 8) + 1
    assert ControllerConfig.from_params(flat).nn == NNBasis(deflection_size=2)
    for bad, why in ((NNBasis(rate_size=0), r'nn.rate_size must be finite and in \[1, 16\]'),
                     (NNBasis(rate_grading=0.5), r'nn.rate_grading must be finite and in \[1, 4\]')):
        with pytest.raises(ValueError, match=why):
            SuspensionController(ControllerConfig(regressor='nn', estimation=EstimationSettings(nn=bad)))


def test_spd_solve_equals_numpy_and_falls_back_when_not_positive_definite():
    rng = np.random.default_rng(5)
    X = rng.normal(size=(300, 20)) * np.logspace(-3, 3, 20)     # badly scaled, as P is (features vs u)
    A = X.T @ X + 1e-9 * np.eye(20)
    rhs = rng.normal(size=20)
    x = rhs.copy()
    _solve_spd(A.copy(), x)
    ref = np.linalg.solve(A, rhs)
    assert np.max(np.abs(x - ref) / np.abs(ref)) < 1e-8
    # symmetric and indefinite with a positive diagonal: the Cholesky fails at its second pivot
    # (1 - 2^2 < 0), not at the diagonal check; then LU solves it
    B = np.array([[1.0, 2.0, 0.5], [2.0, 1.0, 0.3], [0.5, 0.3, 2.0]])
    x = rhs[:3].copy()
    _solve_spd(B.copy(), x)
    assert x == pytest.approx(np.linalg.solve(B, rhs[:3]), rel=1e-12)


def test_information_kernel_equals_the_numpy_schur_complement():
    """The gate's excitation measure, compiled (the kernel backend) and numpy, on a P with unvisited
    features (zero rows), against the Schur complement computed directly."""
    rng = np.random.default_rng(2)
    X = rng.normal(size=(400, 10))
    X[:, 3] = 0.0                                 # a feature never visited
    X[:, -1] = 800.0 * X[:, 0] + 300.0 * rng.normal(size=400)     # u, partly collinear with a feature
    P = X.T @ X * 1e-3
    ch = AdaptiveChannel('proposed_normalized', 9, ChannelGains(), 1e-3, [0.0] * 9, 1 / 1200, backend='numpy')
    ch.P = P
    keep = [i for i in range(10) if i != 3]
    Pk = P[np.ix_(keep, keep)]
    schur = Pk[-1, -1] - Pk[-1, :-1] @ np.linalg.solve(Pk[:-1, :-1], Pk[:-1, -1])
    assert ch.information() == pytest.approx(schur, rel=1e-6)
    assert _information_kernel(P) == pytest.approx(ch.information(), rel=1e-12)


def test_node_gets_the_command_before_the_estimates_are_computed():
    """With defer_estimates (the node) a due estimate is a marker after the command, computed on request with
    the same figures as the component computes at once (the in-process bus)."""
    from adaptive_suspension_controller.component import CommandOut, ControllerComponent, EstimatesDue
    cfg = ControllerConfig(regressor='nn')
    now, later = ControllerComponent(cfg, 1_000_000), ControllerComponent(cfg, 1_000_000)
    later.defer_estimates = True
    x = [0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0]
    for k in range(11):
        a = now.on_state(k, k * 1_000_000, x, (0.0, 0.0))
        b = later.on_state(k, k * 1_000_000, x, (0.0, 0.0))
        assert a[0] == b[0] and type(b[0]) is CommandOut
        if k % 10 == 0:
            assert b[1] == EstimatesDue(k * 1_000_000)
            assert later.estimates(b[1].stamp_ns) == a[1]
        x = [v * 1.01 for v in x]
