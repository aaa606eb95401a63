"""One source for every default: the shipped parameter files hold the nodes' declared defaults, the
nodes' declared defaults are the pure cores' dataclass defaults, and no constructor changes the
configuration it is given."""
import copy
import math
from pathlib import Path

import pytest
import yaml
from adaptive_suspension_controller.adaptive import ChannelGains
from adaptive_suspension_controller.controller import (
    DEFAULT_GAMMA,
    DEFAULT_SIGMA,
    ControllerConfig,
    EstimationSettings,
    SuspensionController,
)
from adaptive_suspension_controller.controller_node import NODE_PARAMS, controller_table
from halfcar_sim.node_params import PARAMS as PLANT_PARAMS
from road_profile_publisher.road_node import PARAMS as ROAD_PARAMS
from suspension_bringup.closedloop import LoopSpec, run_closed_loop

SRC = Path(__file__).resolve().parents[2]
CONTROLLER_TABLE = controller_table('piecewise')


def _same(a, b):
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) or isinstance(b, float):
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=0.0)
    return a == b


@pytest.mark.parametrize('path,node,table', [
    ('adaptive_suspension_controller/config/controller.yaml', 'adaptive_suspension_controller', CONTROLLER_TABLE),
    ('halfcar_sim/config/halfcar_sim.yaml', 'halfcar_sim', PLANT_PARAMS),
    ('road_profile_publisher/config/road_profile_publisher.yaml', 'road_profile_publisher', ROAD_PARAMS),
])
def test_parameter_files_hold_the_declared_defaults(path, node, table):
    values = yaml.safe_load((SRC / path).read_text())[node]['ros__parameters']
    defaults = {p.name: p.default for p in table}
    unknown = sorted(set(values) - set(defaults))
    assert not unknown, f'{path}: keys the node does not declare: {unknown}'
    differ = {k: (v, defaults[k]) for k, v in values.items() if not _same(v, defaults[k])}
    assert not differ, f'{path}: values other than the declared defaults (file, declared): {differ}'


def test_controller_node_defaults_are_the_dataclass_defaults():
    cfg = ControllerConfig.from_params({p.name: p.default for p in CONTROLLER_TABLE})
    want = ControllerConfig()
    for name in ('law', 'regressor', 'rate', 'a', 'b', 'theta1_0', 'theta2_0', 'mass_range', 'inertia_range',
                 'force_limit', 'estimates_every'):
        assert _same(getattr(cfg, name), getattr(want, name)), name
    assert cfg.estimation == want.estimation and cfg.baseline == want.baseline
    g = ChannelGains()
    for ch, gamma in zip((cfg.heave, cfg.pitch), DEFAULT_GAMMA['piecewise']):
        for name in ('Lambda', 'k1', 'filter_k', 'l', 'delta', 'quadrature'):
            assert _same(getattr(ch, name), getattr(g, name)), name
        assert ch.sigma == DEFAULT_SIGMA and _same(ch.Gamma, gamma)


def test_constructors_leave_their_configuration_as_given():
    cfg = ControllerConfig()
    before = copy.deepcopy(cfg)
    ctrl = SuspensionController(cfg)
    assert cfg == before
    assert ctrl.config.heave.Gamma == list(DEFAULT_GAMMA['piecewise'][0])     # the controller's own copy
    spec = LoopSpec(duration=0.01, rate=500.0)
    before = copy.deepcopy(spec.controller)
    r = run_closed_loop(spec)
    assert spec.controller == before and r.controller.config.rate == 500.0


def test_controller_config_round_trips_through_the_flat_parameter_mapping():
    """One mapping for the node, the scenario loader and the parameter files: to_params/from_params."""
    cfg = ControllerConfig(law='gradient', regressor='paper', rate=500.0, mass_min=600.0, mass_max=4000.0,
                           heave=ChannelGains(sigma=50.0, Gamma=[1.0] * 7, quadrature='trapezoid'),
                           estimation=EstimationSettings(measurement_delay=3, excitation_min=(1e-7, 2e-7)))
    flat = cfg.to_params()
    assert flat['mass_min'] == 600.0 and flat['heave.sigma'] == 50.0 and flat['measurement_delay'] == 3
    assert flat['pitch.Gamma'] == list(DEFAULT_GAMMA['paper'][1])      # empty Gamma written as the tuned one
    back = ControllerConfig.from_params(flat)
    assert back.to_params() == flat
    assert back.heave == cfg.heave and back.mass_range == cfg.mass_range and back.law == 'gradient'
    assert set(flat) == {p.name for p in CONTROLLER_TABLE} - {p.name for p in NODE_PARAMS}
