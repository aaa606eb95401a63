"""Blocks of consecutive samples: PlantTruthBlock and RoadProfileBlock (pure: no rclpy).

A block carries ``count`` samples of consecutive time-grid steps, one array per field (struct of
arrays): sample i is step ``first_step + i`` at ``(first_step + i) * period_ns``. ``BlockFiller``
gathers per-step rows and writes them into a block message; ``rows`` and ``samples`` expand a
block (an rclpy message or one that rosbags deserialised) back into per-step values, so that the
monitor, the analysis and the exports see every step whichever form a bag holds.
"""
from __future__ import annotations

import array
from types import SimpleNamespace

from .timegrid import ns_to_stamp_fields

# PlantTruthBlock: the noise-free state (PlantTruth.state) first, then PlantTruth's own fields.
STATE_FIELDS = ('y_c', 'y_c_dot', 'phi', 'phi_dot', 'y_1', 'y_1_dot', 'y_2', 'y_2_dot', 'u1_applied_last',
                'u2_applied_last')
TRUTH_FLOATS = ('heave_accel', 'pitch_accel', 'front_deflection', 'rear_deflection', 'front_deflection_rate',
                'rear_deflection_rate', 'front_tyre_load', 'rear_tyre_load', 'front_static_load', 'rear_static_load',
                'body_mass', 'body_inertia', 'front_road_elevation', 'rear_road_elevation', 'u1_applied', 'u2_applied',
                'front_spring_force', 'rear_spring_force', 'front_damper_force', 'rear_damper_force',
                'front_bump_stop_force', 'rear_bump_stop_force')
TRUTH_FLAGS = ('command_fresh', 'actuator_limited', 'road_held', 'command_saturated', 'command_measurement_rejected',
               'front_tyre_contact', 'rear_tyre_contact')
TRUTH_COLUMNS = STATE_FIELDS + TRUTH_FLOATS + ('command_source',) + TRUTH_FLAGS     # the order of a row
ROAD_COLUMNS = ('distance', 'front_elevation', 'front_velocity', 'rear_elevation', 'rear_velocity')

# Columns that bags recorded before the plant's components existed do not hold: read as these values.
ADDED_LATER = {'front_spring_force': float('nan'), 'rear_spring_force': float('nan'),
               'front_damper_force': float('nan'), 'rear_damper_force': float('nan'),
               'front_bump_stop_force': float('nan'), 'rear_bump_stop_force': float('nan'),
               'front_tyre_contact': None, 'rear_tyre_contact': None}

# Samples per message by default: the plant's truth_block and the road node's block parameters.
TRUTH_BLOCK = 10
ROAD_BLOCK = 10

_UINT8 = frozenset({'command_source'})
_BOOL = frozenset(TRUTH_FLAGS)


class BlockFiller:
    """Per-step rows of one block being gathered (``columns``: the block's array fields, in row order).

    ``add`` returns True once ``size`` rows are in; ``fill`` writes them into a block message (float
    arrays as ``array.array('d')``, which rclpy takes without checking each element) and starts the
    next block. Rows must be consecutive steps.
    """

    def __init__(self, columns: tuple, size: int, period_ns: int):
        if size < 1:
            raise ValueError(f'block size must be at least 1, not {size}')
        self.columns, self.size, self.period_ns = columns, int(size), int(period_ns)
        self.first_step: int | None = None
        self.rows: list[tuple] = []

    def __len__(self) -> int:
        return len(self.rows)

    def add(self, step: int, row: tuple) -> bool:
        if self.first_step is None:
            self.first_step = step
        elif step != self.first_step + len(self.rows):
            raise ValueError(f'step {step} does not follow step {self.first_step + len(self.rows) - 1} in the block')
        self.rows.append(row)
        return len(self.rows) >= self.size

    def fill(self, msg):
        """Write the gathered rows into ``msg`` (header stamp, first_step, period_ns, count, arrays)."""
        k0 = self.first_step if self.first_step is not None else 0
        ns = k0 * self.period_ns
        msg.header.stamp.sec, msg.header.stamp.nanosec = ns_to_stamp_fields(ns)
        msg.first_step, msg.period_ns, msg.count = k0, self.period_ns, len(self.rows)
        cols = list(zip(*self.rows)) if self.rows else [()] * len(self.columns)
        for name, col in zip(self.columns, cols):
            if name in _BOOL:
                setattr(msg, name, [bool(v) for v in col])
            elif name in _UINT8:
                setattr(msg, name, array.array('B', col))
            else:
                setattr(msg, name, array.array('d', col))
        self.first_step, self.rows = None, []
        return msg


def dtype_of(name: str) -> str:
    """The numpy dtype of a block column ('bool', 'uint8' or 'float64')."""
    return 'bool' if name in _BOOL else 'uint8' if name in _UINT8 else 'float64'


def check(block, columns: tuple) -> str | None:
    """Why the block is malformed (an array whose length is not ``count``), or None."""
    n = int(block.count)
    bad = [c for c in columns if len(getattr(block, c)) != n]
    return f'arrays {", ".join(bad)} do not hold count = {n} samples' if bad else None


def rows(block, columns: tuple) -> list[tuple]:
    """The block's samples as per-step tuples (step, stamp_ns, *values of ``columns``)."""
    k0, dt = int(block.first_step), int(block.period_ns)
    cols = [_column(block, c) for c in columns]
    return [(k0 + i, (k0 + i) * dt, *vals) for i, vals in enumerate(zip(*cols))] if cols else []


def _column(block, name: str):
    """A block's array, or for a column an older bag lacks (ADDED_LATER) its stand-in: NaN forces, and the
    contact flags as the tyre loads say (in contact while Z < F_static)."""
    if name not in ADDED_LATER or hasattr(block, name):
        return getattr(block, name)
    n = int(block.count)
    if ADDED_LATER[name] is None:
        axle = name.split('_')[0]
        return [z < f for z, f in zip(getattr(block, f'{axle}_tyre_load'), getattr(block, f'{axle}_static_load'))]
    return [ADDED_LATER[name]] * n


def truth_samples(block) -> list[SimpleNamespace]:
    """Each step of a PlantTruthBlock in the shape of a PlantTruth message (``.step``, ``.stamp_ns``,
    ``.state.y_c``, ``.front_tyre_load``, ``.command_source`` ...): for code written against PlantTruth."""
    n_state = len(STATE_FIELDS)
    out = []
    for step, ns, *vals in rows(block, TRUTH_COLUMNS):
        s = SimpleNamespace(step=step, stamp_ns=ns, state=SimpleNamespace(**dict(zip(STATE_FIELDS, vals[:n_state]))),
                            **dict(zip(TRUTH_COLUMNS[n_state:], vals[n_state:])))
        s.command_source, s.state.step = int(s.command_source), step
        for f in TRUTH_FLAGS:
            setattr(s, f, bool(getattr(s, f)))
        out.append(s)
    return out
