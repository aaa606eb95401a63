"""Blocks of samples: what goes in comes out, step for step, through a real rclpy message and its CDR bytes."""
import array
import math
from types import SimpleNamespace

import pytest
from rclpy.serialization import deserialize_message, serialize_message
from suspension_common.blocks import (
    ROAD_COLUMNS,
    TRUTH_COLUMNS,
    TRUTH_FLAGS,
    BlockFiller,
    check,
    rows,
    truth_samples,
)
from suspension_msgs.msg import PlantTruth, PlantTruthBlock, RoadProfileBlock

DT = 1_000_000


def truth_row(k):
    """A row whose every value is distinct and depends on k (floats not representable in few digits)."""
    floats = [math.pi * (k + 1) + i / 7 for i in range(len(TRUTH_COLUMNS) - 1 - len(TRUTH_FLAGS))]
    return (*floats, k % 4, *((k + i) % 2 == 0 for i in range(len(TRUTH_FLAGS))))


def test_truth_rows_survive_a_block_message_and_its_cdr_bytes():
    f = BlockFiller(TRUTH_COLUMNS, 10, DT)
    full = [f.add(k, truth_row(k)) for k in range(1_999_995, 2_000_005)]
    assert full == [False] * 9 + [True]
    msg = deserialize_message(serialize_message(f.fill(PlantTruthBlock())), PlantTruthBlock)
    assert len(f) == 0 and f.first_step is None           # the next block starts empty
    assert (msg.first_step, msg.period_ns, msg.count) == (1_999_995, DT, 10)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1999, 995_000_000)
    assert check(msg, TRUTH_COLUMNS) is None
    got = rows(msg, TRUTH_COLUMNS)
    assert [r[0] for r in got] == list(range(1_999_995, 2_000_005))
    assert [r[1] for r in got] == [k * DT for k in range(1_999_995, 2_000_005)]
    assert [tuple(r[2:]) for r in got] == [truth_row(k) for k in range(1_999_995, 2_000_005)]   # every bit
    s = truth_samples(msg)[3]
    assert (s.step, s.stamp_ns, s.state.step) == (1_999_998, 1_999_998 * DT, 1_999_998)
    assert s.state.y_c == truth_row(1_999_998)[0] and s.u2_applied == truth_row(1_999_998)[25]
    assert s.command_source == 1_999_998 % 4 and s.command_fresh is True and s.actuator_limited is False
    # Every PlantTruth field but header and step is in the block, under the same name (state's in its place).
    assert set(PlantTruth.get_fields_and_field_types()) - {'header', 'step', 'state'} <= set(TRUTH_COLUMNS)


def test_a_partial_block_and_the_road_block():
    f = BlockFiller(ROAD_COLUMNS, 10, DT)
    f.add(10000, (111.1, 0.01, 0.2, 0.0, 0.0))
    f.add(10001, (111.2, 0.02, 0.3, 0.001, 0.01))
    msg = f.fill(RoadProfileBlock())
    assert msg.count == 2 and list(msg.front_velocity) == [0.2, 0.3] and isinstance(msg.distance, array.array)
    assert rows(msg, ROAD_COLUMNS) == [(10000, 10000 * DT, 111.1, 0.01, 0.2, 0.0, 0.0),
                                       (10001, 10001 * DT, 111.2, 0.02, 0.3, 0.001, 0.01)]


def test_malformed_blocks_and_gaps_are_refused():
    f = BlockFiller(ROAD_COLUMNS, 10, DT)
    f.add(5, (0.0,) * 5)
    with pytest.raises(ValueError, match='step 7 does not follow step 5'):
        f.add(7, (0.0,) * 5)
    with pytest.raises(ValueError, match='at least 1'):
        BlockFiller(ROAD_COLUMNS, 0, DT)
    bad = SimpleNamespace(count=3, first_step=0, period_ns=DT, distance=[0.0] * 3, front_elevation=[0.0] * 2,
                          front_velocity=[0.0] * 3, rear_elevation=[0.0] * 3, rear_velocity=[0.0] * 4)
    assert check(bad, ROAD_COLUMNS) == 'arrays front_elevation, rear_velocity do not hold count = 3 samples'


def test_a_block_recorded_before_the_plant_components_reads_with_stand_ins():
    """A bag of an older plant holds no component forces and no contact flags: they read as NaN and as
    Z < F_static, the rest as recorded."""
    from suspension_common.blocks import ADDED_LATER
    f = BlockFiller(TRUTH_COLUMNS, 3, DT)
    for k in range(3):
        f.add(k, truth_row(k))
    msg = f.fill(PlantTruthBlock())
    old = SimpleNamespace(**{name: getattr(msg, name) for name in ('first_step', 'period_ns', 'count')
                             + TRUTH_COLUMNS if name not in ADDED_LATER})
    old.front_tyre_load = [5000.0, 12000.0, -20000.0]
    old.front_static_load = [10000.0] * 3
    got = rows(old, TRUTH_COLUMNS)
    i = 2 + TRUTH_COLUMNS.index('front_tyre_contact')
    assert [r[i] for r in got] == [True, False, True]
    j = 2 + TRUTH_COLUMNS.index('rear_bump_stop_force')
    assert all(math.isnan(r[j]) for r in got)
    k = 2 + TRUTH_COLUMNS.index('u2_applied')
    assert [r[k] for r in got] == [r[k] for r in rows(msg, TRUTH_COLUMNS)]
