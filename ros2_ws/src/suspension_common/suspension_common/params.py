"""Declarative parameter tables: one row per parameter, declared with a descriptor.

Modelled on ros2_controllers' generate_parameter_library tables (which is not available
from the package index): each ``Param`` names its type, default, unit, range, read-only
flag and valid choices. ``declare(node, table)`` declares them all with
``ParameterDescriptor`` ranges, so rclpy itself refuses out-of-range values at start-up
and at run time with the reason; string choices are checked by a set-parameters callback.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import InvalidParameterValueException
from rclpy.parameter import Parameter


@dataclass(frozen=True)
class Param:
    name: str
    default: Any
    description: str
    unit: str = ''
    min: float | None = None
    max: float | None = None
    read_only: bool = False
    choices: Sequence[str] = field(default_factory=tuple)

    def descriptor(self) -> ParameterDescriptor:
        unit = f' [{self.unit}]' if self.unit else ''
        text = self.description + unit
        if self.choices:
            text += f'; one of: {", ".join(self.choices)}'
        d = ParameterDescriptor(name=self.name, description=text, read_only=self.read_only)
        if isinstance(self.default, bool):
            return d
        if isinstance(self.default, float) and (self.min is not None or self.max is not None):
            d.floating_point_range = [FloatingPointRange(
                from_value=float(self.min if self.min is not None else -math.inf),
                to_value=float(self.max if self.max is not None else math.inf), step=0.0)]
        elif isinstance(self.default, int) and (self.min is not None or self.max is not None):
            d.integer_range = [IntegerRange(
                from_value=int(self.min if self.min is not None else -2**63),
                to_value=int(self.max if self.max is not None else 2**63 - 1), step=0)]
        return d

    def check(self, value) -> str | None:
        """Reason why ``value`` is not valid for this parameter, or None."""
        if self.choices and value not in self.choices:
            return f'{self.name}={value!r} is not valid; valid values: {", ".join(self.choices)}'
        if isinstance(value, float) and not math.isfinite(value):
            return f'{self.name}={value!r} must be finite'
        return None


def declare(node, table: Sequence[Param]) -> dict[str, Any]:
    """Declare every parameter of ``table`` on ``node``; return {name: value}.

    Raises ValueError naming the parameter when a start-up value is out of range or not a
    valid choice (rclpy's own range check raises InvalidParameterValueException; it is
    turned into the same ValueError so that nodes report it in one way).
    """
    by_name = {p.name: p for p in table}
    values = {}
    for p in table:
        try:
            node.declare_parameter(p.name, p.default, p.descriptor())
        except InvalidParameterValueException as exc:
            raise ValueError(f'parameter {p.name}: {exc}') from None
        value = node.get_parameter(p.name).value
        reason = p.check(value)
        if reason:
            raise ValueError(f'parameter {reason}')
        values[p.name] = value

    def on_set(params: list[Parameter]) -> SetParametersResult:
        for prm in params:
            spec = by_name.get(prm.name)
            if spec is None:
                continue
            reason = spec.check(prm.value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
    return values


def schema_params(cls, defaults: Mapping[str, Any] | None = None) -> list[Param]:
    """The parameter table of schema ``cls`` (suspension_common.schema): one row per field with a spec,
    its unit, range, read-only flag and choices as declared there; ``defaults`` replaces some defaults
    (a default that depends on another parameter). Lists get no ROS range (rclpy checks none): the
    node's own check of the schema refuses them."""
    from .schema import entries
    rows = []
    for e in entries(cls):
        s, d = e.spec, (defaults or {}).get(e.flat, e.default)
        ranged = isinstance(d, (int, float)) and not isinstance(d, bool)
        rows.append(Param(e.flat, d, s.description, s.unit, s.min if ranged else None, s.max if ranged else None,
                          s.read_only, tuple(s.choices)))
    return rows
