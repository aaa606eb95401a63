"""Typed status records on /diagnostics, and one exit code per cause (pure, no ROS).

A node's status travels as a ``diagnostic_msgs/DiagnosticStatus`` (the ROS tools read it), whose
values are text. A ``StatusSchema`` names each key's type once: the node encodes its record with
it, and every reader (the runner, the stack watcher, the analysis of a bag) decodes with the same
schema, reading fields instead of parsing message wording or guessing numbers from strings.
"""
from __future__ import annotations

import enum
import math
from typing import Any, Iterable, Mapping, NamedTuple

INFO, WARN, ERROR = 'info', 'warn', 'error'


class LogOut(NamedTuple):
    """What an operator should read, as a component's record (the node logs it: node_main.log_record)."""

    level: str              # INFO, WARN or ERROR
    text: str
    throttle: float = 0.0   # [s] the node logs a throttled record of this ``key`` at most once per this time
    key: str = ''           # what kind of message it is (each kind has its own throttle window)


class ExitCode(enum.IntEnum):
    """A node's process exit code, one per cause (``node_main.run`` returns them)."""

    OK = 0
    STARTUP_TIMEOUT = 1     # no road, controller or subscribers within startup_timeout
    BAD_PARAMETER = 2       # a parameter refused at start-up (the reason is printed)
    ROAD_SILENT = 3         # the plant stopped rather than step on invented road data
    CALLBACK_ERROR = 4      # an exception inside a callback at run time (its traceback is printed)
    BAG_WRITE_FAILED = 5    # the recorder could not write some messages (counted in its status)


_TYPES = (bool, int, float, str)


def _encode(kind: type, key: str, value: Any) -> str:
    if kind is bool:
        if not isinstance(value, (bool, int)):
            raise TypeError(f'status field {key!r} is a bool, got {value!r}')
        return 'True' if value else 'False'
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise TypeError(f'status field {key!r} is an int, got {value!r}')
        return str(value)
    if kind is float:
        return repr(float(value))
    return str(value)


def _decode(kind: type, text: str):
    if kind is bool:
        return text == 'True'
    if kind is int:
        return int(text)
    if kind is float:
        return float(text) if text not in ('', 'None') else math.nan
    return text


class StatusSchema:
    """The keys of one status (``suffix``, e.g. ': plant', ends the status name) and their types.

    ``fields`` maps fixed keys to bool, int, float or str; ``prefixed`` maps key prefixes to a type,
    for keys that carry a name (``'refused_untrusted ' + topic``).
    """

    def __init__(self, suffix: str, fields: Mapping[str, type], prefixed: Mapping[str, type] | None = None):
        for k, t in {**fields, **(prefixed or {})}.items():
            if t not in _TYPES:
                raise TypeError(f'status field {k!r}: type {t!r} is not one of bool, int, float, str')
        self.suffix = suffix
        self.fields = dict(fields)
        self.prefixed = dict(prefixed or {})

    def type_of(self, key: str) -> type | None:
        kind = self.fields.get(key)
        if kind is None:
            kind = next((t for p, t in self.prefixed.items() if key.startswith(p)), None)
        return kind

    def encode(self, values: Mapping[str, Any]) -> list[tuple[str, str]]:
        """(key, text) pairs of a record; a key the schema does not name is a KeyError (a writer's bug)."""
        out = []
        for key, value in values.items():
            kind = self.type_of(key)
            if kind is None:
                raise KeyError(f'{key!r} is not a field of the {self.suffix!r} status')
            out.append((key, _encode(kind, key, value)))
        return out

    def decode(self, pairs: Mapping[str, str] | Iterable[tuple[str, str]]) -> dict:
        """The typed record of (key, text) pairs; keys the schema does not name are left out."""
        items = pairs.items() if isinstance(pairs, Mapping) else pairs
        out = {}
        for key, text in items:
            kind = self.type_of(key)
            if kind is not None:
                out[key] = _decode(kind, text)
        return out

    def matches(self, status_name: str) -> bool:
        return status_name.endswith(self.suffix)


# The recorder's status ('bag_recorder: bag'): messages written per topic (the key is the topic's full
# name), the number of writes that failed, and the publishers each recorded topic has matched.
BAG_STATUS = StatusSchema(': bag', {'failed': int}, {'/': int, 'publishers ': int})
