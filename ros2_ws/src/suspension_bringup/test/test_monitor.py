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
