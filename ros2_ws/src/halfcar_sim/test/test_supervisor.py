"""The plant's protocol without DDS: the supervisor and the road buffer with an injected clock (ms)."""
import pytest
from halfcar_sim.stepper import COMMAND_FALLBACK, COMMAND_FRESH, COMMAND_REFUSED, COMMAND_STALE
from halfcar_sim.supervisor import (
    ERROR_LEVEL,
    OK_LEVEL,
    WARN_LEVEL,
    CommandSupervisor,
    Limits,
    RoadBuffer,
    RoadSilent,
    plant_status,
)

DT_NS = 1_000_000
MS = 1e-3
ROAD = (0.01, 0.1, 0.0, 0.0)


def supervisor(**limits):
    logs = []
    sup = CommandSupervisor(Limits(**limits), DT_NS, log=lambda level, text: logs.append((level, text)))
    return sup, logs


def test_only_the_command_answering_step_k_with_its_stamp_is_taken():
    sup, _ = supervisor()
    sup.begin(0.0)
    sup.command(4, 4 * DT_NS, 5, 1.0, 2.0, (True, False), 1 * MS)          # an older step
    sup.command(5, 5 * DT_NS + 1, 5, 1.0, 2.0, (True, False), 1 * MS)      # right step, wrong stamp
    assert sup.pending is None and sup.counters['stale_commands'] == 2
    sup.command(5, 5 * DT_NS, 5, 1.0, 2.0, (True, False), 2 * MS)
    assert sup.take() == (1.0, 2.0, COMMAND_FRESH, (True, False))
    sup.command(5, 5 * DT_NS, 5, 1.0, 2.0, (True, False), 3 * MS)          # a duplicate after it was taken
    assert sup.pending is None and sup.counters['stale_commands'] == 3


def test_resend_then_time_out_then_lost_then_back():
    sup, logs = supervisor(command_timeout=0.5, resend_after=0.05, lost_after=3)
    k = 0
    for attempt in range(3):
        t0 = attempt * 1000 * MS
        sup.begin(t0)
        assert sup.tick(t0 + 49 * MS, k) == (False, False)            # before resend_after
        assert sup.tick(t0 + 51 * MS, k) == (True, False)             # resent
        assert sup.tick(t0 + 100 * MS, k) == (False, False)           # 49 ms since the resend
        assert sup.tick(t0 + 500 * MS, k) == (True, False)            # resent, still inside the time-out
        assert sup.tick(t0 + 501 * MS, k) == (False, True)            # timed out: passive step pending
        assert sup.take().source == COMMAND_FALLBACK
        k += 1
    assert sup.counters['state_resends'] == 6 and sup.counters['fallback_steps'] == 3
    assert sup.lost and sup.counters['controller_lost'] == 1
    assert [lv for lv, _ in logs] == ['warn', 'warn', 'warn', 'error']
    # lost: no waiting, passive steps at lost_pace = 1x real time from the step after the third time-out
    sup.begin(2501 * MS)
    assert not sup.awaiting and sup.pending is None
    assert sup.passive_due(sup.lost_since[0] + 10.5 * MS, k) == 10 - (k - sup.lost_since[1])
    # a command comes back: lockstep resumes with the current step
    sup.command(7, 7 * DT_NS, k, 1.0, 1.0, (False, False), 2600 * MS)
    assert not sup.lost and sup.awaiting and 'controller back (command for step 7 arrived at step 3)' in logs[-1][1]
    assert sup.back_at == 3                                            # what the plant's status reports
    assert sup.passive_due(3000 * MS, k) == 0


def test_lost_pace_zero_steps_as_fast_as_possible():
    sup, _ = supervisor(lost_after=1, lost_pace=0.0)
    sup.begin(0.0)
    sup.tick(1.0, 0)
    sup.take()
    assert sup.lost and sup.passive_due(1.0, 1) == 10**9


def test_open_loop_steps_passive_without_counting_fallbacks():
    sup, _ = supervisor(wait_for_command=False)
    sup.begin(0.0)
    assert sup.take().source == COMMAND_FALLBACK and sup.counters['fallback_steps'] == 0


def test_intruder_refuses_every_step_until_it_leaves():
    sup, logs = supervisor()
    sup.begin(0.0)
    sup.set_intruders(['/spoof'], '/suspension/command', 'adaptive_suspension_controller')
    assert sup.pending.source == COMMAND_REFUSED and not sup.awaiting     # the wait ends at once
    sup.command(0, 0, 0, 9.0, 9.0, (False, False), 1 * MS)                 # commands are ignored meanwhile
    assert sup.take().source == COMMAND_REFUSED and sup.counters['refused_steps'] == 1
    sup.begin(2 * MS)
    assert sup.take().source == COMMAND_REFUSED
    assert plant_status(sup, RoadBuffer(DT_NS, 100), False)[0] == ERROR_LEVEL
    sup.set_intruders([], '/suspension/command', 'adaptive_suspension_controller')
    sup.begin(3 * MS)
    assert sup.awaiting and sup.pending is None
    assert logs[0][0] == 'error' and '/spoof' in logs[0][1] and 'only again' in logs[1][1]
    assert sup.refused_from == ['/spoof'] and sup.intruders == []        # the status still names it


def test_realtime_takes_the_newest_command_while_it_is_young_enough():
    sup, _ = supervisor(command_timeout=0.005)
    assert sup.realtime(None, 0, 0.0).source == COMMAND_FALLBACK
    cmd = (3, 10.0, 20.0, 1.000, (True, True))
    assert sup.realtime(cmd, 3, 1.001) == (10.0, 20.0, COMMAND_FRESH, (True, True))
    assert sup.realtime(cmd, 4, 1.005) == (10.0, 20.0, COMMAND_STALE, (False, False))   # held, its flags not
    assert sup.realtime(cmd, 5, 1.0051).source == COMMAND_FALLBACK                       # older than 5 ms
    c = sup.counters
    assert (c['on_time_commands'], c['late_commands'], c['fallback_steps']) == (1, 1, 2)
    # The controller answered, then fell silent for command_timeout: lost, counted once, said on the status.
    assert c['controller_lost'] == 1 and sup.lost
    level, text = plant_status(sup, RoadBuffer(DT_NS, 100), False)
    assert level == ERROR_LEVEL and text.startswith('controller lost')
    assert sup.realtime(cmd, 6, 1.0052).source == COMMAND_FALLBACK and c['controller_lost'] == 1
    assert sup.realtime((7, 1.0, 2.0, 1.007, (False, False)), 7, 1.0071).source == COMMAND_FRESH
    assert not sup.lost and sup.back_at == 7
    assert plant_status(sup, RoadBuffer(DT_NS, 100), False) == (WARN_LEVEL, '3 passive fallback step(s) so far')


def test_road_buffer_refuses_with_the_reason():
    road = RoadBuffer(DT_NS, 100)
    assert road.offer(5 * DT_NS + 3, ROAD, 0).startswith('off the')
    assert road.offer(5 * DT_NS, (float('nan'),) * 4, 0) == 'non-finite'
    assert road.offer(2 * DT_NS, ROAD, 3).startswith('stale')
    assert road.offer(5 * DT_NS, ROAD, 0) is None
    assert road.offer(5 * DT_NS, ROAD, 0) == 'a duplicate stamp'
    assert road.counters['road_refused'] == 4


def test_road_pairs_waits_and_holds_at_most_max_held_steps():
    road = RoadBuffer(DT_NS, 3)
    for k in range(3):
        road.offer(k * DT_NS, (0.001 * k, 0.0, 0.0, 0.0), 0)
    assert road.take(0, hold=False) == ((0.0, 0.0, 0.0, 0.0), (0.001, 0.0, 0.0, 0.0), False)
    assert road.take(1, hold=False)[2] is False
    assert road.take(2, hold=False) is None                # sample 3 missing: wait
    last = (0.002, 0.0, 0.0, 0.0)
    for k in (2, 3, 4):                                    # hold: three steps on the last sample
        assert road.take(k, hold=True) == (last, last, True)
    with pytest.raises(RoadSilent):
        road.take(5, hold=True)
    assert road.counters['road_held_steps'] == 3
    road.offer(6 * DT_NS, ROAD, 5)                         # the road is back: the hold count restarts
    assert road.take(5, hold=True) == (last, ROAD, False) and road.held_in_a_row == 0
    assert plant_status(CommandSupervisor(Limits(), DT_NS), road, False) == (OK_LEVEL, 'stepping on fresh commands')
