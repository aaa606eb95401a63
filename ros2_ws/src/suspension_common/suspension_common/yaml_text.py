"""YAML as users write it (pure): PyYAML's safe loader with YAML 1.2's floats.

PyYAML follows YAML 1.1, where ``3.2e7`` (no dot, or no sign in the exponent) is a string, not a
number; an engineer writing a stiffness that way would get "must be a number". ``load`` reads every
scientific form (3.2e7, 1E-3, .5, 6.) as a float, everything else as ``yaml.safe_load`` does.
"""
from __future__ import annotations

import re

import yaml


class _Loader(yaml.SafeLoader):
    pass


_Loader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'''^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                  |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                  |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                  |[-+]?\.(?:inf|Inf|INF)
                  |\.(?:nan|NaN|NAN))$''', re.X),
    list('-+0123456789.'))


def load(text: str):
    """The document in ``text`` (safe: plain data only), numbers in scientific notation as floats."""
    return yaml.load(text, Loader=_Loader)   # noqa: S506 (a SafeLoader subclass)
