"""Plant events (a payload change at a time): parsed without importing the plant's numeric kernels."""
from __future__ import annotations

import math
from typing import NamedTuple


class PlantEvent(NamedTuple):
    """A change of plant parameters at a simulation time, e.g. a payload: t [s], HalfCarParams overrides."""

    t: float
    overrides: dict

    @classmethod
    def parse(cls, entries) -> list['PlantEvent']:
        """Events from a list of mappings {t: s, FIELD: value, ...}; a bad entry is a ValueError naming it."""
        out = []
        for i, e in enumerate(entries or []):
            if not isinstance(e, dict) or 't' not in e:
                raise ValueError(f'plant event {i} must be a mapping with a time t [s] and fields, got {e!r}')
            t = e['t']
            if isinstance(t, bool) or not isinstance(t, (int, float)) or not (math.isfinite(t) and t >= 0.0):
                raise ValueError(f'plant event {i}: t must be a finite time >= 0 s, got {t!r}')
            ov = {k: v for k, v in e.items() if k != 't'}
            if not ov:
                raise ValueError(f'plant event {i} at t = {t} s changes nothing')
            from .plant import HalfCarParams  # names and values checked here (the plant's import: only then)
            HalfCarParams().with_overrides(**ov)
            out.append(cls(float(t), ov))
        return sorted(out, key=lambda ev: ev.t)


def parse_events(text: str) -> list[PlantEvent]:
    """The ``plant_events`` parameter: a YAML list of {t, FIELD: value} mappings ('' for none)."""
    if not text.strip():
        return []
    import yaml
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ValueError(f'plant_events is not valid YAML: {exc}') from None
    if not isinstance(data, list):
        raise ValueError(f'plant_events must be a list of mappings, got {data!r}')
    return PlantEvent.parse(data)
