"""The stack nodes' parameters for a Foxglove client, through each node's own parameter services.

The live view's server offers the Foxglove protocol's parameters capability; this bridge answers it.
A parameter is named '<node>.<parameter>' with the node's fully qualified name ('/halfcar_sim.
command_timeout', as ROS's foxglove_bridge names them). Reading asks the node (list_parameters,
get_parameters); setting goes through the node's set_parameters service, so the node's own checks
decide (read-only, range, type): a refused change keeps the node's value, which is what the client
gets back, with the node's reason. The calls come from the server's thread and wait on futures
that the node's executor completes.
"""
from __future__ import annotations

import threading

from rcl_interfaces.msg import Parameter as RosParameter
from rcl_interfaces.msg import ParameterType as T
from rcl_interfaces.msg import ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters

# rcl_interfaces ParameterValue field of each type
FIELDS = {T.PARAMETER_BOOL: 'bool_value', T.PARAMETER_INTEGER: 'integer_value', T.PARAMETER_DOUBLE: 'double_value',
          T.PARAMETER_STRING: 'string_value', T.PARAMETER_BOOL_ARRAY: 'bool_array_value',
          T.PARAMETER_INTEGER_ARRAY: 'integer_array_value', T.PARAMETER_DOUBLE_ARRAY: 'double_array_value',
          T.PARAMETER_STRING_ARRAY: 'string_array_value'}


def to_native(v: ParameterValue):
    """The Python value of a ROS parameter value (None: not set, or a byte array, which is not offered)."""
    field = FIELDS.get(v.type)
    if field is None:
        return None
    x = getattr(v, field)
    return list(x) if v.type in (T.PARAMETER_BOOL_ARRAY, T.PARAMETER_INTEGER_ARRAY, T.PARAMETER_DOUBLE_ARRAY,
                                 T.PARAMETER_STRING_ARRAY) else x


# What each ROS type takes from a client (JSON numbers: an integer is a double's value too)
ACCEPTS = {T.PARAMETER_BOOL: lambda v: isinstance(v, bool),
           T.PARAMETER_INTEGER: lambda v: isinstance(v, int) and not isinstance(v, bool) or
           isinstance(v, float) and v.is_integer(),
           T.PARAMETER_DOUBLE: lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
           T.PARAMETER_STRING: lambda v: isinstance(v, str)}
ELEMENT = {T.PARAMETER_BOOL_ARRAY: T.PARAMETER_BOOL, T.PARAMETER_INTEGER_ARRAY: T.PARAMETER_INTEGER,
           T.PARAMETER_DOUBLE_ARRAY: T.PARAMETER_DOUBLE, T.PARAMETER_STRING_ARRAY: T.PARAMETER_STRING}
CAST = {T.PARAMETER_INTEGER: int, T.PARAMETER_DOUBLE: float}


def to_ros(value, like: int) -> ParameterValue:
    """A ROS parameter value of the type ``like`` (the node's declared type) from a client's value;
    ValueError when it cannot be one (the node never sees it). The check is made here: rclpy's
    messages do not check the types of the values they are given."""
    field = FIELDS.get(like)
    if field is None:
        raise ValueError('parameters of this type cannot be set from the view')
    kind = ELEMENT.get(like, like)
    values = value if like in ELEMENT else [value]
    if (like in ELEMENT and not isinstance(value, list)) or not all(ACCEPTS[kind](v) for v in values):
        raise ValueError(f'{value!r} is not a value of this parameter\'s type ({field[:-6].replace("_", " ")})')
    cast = CAST.get(kind, lambda v: v)
    out = ParameterValue(type=like)
    setattr(out, field, [cast(v) for v in values] if like in ELEMENT else cast(value))
    return out


class ParameterBridge:
    def __init__(self, node, targets: list[str], timeout: float = 2.0):
        """``targets``: node names in ``node``'s namespace whose parameters are offered."""
        self.node, self.timeout = node, timeout
        ns = node.get_namespace().rstrip('/')
        self.clients = {}
        for t in targets:
            fq = f'{ns}/{t}'
            self.clients[fq] = {kind: node.create_client(srv, f'{fq}/{name}') for kind, srv, name in (
                ('list', ListParameters, 'list_parameters'), ('get', GetParameters, 'get_parameters'),
                ('set', SetParameters, 'set_parameters'))}
        self.types: dict[str, int] = {}      # '/node.param' -> its ROS type, as last read

    def _call(self, client, request):
        """The response, or None when the service is not there or does not answer within the time-out."""
        if not client.service_is_ready():
            return None
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _: done.set())
        if not done.wait(self.timeout):
            future.cancel()
            return None
        return future.result()

    def split(self, name: str) -> tuple[str, str] | None:
        """('/halfcar_sim', 'command_timeout') of '/halfcar_sim.command_timeout', None if no target's."""
        for fq in self.clients:
            if name.startswith(fq + '.'):
                return fq, name[len(fq) + 1:]
        return None

    def get(self, names: list[str]) -> list[tuple[str, object]]:
        """(name, value) of the named parameters (none named: every parameter of every target node)."""
        wanted: dict[str, list[str] | None] = {fq: None for fq in self.clients} if not names else {}
        for n in names:
            s = self.split(n)
            if s is not None:
                wanted.setdefault(s[0], []).append(s[1])
        out = []
        for fq, params in wanted.items():
            c = self.clients[fq]
            if params is None:
                listed = self._call(c['list'], ListParameters.Request())
                params = sorted(listed.result.names) if listed is not None else []
            if not params:
                continue
            got = self._call(c['get'], GetParameters.Request(names=params))
            for p, v in zip(params, got.values if got is not None else []):
                value = to_native(v)
                if value is not None:
                    self.types[f'{fq}.{p}'] = v.type
                    out.append((f'{fq}.{p}', value))
        return out

    def set(self, changes: list[tuple[str, object]]) -> tuple[list[tuple[str, object]], list[str]]:
        """Ask each node to set the changes: (the parameters' values now, as the nodes say, the reasons of
        every refusal). A parameter the view has not read yet is read first (its type)."""
        reasons, names = [], [n for n, _ in changes]
        unknown = [n for n in names if n not in self.types]
        if unknown:
            self.get(unknown)
        per_node: dict[str, list] = {}
        for name, value in changes:
            s = self.split(name)
            if s is None or name not in self.types:
                reasons.append(f'{name}: no such parameter of the stack\'s nodes')
                continue
            try:
                per_node.setdefault(s[0], []).append(RosParameter(name=s[1], value=to_ros(value, self.types[name])))
            except ValueError as exc:
                reasons.append(f'{name}: {exc}')
        for fq, params in per_node.items():
            res = self._call(self.clients[fq]['set'], SetParameters.Request(parameters=params))
            if res is None:
                reasons.append(f'{fq}: set_parameters did not answer within {self.timeout:g} s')
                continue
            for p, r in zip(params, res.results):
                if not r.successful:
                    reasons.append(f'{fq}.{p.name}: refused by the node: {r.reason}')
        return self.get([n for n in names if n in self.types]), reasons
