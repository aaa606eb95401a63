"""The default estimator with body accelerometers (estimator.AccelIV, ``estimator: auto``) in closed loop, on
roads, bodies and sensor seeds no shipped scenario names: noise-free exact, typical and poor sensors within
2 % and 5 % where the law's own estimator runs to a bound, a payload step followed, a flat road held."""
import copy
import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest
from adaptive_suspension_controller.component import ControllerComponent
from halfcar_sim.component import TruthOut
from suspension_bringup import scenario as S
from suspension_bringup.closedloop import build_bus, run_closed_loop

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


def _restarted(data, restarts, down=2.0, hold=1.0, resume=True):
    """The in-process loop with the controller killed at each time of ``restarts`` [s]: silent for ``down`` s
    (the plant times out and runs passive), then a new controller, resumed from the old one's last estimates
    (``resume``) as the node's resume_estimates does, else from its initial values. Returns theta_hat per step
    (of the controller running then), the estimates each restart resumed from, and the final plant."""
    sc = S.validate(copy.deepcopy(data), data['name'])
    spec = sc.loop_spec()
    rate = spec.rate
    due = {int(round(t * rate)): int(round((t + down) * rate)) for t in restarts}
    st = {'until': -1, 'kept': None}
    bus = build_bus(spec, answers=lambda k: k >= st['until'])
    theta = np.full((int(round(spec.duration * rate)), 2), np.nan)
    kept = []

    def listen(rec):
        if type(rec) is not TruthOut:
            return
        k, c = rec.step, bus.controller.ctrl
        theta[k] = c.heave.theta_hat, c.pitch.theta_hat
        if k in due:
            e = bus.controller.estimates(k * bus.dt_ns)
            st['kept'] = SimpleNamespace(regressor=e.regressor, w1_hat=e.w1_hat, w2_hat=e.w2_hat, t=k / rate,
                                         theta1_hat=e.theta1_hat, theta2_hat=e.theta2_hat)
            kept.append(st['kept'])
            st['until'] = due[k]
            bus.controller = ControllerComponent(dataclasses.replace(spec.controller, rate=rate), bus.dt_ns)
        if st['kept'] is not None and k + 1 == st['until']:
            if resume:
                bus.controller.resume(st['kept'], hold)
            st['kept'] = None
    bus.listen = listen
    bus.run()
    return theta, kept, sc.final_plant_params()


def test_a_controller_killed_and_resumed_keeps_the_estimates():
    """Typical sensors on ISO D at 80 km/h, a body of 1750 kg / 820 kg m^2: the controller killed at 20, 35 and
    50 s, 2 s of silence (passive steps), then started again. Resumed from the last estimates, it starts from
    them exactly and M, I stay within 0.5 % of the truth from 2 s after each restart on (the restart study of
    the soak's finding: 0.24 % worst over 12 restarts, 4 bodies and seeds); started from its initial values
    instead, it is more than 2 % off after the restart."""
    data = dict(HELD_OUT, duration=60.0, noise={**TYPICAL, 'seed': 3},
                road={'type': 'iso8608', 'iso_class': 'D', 'speed': 80.0 / 3.6, 'seed': 29},
                controller={'sensor_sigma': WHITE})
    theta, kept, p = _restarted(data, (20.0, 35.0, 50.0))
    for e in kept:
        k = int(round((e.t + 2.0) * 1000))          # the first step the new controller answered
        assert tuple(theta[k]) == (e.theta1_hat, e.theta2_hat)
    eM, eI = 1.0 / theta[:, 0] / p.M - 1.0, 1.0 / theta[:, 1] / p.I - 1.0
    for t in (20.0, 35.0, 50.0):
        after = slice(int((t + 2.0) * 1000), int((t + 15.0) * 1000))
        assert worst(eM[after], 0) < 0.005 and worst(eI[after], 0) < 0.005, (t, worst(eM[after], 0),
                                                                             worst(eI[after], 0))
    theta, _, p = _restarted(data, (20.0,), resume=False)
    k = int(22.0 * 1000)
    assert max(abs(1.0 / theta[k, 0] / p.M - 1.0), abs(1.0 / theta[k, 1] / p.I - 1.0)) > 0.02
