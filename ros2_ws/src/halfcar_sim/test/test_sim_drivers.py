"""The real-time driver's command rule, without DDS: the newest command wins, and what it skipped is counted."""
import threading
from types import SimpleNamespace

from halfcar_sim.sim_drivers import RealtimeDriver
from halfcar_sim.supervisor import new_counters


def driver():
    plant = SimpleNamespace(counters=new_counters(), stepper=SimpleNamespace(k=0))
    params = {'stepping_priority': 0, 'wait_for_command': True, 'startup_timeout': 1.0, 'cpu_latency_request': False}
    return RealtimeDriver(plant, None, None, None, threading.Lock(), None, params, None), plant


def test_the_newest_command_is_kept_and_the_steps_it_skipped_are_counted():
    d, plant = driver()
    for step in (0, 1, 2, 7):          # 3-6 never answered (the controller took a newer state)
        d.on_command(step, 10.0 * step, -1.0, (False, False))
    assert d.latest_cmd[:3] == (7, 70.0, -1.0)
    assert plant.counters['superseded_commands'] == 4
    # A late retried answer for an older step does not replace the newest one, nor count again.
    d.on_command(5, 50.0, -1.0, (False, False))
    d.on_command(7, 71.0, -1.0, (False, False))
    assert d.latest_cmd[:3] == (7, 70.0, -1.0)
    assert plant.counters['superseded_commands'] == 4


def test_the_command_of_the_current_step_wakes_the_stepping_thread():
    d, plant = driver()
    plant.stepper.k = 3
    d.on_command(2, 0.0, 0.0, (False, False))
    assert not d.cmd_arrived.is_set()
    d.on_command(3, 0.0, 0.0, (False, False))
    assert d.cmd_arrived.is_set()


def test_a_machine_that_does_not_hold_the_rate_is_told_what_it_gave_and_what_to_do():
    from halfcar_sim.messages import rate_verdict
    assert rate_verdict(995, 1000, 800.0, 1000.0) is None          # 99.5 %: held
    line = rate_verdict(900, 1000, 4200.0, 1000.0)
    assert '90.0 % of 1000 commands' in line and '99.5 % within 1000 us' in line
    assert 'p99 4200 us' in line and '--rate' in line and '500 Hz' in line and 'lockstep' in line
    assert 'p99' not in rate_verdict(10, 100, None, 200.0) and 'within 5000 us' in rate_verdict(10, 100, None, 200.0)


def test_the_latency_log_keeps_constant_memory_and_gives_numpys_quantiles_within_its_bin():
    import numpy as np
    from halfcar_sim.messages import LatencyLog, latency_stats
    rng = np.random.default_rng(3)
    lat = np.concatenate([rng.lognormal(np.log(300e-6), 0.4, 200_000), rng.uniform(2e-3, 40e-3, 500), [0.5e-6]])
    log = LatencyLog()
    for x in lat:
        log.append(float(x))
    assert len(log) == len(lat) and len(log.counts) == LatencyLog.PER_DECADE * LatencyLog.DECADES + 1
    exact, binned = latency_stats(list(lat)), latency_stats(log)
    assert binned['latency_max_us'] == exact['latency_max_us']
    for key in ('latency_median_us', 'latency_p99_us'):
        assert abs(binned[key] / exact[key] - 1) < 0.006, (key, binned[key], exact[key])
