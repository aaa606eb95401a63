"""A fault over DDS equals the same fault in process, bit for bit: a controller node that does not answer
100 states (controller.silent_steps) gives the same time-outs, the same passive steps, the same way back and
the same bag as the in-process run of that scenario."""
import json
import subprocess
from pathlib import Path

import numpy as np
from halfcar_sim.stepper import COMMAND_FALLBACK
from suspension_bringup.analysis import load_run

ROOT = Path(__file__).resolve().parents[4]
# Passive steps at 0.02 x real time while the controller is lost: the command answering the state of step 600
# has 50 ms to arrive before the plant would step on without it (in process it comes at once).
SCENARIO = """name: silent_controller
duration: 1.5
command_timeout: 0.2
lost_pace: 0.02
road: {type: bump, bump_position: 4.5}
controller: {silent_steps: [500, 600]}
"""


def test_a_silent_controller_over_dds_equals_its_in_process_run(ros_env, tmp_path):
    sc = tmp_path / 'silent.yaml'
    sc.write_text(SCENARIO)
    runs = {}
    for mode, extra in (('online', []), ('offline', ['--offline'])):
        out = tmp_path / mode
        res = subprocess.run(['bash', str(ROOT / 'scripts/run_scenario.sh'), str(sc), '--out', str(out), '--quiet',
                              *extra], env=ros_env, capture_output=True, text=True, timeout=600)
        assert res.returncode == 0, res.stdout + res.stderr
        runs[mode] = (load_run(out / 'bag'), json.loads((out / 'summary.json').read_text()))
    (on, s_on), (off, s_off) = runs['online'], runs['offline']
    assert np.flatnonzero(on.source == COMMAND_FALLBACK).tolist() == list(range(500, 600))
    for f in ('t', 'state', 'u', 'source', 'tyre_load', 'est_t', 'mass_hat', 'inertia_hat'):
        np.testing.assert_array_equal(getattr(on, f), getattr(off, f), err_msg=f)
    assert s_on['fallback_steps'] == s_off['fallback_steps'] == 100
    assert s_on['plant_counters']['controller_lost'] == 1
