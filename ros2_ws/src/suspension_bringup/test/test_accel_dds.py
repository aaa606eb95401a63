"""The accelerometer estimator over DDS: the controller node takes the body accelerations from HalfCarState
(accel_valid, heave_accel, pitch_accel) and knows M and I with the typical sensors as the in-process run does."""
import json
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[4]


def test_sensors_typical_over_dds_equals_offline_and_knows_M_and_I(ros_env, tmp_path):
    """sensors_typical (the default law, accelerometers, the sensors' sigma told), 6 s in lockstep: the graph's
    final estimates equal the --offline run's to 1e-9 and are within 2 % of the truth; the law's own
    estimator (the paper's regression, which the node would run if it dropped the accelerations) is more
    than 30 % off on the same run (test_accel_estimator.py)."""
    runs = {}
    for mode, extra in (('online', []), ('offline', ['--offline'])):
        out = tmp_path / mode
        res = subprocess.run(['bash', str(ROOT / 'scripts/run_scenario.sh'), 'sensors_typical', '--duration', '6',
                              '--out', str(out), '--quiet', *extra], env=ros_env, capture_output=True, text=True,
                             timeout=600)
        assert res.returncode == 0, res.stdout + res.stderr
        runs[mode] = json.loads((out / 'summary.json').read_text())
    on, off = runs['online'], runs['offline']
    fe, tr = on['final_estimates'], on['true']
    assert abs(fe['mass_kg'] / tr['mass_kg'] - 1) < 0.02 and abs(fe['inertia_kgm2'] / tr['inertia_kgm2'] - 1) < 0.02
    for key in ('mass_kg', 'inertia_kgm2'):
        assert fe[key] == pytest.approx(off['final_estimates'][key], rel=1e-9), key
