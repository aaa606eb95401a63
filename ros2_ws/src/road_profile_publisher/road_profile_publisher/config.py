"""Build a road input from a plain configuration mapping (scenario file or node parameters)."""
from __future__ import annotations

from typing import Any, Mapping

from suspension_common.vehicle import TABLE2

from .profiles import Bump, Iso8608, Profile, RoadInput, SineSweep, load_csv

ROAD_TYPES = ('flat', 'bump', 'sine_sweep', 'iso8608', 'bump_random', 'csv')

# Every key a road configuration may hold, with its default (SI units).
ROAD_DEFAULTS: dict[str, Any] = {
    'type': 'bump',
    'speed': 40.0 / 3.6,        # [m/s] V of Table 2
    'wheelbase': TABLE2.wheelbase,  # [m] a + b (a scenario: its plant's)
    'bump_height': 0.035,       # [m] h of Table 2
    'bump_length': 0.40,        # [m] l_b of Table 2
    'bump_position': 5.0,       # [m] distance of the bump's start from the front tyre at t = 0
    'sweep_amplitude': 0.01,    # [m]
    'sweep_f_start': 0.5,       # [Hz] at the vehicle speed
    'sweep_f_end': 5.0,         # [Hz]
    'sweep_start': 2.0,         # [m]
    'sweep_span': 100.0,        # [m]
    'iso_class': 'B',           # ISO 8608 class A-H
    'seed': 0,                  # random road seed
    'random_start': -1.0,       # [m] start of the random road; < 0: just after the bump (bump_random) or 0
    'csv_path': '',             # road file for type csv
}


class _Flat(Profile):
    def evaluate(self, s):
        import numpy as np
        s = np.asarray(s, dtype=float)
        return np.zeros_like(s), np.zeros_like(s)


def build_road(config: Mapping[str, Any]) -> RoadInput:
    """A ``RoadInput`` from a mapping with the keys of ``ROAD_DEFAULTS`` (missing: default)."""
    unknown = sorted(set(config) - set(ROAD_DEFAULTS))
    if unknown:
        raise ValueError(f'unknown road key(s) {unknown}; valid: {sorted(ROAD_DEFAULTS)}')
    c = {**ROAD_DEFAULTS, **config}
    kind = c['type']
    if kind not in ROAD_TYPES:
        raise ValueError(f'road type {kind!r} is not valid; valid types: {", ".join(ROAD_TYPES)}')
    speed = float(c['speed'])
    bump = None
    if kind in ('bump', 'bump_random'):
        bump = Bump(c['bump_height'], c['bump_length'], c['bump_position'])
    if kind == 'flat':
        profile: Profile = _Flat()
    elif kind == 'bump':
        profile = bump
    elif kind == 'sine_sweep':
        profile = SineSweep.from_frequencies(c['sweep_amplitude'], c['sweep_f_start'], c['sweep_f_end'],
                                             speed, c['sweep_start'], c['sweep_span'])
    elif kind == 'iso8608':
        start = max(0.0, float(c['random_start']))
        profile = Iso8608(c['iso_class'], int(c['seed']), start=start)
    elif kind == 'bump_random':
        start = float(c['random_start'])
        if start < 0.0:
            start = bump.end + 0.5
        profile = bump + Iso8608(c['iso_class'], int(c['seed']), start=start)
    else:
        if not c['csv_path']:
            raise ValueError('road type csv needs csv_path')
        profile = load_csv(c['csv_path'], speed=speed)
    return RoadInput(profile, speed=speed, wheelbase=float(c['wheelbase']))
