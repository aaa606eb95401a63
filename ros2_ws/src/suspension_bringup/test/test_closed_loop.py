"""What the controller issue must show, on the in-process closed loop (Table 2, paper x(0), 10 s)."""
import numpy as np
import pytest
from adaptive_suspension_controller.adaptive import ChannelGains
from adaptive_suspension_controller.controller import ControllerConfig, EstimationSettings
from halfcar_sim.noise import SensorNoise
from suspension_bringup.closedloop import LoopSpec, run_closed_loop

ROADS = ('bump', 'sine_sweep', 'bump_random')
M_TRUE, I_TRUE = 1590.0, 750.0
_cache = {}


def run(law, regressor, road):
    key = (law, regressor, road)
    if key not in _cache:
        _cache[key] = run_closed_loop(LoopSpec(road={'type': road},
                                               controller=ControllerConfig(law=law, regressor=regressor)))
    return _cache[key]


@pytest.mark.parametrize('road', ROADS)
def test_normalized_piecewise_estimates_within_1_percent_at_end(road):
    r = run('proposed_normalized', 'piecewise', road)
    assert r.mass_hat[-1] == pytest.approx(M_TRUE, rel=0.01)
    assert r.inertia_hat[-1] == pytest.approx(I_TRUE, rel=0.01)


def test_normalized_piecewise_within_1_percent_by_2_s_on_bump():
    r = run('proposed_normalized', 'piecewise', 'bump')
    after = r.t >= 2.0
    assert np.all(np.abs(r.mass_hat[after] / M_TRUE - 1) < 0.01)
    assert np.all(np.abs(r.inertia_hat[after] / I_TRUE - 1) < 0.01)
    # ...and it starts from the paper's theta_hat(0) = 1/1200, 1/500: it really moved.
    assert r.mass_hat[0] == pytest.approx(1200.0, rel=0.05)


@pytest.mark.parametrize('regressor', ['piecewise', 'paper'])
def test_printed_law_ends_closer_to_truth_than_sigma_mod_and_gradient_on_bump(regressor):
    err = {}
    for law in ('proposed', 'sigma_modification', 'gradient'):
        r = run(law, regressor, 'bump')
        err[law] = abs(r.mass_hat[-1] / M_TRUE - 1) + abs(r.inertia_hat[-1] / I_TRUE - 1)
    assert err['proposed'] < err['sigma_modification']
    assert err['proposed'] < err['gradient']


@pytest.mark.parametrize('road', ROADS)
def test_active_proposed_lowers_heave_and_pitch_rms_against_passive(road):
    act = run('proposed', 'piecewise', road)
    pas = run('passive', 'piecewise', road)
    for i in (0, 2):   # heave x1, pitch x3
        assert np.sqrt(np.mean(act.x[:, i] ** 2)) < np.sqrt(np.mean(pas.x[:, i] ** 2))


def test_closed_loop_is_deterministic():
    a = run_closed_loop(LoopSpec(duration=0.5))
    b = run_closed_loop(LoopSpec(duration=0.5))
    assert np.array_equal(a.x, b.x) and np.array_equal(a.theta, b.theta)


def test_plant_actuator_limits_hold_and_estimator_uses_applied_force():
    """The plant's own force/slew limits bind; regressing on the applied force keeps M, I right."""
    from halfcar_sim.stepper import ActuatorLimits
    lim = ActuatorLimits(force_limit=3000.0, slew_limit=2.0e5)
    good = run_closed_loop(LoopSpec(actuators=lim))
    assert np.max(np.abs(good.u)) <= 3000.0
    assert np.max(np.abs(np.diff(good.u, axis=0))) <= 2.0e5 * 1e-3 * (1 + 1e-12)
    assert good.mass_hat[-1] == pytest.approx(M_TRUE, rel=0.01)
    assert good.inertia_hat[-1] == pytest.approx(I_TRUE, rel=0.01)
    # Regressing on the commanded (not applied) force instead: the estimates go wrong.
    blind = run_closed_loop(LoopSpec(actuators=ActuatorLimits(force_limit=3000.0, slew_limit=2.0e5),
                                     measured_force=False))
    err_blind = abs(blind.mass_hat[-1] / M_TRUE - 1) + abs(blind.inertia_hat[-1] / I_TRUE - 1)
    err_good = abs(good.mass_hat[-1] / M_TRUE - 1) + abs(good.inertia_hat[-1] / I_TRUE - 1)
    assert err_blind > 5 * err_good and err_blind > 0.02


def test_in_process_monitor_agrees_with_the_time_series():
    """The monitor fed inside the loop counts and peaks what numpy finds in the kept arrays."""
    r = run('proposed_normalized', 'piecewise', 'bump')
    m, (F_f, F_r) = r.monitor, r.static_loads
    assert m.samples == len(r.t) == 10000
    ratio_r = np.abs(r.outputs[:, 7]) / F_r
    assert m.worst['tyre_load_rear'].ratio == pytest.approx(ratio_r.max(), rel=1e-12)
    assert m.worst['tyre_load_rear'].time == pytest.approx(r.t[np.argmax(ratio_r)], abs=1e-12)
    assert m.violations['tyre_load_rear'] == int(np.sum(ratio_r >= 1.0)) > 0     # eq. (5) is violated (note)
    assert m.violations['tyre_load_front'] == int(np.sum(np.abs(r.outputs[:, 6]) / F_f >= 1.0))
    assert m.peak['deflection_front'] == pytest.approx(np.max(np.abs(r.outputs[:, 2])), rel=1e-12)
    assert m.rms()['heave'] == pytest.approx(np.sqrt(np.mean(r.x[:, 0] ** 2)), rel=1e-9)


@pytest.mark.parametrize('law', ['proposed_normalized', 'proposed', 'gradient', 'sigma_modification',
                                 'e_modification', 'proposed_iv'])
def test_kernel_backend_equals_numpy_reference(law):
    """The compiled channel kernel and the numpy reference give the same run (10 s, bump; the
    instrumented law with its probe, on a noisy random road so that its instrument works).

    They differ only in rounding (their own linear solvers and summation order): the
    estimates agree to 1e-9, the states to 1e-9 of their peak.
    """
    extra = {}
    if law == 'proposed_iv':
        g = ChannelGains(filter_k=0.05, l=0.1, Gamma=[])     # [] : the tuned Gamma
        extra = {'road': {'type': 'bump_random', 'speed': 11.11, 'iso_class': 'B', 'seed': 3},
                 'controller_extra': {'estimation': EstimationSettings(probe_amplitude=(1500.0, 1500.0)),
                                      'heave': g, 'pitch': g,
                                      'control_filter': 0.0016}}     # the control law on filtered states
    ctrl = extra.pop('controller_extra', {})
    runs = {b: run_closed_loop(LoopSpec(controller=ControllerConfig(law=law, backend=b, **ctrl),
                                        noise=SensorNoise([1e-4, 1e-3] * 4, seed=1) if ctrl else None, **extra))
            for b in ('numpy', 'kernel')}      # a noise model of its own per run: it carries its random state
    a, k = runs['numpy'], runs['kernel']
    np.testing.assert_allclose(k.theta, a.theta, rtol=1e-9)
    np.testing.assert_allclose(k.x, a.x, rtol=0, atol=1e-9 * np.max(np.abs(a.x)))
    np.testing.assert_allclose(k.w1, a.w1, rtol=0, atol=1e-7 * np.max(np.abs(a.w1)))
    np.testing.assert_allclose(k.w2, a.w2, rtol=0, atol=1e-7 * np.max(np.abs(a.w2)))


def test_long_decay_produces_no_subnormal_floats():
    """After the bump the motion decays for 150 s: without flushing, states, filtered features
    and P run into subnormal floats (x86 computes them ~100x slower; a 1000 s run took twice
    the time per step of a 100 s one: scripts/bench.sh shows the cost). No value may lie
    strictly between 0 and the smallest normal double."""
    tiny = np.finfo(float).tiny
    seen = []

    def subnormal(v):
        a = np.abs(np.asarray(v, dtype=float))
        return bool(np.any((a > 0) & (a < tiny)))

    def observer(k, y, out, rec, r_k, ctrl):
        if k % 1000 == 999:
            seen.append(subnormal(rec.state) or subnormal(y) or any(
                subnormal(a) for ch in (ctrl.heave, ctrl.pitch) for a in (ch.P, ch.Q, ch.Phi_f, ch.W, ch.st)))
    r = run_closed_loop(LoopSpec(duration=150.0), observer=observer, keep=False)
    assert len(seen) == 150 and not any(seen)
    assert r.controller.heave.st[0] == 0.0 or abs(r.controller.heave.st[0]) >= 1e-150
