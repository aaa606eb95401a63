"""The default estimator with body accelerometers (estimator.AccelIV, ``estimator: auto``) in closed loop, on
roads, bodies and sensor seeds no shipped scenario names: noise-free exact, typical and poor sensors within
2 % and 5 % where the law's own estimator runs to a bound, a payload step followed, a flat road held."""
import copy

import numpy as np
import pytest
from suspension_bringup import scenario as S
from suspension_bringup.closedloop import run_closed_loop

WHITE = [1e-4, 1e-3, 1e-4, 1e-3, 1e-4, 1e-3, 1e-4, 1e-3]
TYPICAL = {'sigma': WHITE, 'force_sigma': 10.0, 'accelerometers': True, 'accel_sigma': [0.02, 0.02]}
POOR = {'sigma': [3 * v for v in WHITE], 'quantum': WHITE, 'force_sigma': 30.0, 'accelerometers': True,
        'accel_sigma': [0.06, 0.06]}
HELD_OUT = {'name': 'held_out', 'duration': 20.0, 'plant': {'M': 1750.0, 'I': 820.0},
            'road': {'type': 'iso8608', 'iso_class': 'D', 'speed': 80.0 / 3.6, 'seed': 23}}


def run(data, **controller):
    data = copy.deepcopy(data)
    data.setdefault('controller', {}).update(controller)
    sc = S.validate(data, data['name'])
    r = run_closed_loop(sc.loop_spec())
    p = sc.final_plant_params()
    return r, r.mass_hat / p.M - 1.0, r.inertia_hat / p.I - 1.0


def worst(e, start):
    return float(np.max(np.abs(e[start:])))


def test_noise_free_accelerometers_give_the_truth():
    """Ideal sensors with accelerometers, a body of 1750 kg / 820 kg m^2 on ISO D at 80 km/h: the rows are
    exact (the piecewise regressor spans the paper plant's forces), M and I within 1e-6 at the end."""
    r, eM, eI = run(dict(HELD_OUT, noise={'accelerometers': True}))
    assert r.controller.estimator == 'accel_iv'
    assert abs(eM[-1]) < 1e-6 and abs(eI[-1]) < 1e-6


@pytest.mark.parametrize('sensors,tol,seed', [(TYPICAL, 0.02, 4), (TYPICAL, 0.02, 9), (POOR, 0.05, 4)])
def test_sensor_noise_default_within_target_where_the_law_runs_to_a_bound(sensors, tol, seed):
    """Typical (poor) sensors: the default within 2 % (5 %) over the whole last half; the same run with the
    law's own estimator (estimator: law, the paper's regression) ends more than 30 % off."""
    data = dict(HELD_OUT, noise={**sensors, 'seed': seed})
    r, eM, eI = run(data)
    h = len(r.t) // 2
    assert worst(eM, h) < tol and worst(eI, h) < tol, (worst(eM, h), worst(eI, h))
    _, eM_law, eI_law = run(data, estimator='law')
    assert max(abs(eM_law[-1]), abs(eI_law[-1])) > 0.3


@pytest.mark.parametrize('sensors,after', [({'accelerometers': True}, 3.0), (TYPICAL, 5.0)])
def test_payload_step_is_followed(sensors, after):
    """+300 kg and +25 % I at 10 s on ISO C at 60 km/h (a road seed of its own): within 2 % from 3 s after
    the step noise-free and from 5 s after it with typical sensors, to the end (20 s)."""
    data = dict(S.load('payload_step').data, name='payload_held_out', noise={**sensors, 'seed': 5})
    data['road'] = dict(data['road'], seed=31)
    r, eM, eI = run(data)
    k = int(round((10.0 + after) * 1000))
    assert worst(eM, k) < 0.02 and worst(eI, k) < 0.02, (worst(eM, k), worst(eI, k))
    assert r.controller.estimators[0].changes >= 1


def test_flat_road_after_the_bump_moves_nothing():
    """The bump then 25 s of flat road. Ideal sensors: nothing new to learn, the estimates move by less than
    1e-9 over t = 15-35 s. Typical sensors: the fed-back noise moves the body and the accelerometers see it,
    so the estimator goes on learning, and stays within 0.5 % of the truth over t = 15-35 s."""
    for noise, moved in (({'accelerometers': True}, 1e-9), ({**TYPICAL, 'seed': 2}, None)):
        r, eM, eI = run(dict(S.load('bump').data, duration=35.0, noise=noise))
        sel = r.t >= 15.0
        if moved is not None:
            assert np.ptp(r.mass_hat[sel]) / r.mass_hat[sel][0] < moved
            assert np.ptp(r.inertia_hat[sel]) / r.inertia_hat[sel][0] < moved
        else:
            assert np.max(np.abs(eM[sel])) < 0.005 and np.max(np.abs(eI[sel])) < 0.005


def test_auto_keeps_the_printed_laws_and_no_accelerometers_as_they_were():
    """estimator auto: without accelerometers the run is bit for bit the law's own (estimator: law); the
    paper's comparison laws keep their own estimator even with accelerometers."""
    data = dict(S.load('bump').data, duration=3.0)
    a, _, _ = run(data)
    b, _, _ = run(data, estimator='law')
    np.testing.assert_array_equal(a.theta, b.theta)
    assert a.controller.estimator == 'law'
    c, _, _ = run(dict(data, noise={'accelerometers': True}), law='proposed')
    assert c.controller.estimator == 'law'


def _probe_run(data, **controller):
    data = copy.deepcopy(data)
    data.setdefault('controller', {}).update(controller)
    sc = S.validate(data, data['name'])
    scale = []
    r = run_closed_loop(sc.loop_spec(), observer=lambda k, y, out, rec, r_k, ctrl: scale.append(
        tuple(ctrl.probe.scale) if ctrl.probe is not None else (0.0, 0.0)))
    p = sc.final_plant_params()
    return r, r.mass_hat / p.M - 1.0, r.inertia_hat / p.I - 1.0, np.array(scale)


def test_scheduled_probe_runs_where_information_lacks_and_not_where_the_road_gives_it():
    """Typical sensors, told to the controller. lqr_adaptive on a smooth road (ISO A, 20 km/h, a road seed of
    its own): without the probe the estimates are more than 2 % off over the last half, with the scheduled
    probe (1000 N max) within 1 %. The default law on ISO C at 60 km/h: its fed-back noise excites the body
    enough, the heave probe never runs."""
    smooth = {'name': 'smooth', 'duration': 20.0, 'noise': {**TYPICAL, 'seed': 6},
              'controller': {'sensor_sigma': WHITE},
              'road': {'type': 'iso8608', 'iso_class': 'A', 'speed': 20.0 / 3.6, 'seed': 41}}
    r, eM, eI, scale = _probe_run(smooth, law='lqr_adaptive', probe_max=[0.0, 0.0])
    h = len(r.t) // 2
    assert max(worst(eM, h), worst(eI, h)) > 0.02
    r, eM, eI, scale = _probe_run(smooth, law='lqr_adaptive')
    assert worst(eM, h) < 0.01 and worst(eI, h) < 0.01, (worst(eM, h), worst(eI, h))
    assert scale[:, 0].max() > 0.0
    iso_c = dict(smooth, road={'type': 'iso8608', 'iso_class': 'C', 'speed': 60.0 / 3.6, 'seed': 41})
    r, eM, eI, scale = _probe_run(iso_c)
    assert scale[:, 0].max() == 0.0
    assert worst(eM, h) < 0.02 and worst(eI, h) < 0.02


def test_known_delay_and_missing_states_keep_the_rows_aligned():
    """A 2-step sensor delay told to the controller (measurement_delay), estimator: accel_iv named, ideal
    accelerometers (delayed alike): the rows pair each delayed sample with the force of its interval, and the
    estimates are exact (1e-6), also when the controller misses the states of steps 3000-3004 (the plant
    steps on passive, the regression restarts)."""
    data = {'name': 'delay', 'duration': 8.0, 'noise': {'accelerometers': True, 'delay': 2},
            'controller': {'measurement_delay': 2, 'estimator': 'accel_iv'},
            'road': {'type': 'iso8608', 'iso_class': 'C', 'speed': 60.0 / 3.6, 'seed': 17}}
    r, eM, eI = run(data)
    assert r.controller.estimator == 'accel_iv'
    assert abs(eM[-1]) < 1e-6 and abs(eI[-1]) < 1e-6
    sc = S.validate(data, 'delay')
    r = run_closed_loop(sc.loop_spec(), answers=lambda step: not 3000 <= step < 3005)
    assert r.controller.steps == len(r.t) - 5
    assert abs(r.mass_hat[-1] / 1590.0 - 1) < 1e-6 and abs(r.inertia_hat[-1] / 750.0 - 1) < 1e-6
