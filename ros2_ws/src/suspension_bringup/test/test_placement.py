"""The real-time placement rule: the controller leaves a shared CPU only when the measured load says so."""
from suspension_bringup.placement import OVERCOMMITTED, replan

AUTO = {'plant': {0}, 'controller': {0}, 'road': {1}, 'monitor': {1}, 'recorder': {1}}
OBS = {'road': 0.13, 'monitor': 0.1, 'recorder': 0.2}


def test_a_shared_cpu_the_loop_fits_on_is_kept():
    # This VM's figures: plant 0.37, controller 0.33 of a CPU per second of 1 kHz real time.
    assert replan({'plant': 0.37, 'controller': 0.33, **OBS}, AUTO) is None


def test_an_overcommitted_shared_cpu_sends_the_controller_to_the_observers():
    why, target = replan({'plant': 0.55, 'controller': 0.5, **OBS}, AUTO)
    assert target == {1} and '105 % of CPU 0' in why


def test_it_stays_when_the_observers_cpu_could_not_take_the_controller_either():
    busy = {'road': 0.15, 'monitor': 0.15, 'recorder': 0.2}      # 0.5 + 0.5 > FULL
    assert replan({'plant': 0.55, 'controller': 0.5, **busy}, AUTO) is None


def test_it_moves_back_when_the_observers_cpu_becomes_overcommitted_and_the_first_is_free():
    moved = dict(AUTO, controller={1})
    why, target = replan({'plant': 0.4, 'controller': 0.4, 'road': 0.2, 'monitor': 0.2, 'recorder': 0.2}, moved)
    assert target == {0} and 'back' in why
    # ... but not when the plant's CPU could not take it: 0.5 + 0.4 > OVERCOMMITTED.
    assert 0.5 + 0.4 > OVERCOMMITTED
    assert replan({'plant': 0.5, 'controller': 0.4, 'road': 0.2, 'monitor': 0.2, 'recorder': 0.2}, moved) is None


def test_nothing_moves_without_a_second_cpu_or_a_measurement():
    one = {k: None for k in AUTO}
    assert replan({'plant': 0.9, 'controller': 0.9}, one) is None
    assert replan({'plant': 0.9}, AUTO) is None
