"""The performance monitor's checks of eq. (5) and eq. (8) against hand-computed values."""
import math

import pytest
from adaptive_suspension_controller.monitor import ERROR, OK, WARN, PerformanceMonitor


def feed(mon, rows):
    for t, zf, zr, dyf, dyr in rows:
        mon.update(t, 0.01, -0.02, 1.0, 2.0, dyf, dyr, zf, zr, 10000.0, 8000.0)


def test_violations_peaks_worst_and_levels():
    mon = PerformanceMonitor(deflection_limit=0.1, warn_fraction=0.8)
    feed(mon, [(0.0, 1000.0, 500.0, 0.01, -0.02), (0.1, -9000.0, 8000.0, 0.1, -0.05),
               (0.2, 2000.0, -8400.0, -0.12, 0.03)])
    # eq. (5) is strict: |Z_r| = F_r at t = 0.1 already violates; eq. (8) allows |dy| = 0.1.
    assert mon.violations == {'tyre_load_front': 0, 'tyre_load_rear': 2, 'deflection_front': 1,
                              'deflection_rear': 0}
    assert mon.worst['tyre_load_rear'].ratio == pytest.approx(8400 / 8000)
    assert mon.worst['tyre_load_rear'].value == -8400.0 and mon.worst['tyre_load_rear'].time == 0.2
    assert mon.peak['deflection_front'] == pytest.approx(0.12)
    assert mon.peak['tyre_load_ratio_front'] == pytest.approx(0.9)
    rms = mon.rms()
    assert rms['heave'] == pytest.approx(0.01) and rms['pitch_accel'] == pytest.approx(2.0)
    level, text = mon.status('road_holding')
    assert level == ERROR and 'tyre_load_rear violated 2 time(s), worst -8400' in text and 't = 0.200 s' in text
    assert mon.status('suspension_space')[0] == ERROR


def test_warn_below_limit_and_ok():
    mon = PerformanceMonitor(deflection_limit=0.1, warn_fraction=0.8)
    feed(mon, [(0.0, 1000.0, 500.0, 0.01, 0.085)])
    assert mon.status('road_holding')[0] == OK
    level, text = mon.status('suspension_space')
    assert level == WARN and '0.850 of the limit' in text
    mon.saturated_steps = 3
    assert mon.status('actuation') == (WARN, 'actuator force saturated in 3 command(s)')
    mon.update(0.5, 0, 0, 0, 0, 0, 0, 0, 0, 1, 1, fallback=True)
    assert mon.status('actuation')[0] == ERROR and mon.fallback_steps == 1


def test_bad_limits_are_refused():
    with pytest.raises(ValueError, match='deflection_limit'):
        PerformanceMonitor(deflection_limit=0.0)
    with pytest.raises(ValueError, match='warn_fraction'):
        PerformanceMonitor(warn_fraction=1.5)
    assert math.isnan(PerformanceMonitor().last_fallback_time)


def test_airborne_time_and_flights_from_the_contact_flags():
    mon = PerformanceMonitor()
    # 1 kHz; the front tyre off the road at steps 3-5 and 8, the rear at 6.
    air_f, air_r = {3, 4, 5, 8}, {6}
    for k in range(12):
        mon.update(k * 1e-3, 0, 0, 0, 0, 0, 0, 0, 0, 1.0, 1.0, contact=(k not in air_f, k not in air_r))
    assert mon.airborne_steps == {'front': 4, 'rear': 1} and mon.flights == {'front': 2, 'rear': 1}
    assert mon.airborne_s('front') == pytest.approx(0.004, rel=1e-9)
    level, text = mon.status('road_holding')
    assert 'front tyre off the road 0.004 s in 2 flight(s)' in text and 'rear tyre off the road 0.001 s' in text
    mon.period_s = 0.002                # the blocks' period, where the feeder knows it, wins over the spacing
    assert mon.airborne_s('front') == 0.008


def test_the_realistic_car_flies_and_every_count_agrees():
    """On the paper's bump the realistic sedan's one-sided tyres leave the road: the truth's contact flags, the
    monitor fed over the in-process bus and summary.json's airborne time count the same steps, and a flying
    tyre carries exactly its static load (Z = F_static)."""
    import numpy as np
    from suspension_bringup import scenario as scn
    from suspension_bringup.analysis import from_loop, summary
    from suspension_bringup.closedloop import run_closed_loop
    sc = scn.load('realistic_sedan').with_overrides(law='passive', duration=3.0)
    r = run_closed_loop(sc.loop_spec())
    o = r.outputs
    off = o[:, 14:16] == 0.0
    assert off.sum() > 10, 'the bump throws a wheel of this car'
    assert off[:, 1].sum() > 10, 'the rear wheel flies'
    np.testing.assert_array_equal(o[off[:, 1], 7], r.static_loads[1])      # a flying tyre carries nothing
    np.testing.assert_array_equal(o[off[:, 0], 6], r.static_loads[0])
    assert np.all(o[~off[:, 1], 7] < r.static_loads[1])
    assert r.monitor.airborne_steps == {'front': int(off[:, 0].sum()), 'rear': int(off[:, 1].sum())}
    s = summary(from_loop(r, 'passive', 'piecewise'))
    assert s['airborne_s']['front'] == pytest.approx(off[:, 0].sum() * 1e-3, rel=1e-9)
    assert s['airborne_s']['rear'] == pytest.approx(r.monitor.airborne_s('rear'), rel=1e-6)
