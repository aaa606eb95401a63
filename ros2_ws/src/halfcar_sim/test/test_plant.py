"""The fixed-step half-car plant against independent expectations."""
import math

import numpy as np
import pytest
from halfcar_sim.plant import FLAT_ROAD, HalfCar, HalfCarParams, hermite_midpoint
from road_profile_publisher.profiles import Bump, RoadInput
from scipy.integrate import solve_ivp

X0 = (0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0)   # the paper's initial conditions


def test_static_loads_eq6_table2():
    front, rear = HalfCarParams().static_loads()
    # By hand: M g b/(a+b) + m_f g = 1590*9.81*1.77/2.95 + 120*9.81 = 9358.74 + 1177.20
    assert front == pytest.approx(10535.94, abs=0.005)
    # M g a/(a+b) + m_r g = 1590*9.81*1.18/2.95 + 150*9.81 = 6239.16 + 1471.50
    assert rear == pytest.approx(7710.66, abs=0.005)
    assert round(front) == 10536 and int(rear) == 7710   # eq. (6) with g = 9.81 (docs/paper-notes.md)


@pytest.mark.parametrize('field,value', [('M', -1.0), ('I', 0.0), ('a', float('nan')),
                                         ('k_f2', float('inf')), ('k_nf1', -1.0), ('b_c', 0.0)])
def test_invalid_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=rf'HalfCarParams\.{field}\b'):
        HalfCarParams(**{field: value})


def test_overrides_refuse_unknown_fields():
    assert HalfCarParams().with_overrides(M=1800).M == 1800.0
    with pytest.raises(ValueError, match='mass'):
        HalfCarParams().with_overrides(mass=1800)


def test_hermite_midpoint_is_exact_for_cubics():
    def z(t):
        return 0.3 - 2.0 * t + 5.0 * t * t - 7.0 * t ** 3

    def v(t):
        return -2.0 + 10.0 * t - 21.0 * t * t
    h = 0.37
    mid = hermite_midpoint((z(0), v(0), 2 * z(0), 2 * v(0)), (z(h), v(h), 2 * z(h), 2 * v(h)), h)
    assert mid[0] == pytest.approx(z(h / 2), rel=1e-13)
    assert mid[1] == pytest.approx(v(h / 2), rel=1e-13)
    assert mid[3] == pytest.approx(2 * v(h / 2), rel=1e-13)


def reference_rhs(p: HalfCarParams, road: RoadInput):
    """Eq. (1) written out again, independently of HalfCar, with the exact road."""
    def rhs(t, x):
        yc, ycd, ph, phd, y1, y1d, y2, y2d = x
        _, zf, vf, zr, vr = (float(v[0]) for v in road.at_times(np.array([t])))
        dyf, dyr = yc + p.a * math.sin(ph) - y1, yc - p.b * math.sin(ph) - y2
        vdf, vdr = ycd + p.a * phd * math.cos(ph) - y1d, ycd - p.b * phd * math.cos(ph) - y2d
        Fsf, Fsr = p.k_f1 * dyf + p.k_nf1 * dyf ** 3, p.k_r1 * dyr + p.k_nr1 * dyr ** 3
        Fdf = (p.b_e if vdf > 0 else p.b_c) * vdf
        Fdr = (p.b_e if vdr > 0 else p.b_c) * vdr
        Ftf, Fbf = p.k_f2 * (y1 - zf), p.b_f2 * (y1d - vf)
        Ftr, Fbr = p.k_r2 * (y2 - zr), p.b_r2 * (y2d - vr)
        return [ycd, (-Fdf - Fdr - Fsf - Fsr) / p.M,
                phd, (-p.a * (Fdf + Fsf) + p.b * (Fdr + Fsr)) / p.I,
                y1d, (Fsf + Fdf - Ftf - Fbf) / p.m_f,
                y2d, (Fsr + Fdr - Ftr - Fbr) / p.m_r]
    return rhs


def test_rk4_at_1khz_matches_solve_ivp_on_passive_bump_run():
    p = HalfCarParams()
    plant = HalfCar(p)
    road = RoadInput(Bump(0.035, 0.40, 2.0), speed=40 / 3.6, wheelbase=p.a + p.b)
    dt, n = 1e-3, 2000
    t = np.arange(n + 1) * dt
    _, zf, vf, zr, vr = road.at_times(t)
    x = X0
    heave = [x[0]]
    for k in range(n):
        x = plant.step(x, 0.0, 0.0, (zf[k], vf[k], zr[k], vr[k]),
                       (zf[k + 1], vf[k + 1], zr[k + 1], vr[k + 1]), dt)
        heave.append(x[0])
    sol = solve_ivp(reference_rhs(p, road), (0.0, t[-1]), X0, method='DOP853', t_eval=t,
                    rtol=1e-10, atol=1e-13, max_step=2e-4)
    assert sol.success
    ref = sol.y[0]
    peak = np.max(np.abs(ref))
    assert peak > 0.005                       # the bump and the initial offset really excite heave
    err = np.max(np.abs(np.array(heave) - ref))
    assert err < 1e-3 * peak, (err, peak)


def test_undamped_frequencies_equal_jacobian_eigenvalues():
    """Linear model M, K (assembled by hand) against the finite-difference Jacobian."""
    plant = HalfCar(HalfCarParams(b_e=1350.0, b_c=1350.0))   # symmetric damper: smooth at 0
    n = 8
    jac = np.zeros((n, n))
    h = 1e-7
    for j in range(n):
        e = np.zeros(n)
        e[j] = h
        fp = np.array(plant.derivative(tuple(e), 0.0, 0.0, FLAT_ROAD))
        fm = np.array(plant.derivative(tuple(-e), 0.0, 0.0, FLAT_ROAD))
        jac[:, j] = (fp - fm) / (2 * h)
    # Undamped: accelerations against positions.
    kq = -jac[1::2, 0::2]
    w2 = np.sort(np.linalg.eigvals(kq).real)
    f_jac = np.sqrt(w2) / (2 * math.pi)
    f_lin = plant.undamped_natural_frequencies()
    np.testing.assert_allclose(f_lin, f_jac, rtol=1e-6)
    # Body bounce/pitch near 1 Hz, wheel hop 5-7 Hz: the classic half-car picture.
    assert 0.5 < f_lin[0] < 1.0 and 1.0 < f_lin[1] < 2.0 and 4.5 < f_lin[2] < 6.0 and 6.0 < f_lin[3] < 8.0
    # Damped: eigenvalues of the full Jacobian equal those of the assembled (M, C, K) model.
    mass, damp, stiff = plant.linear_matrices(damping=1350.0)
    mi = np.linalg.inv(mass)
    a_lin = np.block([[np.zeros((4, 4)), np.eye(4)], [-mi @ stiff, -mi @ damp]])
    ev_lin = np.sort_complex(np.linalg.eigvals(a_lin))
    ev_jac = np.sort_complex(np.linalg.eigvals(jac))
    np.testing.assert_allclose(ev_jac, ev_lin, rtol=1e-5)


def test_outputs_deflection_and_tyre_load_definitions():
    plant = HalfCar()
    x = (0.02, 0.1, 0.01, -0.2, 0.005, 0.3, -0.004, -0.1)
    road = (0.001, 0.05, -0.002, 0.02)
    o = plant.outputs(x, 100.0, -50.0, road)
    p = plant.params
    assert o.front_deflection == pytest.approx(0.02 + 1.18 * math.sin(0.01) - 0.005, rel=1e-14)
    assert o.rear_deflection == pytest.approx(0.02 - 1.77 * math.sin(0.01) + 0.004, rel=1e-14)
    assert o.front_tyre_load == pytest.approx(p.k_f2 * (0.005 - 0.001) + p.b_f2 * (0.3 - 0.05), rel=1e-14)
    assert o.rear_tyre_load == pytest.approx(p.k_r2 * (-0.004 + 0.002) + p.b_r2 * (-0.1 - 0.02), rel=1e-14)
    # An actuator force pushes body up and wheel down: u1 = 100 N alone.
    d0 = plant.derivative(x, 0.0, 0.0, road)
    d1 = plant.derivative(x, 100.0, 0.0, road)
    assert d1[1] - d0[1] == pytest.approx(100.0 / p.M, rel=1e-9)
    assert d1[3] - d0[3] == pytest.approx(100.0 * p.a / p.I, rel=1e-9)
    assert d1[5] - d0[5] == pytest.approx(-100.0 / p.m_f, rel=1e-9)
