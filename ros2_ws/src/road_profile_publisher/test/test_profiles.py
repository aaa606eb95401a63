"""Road profiles against analytic values, finite differences and the ISO 8608 PSD."""
import math

import numpy as np
import pytest
from road_profile_publisher.config import build_road
from road_profile_publisher.profiles import Bump, Iso8608, RoadInput, SineSweep, iso8608_psd, load_csv
from road_profile_publisher.sampler import RoadSampler
from scipy.signal import welch


def test_bump_shape():
    b = Bump(0.035, 0.40, 5.0)
    z, dz = b.evaluate(np.array([4.99, 5.0, 5.1, 5.2, 5.3, 5.4, 5.41]))
    np.testing.assert_allclose(z, [0, 0, 0.0175, 0.035, 0.0175, 0, 0], atol=1e-15)
    # Largest slope at the quarter points: h/2 * 2*pi/l_b.
    assert dz[2] == pytest.approx(0.0175 * 2 * math.pi / 0.4, rel=1e-12)
    assert dz[4] == pytest.approx(-0.0175 * 2 * math.pi / 0.4, rel=1e-12)


@pytest.mark.parametrize('profile', [
    Bump(0.035, 0.4, 1.0),
    SineSweep(0.01, 0.05, 0.5, start=1.0, span=40.0, taper=1.5),
    Iso8608('C', seed=3, start=0.5, fade=2.0),
])
def test_slope_equals_finite_difference_of_elevation(profile):
    s = np.linspace(0.0, 45.0, 20001)
    z, dz = profile.evaluate(s)
    h = 1e-6
    fd = (profile.evaluate(s + h)[0] - profile.evaluate(s - h)[0]) / (2 * h)
    scale = np.max(np.abs(dz))
    assert scale > 0
    # Away from the kinks of the bump ends the two agree closely.
    np.testing.assert_allclose(dz, fd, atol=1e-5 * scale)


def test_sine_sweep_frequency_runs_between_bounds():
    speed = 40 / 3.6
    sw = SineSweep.from_frequencies(0.01, 0.5, 5.0, speed, start=0.0, span=100.0, taper=0.0)
    s = np.linspace(0.0, 100.0, 400001)
    z, _ = sw.evaluate(s)
    # Number of cycles = integral of n(s) ds = (n0 + n1)/2 * span.
    expected = 0.5 * (0.5 + 5.0) / speed * 100.0
    crossings = np.count_nonzero(np.diff(np.signbit(z[1:-1])))
    assert crossings / 2 == pytest.approx(expected, abs=1.0)
    assert np.max(np.abs(z)) == pytest.approx(0.01, rel=1e-3)


@pytest.mark.parametrize('road_class', ['A', 'C', 'E'])
def test_iso8608_welch_psd_within_factor_1_5(road_class):
    ds = 0.05
    s = np.arange(0.0, 3000.0, ds)
    z, _ = Iso8608(road_class, seed=11, start=0.0, fade=0.0).evaluate(s)
    f, pxx = welch(z, fs=1 / ds, nperseg=1024)
    band = (f >= 0.05) & (f <= 2.0)
    ratio = pxx[band] / iso8608_psd(f[band], road_class)
    assert band.sum() >= 100
    assert np.all(ratio > 1 / 1.5) and np.all(ratio < 1.5), (ratio.min(), ratio.max())


def test_iso8608_class_psd_values():
    # Geometric means of ISO 8608 Table 1 at n0 = 0.1 cycles/m.
    for k, c in enumerate('ABCDEFGH'):
        assert iso8608_psd(0.1, c) == pytest.approx(16e-6 * 4 ** k, rel=1e-12)
    assert iso8608_psd(0.2, 'A') == pytest.approx(16e-6 / 4, rel=1e-12)   # w = 2
    with pytest.raises(ValueError, match='class'):
        iso8608_psd(0.1, 'J')


def test_iso8608_reproducible_from_seed():
    s = np.linspace(0, 50, 1001)
    a = Iso8608('B', seed=5).evaluate(s)[0]
    b = Iso8608('B', seed=5).evaluate(s)[0]
    c = Iso8608('B', seed=6).evaluate(s)[0]
    assert np.array_equal(a, b) and not np.allclose(a, c)


@pytest.mark.parametrize('kind', ['bump', 'sine_sweep', 'bump_random', 'iso8608'])
def test_rear_input_is_front_delayed_by_wheelbase_over_speed(kind):
    road = build_road({'type': kind, 'speed': 12.5, 'wheelbase': 2.95})
    t = np.linspace(0.3, 9.0, 3001)
    delay = 2.95 / 12.5
    _, zf_late, vf_late, _, _ = road.at_times(t - delay)
    _, _, _, zr, vr = road.at_times(t)
    assert np.max(np.abs(zf_late)) > 1e-3
    np.testing.assert_allclose(zr, zf_late, atol=1e-12)
    np.testing.assert_allclose(vr, vf_late, atol=1e-9)


def test_sampler_blocks_equal_direct_evaluation():
    road = build_road({'type': 'bump_random'})
    sampler = RoadSampler(road, 1_000_000, block=1000)
    ks = [0, 1, 999, 1000, 2500, 7777]
    direct = np.column_stack(road.at_times(np.array(ks) * 1e-3))
    # The blocks take the fast path of equally spaced distances, the scattered ks the direct
    # sums: equal to the rounding of the harmonic arguments (test below).
    for i, k in enumerate(ks):
        np.testing.assert_allclose(sampler.sample(k), direct[i], rtol=1e-12, atol=1e-13)


def test_csv_profile_interpolates_and_reports_bad_lines(tmp_path):
    good = tmp_path / 'road.csv'
    good.write_text('# a ramp\ndistance,elevation\n0,0\n10,0.1\n20,0.1\n')
    prof = load_csv(good)
    z, dz = prof.evaluate(np.array([5.0, 15.0, 25.0]))
    np.testing.assert_allclose(z, [0.05, 0.1, 0.1])
    np.testing.assert_allclose(dz, [0.01, 0.0, 0.0])
    timed = tmp_path / 'timed.csv'
    timed.write_text('time,elevation\n0,0\n1,0.02\n')
    road = RoadInput(load_csv(timed, speed=10.0), speed=10.0)
    _, zf, vf, _, _ = road.at_times(np.array([0.5]))
    assert zf[0] == pytest.approx(0.01) and vf[0] == pytest.approx(0.02)
    cases = {
        'distance,elevation\n0,0\n1,abc\n': r':3: not a number',
        'distance,elevation\n0,0\n1\n': r':3: expected 2 columns',
        'distance,elevation\n0,0\n0,1\n': r':3: distance 0.0 does not increase',
        'dist,z\n0,0\n': r':1: header',
        'distance,elevation\n0,nan\n1,0\n': r':2: non-finite',
        'distance,elevation\n0,0\n': r'at least two data rows',
    }
    for i, (text, pattern) in enumerate(cases.items()):
        f = tmp_path / f'bad{i}.csv'
        f.write_text(text)
        with pytest.raises(ValueError, match=pattern):
            load_csv(f)
    with pytest.raises(ValueError, match='not found'):
        load_csv(tmp_path / 'missing.csv')


def test_road_config_refuses_unknown_keys_and_types():
    with pytest.raises(ValueError, match='unknown road key'):
        build_road({'type': 'bump', 'bump_hieght': 0.1})
    with pytest.raises(ValueError, match='valid types'):
        build_road({'type': 'cobbles'})


@pytest.mark.parametrize('start', [0.0, 11000.0])
def test_iso8608_uniform_grid_sums_equal_the_direct_sums(start):
    """The fast path for equally spaced distances (the simulation grid) against the direct sum."""
    p = Iso8608('B', seed=3, start=5.0)
    d = start + 11.1111111111 * np.arange(1000) * 1e-3     # 40 km/h at 1 kHz
    z, dz = p.harmonics(d)
    zu, dzu = p.harmonics_uniform(d)
    assert np.max(np.abs(zu - z)) < 1e-9 * np.std(z)
    assert np.max(np.abs(dzu - dz)) < 1e-8 * np.std(dz)
    # evaluate() picks the fast path on a uniform grid and the direct one otherwise: same numbers
    s = d + 5.0
    order = np.random.default_rng(0).permutation(s.size)      # not equally spaced: direct sums
    back = np.empty_like(s)
    back[order] = p.evaluate(s[order])[0]
    np.testing.assert_allclose(p.evaluate(s)[0], back, rtol=0, atol=1e-9 * np.std(z))
