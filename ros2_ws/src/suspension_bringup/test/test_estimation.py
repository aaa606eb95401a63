"""Estimation targets of the default law (noise-free, in-process loop), and the root cause of the
rough-road bias: the trapezoidal step mean of the features (docs/estimation.md)."""
import copy

import numpy as np
import pytest
from adaptive_suspension_controller.adaptive import AdaptiveChannel, ChannelGains
from adaptive_suspension_controller.monitor import OK, WARN, estimation_status
from halfcar_sim.plant import HalfCar, HalfCarParams
from halfcar_sim.stepper import PlantEvent, PlantStepper
from suspension_bringup import scenario as S
from suspension_bringup.closedloop import run_closed_loop

ISO_C_60 = {'type': 'iso8608', 'iso_class': 'C', 'speed': 60.0 / 3.6, 'seed': 7}


def _run(data, **controller):
    data = copy.deepcopy(data)
    data.setdefault('controller', {}).update(controller)
    sc = S.validate(data, data['name'])
    return sc, run_closed_loop(sc.loop_spec())


def _errors(r, M, I):
    return r.mass_hat / M - 1.0, r.inertia_hat / I - 1.0


def test_cubic_step_mean_is_exact_to_third_order_and_trapezoid_is_not():
    """The step mean of f(t) = sin(w t) over [t1, t2] from samples at t0..t3, against the integral."""
    dt, w = 1e-3, 2 * np.pi * 12.0
    t = np.arange(4) * dt
    f = np.sin(w * t)
    exact = (np.cos(w * t[1]) - np.cos(w * t[2])) / (w * dt)
    cubic = (13.0 * (f[1] + f[2]) - f[0] - f[3]) / 24.0
    trap = 0.5 * (f[1] + f[2])
    # trapezoid error -dt^2 f''/12 at the midpoint; cubic error 11 dt^4 f''''/720
    mid = 1.5 * dt
    assert trap - exact == pytest.approx(dt ** 2 * (-w ** 2 * np.sin(w * mid)) / 12, rel=1e-3)
    assert abs(cubic - exact) < 11 * dt ** 4 * w ** 4 / 720 * 1.01
    assert abs(cubic - exact) < 1.1 * (11 * 12 / 720) * (w * dt) ** 2 * abs(trap - exact)   # ratio of the two errors


def test_rough_road_bias_is_the_trapezoid_step_mean():
    """ISO C at 60 km/h with a heavier body: the earlier trapezoid scheme is +2 % off, cubic within 0.5 %."""
    data = {'name': 'iso_heavy', 'duration': 20.0, 'plant': {'M': 1890.0, 'I': 937.5}, 'road': ISO_C_60}
    res = {}
    for q in ('trapezoid', 'cubic'):
        sc, r = _run(data, law='proposed_normalized', heave={'quadrature': q}, pitch={'quadrature': q})
        eM, eI = _errors(r, 1890.0, 937.5)
        res[q] = (eM[-1], eI[-1], np.max(np.abs(eM[10000:])), np.max(np.abs(eI[10000:])))
    assert res['trapezoid'][0] > 0.015 and res['trapezoid'][1] > 0.015
    assert max(res['cubic'][2:]) < 0.005


@pytest.mark.parametrize('name', ['bump', 'sine_sweep', 'bump_random', 'heavy_payload', 'sensors_clean'])
def test_shipped_noise_free_scenarios_within_half_a_percent_over_the_last_half(name):
    sc, r = _run(S.load(name).data)
    p = sc.plant_params()
    eM, eI = _errors(r, p.M, p.I)
    half = len(eM) // 2
    assert np.max(np.abs(eM[half:])) < 0.005 and np.max(np.abs(eI[half:])) < 0.005


@pytest.mark.parametrize('cls,kmh,M,I', [('A', 20.0, 1400.0, 600.0), ('B', 60.0, 1590.0, 750.0),
                                         ('C', 100.0, 2000.0, 1000.0), ('D', 60.0, 2000.0, 600.0)])
def test_iso_roads_and_bodies_within_half_a_percent_at_20_s(cls, kmh, M, I):
    data = {'name': 'iso', 'duration': 20.0, 'plant': {'M': M, 'I': I},
            'road': {'type': 'iso8608', 'iso_class': cls, 'speed': kmh / 3.6, 'seed': 7}}
    sc, r = _run(data)
    eM, eI = _errors(r, M, I)
    assert abs(eM[-1]) < 0.005 and abs(eI[-1]) < 0.005


def test_no_drift_on_a_long_rough_road():
    """bump_random for 120 s (the 600 s case is in the study tool): within 0.5 % at every step after 5 s."""
    worst = [0.0]

    def observer(k, y, out, rec, r_k, ctrl):
        if k >= 5000:
            worst[0] = max(worst[0], abs(ctrl.mass_hat / 1590.0 - 1.0), abs(ctrl.inertia_hat / 750.0 - 1.0))
    sc = S.validate(dict(S.load('bump_random').data, duration=120.0))
    run_closed_loop(sc.loop_spec(), observer=observer, keep=False)
    assert 0.0 < worst[0] < 0.005


def test_control_is_as_good_with_cubic_step_means():
    """RMS heave and pitch on the paper's bump within 5 % of the earlier (trapezoid) scheme's."""
    rms = {}
    for q in ('trapezoid', 'cubic'):
        sc, r = _run(S.load('bump').data, heave={'quadrature': q}, pitch={'quadrature': q})
        rms[q] = np.sqrt(np.mean(r.x[:, [0, 2]] ** 2, axis=0))
    assert np.all(np.abs(rms['cubic'] / rms['trapezoid'] - 1.0) < 0.05)


def test_payload_step_is_followed():
    """+300 kg and +25 % inertia at t = 10 s: within 2 % by 3 s after, 0.5 % by 10 s after."""
    data = {'name': 'payload', 'duration': 20.0, 'road': ISO_C_60,
            'plant_events': [{'t': 10.0, 'M': 1890.0, 'I': 937.5}]}
    sc, r = _run(data)
    assert sc.final_plant_params().M == 1890.0
    M = np.where(r.t >= 10.0, 1890.0, 1590.0)
    I = np.where(r.t >= 10.0, 937.5, 750.0)
    eM, eI = _errors(r, M, I)
    e = np.maximum(np.abs(eM), np.abs(eI))
    assert e[10000] > 0.15                       # the step is really there
    assert np.max(e[13000:]) < 0.02              # within 2 % by 3 s after the step
    assert e[-1] < 0.005
    assert r.monitor.samples == 20000


def test_plant_event_changes_the_dynamics_at_its_step():
    """The stepper applies an event before the first step with t_k >= t; the state then follows
    the new plant, and before it the old one (both against a plant built with those values)."""
    ev = PlantEvent.parse([{'t': 0.0105, 'M': 1890.0}])
    x0 = (0.01, 0.0, 0.01, 0.0, 0.0, 0.0, 0.0, 0.0)
    road = (0.0,) * 4
    st = PlantStepper(HalfCar(), 1000.0, x0, events=ev)
    old, new = HalfCar(), HalfCar(HalfCarParams(M=1890.0))
    x = x0
    for k in range(20):
        rec = st.advance(100.0, 50.0, 0, road, road)
        x = (new if k >= 11 else old).step(x, 100.0, 50.0, road, road, 1e-3)
        assert rec.params.M == (1890.0 if k >= 11 else 1590.0)
    assert st.x == x
    assert st.applied[0][0] == 11
    with pytest.raises(ValueError, match='plant event 0'):
        PlantEvent.parse([{'M': 1890.0}])
    with pytest.raises(ValueError, match='unknown HalfCarParams'):
        PlantEvent.parse([{'t': 1.0, 'mass': 1890.0}])


def test_flat_road_after_the_bump_holds_the_estimate_and_says_not_excited():
    data = dict(S.load('bump').data, duration=40.0)
    seen = {}

    def observer(k, y, out, rec, r_k, ctrl):
        if k in (2000, 39999):
            seen[k] = (ctrl.mass_hat, ctrl.inertia_hat, ctrl.excited)
    sc = S.validate(data)
    r = run_closed_loop(sc.loop_spec(), observer=observer)
    sel = r.t >= 10.0
    assert np.ptp(r.mass_hat[sel]) / 1590.0 < 0.001 and np.ptp(r.inertia_hat[sel]) / 750.0 < 0.001
    assert seen[2000][2] == (True, True)
    assert seen[39999][2] == (False, False)
    level, text = estimation_status(*seen[39999][2], seen[39999][0], seen[39999][1])
    assert level == WARN and 'not excited (heave, pitch)' in text
    assert estimation_status(True, True, 1590.0, 750.0)[0] == OK


def test_information_is_the_schur_complement_of_P():
    """information() against the inverse of P's theta-theta entry on a well-conditioned P."""
    ch = AdaptiveChannel('proposed', 2, ChannelGains(Gamma=[1.0]), 1e-3, [0.0, 0.0], 1e-3, backend='numpy')
    A = np.array([[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]])
    ch.P = A
    assert ch.information() == pytest.approx(1.0 / np.linalg.inv(A)[-1, -1], rel=1e-9)   # regularised by 1e-10
    assert ch.excitation() == pytest.approx(ch.information() * 1e-6, rel=1e-12)


def test_a_known_measurement_delay_is_absorbed_and_an_unknown_one_is_not():
    """2-step sensor delay on ISO C at 60 km/h: told the delay, the regression pairs each measured
    interval with the force applied over it and stays within 0.5 %; not told, it runs to a bound."""
    data = {'name': 'delay', 'duration': 10.0, 'road': ISO_C_60, 'noise': {'delay': 2}}
    sc, r = _run(data, measurement_delay=2)
    eM, eI = _errors(r, 1590.0, 750.0)
    assert max(np.max(np.abs(eM[5000:])), np.max(np.abs(eI[5000:]))) < 0.005
    sc, r = _run(data)
    assert r.mass_hat[-1] == pytest.approx(5000.0) or r.mass_hat[-1] == pytest.approx(500.0)


def test_a_five_percent_velocity_gain_error_costs_under_five_percent():
    data = {'name': 'gain', 'duration': 20.0, 'road': ISO_C_60, 'noise': {'scale': [1.0, 1.05] + [1.0] * 6}}
    sc, r = _run(data)
    eM, eI = _errors(r, 1590.0, 750.0)
    assert 0.03 < abs(eM[-1]) < 0.05 and abs(eI[-1]) < 0.005


# --- measurement noise: the instrumented law (issue targets; docs/estimation.md) -------------------
WHITE = [1e-4, 1e-3, 1e-4, 1e-3, 1e-4, 1e-3, 1e-4, 1e-3]     # the typical sensor set, state units
BUMP_RANDOM_20 = dict(S.load('bump_random').data, duration=20.0)
NOISY_ROADS = {'iso_c_60': {'name': 'iso', 'duration': 20.0, 'road': ISO_C_60}, 'bump_random': BUMP_RANDOM_20}


def _run_law(data, law):
    sc = S.validate(S.set_law(copy.deepcopy(data), law), data['name'])
    return sc, run_closed_loop(sc.loop_spec())


def _end_and_worst(r, M=1590.0, I=750.0):
    """|error| at the end and the worst over the last half [1], M and I."""
    eM, eI = _errors(r, M, I)
    h = len(eM) // 2
    return max(abs(eM[-1]), abs(eI[-1])), max(np.max(np.abs(eM[h:])), np.max(np.abs(eI[h:])))


def _at_bound(r, cfg):
    th, tol = r.theta, 1e-12
    return any(bool(np.any(th[:, i] <= (1 + tol) / hi) or np.any(th[:, i] >= (1 - tol) / lo))
               for i, (lo, hi) in enumerate((cfg.mass_range, cfg.inertia_range)))


@pytest.mark.parametrize('road', sorted(NOISY_ROADS))
@pytest.mark.parametrize('scale,tol', [(1.0, 0.02), (3.0, 0.05)])
def test_instrumented_law_knows_M_and_I_under_white_sensor_noise(road, scale, tol):
    """White noise on every state (typical set and three times it), 20 s: proposed_iv within 2 % / 5 %
    at the end and over the whole last half, never at a projection bound; the default law, on the
    same data, runs to a bound (the closed-loop errors-in-variables problem)."""
    data = dict(NOISY_ROADS[road], noise={'sigma': [scale * v for v in WHITE], 'seed': 1})
    sc, r = _run_law(data, 'proposed_iv')
    end, worst = _end_and_worst(r)
    assert end < tol and worst < tol, (end, worst)
    assert not _at_bound(r, sc.controller_config())
    sc, r = _run_law(data, 'proposed_normalized')
    assert _at_bound(r, sc.controller_config())


def test_instrumented_law_holds_on_fig_10_and_noise_free():
    """Fig. 10 (the 50 Hz sinusoid on the measured heave velocity, bump_noise_iv) within 2 % over the
    last half; noise-free on ISO C within 0.2 % over the last half (the probe and the instrument cost
    nothing in accuracy); the shipped sensor scenarios as proposed_iv within 2 % (typical) and 5 % (poor)
    at the end."""
    sc = S.load('bump_noise_iv')
    end, worst = _end_and_worst(run_closed_loop(sc.loop_spec()))
    assert worst < 0.02
    sc, r = _run_law(NOISY_ROADS['iso_c_60'], 'proposed_iv')
    assert _end_and_worst(r)[1] < 0.002
    for name, tol in (('sensors_typical', 0.02), ('sensors_poor', 0.05)):
        data = S.set_law(copy.deepcopy(S.load(name).data), 'proposed_iv')
        assert _end_and_worst(run_closed_loop(S.validate(data, name).loop_spec()))[0] < tol, name


def test_probe_is_the_known_multisine_and_costs_little_force():
    """The probe adds z = A/sqrt(6) sum sin(2 pi f_i t + phi_i) to u_y (RMS A/sqrt(2)); the closed loop
    absorbs most of it (the sliding-mode feedback cancels its effect on s), so the forces grow by
    far less than the probe's own RMS."""
    from adaptive_suspension_controller.controller import PROBE_FREQUENCIES, Probe
    p = Probe((1500.0, 1000.0), seed=4, dt=1e-3)
    z = np.array([p(k) for k in range(200000)])
    assert np.sqrt(np.mean(z ** 2, axis=0)) == pytest.approx((1500.0 / np.sqrt(2), 1000.0 / np.sqrt(2)), rel=0.02)
    spec = np.abs(np.fft.rfft(z[:, 0]))
    f = np.fft.rfftfreq(len(z), 1e-3)
    top = sorted(f[np.argsort(spec)[-6:]])
    np.testing.assert_allclose(top, PROBE_FREQUENCIES, atol=0.01)
    data = NOISY_ROADS['iso_c_60']
    _, with_probe = _run_law(data, 'proposed_iv')
    _, without = _run_law(data, 'proposed_normalized')
    extra = np.sqrt(np.mean(with_probe.u[5000:] ** 2) - np.mean(without.u[5000:] ** 2))
    assert 0.0 < extra < 0.25 * 1500.0 / np.sqrt(2)


def test_control_filter_keeps_fed_back_noise_out_of_the_forces():
    """The 100 Hz low-pass on the states the control law uses (IV_SETTINGS' control_filter) cuts the
    share of the actuator force power above 100 Hz with the typical sensors from over 10 % to under
    6 %; the regression, which sees the unfiltered states, knows M and I as well as without it."""
    from suspension_bringup.analysis import power_share_above
    data = dict(NOISY_ROADS['iso_c_60'], noise={'sigma': WHITE, 'seed': 1})
    shares, worst = {}, {}
    for tau in (0.0, 0.0016):
        d = S.set_law(copy.deepcopy(data), 'proposed_iv')
        d['controller']['control_filter'] = tau
        r = run_closed_loop(S.validate(d, 'x').loop_spec())
        shares[tau] = max(power_share_above(r.u[:, i], 1000.0) for i in (0, 1))
        worst[tau] = _end_and_worst(r)[1]
    assert shares[0.0] > 0.10 and shares[0.0016] < 0.06, shares
    assert max(worst.values()) < 0.02 and abs(worst[0.0016] - worst[0.0]) < 0.002, worst
