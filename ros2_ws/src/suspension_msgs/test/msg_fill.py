"""Fill any ROS 2 message with distinct, deterministic values (shared by test and publisher)."""
import importlib

UINT_MAX = {'uint8': 2**8 - 1, 'uint16': 2**16 - 1, 'uint32': 2**32 - 1, 'uint64': 2**64 - 1,
            'octet': 255, 'byte': 255, 'char': 255}
INT_MIN = {'int8': -2**7, 'int16': -2**15, 'int32': -2**31, 'int64': -2**63}


def _scalar(typ, i):
    if typ in ('double', 'float64'):
        return [1.0e-300, -2.5e7, 0.1 * (i + 1), 6.02214076e23][i % 4]
    if typ in ('float', 'float32'):
        return [0.5, -1024.25, 3.0][i % 3]
    if typ == 'boolean':
        return i % 2 == 0
    if typ in UINT_MAX:
        return UINT_MAX[typ] - i
    if typ in INT_MIN:
        return INT_MIN[typ] + i
    if typ in ('string', 'wstring') or typ.startswith('string<'):
        return f'field-{i}-Δy'
    return None


def fill(msg, seed=0):
    """Set every field of ``msg`` (recursively) to a value derived from its position."""
    for i, (name, typ) in enumerate(msg.get_fields_and_field_types().items()):
        k = i + seed
        if typ.startswith('sequence<'):
            inner = typ[len('sequence<'):-1].split(',')[0]
            value = _scalar(inner, k)
            if value is None:
                raise NotImplementedError(f'sequence of {inner}')
            setattr(msg, name, [_scalar(inner, k + j) for j in range(3)])
            continue
        value = _scalar(typ, k)
        if value is not None:
            setattr(msg, name, value)
            continue
        pkg, _, cls = typ.partition('/')
        sub = getattr(importlib.import_module(f'{pkg}.msg'), cls)()
        fill(sub, seed=k + 1)
        setattr(msg, name, sub)
    return msg


def as_dict(msg):
    """Nested plain-Python view of a message, for field-by-field comparison."""
    out = {}
    for name in msg.get_fields_and_field_types():
        value = getattr(msg, name)
        if hasattr(value, 'get_fields_and_field_types'):
            value = as_dict(value)
        elif hasattr(value, 'tolist'):
            value = value.tolist()
        out[name] = value
    return out
