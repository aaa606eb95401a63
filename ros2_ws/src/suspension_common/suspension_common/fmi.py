"""The FMI 2.0 co-simulation interface of the project's FMUs, as plain data (pure, no ROS, no FMI library).

A ``Var`` is one scalar variable of a model description: its name, causality (parameter, input, output),
type (Real, Integer, Boolean, String), start value, unit and description, taken from the project's own
parameter tables (the nodes' ``Param`` rows, the controller's schema, the plant's field tables), so that
an FMU says what a node says. ``param_vars`` turns a parameter into variables (a list parameter of
fixed length becomes one Real per element, ``name[1]`` ... ``name[n]``, FMI's structured naming).

``UNITS`` gives each unit the project writes its exponents of the SI base units (kg, m, s, rad), which
the model description's UnitDefinitions declare, so that a tool that checks units (Modelica, Simulink)
can check the connections.
"""
from __future__ import annotations

from typing import Any, NamedTuple, Sequence

PARAMETER, INPUT, OUTPUT = 'parameter', 'input', 'output'

# unit -> exponents (kg, m, s, rad) and factor; the units the project's tables use
UNITS = {
    'N': ((1, 1, -2, 0), 1.0), 'N/m': ((1, 0, -2, 0), 1.0), 'N/m^3': ((1, -2, -2, 0), 1.0),
    'N s/m': ((1, 0, -1, 0), 1.0), 'N/s': ((1, 1, -3, 0), 1.0), 'kg': ((1, 0, 0, 0), 1.0),
    'kg m^2': ((1, 2, 0, 0), 1.0), 'm': ((0, 1, 0, 0), 1.0), 'm/s': ((0, 1, -1, 0), 1.0),
    'm/s^2': ((0, 1, -2, 0), 1.0), 'rad': ((0, 0, 0, 1), 1.0), 'rad/s': ((0, 0, -1, 1), 1.0),
    'rad/s^2': ((0, 0, -2, 1), 1.0), 's': ((0, 0, 1, 0), 1.0), 'Hz': ((0, 0, -1, 0), 1.0),
    '1/s': ((0, 0, -1, 0), 1.0), '1/kg': ((-1, 0, 0, 0), 1.0), '1/(kg m^2)': ((-1, -2, 0, 0), 1.0),
    'N m': ((1, 2, -2, 0), 1.0), 'N s/m^2': ((1, -1, -1, 0), 1.0), 'steps': ((0, 0, 0, 0), 1.0),
}
BASE_UNITS = ('kg', 'm', 's', 'rad')


class Var(NamedTuple):
    name: str
    causality: str          # PARAMETER, INPUT or OUTPUT
    type: str               # 'Real', 'Integer', 'Boolean' or 'String'
    start: Any              # the start value (parameters and inputs; outputs: the value before the first step)
    unit: str = ''          # one of UNITS, or '' (dimensionless)
    description: str = ''
    key: str = ''           # the project's name of the value (a parameter's flat name; '' : the name itself)
    index: int = -1         # the element of a list parameter ``key`` (0-based), -1: a scalar


def _type_of(value) -> str:
    if isinstance(value, bool):
        return 'Boolean'
    if isinstance(value, int):
        return 'Integer'
    if isinstance(value, float):
        return 'Real'
    if isinstance(value, str):
        return 'String'
    raise TypeError(f'no FMI type for {value!r}')


def _unit(unit: str) -> str:
    return unit if unit in UNITS else ''


def param_vars(name: str, default, unit: str, description: str, choices: Sequence[str] = (),
               element_units: Sequence[str] = ()) -> list[Var]:
    """The FMU variables of one project parameter: a scalar is one variable; a list one Real per element
    (``name[1]`` ...), ``element_units`` naming each element's unit where they differ."""
    if choices:
        description = f'{description} (one of: {", ".join(choices)})'
    if isinstance(default, (list, tuple)):
        return [Var(f'{name}[{i + 1}]', PARAMETER, 'Real', float(v),
                    _unit(element_units[i] if element_units else unit), f'{description}, element {i + 1}', name, i)
                for i, v in enumerate(default)]
    return [Var(name, PARAMETER, _type_of(default), default, _unit(unit), description, name)]


def values_by_key(vars_: Sequence[Var], values: dict) -> dict:
    """The project's parameters {key: value} from the FMU's values {variable name: value}: list
    parameters gathered back from their elements."""
    out: dict = {}
    for v in vars_:
        if v.causality != PARAMETER:
            continue
        if v.index < 0:
            out[v.key] = values[v.name]
        else:
            out.setdefault(v.key, []).append(values[v.name])
    return out
