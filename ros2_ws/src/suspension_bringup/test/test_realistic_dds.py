"""The realistic sedan over DDS: every node its own process, the plant's components and actuators taken as
the node's parameters, equal to the in-process run of the same scenario, tyres leaving the road included."""
import json
import subprocess
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

ROOT = Path(__file__).resolve().parents[4]


def monitor_status(bag: Path) -> dict:
    """The last road-holding status of the monitor in the bag, read with the mcap library."""
    (f,) = bag.glob('*.mcap')
    last = None
    with f.open('rb') as fh:
        for _, _channel, _, decoded in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                topics=['/diagnostics']):
            for st in decoded.status:
                if st.name == 'suspension_monitor: road_holding':
                    last = st
    return {'message': last.message, **{kv.key: kv.value for kv in last.values}}


def test_realistic_sedan_online_equals_offline_and_its_tyres_fly(ros_env, tmp_path):
    runs = {}
    for mode, extra in (('online', []), ('offline', ['--offline'])):
        out = tmp_path / mode
        res = subprocess.run(['bash', str(ROOT / 'scripts/run_scenario.sh'), 'realistic_sedan', '--duration', '3',
                              '--law', 'passive', '--out', str(out), '--quiet', *extra], env=ros_env,
                             capture_output=True, text=True, timeout=600)
        assert res.returncode == 0, res.stdout + res.stderr
        runs[mode] = (out, json.loads((out / 'summary.json').read_text()))
    on, off = runs['online'][1], runs['offline'][1]
    assert on['airborne_s']['rear'] > 0.005, on['airborne_s']     # the bump throws the rear wheel of this car
    assert on['airborne_s'] == off['airborne_s']
    assert on['peak'] == off['peak'] and on['rms'] == off['rms']
    st = monitor_status(runs['online'][0] / 'bag')
    assert 'rear tyre off the road' in st['message']
    assert float(st['airborne rear [s]']) == pytest.approx(on['airborne_s']['rear'], rel=1e-5)   # printed to 6 digits


def test_nn_learns_online_in_the_graph_as_offline(ros_env, tmp_path):
    """realistic_sedan_nn over DDS (the controller node sizes its 49-entry Gammas from its nn.* parameters):
    M and I within 1 % at 20 s, the learned lumped forces within 3 % of the truth's over the second half
    (summary.json's epsilon; 0.95 % measured), and the same numbers as the --offline run of it."""
    runs = {}
    for mode, extra in (('online', []), ('offline', ['--offline'])):
        out = tmp_path / mode
        res = subprocess.run(['bash', str(ROOT / 'scripts/run_scenario.sh'), 'realistic_sedan_nn', '--out', str(out),
                              '--quiet', *extra], env=ros_env, capture_output=True, text=True, timeout=900)
        assert res.returncode == 0, res.stdout + res.stderr
        runs[mode] = json.loads((out / 'summary.json').read_text())
    on, off = runs['online'], runs['offline']
    fe, tr = on['final_estimates'], on['true']
    assert abs(fe['mass_kg'] / tr['mass_kg'] - 1) < 0.01 and abs(fe['inertia_kgm2'] / tr['inertia_kgm2'] - 1) < 0.01
    eps = on['approximation_error']
    assert eps['heave']['rms_ratio_second_half'] < 0.03 and eps['pitch']['rms_ratio_second_half'] < 0.03, eps
    assert on['final_estimates'] == off['final_estimates'] and on['approximation_error'] == off['approximation_error']
