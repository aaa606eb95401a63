"""The plant's real components against independent references: scipy's PCHIP for the curves, the
matrix exponential of the airborne car for a drop and its landing, the exact first-order response for
the actuator, scipy's solve_ivp with contact events for the whole plant, and plain Python against the
compiled kernels."""
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from halfcar_sim.actuator import ActuatorLimits
from halfcar_sim.components import BumpStop, Curve, PlantComponents, pchip_slopes
from halfcar_sim.plant import HalfCar, HalfCarParams
from scipy.integrate import solve_ivp
from scipy.interpolate import PchipInterpolator

# A digressive damper (steep to 0.1 m/s, then blow-off) and a progressive spring, of no shipped car.
DAMPER = {'velocity': [-1.2, -0.4, -0.12, 0.0, 0.1, 0.35, 1.1],
          'front': [-2900.0, -1500.0, -700.0, 0.0, 1100.0, 2300.0, 4100.0],
          'rear': [-2600.0, -1300.0, -600.0, 0.0, 1000.0, 2000.0, 3700.0]}
SPRING = {'deflection': [-0.09, -0.05, 0.0, 0.05, 0.09],
          'front': [-2300.0, -1050.0, 0.0, 1000.0, 2000.0],
          'rear': [-2100.0, -950.0, 0.0, 900.0, 1850.0]}
FULL = {'tyre_contact': 'one_sided', 'spring_curve': SPRING, 'damper_curve': DAMPER,
        'bump_stop': {'clearance': 0.03, 'stiffness': 4.0e6, 'exponent': 2.0}}


def _eval(curve: Curve, axle: str, v: float) -> float:
    """A curve as the plant evaluates it: the front or rear damper force of a plant with only that curve."""
    plant = HalfCar(HalfCarParams(), PlantComponents(damper_curve=curve))
    x = (0.0, v, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)      # body heave rate v: both deflection rates are v
    o = plant.outputs(x, 0.0, 0.0, (0.0, 0.0, 0.0, 0.0))
    return o.front_damper_force if axle == 'front' else o.rear_damper_force


def test_pchip_slopes_equal_scipy():
    rng = np.random.default_rng(11)
    for n in (2, 3, 4, 7, 12):
        x = np.cumsum(rng.uniform(0.01, 0.3, n))
        y = np.cumsum(rng.uniform(-1.0, 3.0, n))        # not monotone: the shape-preserving zeros too
        want = PchipInterpolator(x, y).derivative()(x)
        np.testing.assert_allclose(pchip_slopes(list(x), list(y)), want, rtol=1e-12, atol=1e-12)


def test_curve_in_the_plant_equals_scipy_pchip_and_extends_linearly():
    curve = Curve.parse(DAMPER, 'plant.damper_curve', 'velocity')
    for axle in ('front', 'rear'):
        ref = PchipInterpolator(DAMPER['velocity'], DAMPER[axle])
        for v in np.linspace(-1.19, 1.09, 37):
            assert _eval(curve, axle, v) == pytest.approx(float(ref(v)), rel=1e-12, abs=1e-9)
        slope_hi = float(ref.derivative()(1.1))
        slope_lo = float(ref.derivative()(-1.2))
        assert _eval(curve, axle, 2.0) == pytest.approx(DAMPER[axle][-1] + slope_hi * 0.9, rel=1e-12)
        assert _eval(curve, axle, -3.0) == pytest.approx(DAMPER[axle][0] - slope_lo * 1.8, rel=1e-12)


@pytest.mark.parametrize('change,match', [
    (lambda d: d.update(velocity=[-1.2, -0.4, -0.12, 0.0, 0.35, 0.1, 1.1]), 'velocity must be strictly increasing'),
    (lambda d: d.update(front=[-2900.0, -1500.0, -1600.0, 0.0, 1100.0, 2300.0, 4100.0]),
     'front must be strictly increasing'),
    (lambda d: d.update(velocity=[-1.0, 1.0], front=[-1.0, 1.0], rear=[-1.0, 1.0]), 'at least 3 points'),
    (lambda d: d.update(rear=[-2600.0, -1300.0, 0.0, 1000.0]), 'rear has 4 values.*equal length'),
    (lambda d: d.update(front=[-2900.0, -1500.0, -700.0, 0.0, float('nan'), 2300.0, 4100.0]), 'front must be finite'),
    (lambda d: d.update(front=[-2900.0, -1500.0, -700.0, 10.0, 1100.0, 2300.0, 4100.0]), 'front must be 0 N'),
    (lambda d: d.update(velocity=[-1.2, -0.4, -0.12, 0.05, 0.1, 0.35, 1.1]), 'must hold 0'),
    (lambda d: d.pop('rear'), 'lists velocity, front, rear'),
])
def test_bad_curves_are_refused_with_the_key_path(change, match):
    d = {k: list(v) for k, v in DAMPER.items()}
    change(d)
    with pytest.raises(ValueError, match=match) as e:
        PlantComponents.from_mapping({'damper_curve': d})
    assert 'plant.damper_curve' in str(e.value)


def test_bump_stop_law():
    plant = HalfCar(HalfCarParams(), PlantComponents(bump_stop=BumpStop(0.05, 2.0e6, 2.0)))

    def stop_forces(yc, y1, y2):        # the plant's bump-stop forces at front, rear deflections yc - y1, yc - y2
        o = plant.outputs((yc, 0.0, 0.0, 0.0, y1, 0.0, y2, 0.0), 0.0, 0.0, (0.0, 0.0, 0.0, 0.0))
        return o.front_bump_stop_force, o.rear_bump_stop_force
    assert stop_forces(0.049, 0.0, 0.098) == (0.0, 0.0)          # within the clearance, both ways
    front, rear = stop_forces(0.0, 0.08, -0.07)                  # compression 0.08, rebound 0.07
    assert front == pytest.approx(-2.0e6 * 0.03 ** 2, rel=1e-12)
    assert rear == pytest.approx(2.0e6 * 0.02 ** 2, rel=1e-12)
    x = (0.07, 0.0, 0.0, 0.0, 0.0, 0.0, -0.01, 0.0)     # front deflection 0.07, rear 0.08
    o = plant.outputs(x, 0.0, 0.0, (0.0, 0.0, 0.0, 0.0))
    assert o.front_bump_stop_force == pytest.approx(2.0e6 * 0.02 ** 2, rel=1e-12)
    assert o.rear_bump_stop_force == pytest.approx(2.0e6 * 0.03 ** 2, rel=1e-12)
    p = plant.params
    d = plant.derivative(x, 0.0, 0.0, (0.0, 0.0, 0.0, 0.0))
    ff = p.k_f1 * 0.07 + p.k_nf1 * 0.07 ** 3 + 2.0e6 * 0.02 ** 2
    fr = p.k_r1 * 0.08 + p.k_nr1 * 0.08 ** 3 + 2.0e6 * 0.03 ** 2
    assert d[1] == pytest.approx(-(ff + fr) / p.M, rel=1e-12)
    for bad in ({'clearance': 0.0, 'stiffness': 1.0}, {'clearance': 0.05}, {'clearance': 0.05, 'stiffness': 1e6,
                                                                             'exponent': 0.5}):
        with pytest.raises(ValueError, match='plant.bump_stop'):
            PlantComponents.from_mapping({'bump_stop': bad})


def _airborne_matrices(p: HalfCarParams, c: float):
    """x' = A x + f of the car with both tyres in the air (linear spring k1, damper c both ways, small phi):
    the tyres carry nothing, so the wheels feel the static loads as constant forces."""
    ff, fr = p.static_loads()
    A = np.zeros((8, 8))
    # dy_f = y_c + a phi - y_1, dy_r = y_c - b phi - y_2; F = k dy + c dy'.
    gf = np.array([1.0, p.a, -1.0, 0.0])    # d(dy_f)/d(y_c, phi, y_1, y_2)
    gr = np.array([1.0, -p.b, 0.0, -1.0])
    pos, vel = [0, 2, 4, 6], [1, 3, 5, 7]
    # Generalised forces of each suspension force F: body -F, pitch -a F (front) / +b F (rear), wheel +F.
    for g, k, arm, wheel in ((gf, p.k_f1, -p.a, 5), (gr, p.k_r1, p.b, 7)):
        for col in range(4):
            for row, gain, mass in ((1, -1.0, p.M), (3, arm, p.I), (wheel, 1.0, p.m_f if wheel == 5 else p.m_r)):
                A[row, pos[col]] += gain * k * g[col] / mass
                A[row, vel[col]] += gain * c * g[col] / mass
    for i in range(4):
        A[pos[i], vel[i]] = 1.0
    f = np.zeros(8)
    f[5], f[7] = -ff / p.m_f, -fr / p.m_r
    return A, f


def test_drop_lands_when_the_exact_airborne_solution_says():
    """The car lifted 12 cm (above the tyres' static deflection): a free fall of its centre of mass at g,
    then landing when the total tyre force F_static - k2 (y_w) - b2 y_w' comes back above 0."""
    p = HalfCarParams(k_nf1=0.0, k_nr1=0.0, b_e=1300.0, b_c=1300.0)
    plant = HalfCar(p, PlantComponents(tyre_contact='one_sided'))
    h, dt = 0.12, 1e-3
    x0 = (h, 0.0, 0.0, 0.0, h, 0.0, h, 0.0)
    A, f = _airborne_matrices(p, 1300.0)
    aug = np.zeros((9, 9))
    aug[:8, :8], aug[:8, 8] = A, f

    def exact(t):
        return (scipy.linalg.expm(aug * t) @ np.r_[x0, 1.0])[:8]

    def normal(t, axle):
        x = exact(t)
        (k2, b2, i, F) = (p.k_f2, p.b_f2, 4, p.static_loads()[0]) if axle == 0 else \
            (p.k_r2, p.b_r2, 6, p.static_loads()[1])
        return F - k2 * x[i] - b2 * x[i + 1]

    ts = np.arange(0.0, 0.3, 1e-4)
    landing = []
    for axle in (0, 1):
        n = np.array([normal(t, axle) for t in ts])
        i = int(np.argmax(n > 0.0))
        assert i > 0, 'the exact solution lands within 0.3 s'
        landing.append(scipy.optimize.brentq(normal, ts[i - 1], ts[i], args=(axle,), xtol=1e-12))
    first = min(landing)
    # The fixed-step plant: the first step at which each tyre is in contact again.
    x, k = x0, 0
    mtot = p.M + p.m_f + p.m_r
    g = sum(p.static_loads()) / mtot
    contact_at = [None, None]
    while None in contact_at and k < 400:
        o = plant.outputs(x, 0.0, 0.0, (0.0, 0.0, 0.0, 0.0))
        t = k * dt
        if t < first:
            com = (p.M * x[0] + p.m_f * x[4] + p.m_r * x[6]) / mtot
            assert com == pytest.approx(h - 0.5 * g * t * t, abs=1e-12)     # free fall of the centre of mass
            assert o.front_contact == 0.0 and o.rear_contact == 0.0
        for axle, flag in ((0, o.front_contact), (1, o.rear_contact)):
            if flag and contact_at[axle] is None:
                contact_at[axle] = t
        x = plant.step(x, 0.0, 0.0, (0.0,) * 4, (0.0,) * 4, dt)
        k += 1
    for axle in (0, 1):
        assert abs(contact_at[axle] - landing[axle]) <= dt, (axle, contact_at[axle], landing[axle])
    assert first > 0.02     # a real flight, not a step or two


def test_actuator_step_response_and_delay():
    dt, fc, delay = 1e-3, 20.0, 3
    tau = 1.0 / (2 * math.pi * fc)
    st = ActuatorLimits(bandwidth_hz=fc, delay_steps=delay).start(dt)
    u_prev, applied, lag = (0.0, 0.0), [], []
    for _ in range(200):
        lag.append(st.lag[0])
        v1, v2, limited = st.step(1000.0, -500.0, u_prev)
        applied.append(v1)
        u_prev = (v1, v2)
        assert not limited
    for k in range(200):
        t_on = (k - delay) * dt        # the command of step 0 reaches the lag at step `delay`
        want_state = 1000.0 * (1.0 - math.exp(-t_on / tau)) if k >= delay else 0.0
        assert lag[k] == pytest.approx(want_state, abs=1e-6 * 1000.0)
        # Mean over [t_k, t_k+1) of the exact response: the impulse the body receives.
        if k >= delay:
            mean = 1000.0 * (1.0 - tau / dt * (math.exp(-t_on / tau) - math.exp(-(t_on + dt) / tau)))
        else:
            mean = 0.0
        assert applied[k] == pytest.approx(mean, abs=1e-6 * 1000.0)
    assert u_prev[1] == pytest.approx(-500.0 * (1 - tau / dt * (math.exp(-(196 * dt) / tau)
                                                               - math.exp(-(197 * dt) / tau))), abs=1e-9)


def test_actuator_limits_still_act_and_ideal_is_bit_for_bit_the_old_rule():
    a = ActuatorLimits(force_limit=3000.0, slew_limit=2.0e5)
    st = a.start(1e-3)
    v1, v2, limited = st.step(5000.0, -100.0, (0.0, 0.0))
    assert (v1, v2, limited) == (200.0, -100.0, True)
    # The ideal path (no lag, no delay) is the former rule, ActuatorLimits.apply, bit for bit.
    rng = np.random.default_rng(5)
    for lim, slew in ((3000.0, 0.0), (3000.0, 2.0e5), (20000.0, 0.0)):
        act = ActuatorLimits(force_limit=lim, slew_limit=slew)
        st, prev = act.start(1e-3), (0.0, 0.0)
        for u1, u2 in rng.uniform(-6000.0, 6000.0, (300, 2)):
            v1, v2, limited = st.step(u1, u2, prev)
            w1, w2 = act.apply(u1, prev[0], 1e-3), act.apply(u2, prev[1], 1e-3)
            assert (v1, v2, limited) == (w1, w2, w1 != u1 or w2 != u2)
            prev = (v1, v2)
    lagged = ActuatorLimits(force_limit=3000.0, bandwidth_hz=10.0).start(1e-3)
    v1, _, limited = lagged.step(5000.0, 0.0, (0.0, 0.0))
    assert limited and 0.0 < v1 < 3000.0 * (1 - math.exp(-2 * math.pi * 10.0 * 1e-3))
    with pytest.raises(ValueError, match='delay_steps'):
        ActuatorLimits(delay_steps=1.5)
    with pytest.raises(ValueError, match='bandwidth_hz'):
        ActuatorLimits(bandwidth_hz=-1.0)


def _reference_rhs(p: HalfCarParams, road, comp: dict):
    """The plant with every component written again (scipy's PCHIP, the bump law, the one-sided tyre)."""
    sx, dx = comp['spring_curve']['deflection'], comp['damper_curve']['velocity']
    sc = {ax: PchipInterpolator(sx, comp['spring_curve'][ax]) for ax in ('front', 'rear')}
    dc = {ax: PchipInterpolator(dx, comp['damper_curve'][ax]) for ax in ('front', 'rear')}
    bump = comp['bump_stop']
    stat = p.static_loads()

    def curve(ip, x, v):
        lo, hi = x[0], x[-1]
        if v < lo:
            return float(ip(lo) + ip.derivative()(lo) * (v - lo))
        if v > hi:
            return float(ip(hi) + ip.derivative()(hi) * (v - hi))
        return float(ip(v))

    def susp(ax, dy, dyd):
        e = abs(dy) - bump['clearance']
        fb = math.copysign(bump['stiffness'] * e ** bump['exponent'], dy) if e > 0 else 0.0
        return curve(sc[ax], sx, dy) + curve(dc[ax], dx, dyd) + fb

    def tyre(k2, b2, y, yd, z, zd, F):
        Z = k2 * (y - z) + b2 * (yd - zd)
        return min(Z, F)

    def rhs(t, x):
        yc, ycd, ph, phd, y1, y1d, y2, y2d = x
        _, zf, vf, zr, vr = (float(v[0]) for v in road.at_times(np.array([t])))
        ff = susp('front', yc + p.a * math.sin(ph) - y1, ycd + p.a * phd * math.cos(ph) - y1d)
        fr = susp('rear', yc - p.b * math.sin(ph) - y2, ycd - p.b * phd * math.cos(ph) - y2d)
        zf_ = tyre(p.k_f2, p.b_f2, y1, y1d, zf, vf, stat[0])
        zr_ = tyre(p.k_r2, p.b_r2, y2, y2d, zr, vr, stat[1])
        return [ycd, (-ff - fr) / p.M, phd, (-p.a * ff + p.b * fr) / p.I,
                y1d, (ff - zf_) / p.m_f, y2d, (fr - zr_) / p.m_r]

    def contact(axle):
        def ev(t, x):
            _, zf, vf, zr, vr = (float(v[0]) for v in road.at_times(np.array([t])))
            if axle == 0:
                return stat[0] - p.k_f2 * (x[4] - zf) - p.b_f2 * (x[5] - vf)
            return stat[1] - p.k_r2 * (x[6] - zr) - p.b_r2 * (x[7] - vr)
        ev.terminal = True
        return ev
    return rhs, [contact(0), contact(1)]


def test_whole_plant_matches_solve_ivp_with_contact_events():
    """A 9 cm bump at 50 km/h throws the wheels of a car with every component: the fixed-step plant
    against DOP853 restarted at every contact switch, within 1e-4 of each signal's peak."""
    from road_profile_publisher.profiles import Bump, RoadInput
    p = HalfCarParams()
    plant = HalfCar(p, PlantComponents.from_mapping(FULL))
    road = RoadInput(Bump(0.09, 0.5, 1.0), speed=50 / 3.6, wheelbase=p.a + p.b)
    dt, n = 1e-3, 1500
    t = np.arange(n + 1) * dt
    _, zf, vf, zr, vr = road.at_times(t)
    xs, x, airborne = [], (0.0,) * 8, 0
    for k in range(n):
        xs.append(x)
        o = plant.outputs(x, 0.0, 0.0, (zf[k], vf[k], zr[k], vr[k]))
        airborne += (o.front_contact == 0.0) + (o.rear_contact == 0.0)
        x = plant.step(x, 0.0, 0.0, (zf[k], vf[k], zr[k], vr[k]), (zf[k + 1], vf[k + 1], zr[k + 1], vr[k + 1]), dt)
    xs.append(x)
    assert airborne > 20, 'the bump must throw a wheel for the contact switch to be tested'
    rhs, events = _reference_rhs(p, road, FULL)
    t0, y0, ref_t, ref_y = 0.0, np.zeros(8), [], []
    while t0 < t[-1] - 1e-12:
        sol = solve_ivp(rhs, (t0, t[-1]), y0, method='DOP853', rtol=1e-10, atol=1e-12, max_step=2e-4,
                        events=events, dense_output=True)
        t_end = sol.t[-1]
        mask = (t >= t0) & (t <= t_end)
        ref_t.extend(t[mask])
        ref_y.extend(sol.sol(t[mask]).T)
        t0, y0 = t_end + 1e-9, sol.y[:, -1]    # past the switch: the event is not found again at once
    ref = np.array(ref_y)
    got = np.array(xs)[np.searchsorted(t, ref_t)]
    for i in range(8):
        peak = np.max(np.abs(ref[:, i]))
        err = np.max(np.abs(got[:, i] - ref[:, i]))
        assert err < 1e-4 * peak + 1e-12, (i, err, peak)


_PY_RUN = r'''
import json, sys
from halfcar_sim.components import PlantComponents
from halfcar_sim.plant import HalfCar, HalfCarParams
from road_profile_publisher.profiles import Bump, RoadInput
import numpy as np
comp = PlantComponents.from_mapping(json.loads(sys.argv[1]))
plant = HalfCar(HalfCarParams(), comp)
road = RoadInput(Bump(0.09, 0.5, 1.0), speed=50 / 3.6, wheelbase=2.95)
t = np.arange(1501) * 1e-3
_, zf, vf, zr, vr = road.at_times(t)
x, out = (0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0), []
for k in range(1500):
    r0, r1 = (zf[k], vf[k], zr[k], vr[k]), (zf[k + 1], vf[k + 1], zr[k + 1], vr[k + 1])
    out.append(list(map(float, plant.outputs(x, 300.0, -200.0, r0))))
    x = plant.step(x, 300.0, -200.0, r0, r1, 1e-3)
from suspension_common.jit import BACKEND
print(json.dumps({'x': list(map(float, x)), 'outputs': out, 'backend': BACKEND}))
'''


def test_plain_python_equals_the_compiled_kernel_with_every_component():
    runs = {}
    for jit in ('1', '0'):
        env = {**os.environ, 'SUSPENSION_JIT': jit}
        res = subprocess.run([sys.executable, '-c', _PY_RUN, json.dumps(FULL)], env=env, capture_output=True,
                             text=True, timeout=300, check=True)
        runs[jit] = json.loads(res.stdout)
    assert runs['0']['backend'] == 'python' and runs['1']['backend'] == 'numba'
    np.testing.assert_allclose(runs['1']['x'], runs['0']['x'], rtol=0, atol=1e-9)
    a, b = np.array(runs['1']['outputs']), np.array(runs['0']['outputs'])
    scale = np.maximum(np.max(np.abs(b), axis=0), 1.0)
    assert np.max(np.abs(a - b) / scale) < 1e-9
    assert np.min(b[:, 14:16]) == 0.0 and np.max(np.abs(b[:, 12:14])) > 0.0     # a wheel flew, a stop was hit


def test_bouncing_without_damping_keeps_its_energy():
    """A symmetric car without damping dropped 12 cm bounces on one-sided tyres for 3 s: its energy (motion,
    springs, and the tyres' one-sided potential, in which gravity lives in these deviation coordinates) stays
    what it was, so the split steps at every landing and lift-off lose nothing the model does not dissipate."""
    p = HalfCarParams(a=1.4, b=1.4, m_f=130.0, m_r=130.0, k_nf1=0.0, k_nr1=0.0, k_f2=180000.0, k_r2=180000.0,
                      b_f2=1e-9, b_r2=1e-9, b_e=1e-9, b_c=1e-9)
    plant = HalfCar(p, PlantComponents(tyre_contact='one_sided'))
    F = p.static_loads()

    def tyre_potential(s, k, f):      # the integral of min(k s, f)
        return 0.5 * k * s * s if s <= f / k else f * f / (2 * k) + f * (s - f / k)

    def energy(x):
        yc, ycd, _, phd, y1, y1d, y2, y2d = x
        return (0.5 * (p.M * ycd ** 2 + p.I * phd ** 2 + p.m_f * y1d ** 2 + p.m_r * y2d ** 2)
                + 0.5 * p.k_f1 * (yc - y1) ** 2 + 0.5 * p.k_r1 * (yc - y2) ** 2
                + tyre_potential(y1, p.k_f2, F[0]) + tyre_potential(y2, p.k_r2, F[1]))
    x = (0.12, 0.0, 0.0, 0.0, 0.12, 0.0, 0.12, 0.0)
    e0, worst, switches, last = energy(x), 0.0, 0, 0.0
    for _ in range(3000):
        x = plant.step(x, 0.0, 0.0, (0.0,) * 4, (0.0,) * 4, 1e-3)
        worst = max(worst, abs(energy(x) - e0))
        c = plant.outputs(x, 0.0, 0.0, (0.0,) * 4).front_contact
        switches += c != last
        last = c
    assert switches >= 6                    # several landings and lift-offs
    assert worst < 2e-5 * e0, worst / e0    # measured 4.9e-6 at 1 kHz
