"""The vehicle in one place: a scenario that changes only the plant gets the matching road delay and
controller geometry in both paths (in-process and the nodes' parameters), and its estimates converge
as on Table 2; a mismatch set on purpose is named in the summary."""
import io
import json
import math

import numpy as np
import pytest
from halfcar_sim.plant import HalfCar
from road_profile_publisher.config import build_road
from road_profile_publisher.sampler import RoadSampler
from suspension_bringup import runner
from suspension_bringup import scenario as S
from suspension_bringup.closedloop import run_closed_loop
from suspension_common.vehicle import TABLE2, VehicleParams, deflections

# A small hatchback, none of whose numbers is Table 2's: shorter, lighter, stiffer springs and tyres,
# lighter wheels (per axle, as in a half car), a more asymmetric damper.
HATCHBACK = {'M': 1150.0, 'I': 1420.0, 'm_f': 85.0, 'm_r': 75.0, 'k_f1': 24000.0, 'k_r1': 21000.0,
             'k_f2': 230000.0, 'k_r2': 210000.0, 'b_e': 2100.0, 'b_c': 1300.0, 'a': 0.98, 'b': 1.57}


def _scenario(plant, road=None, controller=None, duration=10.0):
    data = {'name': 'other_vehicle', 'duration': duration, 'plant': plant}
    if road:
        data['road'] = road
    if controller:
        data['controller'] = controller
    return S.validate(data, 'test')


def test_static_loads_balance_force_and_moment():
    """eq. (6) against statics: the loads carry the whole weight, and the body's shares balance about its centre."""
    p = VehicleParams(**HATCHBACK)
    f, r = p.static_loads()
    assert f + r == pytest.approx((p.M + p.m_f + p.m_r) * p.g, rel=1e-14)
    assert (f - p.m_f * p.g) * p.a == pytest.approx((r - p.m_r * p.g) * p.b, rel=1e-14)


def test_deflections_equal_the_plant_kernel_at_random_states():
    """eq. (7) of the vehicle module against the plant's compiled kernel (its own inline copy)."""
    p = VehicleParams(**HATCHBACK)
    plant = HalfCar(p)
    rng = np.random.default_rng(11)
    for x in rng.normal(0.0, [0.05, 0.5, 0.05, 0.5, 0.02, 0.8, 0.02, 0.8], size=(50, 8)):
        o = plant.outputs(tuple(x), 0.0, 0.0, (0.0, 0.0, 0.0, 0.0))
        got = deflections(x, p.a, p.b)
        assert got == pytest.approx((o.front_deflection, o.rear_deflection, o.front_deflection_rate,
                                     o.rear_deflection_rate), rel=0, abs=1e-15)
    cols = deflections(rng.normal(size=(20, 8)).T, p.a, p.b, np.sin, np.cos)     # column form
    assert all(c.shape == (20,) for c in cols)


def test_road_and_controller_follow_the_plant_in_both_paths():
    sc = _scenario(HATCHBACK)
    wb = HATCHBACK['a'] + HATCHBACK['b']
    assert sc.road_config()['wheelbase'] == pytest.approx(wb, rel=1e-15)
    c = sc.controller_config()
    assert (c.a, c.b) == (HATCHBACK['a'], HATCHBACK['b'])
    nodes = sc.node_parameters()            # what the ROS graph runs on
    assert nodes['road_profile_publisher']['wheelbase'] == pytest.approx(wb, rel=1e-15)
    assert (nodes['adaptive_suspension_controller']['a'], nodes['adaptive_suspension_controller']['b']) == \
        (HATCHBACK['a'], HATCHBACK['b'])
    assert sc.geometry().mismatch() == []
    # The rear wheel meets the bump's start (bump_position + a + b)/V after t = 0: the first rear sample
    # off the flat lies within one step after that.
    road = build_road(sc.road_config())
    sampler = RoadSampler(road, 1_000_000)
    rear = np.array([sampler.wheels(k)[2] for k in range(3000)])
    front = np.array([sampler.wheels(k)[0] for k in range(3000)])
    t_rear = (5.0 + wb) / road.speed
    t_front = 5.0 / road.speed
    assert np.flatnonzero(rear)[0] == math.floor(t_rear * 1000) + 1
    assert np.flatnonzero(front)[0] == math.floor(t_front * 1000) + 1


def test_table_2_scenario_is_unchanged():
    sc = _scenario({})
    assert sc.road_config()['wheelbase'] == TABLE2.a + TABLE2.b
    assert (sc.controller_config().a, sc.controller_config().b) == (1.18, 1.77)


def test_another_vehicle_converges_as_table_2_does():
    """The default law on the hatchback, held to the bounds of the Table 2 scenarios (test_estimation):
    the bump, within 0.5 % over the last half; ISO C at 60 km/h, within 0.5 % at 20 s. Given Table 2's
    geometry instead (what such a scenario got before the geometry followed the plant), I_hat is 22 % off."""
    sc = _scenario(HATCHBACK)
    r = run_closed_loop(sc.loop_spec())
    half = len(r.mass_hat) // 2
    assert np.max(np.abs(r.mass_hat[half:] / HATCHBACK['M'] - 1)) < 0.005
    assert np.max(np.abs(r.inertia_hat[half:] / HATCHBACK['I'] - 1)) < 0.005
    iso = {'type': 'iso8608', 'iso_class': 'C', 'speed': 60.0 / 3.6, 'seed': 3}
    r = run_closed_loop(_scenario(HATCHBACK, road=iso, duration=20.0).loop_spec())
    assert abs(r.mass_hat[-1] / HATCHBACK['M'] - 1) < 0.005 and abs(r.inertia_hat[-1] / HATCHBACK['I'] - 1) < 0.005
    r = run_closed_loop(_scenario(HATCHBACK, controller={'a': 1.18, 'b': 1.77}).loop_spec())
    assert abs(r.inertia_hat[-1] / HATCHBACK['I'] - 1) > 0.1


def test_a_mismatch_set_on_purpose_is_named_in_the_summary(tmp_path):
    """Table 2's geometry given to the controller of the hatchback (what every such scenario got before
    the geometry followed the plant): named in summary.json and in the printed table."""
    sc = _scenario(HATCHBACK, controller={'a': 1.18, 'b': 1.77}, road={'wheelbase': 2.95}, duration=1.0)
    text = sc.geometry().mismatch()
    assert len(text) == 2 and 'controller a, b = 1.18, 1.77 m' in text[0] and 'road wheelbase 2.95 m' in text[1]
    out = tmp_path / 'run'
    out.mkdir()
    runner.write_inputs(sc, out)
    s = runner.run_offline(sc, out)
    table = io.StringIO()
    runner.print_summary(s, file=table)
    saved = json.loads((out / 'summary.json').read_text())['geometry']
    assert saved['mismatch'] == text and saved['controller_a_m'] == 1.18 and saved['plant_a_m'] == 0.98
    assert 'geometry differs from the plant' in table.getvalue()


def test_a_plant_geometry_beyond_the_controllers_range_says_where_the_value_came_from():
    from suspension_bringup import scenario as S
    text = (r"controller b must be finite and in \[0.1, 5\] m, got 5.5 "
            r"\(controller.a and controller.b are the plant's unless set: plant.a, plant.b\)")
    with pytest.raises(S.ScenarioError, match=text):
        _scenario({'b': 5.5})
