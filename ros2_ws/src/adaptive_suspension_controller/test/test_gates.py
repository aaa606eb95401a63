"""The trust boundary of the measured state without DDS: the source guard and the state gates."""
import math

import pytest
from adaptive_suspension_controller.component import CommandOut, ControllerComponent
from adaptive_suspension_controller.controller import ControllerConfig
from adaptive_suspension_controller.gates import CLOCK_LEAD, JUMP_MARGIN, MAX_RATE, RESTART_AFTER, StateGate
from suspension_common.source_guard import UNKNOWN, SourceGuard

DT = 1_000_000
X = [0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0]


def test_guard_trusts_the_topic_only_while_the_plant_alone_publishes():
    g = SourceGuard('/halfcar/state', '/halfcar_sim')
    g.set_graph(['/halfcar_sim'])
    assert g.trusted(1) and g.refused == 0
    # an intruder matched before the graph names it: refused from its first message on
    assert g.needs_graph(2) and not g.trusted(2) and g.intruders(2) == ['unidentified']
    g.set_graph(['/halfcar_sim', '/spoof'])
    assert not g.trusted(2) and g.intruders(2) == ['/spoof'] and g.refused == 2
    g.set_graph(['/halfcar_sim', UNKNOWN])                 # a node the graph does not know yet
    assert not g.trusted(2) and g.intruders(2) == ['unidentified']
    g.set_graph(['/halfcar_sim'])                          # the intruder left
    assert g.trusted(1) and g.refused == 3 and g.last_intruders == ['unidentified']
    g.set_graph([])
    assert not g.trusted(0)                                # nobody (or a publisher that left): nothing counts
    n = g.refused
    for graph in ([], [UNKNOWN]):                          # a lone publisher not named yet: pending, not counted
        g.set_graph(graph)
        assert g.verdict(1) == 'pending' and g.refused == n
    g.set_graph([UNKNOWN, UNKNOWN])
    assert g.verdict(2) == 'refused'                       # two of them cannot both be the plant


def test_gate_takes_the_next_steps_and_refuses_stamp_replay_and_jumps():
    gate = StateGate(DT)
    assert gate.check(5, 5 * DT, X) is None                # the first one may start anywhere
    assert gate.check(6, 6 * DT + 1, X) == 'stamp'
    assert gate.check(5, 5 * DT, X) == 'sequence'          # a replay
    assert gate.check(8, 8 * DT, X) is None                # a gap (passive steps) is legitimate
    jump = MAX_RATE[1] * 1e-3 + JUMP_MARGIN[1]             # the most x2 may move in one step [m/s]
    assert jump == pytest.approx(0.15)
    y = list(X)
    y[1] = 0.99 * jump
    assert gate.check(9, 9 * DT, y) is None
    z = list(y)
    z[1] += 1.01 * jump
    assert gate.check(10, 10 * DT, z) == 'jump'
    assert 'x2 moved' in gate.describe(10, 10 * DT, z, 'jump')
    z[1] = y[1] + 1.9 * jump                               # two steps later: twice the bound
    assert gate.check(11, 11 * DT, z) is None
    assert gate.refused == {'sequence': 1, 'stamp': 1, 'jump': 1, 'ahead': 0}


def test_gate_lets_bad_values_through_to_the_controller_and_restarts_after_a_real_discontinuity():
    gate = StateGate(DT)
    assert gate.check(0, 0, X) is None
    bad = [math.nan] + X[1:]
    assert gate.check(1, DT, bad) is None                  # the controller rejects it (zero force)
    far = [0.5] + X[1:]
    assert gate.check(2, 2 * DT, far) is None              # no reference after a rejected sample
    assert gate.check(3, 3 * DT, X, values_ok=False) is None
    gate.check(4, 4 * DT, X)
    moved = [0.9] + X[1:]               # the plant really is elsewhere now (further than 100 steps can move)
    reasons = [gate.check(5 + i, (5 + i) * DT, moved) for i in range(RESTART_AFTER + 1)]
    assert reasons[:RESTART_AFTER] == ['jump'] * RESTART_AFTER and reasons[-1] is None and gate.restarts == 1


def test_guard_counts_endpoints_so_an_impostor_of_the_plants_name_makes_the_topic_untrusted():
    g = SourceGuard('/halfcar/state', '/halfcar_sim')
    g.set_graph(['/halfcar_sim'], ['01aa'])
    assert g.trusted(1) and not g.contested()
    # a second endpoint under the plant's own node name: every message refused, both endpoints named
    g.set_graph(['/halfcar_sim', '/halfcar_sim'], ['01aa', '01bb'])
    assert not g.trusted(2) and g.refused == 1 and g.contested()
    assert g.intruders(2) == ['/halfcar_sim x 2 (01aa, 01bb)'] and g.last_intruders == g.intruders(2)
    # ... and with another intruder too: not only contested
    g.set_graph(['/halfcar_sim', '/halfcar_sim', '/spoof'], ['01aa', '01bb', '01cc'])
    assert not g.trusted(3) and not g.contested() and g.intruders(3)[0] == '/spoof'
    g.set_graph(['/halfcar_sim'], ['01aa'])              # the impostor left
    assert g.trusted(1) and g.refused == 2
    two = SourceGuard('/t', '/node', endpoints=2)         # a source with two publishers on the topic
    two.set_graph(['/node', '/node'], ['01', '02'])
    assert two.trusted(2) and not two.contested()


def test_gate_refuses_states_ahead_of_the_plants_clock_without_taking_them_as_reference():
    """The hole a held-out test found: one false state far in the future (its stamp matching its step) became the
    sequence's reference, and every true state after it was refused as out of sequence."""
    gate = StateGate(DT)
    assert gate.check(6919, 6919 * DT, X) is None            # before any clock: not checked
    assert not gate.hear_clock(6910)
    assert gate.check(1_002_000, 1_002_000 * DT, X) == 'ahead'
    assert 'ahead of the plant' in gate.describe(1_002_000, 1_002_000 * DT, X, 'ahead')
    assert gate.check(6920, 6920 * DT, X) is None            # the true stream goes on
    assert gate.check(6910 + CLOCK_LEAD, (6910 + CLOCK_LEAD) * DT, X) is None   # within the lead: taken
    assert gate.check(6911 + CLOCK_LEAD, (6911 + CLOCK_LEAD) * DT, X) == 'ahead'    # one step beyond it
    assert gate.refused == {'sequence': 0, 'stamp': 0, 'jump': 0, 'ahead': 2} and gate.jumps_in_a_row == 0
    # a false state taken before the first clock was heard stops being the reference once the clock comes
    late = StateGate(DT)
    assert late.check(1_002_000, 1_002_000 * DT, X) is None
    assert late.hear_clock(7000) and late.last_step is None
    assert late.check(7001, 7001 * DT, X) is None


def _component():
    return ControllerComponent(ControllerConfig(), DT)


def test_the_plants_retry_of_an_earlier_step_restarts_a_captured_sequence():
    """A false state slipped through (before its publisher was counted) and took the sequence ahead of the plant:
    the plant's own retry of its step is the authority, answered at once, and the true stream goes on."""
    c = _component()
    for k in range(3):
        assert any(type(r) is CommandOut for r in c.on_state(k, k * DT, X, (0.0, 0.0)))
    c.on_state(90, 90 * DT, X, (0.0, 0.0))                # the false one (within the jump bound for 87 steps)
    assert not any(type(r) is CommandOut for r in c.on_state(3, 3 * DT, X, (0.0, 0.0)))   # refused: sequence
    out = c.on_retry(3, 3 * DT, X, (0.0, 0.0))
    cmds = [r for r in out if type(r) is CommandOut]
    assert [r.step for r in cmds] == [3] and c.reference_resets == 1
    assert any(type(r) is CommandOut for r in c.on_state(4, 4 * DT, X, (0.0, 0.0)))
    assert c.status()[3]['sequence_resets'] == 1 and c.status()[3]['refused_sequence'] == 1
    # a retry of the step just answered is answered again, and resets nothing
    assert [r.step for r in c.on_retry(4, 4 * DT, X, (0.0, 0.0))] == [4] and c.reference_resets == 1


def test_a_retry_older_than_the_plants_clock_restarts_nothing():
    """A retry delayed on a cut link arrives after newer states: the plant is past that step (its clock says so)."""
    c = _component()
    for k in range(60):
        c.on_state(k, k * DT, X, (0.0, 0.0))
    c.on_clock(50)
    assert c.on_retry(33, 33 * DT, X, (0.0, 0.0)) == [] and c.reference_resets == 0
    assert any(type(r) is CommandOut for r in c.on_state(60, 60 * DT, X, (0.0, 0.0)))
