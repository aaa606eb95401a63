"""One schema per component: a field declared once gives the ROS parameter row, the scenario key and
its type, the flat mapping both ways and the range check with its message."""
import dataclasses
import math

import pytest
from suspension_common.params import schema_params
from suspension_common.schema import check, entries, from_flat, group, scenario_keys, spec, to_flat


@dataclasses.dataclass(frozen=True)
class Pair:
    x: float = 1.0
    y: float = 2.0


@dataclasses.dataclass
class Inner:
    gain: float = spec(3.0, description='a gain', unit='1/s', min=0.5, max=10.0)
    mode: str = spec('fast', description='a mode', choices=('fast', 'slow'), what='modes')


@dataclasses.dataclass
class Outer:
    rate: float = spec(100.0, description='a rate', unit='Hz', min=1.0, max=1e4)
    count: int = spec(5, description='a count', min=0, max=10, read_only=False)
    limits: tuple = spec((1.0, 2.0), description='two limits', min=0.0, length=(2,))
    pair: Pair = spec(default_factory=Pair, name='pair_values', packed=True, description='x and y', length=(2,))
    left: Inner = group(Inner, 'left.')
    flat_inner: Inner = group(lambda: Inner(gain=4.0), '')
    derived: float = 0.0        # no spec: not a parameter


def test_one_declaration_gives_every_view():
    names = [e.flat for e in entries(Outer)]
    assert names == ['rate', 'count', 'limits', 'pair_values', 'left.gain', 'left.mode', 'gain', 'mode']
    rows = {p.name: p for p in schema_params(Outer, {'gain': 6.0})}
    assert (rows['rate'].min, rows['rate'].max, rows['rate'].unit, rows['rate'].read_only) == (1.0, 1e4, 'Hz', True)
    assert rows['count'].read_only is False and rows['count'].default == 5 and isinstance(rows['count'].default, int)
    assert rows['limits'].default == [1.0, 2.0] and rows['limits'].min is None      # lists: no ROS range
    assert rows['gain'].default == 6.0 and rows['left.gain'].default == 3.0
    assert rows['left.mode'].choices == ('fast', 'slow')
    d = rows['rate'].descriptor()
    fr = d.floating_point_range[0]
    assert (fr.from_value, fr.to_value) == (1.0, 1e4) and d.read_only and d.description == 'a rate [Hz]'
    assert scenario_keys(Outer) == {'rate': float, 'count': int, 'limits': list, 'pair_values': list,
                                    'left': {'gain': float, 'mode': str}, 'gain': float, 'mode': str}


def test_flat_mapping_round_trips_and_keeps_types():
    o = Outer(rate=50.0, limits=(0.5, 0.7), pair=Pair(3.0, 4.0), left=Inner(gain=9.0, mode='slow'))
    flat = to_flat(o)
    assert flat == {'rate': 50.0, 'count': 5, 'limits': [0.5, 0.7], 'pair_values': [3.0, 4.0], 'left.gain': 9.0,
                    'left.mode': 'slow', 'gain': 4.0, 'mode': 'fast'}
    back = from_flat(Outer, flat)
    assert back == o and isinstance(back.limits, tuple) and isinstance(back.pair, Pair)
    assert from_flat(Outer, {'rate': 7, 'unknown': 1}).rate == 7.0          # int -> float, unknown ignored
    ints = to_flat(Outer(limits=(1, 2)))['limits']                           # a ROS double array: floats
    assert ints == [1.0, 2.0] and all(type(v) is float for v in ints)
    with pytest.raises(ValueError, match='pair_values needs 2 values'):
        from_flat(Outer, {'pair_values': [1.0]})


@pytest.mark.parametrize('change,message', [
    ({'rate': 0.5}, r'x rate must be finite and in \[1, 10000\] Hz, got 0.5'),
    ({'rate': math.nan}, r'x rate must be finite and in'),
    ({'count': 2.5}, r'x count must be a whole number, got 2.5'),
    ({'limits': (1.0,)}, r'x limits needs 2 values, got 1'),
    ({'limits': (1.0, -1.0)}, r'x limits entries must be finite and in \[0, inf\]'),
    ({'left': Inner(gain=11.0)}, r'x left.gain must be finite and in \[0.5, 10\] 1/s, got 11.0'),
    ({'left': Inner(mode='medium')}, r"x left.mode 'medium' is not valid; valid modes: fast, slow"),
])
def test_check_names_the_parameter_and_its_range(change, message):
    check(Outer(), 'x ')                # the defaults pass
    with pytest.raises(ValueError, match=message):
        check(dataclasses.replace(Outer(), **change), 'x ')


def test_the_controller_table_is_its_schema_and_a_scenario_is_held_to_the_node_ranges():
    """Before the schema, a scenario could pass controller.heave.sigma = 1e10 and the node then refused
    it at start; now the scenario is refused first, with the node's own range."""
    from adaptive_suspension_controller.controller import ControllerConfig
    from adaptive_suspension_controller.controller_node import controller_table
    from suspension_bringup import scenario as S
    table = {p.name: p for p in controller_table('paper')}
    assert (table['heave.sigma'].min, table['heave.sigma'].max) == (1e-9, 1e9)
    assert len(table['heave.Gamma'].default) == 7          # the paper regressor's tuned Gamma
    assert set(table) >= {e.flat for e in entries(ControllerConfig)}
    for key, value, text in (('heave', {'sigma': 1e10},
                              r'controller heave.sigma must be finite and in \[1e-09, 1e\+09\]'),
                             ('a', 7.0, r'controller a must be finite and in \[0.1, 5\] m, got 7.0'),
                             ('skyhook_c', -1.0, r'controller skyhook_c must be finite and in \[0, 1e\+06\] N s/m')):
        with pytest.raises(S.ScenarioError, match=text):
            S.validate({'name': 'x', 'controller': {key: value}}, 'x.yaml')
