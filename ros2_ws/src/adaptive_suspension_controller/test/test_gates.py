"""The trust boundary of the measured state without DDS: the source guard and the state gates."""
import math

import pytest
from adaptive_suspension_controller.gates import JUMP_MARGIN, MAX_RATE, RESTART_AFTER, StateGate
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
    assert gate.refused == {'sequence': 1, 'stamp': 1, 'jump': 1}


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
