"""What the controller issue must show, on the in-process closed loop (Table 2, paper x(0), 10 s)."""
import numpy as np
import pytest
from adaptive_suspension_controller.controller import ControllerConfig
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
