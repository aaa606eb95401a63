"""The in-process run is the nodes' components over a synchronous bus: the plant's supervisor decides
what a step applies when the controller does not answer, exactly as over DDS (time-outs, lost, passive
steps at lost_pace, back), and the bag written from the records is what the recorder writes."""
import numpy as np
from halfcar_sim.stepper import COMMAND_FALLBACK, COMMAND_FRESH
from halfcar_sim.supervisor import Limits
from suspension_bringup.analysis import load_run
from suspension_bringup.closedloop import LoopSpec, build_bus, run_closed_loop

SILENT = range(500, 800)       # the controller does not answer these 300 states


def test_a_controller_silent_for_300_steps_gives_300_passive_steps_then_lockstep_again():
    rows, logs = {}, []
    spec = LoopSpec(duration=2.0, road={'type': 'bump', 'bump_position': 4.5})

    def listen(rec):
        if type(rec).__name__ == 'TruthOut':
            rows[rec.step] = rec.rec
        elif type(rec).__name__ == 'LogOut':
            logs.append(rec.text)
    r = run_closed_loop(spec, listen=listen, answers=lambda k: k not in SILENT)
    lim = Limits()
    src = np.array([rows[k].source for k in range(2000)])
    assert np.flatnonzero(src == COMMAND_FALLBACK).tolist() == list(SILENT)      # each silent state: passive
    assert np.all(src[:500] == COMMAND_FRESH) and np.all(src[800:] == COMMAND_FRESH)
    assert all(rows[k].u1 == rows[k].u2 == 0.0 for k in SILENT)
    # The first lost_after time-outs wait command_timeout each; after them the controller counts as lost
    # and the plant steps passive at lost_pace x real time without waiting; the state of step 800 is
    # answered and lockstep resumes there.
    timeouts = [t for t in logs if t.startswith('no command for step')]
    assert timeouts == [f'no command for step {k} within {lim.command_timeout} s: passive step'
                        for k in range(500, 500 + lim.lost_after)]
    assert sum('controller lost' in t for t in logs) == 1
    assert 'controller back (command for step 800 arrived at step 800); lockstep resumes' in logs
    # The estimates do not move while the controller hears nothing: the same after 499 and at 799.
    assert r.theta[799].tolist() == r.theta[499].tolist()


def test_the_bus_counts_what_the_node_counts():
    bus = build_bus(LoopSpec(duration=1.0), answers=lambda k: k not in range(100, 110))
    assert bus.run() == 0
    c = bus.plant.counters
    assert c['fallback_steps'] == 10 and c['controller_lost'] == 1 and bus.plant.sup.back_at == 110
    assert bus.monitor.fallback_steps == 10 and bus.plant.stepper.k == 1000


def test_offline_bag_holds_the_records(tmp_path):
    """The bag of an in-process run read back with the analysis: every step, the road one sample further
    (as the road node publishes it), the passive steps marked."""
    from suspension_bringup import scenario as S
    from suspension_bringup.offline_bag import OfflineBag
    sc = S.validate({'name': 'x', 'duration': 1.0}, 'x')
    with OfflineBag(tmp_path / 'bag', sc) as bag:
        r = run_closed_loop(sc.loop_spec(), listen=bag.listen, answers=lambda k: k not in range(300, 310))
    run = load_run(tmp_path / 'bag')
    assert len(run.t) == 1000 and run.plant_counters == {}
    np.testing.assert_array_equal(run.state, r.x)
    assert np.flatnonzero(run.source == COMMAND_FALLBACK).tolist() == list(range(300, 310))
    assert run.mass_hat[-1] == r.mass_hat[990]      # the last estimates message: step 990


def test_the_scenario_command_timeout_holds_in_process():
    """A controller silent for 2 steps: each waits command_timeout of simulated time (10 ms ticks are
    not needed to see it: the first passive step comes after timeout / TICK watchdog ticks)."""
    from suspension_bringup import bus as B
    from suspension_bringup import scenario as S
    sc = S.validate({'name': 'x', 'duration': 0.2, 'command_timeout': 0.02}, 'x')
    b = build_bus(sc.loop_spec(), answers=lambda k: k not in (50, 51))
    b.run()
    assert b.plant.counters['fallback_steps'] == 2
    assert 0.04 <= b.now < 0.04 + 4 * B.TICK          # two waits of 20 ms, nothing else waited


def test_the_controllers_own_silence_is_the_buses():
    """controller.silent_steps (the scenario key and node parameter that mutes the controller node over DDS)
    gives in process the very run a bus that withholds those states gives."""
    import dataclasses
    spec = LoopSpec(duration=1.0)
    c = spec.controller
    muted = run_closed_loop(dataclasses.replace(spec, controller=dataclasses.replace(
        c, node=dataclasses.replace(c.node, silent_steps=(300.0, 400.0)))))
    withheld = run_closed_loop(spec, answers=lambda k: k not in range(300, 400))
    np.testing.assert_array_equal(muted.x, withheld.x)
    np.testing.assert_array_equal(muted.theta, withheld.theta)
    assert muted.monitor.fallback_steps == withheld.monitor.fallback_steps == 100
