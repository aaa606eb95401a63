"""Scenario files: shipped ones run; bad ones are refused before anything starts."""
import json

import pytest
from suspension_bringup import runner
from suspension_bringup import scenario as scn


def test_shipped_scenarios_validate():
    names = set(scn.shipped())
    assert {'bump', 'sine_sweep', 'bump_random', 'bump_noise', 'heavy_payload'} <= names
    for name in names:
        sc = scn.load(name)
        assert sc.name == name
        params = sc.node_parameters()
        assert params['halfcar_sim']['duration'] == sc.duration
        assert params['adaptive_suspension_controller']['law'] == sc.law


def test_realistic_sedan_components_reach_the_plant_node_as_parameters():
    from halfcar_sim.component import components_from_params
    sc = scn.load('realistic_sedan')
    comp = sc.plant_components()
    assert comp.tyre_contact == 'one_sided' and comp.bump_stop.stiffness == 3.2e7     # written 3.2e7 in the file
    params = sc.node_parameters()['halfcar_sim']
    assert components_from_params(params) == comp
    assert (params['actuator.bandwidth_hz'], params['actuator.delay_steps']) == (20.0, 2)
    # The paper's scenarios keep the paper's model.
    assert scn.load('bump').plant_components().is_paper
    assert scn.load('bump').node_parameters()['halfcar_sim']['plant.damper_curve'] == ''


def test_heavy_payload_overrides_plant_and_keeps_the_rest():
    sc = scn.load('heavy_payload')
    p = sc.plant_params()
    assert (p.M, p.I, p.m_f) == (1890.0, 937.5, 120.0)
    assert sc.node_parameters()['halfcar_sim']['plant.M'] == 1890.0


@pytest.mark.parametrize('text,pattern', [
    ('name: x\nduraton: 3\n', r"unknown key 'duraton'; valid keys here: actuator, command_timeout, controller"),
    ('name: x\nroad: {type: bump, hieght: 1}\n', r"unknown key 'road.hieght'"),
    ('name: x\ncontroller: {heave: {Lamda: 3}}\n', r"unknown key 'controller.heave.Lamda'"),
    ('name: x\nduration: fast\n', r'duration must be a number'),
    ('name: x\ncontroller: {law: lms}\n', r"controller.law 'lms' is not valid; valid laws: proposed"),
    ('name: x\nplant: {M: -5}\n', r'HalfCarParams.M must be > 0'),
    ('name: x\nroad: {type: csv, csv_path: missing.csv}\n', r'missing.csv: road file not found'),
    ('name: x\ninitial_state: [1, 2]\n', r'initial_state needs 8 values'),
    ('duration: 3\n', r'missing key "name"'),
    ('name: x\ncontroller: {heave: {Gamma: [1, 2]}}\n', r'heave.Gamma needs 1 or 9 values'),
    ('name: x\nplant: {tyre_contact: sticky}\n', r'plant.tyre_contact must be one of linear, one_sided'),
    ('name: x\nplant: {damper_curve: {velocity: [-1, 0, 1], front: [-1, 0, 1], rear: [1, 0, 2]}}\n',
     r'plant.damper_curve.rear must be strictly increasing'),
    ('name: x\nplant: {spring_curve: {deflection: [-1, 0, 1], front: [-1, 0], rear: [-1, 0, 1]}}\n',
     r'plant.spring_curve.front has 2 values, plant.spring_curve.deflection 3'),
    ('name: x\nplant: {bump_stop: {clearance: 0.05}}\n', r'plant.bump_stop must be a mapping'),
    ('name: x\nactuator: {delay_steps: 2.5}\n', r'actuator.delay_steps must be an integer'),
    ('name: x\nplant: {damper_curve: {velocity: [-1, 0, 1], front: [-1, 0, 1], rear: [-1, 0, 1]}}\n'
     'plant_events: [{t: 1.0, b_e: 2000.0}]\n', r'plant_events\[0\] changes b_e, which plant.damper_curve replaces'),
    ('name: x\nactuator: {bandwidth_hz: -20}\n', r'actuator.bandwidth_hz must be a finite number >= 0 Hz'),
])
def test_bad_scenarios_are_refused_naming_file_and_key(tmp_path, text, pattern):
    f = tmp_path / 'bad.yaml'
    f.write_text(text)
    with pytest.raises(scn.ScenarioError, match=pattern) as exc:
        scn.load(str(f))
    assert str(f) in str(exc.value)


def test_malformed_csv_row_is_refused_with_its_line(tmp_path):
    (tmp_path / 'road.csv').write_text('distance,elevation\n0,0\n1,0.01\n2,oops\n')
    f = tmp_path / 'csv.yaml'
    f.write_text('name: csvroad\nroad: {type: csv, csv_path: road.csv}\n')
    with pytest.raises(scn.ScenarioError, match=r'road.csv:4: not a number'):
        scn.load(str(f))


def test_runner_refuses_bad_scenario_without_starting_or_writing(tmp_path, capsys):
    f = tmp_path / 'bad.yaml'
    f.write_text('name: x\nroad: {type: cobbles}\n')
    out = tmp_path / 'out'
    assert runner.main([str(f), '--out', str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('error: ') and "road.type 'cobbles'" in err[0]
    assert not out.exists()
    assert runner.main(['no_such_scenario', '--out', str(out)]) == 2
    assert 'not one of the shipped scenarios (bump' in capsys.readouterr().err
    assert not out.exists()


def test_offline_run_writes_summary_with_every_key(tmp_path):
    out = tmp_path / 'run'
    assert runner.main(['bump', '--offline', '--duration', '1.0', '--out', str(out), '--quiet']) == 0
    s = json.loads((out / 'summary.json').read_text())
    for key in ('scenario', 'law', 'regressor', 'mode', 'duration_s', 'steps', 'wall_time_s', 'bag', 'true',
                'final_estimates', 'rms', 'peak', 'violations', 'fallback_steps'):
        assert key in s, key
    assert set(s['rms']) >= {'heave_m', 'pitch_rad', 'heave_accel_mps2', 'pitch_accel_radps2',
                             'heave_accel_wk_mps2', 'pitch_accel_we_radps2'}
    assert set(s['peak']) >= {'heave_m', 'pitch_rad', 'tyre_load_ratio_front', 'tyre_load_ratio_rear',
                              'deflection_front_m', 'deflection_rear_m', 'u1_N', 'u2_N'}
    assert s['steps'] == 1000 and s['mode'] == 'offline' and s['true'] == {'mass_kg': 1590.0, 'inertia_kgm2': 750.0}
    assert (out / 'bag' / 'metadata.yaml').exists() and (out / 'params.yaml').exists()
    assert s['final_estimates']['mass_kg'] == pytest.approx(1590.0, rel=0.01)
