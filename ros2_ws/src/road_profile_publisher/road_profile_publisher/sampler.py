"""Road samples on the simulation's time grid, computed in fixed blocks (pure, no ROS).

Sample k is the road input at t_k = k * dt_ns nanoseconds. Samples are evaluated in
blocks of ``block`` steps that always start at a multiple of ``block``, so the node and
the in-process loop evaluate the very same arrays and get bit-identical numbers.
"""
from __future__ import annotations

from collections import OrderedDict

import numpy as np

from .profiles import RoadInput


class RoadSampler:
    def __init__(self, road: RoadInput, dt_ns: int, block: int = 1000, cache_blocks: int = 4):
        if dt_ns <= 0:
            raise ValueError(f'dt_ns must be > 0, got {dt_ns}')
        self.road = road
        self.dt_ns = int(dt_ns)
        self.block = int(block)
        self._cache: OrderedDict[int, np.ndarray] = OrderedDict()
        self._cache_blocks = cache_blocks

    def _block(self, b: int) -> np.ndarray:
        arr = self._cache.get(b)
        if arr is None:
            ks = np.arange(b * self.block, (b + 1) * self.block, dtype=np.int64)
            t = (ks * self.dt_ns) / 1e9
            arr = np.column_stack(self.road.at_times(t))
            self._cache[b] = arr
            while len(self._cache) > self._cache_blocks:
                self._cache.popitem(last=False)
        return arr

    def sample(self, k: int) -> tuple:
        """(distance, yo1, yo1', yo2, yo2') at step k, as Python floats."""
        if k < 0:
            raise ValueError(f'road sample index must be >= 0, got {k}')
        b, i = divmod(int(k), self.block)
        return tuple(self._block(b)[i].tolist())

    def wheels(self, k: int) -> tuple:
        """(yo1, yo1', yo2, yo2') at step k: the plant's road input."""
        return self.sample(k)[1:]
