"""One schema per component (pure, no ROS): a dataclass whose fields carry their unit, range,
description and read-only flag, in the spirit of generate_parameter_library.

A field declared with ``spec(...)`` is a parameter; its flat name is the field's name (or ``name=``),
and a field holding another such dataclass is a group whose parameters are flattened under the
group's ``prefix`` ('heave.' -> 'heave.sigma'; '' keeps the inner names). From the one declaration
come: the ROS parameter table (``params``), the scenario keys and their types (``scenario_keys``),
the flat mapping of node parameters and parameter files (``to_flat`` / ``from_flat``) and the
range and choice checks with their messages (``check``). Fields without a spec (derived values,
test hooks) are not parameters.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import MISSING, dataclass
from typing import Any, Iterator, Mapping, Sequence


@dataclass(frozen=True)
class Spec:
    description: str
    unit: str = ''
    min: float | None = None        # inclusive bounds (of each element of a list)
    max: float | None = None
    read_only: bool = True
    choices: Sequence[str] = ()
    what: str = 'values'            # what the choices are, in messages ('valid laws: ...')
    length: Sequence[int] = ()      # lists: the lengths allowed (empty: any)
    name: str | None = None         # the flat name, when it is not the field's
    packed: bool = False            # a dataclass of floats carried as one list parameter


def spec(default=MISSING, *, default_factory=MISSING, **kw) -> Any:
    """A dataclass field that is a parameter (keywords: those of ``Spec``)."""
    return dataclasses.field(default=default, default_factory=default_factory, metadata={'spec': Spec(**kw)})


def group(default_factory, prefix: str) -> Any:
    """A dataclass field holding a nested schema, its parameters named ``prefix + name``."""
    return dataclasses.field(default_factory=default_factory, metadata={'group': prefix})


@dataclass(frozen=True)
class Entry:
    flat: str                 # the parameter's name
    path: tuple               # attribute names from the root object down to the field
    spec: Spec
    default: Any              # as a parameter value (lists for sequences and packed fields)


def _default(f: dataclasses.Field):
    return f.default_factory() if f.default_factory is not MISSING else f.default


def _as_param(value, s: Spec):
    if s.packed:
        return [float(v) for v in dataclasses.astuple(value)]
    if isinstance(value, (tuple, list)):     # a ROS double array: every number a float
        return [float(v) if isinstance(v, int) and not isinstance(v, bool) else v for v in value]
    return value


def entries(cls, prefix: str = '', path: tuple = ()) -> Iterator[Entry]:
    """Every parameter of schema ``cls``, groups flattened, in declaration order."""
    for f in dataclasses.fields(cls):
        if 'group' in f.metadata:
            yield from entries(type(_default(f)), prefix + f.metadata['group'], path + (f.name,))
        elif 'spec' in f.metadata:
            s = f.metadata['spec']
            yield Entry(prefix + (s.name or f.name), path + (f.name,), s, _as_param(_default(f), s))


def _get(obj, path):
    for name in path:
        obj = getattr(obj, name)
    return obj


def to_flat(obj) -> dict:
    """{flat name: value} of every parameter of ``obj`` (lists for sequences)."""
    return {e.flat: _as_param(_get(obj, e.path), e.spec) for e in entries(type(obj))}


def from_flat(cls, values: Mapping[str, Any], base=None):
    """An instance of ``cls`` from flat parameters over ``base`` (default: ``cls()``); names the
    schema does not know are ignored."""
    base = cls() if base is None else base
    return _build(type(base), base, values, '')


def _build(cls, obj, values, prefix):
    changes = {}
    for f in dataclasses.fields(cls):
        if 'group' in f.metadata:
            inner = getattr(obj, f.name)
            changes[f.name] = _build(type(inner), inner, values, prefix + f.metadata['group'])
        elif 'spec' in f.metadata:
            s = f.metadata['spec']
            key = prefix + (s.name or f.name)
            if key in values:
                changes[f.name] = _from_param(values[key], s, getattr(obj, f.name), key)
    return dataclasses.replace(obj, **changes)


def _from_param(v, s: Spec, current, key):
    if s.packed:
        n = len(dataclasses.fields(current))
        if not isinstance(v, (list, tuple)) or len(v) != n:
            raise ValueError(f'{key} needs {n} values, got {v!r}')
        return type(current)(*map(float, v))
    if isinstance(current, tuple):
        return tuple(v)
    if isinstance(current, list):
        return list(v)
    if isinstance(current, float) and isinstance(v, int) and not isinstance(v, bool):
        return float(v)
    return v


def _bounds_text(s: Spec) -> str:
    lo = '-inf' if s.min is None else f'{s.min:g}'
    hi = 'inf' if s.max is None else f'{s.max:g}'
    return f'[{lo}, {hi}]' + (f' {s.unit}' if s.unit else '')


def _in_range(x, s: Spec) -> bool:
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
        return False
    return (s.min is None or x >= s.min) and (s.max is None or x <= s.max)


def reason(entry: Entry, value, where: str = '') -> str | None:
    """Why ``value`` is not valid for ``entry`` (None: it is), naming ``where`` + its flat name."""
    s, name = entry.spec, f'{where}{entry.flat}'
    if s.choices:
        return None if value in s.choices else \
            f'{name} {value!r} is not valid; valid {s.what}: {", ".join(s.choices)}'
    if isinstance(entry.default, bool):
        return None if isinstance(value, bool) else f'{name} must be true or false, got {value!r}'
    if isinstance(entry.default, str):
        return None if isinstance(value, str) else f'{name} must be a string, got {value!r}'
    if isinstance(entry.default, list):
        if not isinstance(value, (list, tuple)):
            return f'{name} must be a list, got {value!r}'
        if s.length and len(value) not in s.length:
            return f'{name} needs {" or ".join(map(str, s.length))} values, got {len(value)}'
        bad = [x for x in value if not _in_range(x, s)]
        return f'{name} entries must be finite and in {_bounds_text(s)}, got {list(value)!r}' if bad else None
    if isinstance(entry.default, int) and (isinstance(value, bool) or not isinstance(value, int)):
        return f'{name} must be a whole number, got {value!r}'
    return None if _in_range(value, s) else f'{name} must be finite and in {_bounds_text(s)}, got {value!r}'


def check(obj, where: str = '') -> None:
    """Raise ValueError with the first parameter of ``obj`` outside its range or choices."""
    for e in entries(type(obj)):
        why = reason(e, _as_param(_get(obj, e.path), e.spec), where)
        if why:
            raise ValueError(why)


def scenario_keys(cls) -> dict:
    """{key: type} of a scenario's mapping for schema ``cls``: bool, int, float, str or list for
    parameters, and for a group with a dotted prefix ('heave.') a nested {key: type} under its name."""
    out: dict = {}
    for e in entries(cls):
        d = e.default
        kind = list if isinstance(d, list) else bool if isinstance(d, bool) else int if isinstance(d, int) \
            else float if isinstance(d, float) else str
        head, dot, tail = e.flat.partition('.')
        if dot:
            out.setdefault(head, {})[tail] = kind
        else:
            out[e.flat] = kind
    return out
