"""The nn regressor in closed loop (in-process, the nodes' classes): M and I known on a plant whose spring
and damper curves it was not told, the curves learned, epsilon of Lemma 1 in the summary, and the
compiled kernel equal to the numpy reference with 49 weights a channel."""
import copy
import sys
from pathlib import Path

import numpy as np
import pytest
from adaptive_suspension_controller.controller import ControllerConfig
from adaptive_suspension_controller.regressors import make_regressor
from suspension_bringup import analysis
from suspension_bringup import scenario as S
from suspension_bringup.closedloop import LoopSpec, run_closed_loop

sys.path.insert(0, str(Path(__file__).resolve().parents[4] / 'scripts' / 'tools'))
import learned_forces as LF  # noqa: E402


def _run(data):
    sc = S.validate(data, data['name'])
    return sc, run_closed_loop(sc.loop_spec())


def _errors(sc, r):
    p = sc.plant_params()
    return r.mass_hat[-1] / p.M - 1.0, r.inertia_hat[-1] / p.I - 1.0


def test_shipped_nn_scenario_knows_M_and_I_and_learns_the_damper_curves():
    """realistic_sedan_nn as shipped (ISO C 70 km/h, 20 s): M and I within 1 % at the end, and the
    learned damper curve of each axle within 10 % of the peak true force over the rates the run visited
    (1st-99th percentile), from the weights alone against the truth's component forces."""
    sc, r = _run(copy.deepcopy(S.load('realistic_sedan_nn').data))
    eM, eI = _errors(sc, r)
    assert abs(eM) < 0.01 and abs(eI) < 0.01, (eM, eI)
    cv = LF.learned_curves(sc, r)
    for axle in ('front', 'rear'):
        e = LF.curve_error(cv[axle]['rate'], cv[axle]['damper'], cv[axle]['damper_learned'])
        assert e['range'][0] < -0.4 and e['range'][1] > 0.4       # the run visited the curve's knee and beyond
        assert e['max_rel'] < 0.10, (axle, e)
        s = LF.curve_error(cv[axle]['deflection'], cv[axle]['spring'], cv[axle]['spring_learned'])
        assert s['max_rel'] < 0.10, (axle, s)


@pytest.mark.parametrize('cls,kmh,seed', [('C', 55.0, 11), ('B', 85.0, 4), ('D', 85.0, 4)])
def test_nn_on_roads_no_scenario_names(cls, kmh, seed):
    """Speeds and seeds no shipped scenario or study uses: within 1 % at 20 s with the shipped settings
    (measured: 0.34 % at most),
    where the piecewise regressor on the same runs is off by more than 3 % (it cannot span the curves)."""
    data = copy.deepcopy(S.load('realistic_sedan_nn').data)
    data['road'] = {'type': 'iso8608', 'iso_class': cls, 'speed': kmh / 3.6, 'seed': seed}
    eM, eI = _errors(*_run(data))
    assert abs(eM) < 0.01 and abs(eI) < 0.01, (eM, eI)
    pw = LF.case_data('realistic', 'lqr_adaptive', 'piecewise', data['road'], 20.0)
    pM, pI = _errors(*_run(pw))
    assert max(abs(pM), abs(pI)) > 0.03, (pM, pI)


def test_nn_on_the_paper_plant_is_as_exact_as_piecewise():
    """On Table 2's plant (the forces in both spans but for the cubic springs) nn is within 0.5 %, as
    piecewise is, on a random road of 15 s."""
    road = dict(S.load('bump_random').data['road'])
    for reg in ('nn', 'piecewise'):
        sc, r = _run(LF.case_data('paper', 'proposed_normalized', reg, road, 15.0))
        eM, eI = _errors(sc, r)
        assert abs(eM) < 0.005 and abs(eI) < 0.005, (reg, eM, eI)


def test_approximation_error_is_small_for_an_exact_regressor_and_not_for_the_printed_one():
    """epsilon of Lemma 1 (analysis.approximation_error), on the paper's plant and a random road: the piecewise
    regressor spans its forces exactly (second-half RMS under 0.1 % of the force's, heave and pitch), the
    printed one does not (7.6 % here; over 3 % asserted). The function's figures against the same
    computed here by hand from the weights of each step and the truth's component forces."""
    out = {}
    for reg in ('piecewise', 'paper'):
        cfg = ControllerConfig(regressor=reg)
        r = run_closed_loop(LoopSpec(controller=cfg, duration=6.0, road=dict(S.load('bump_random').data['road'])))
        run = analysis.from_loop(r, cfg.law, reg)
        regressor = make_regressor(reg, cfg.a, cfg.b, cfg.nn)
        eps = analysis.approximation_error(run, regressor, cfg.a, cfg.b)
        out[reg] = (eps['heave']['rms_ratio_second_half'], eps['pitch']['rms_ratio_second_half'])
        f = r.outputs[:, 8:14]
        ff, fr = f[:, 0] + f[:, 2] + f[:, 4], f[:, 1] + f[:, 3] + f[:, 5]
        phi = [regressor(x) for x in r.x]
        half = r.t >= 0.5 * r.t[-1]
        for ch, true, name, unit in ((0, -(ff + fr), 'heave', 'N'), (1, -(cfg.a * ff - cfg.b * fr), 'pitch', 'Nm')):
            w = (r.w1, r.w2)[ch]
            err = np.array([np.dot(w[k], phi[k][ch]) for k in range(len(r.t))]) / r.theta[:, ch] - true
            assert eps[name][f'rms_second_half_{unit}'] == pytest.approx(np.sqrt(np.mean(err[half] ** 2)), rel=1e-9)
            assert eps[name][f'peak_{unit}'] == pytest.approx(np.max(np.abs(err)), rel=1e-9)
    assert max(out['piecewise']) < 1e-3 and min(out['paper']) > 0.03, out


def test_bag_estimates_carry_the_weights_and_give_the_same_epsilon():
    """An offline run (the bus and a real bag, as run_scenario.sh --offline): load_run reads each published
    estimate's weights; they are the controller's of those steps, so epsilon from the bag equals epsilon
    from the in-process weights taken at the same steps, and summary.json holds it."""
    import json
    import subprocess
    import tempfile
    root = Path(__file__).resolve().parents[4]
    data = copy.deepcopy(S.load('realistic_sedan_nn').data)
    data['duration'] = 2.0
    with tempfile.TemporaryDirectory() as tmp:
        res = subprocess.run(['bash', str(root / 'scripts/run_scenario.sh'), 'realistic_sedan_nn', '--offline',
                              '--duration', '2', '--out', str(Path(tmp) / 'out'), '--quiet'],
                             capture_output=True, text=True, timeout=600)
        assert res.returncode == 0, res.stdout + res.stderr
        bag = analysis.load_run(Path(tmp) / 'out' / 'bag')
        summary = json.loads((Path(tmp) / 'out' / 'summary.json').read_text())
    sc = S.validate(data, 'x')
    r = run_closed_loop(sc.loop_spec())
    assert bag.est_w1.shape == (len(bag.est_t), 48) and len(bag.est_t) == 200
    steps = np.rint(bag.est_t * 1000).astype(int)
    np.testing.assert_array_equal(bag.est_w1, r.w1[steps])
    np.testing.assert_array_equal(bag.est_theta, r.theta[steps])
    c = sc.controller_config()
    run = analysis.from_loop(r, c.law, c.regressor)
    run.est_t, run.est_theta, run.est_w1, run.est_w2 = r.t[steps], r.theta[steps], r.w1[steps], r.w2[steps]
    p = sc.plant_params()
    want = analysis.approximation_error(run, make_regressor(c.regressor, c.a, c.b, c.nn), p.a, p.b)
    assert summary['approximation_error']['heave']['rms_N'] == pytest.approx(want['heave']['rms_N'], rel=1e-12)
    assert summary['approximation_error']['pitch']['peak_Nm'] == pytest.approx(want['pitch']['peak_Nm'], rel=1e-12)


def test_nn_kernel_equals_numpy_reference():
    """49 weights a channel, the SPD solve and the compiled excitation measure: the kernel and numpy
    reference give the same 5 s on the realistic car: theta to 1e-9, the states to 1e-9 of their peak, the
    weights to 1e-7 of theirs (the weights of rarely visited hats are the least determined)."""
    data = copy.deepcopy(S.load('realistic_sedan_nn').data)
    data['duration'] = 5.0
    runs = {}
    for b in ('numpy', 'kernel'):
        sc = S.validate(data, data['name'])
        spec = sc.loop_spec()
        spec.controller.backend = b
        runs[b] = run_closed_loop(spec)
    a, k = runs['numpy'], runs['kernel']
    np.testing.assert_allclose(k.theta, a.theta, rtol=1e-9)
    np.testing.assert_allclose(k.x, a.x, rtol=0, atol=1e-9 * np.max(np.abs(a.x)))
    np.testing.assert_allclose(k.w1, a.w1, rtol=0, atol=1e-7 * np.max(np.abs(a.w1)))


def test_scenario_nn_keys_are_checked():
    """controller.nn: an unknown key and a value out of range are refused naming the key; the node
    parameters carry the basis and Gammas sized by it."""
    data = copy.deepcopy(S.load('realistic_sedan_nn').data)
    data['controller']['nn'] = {'rate_sizes': 3}
    with pytest.raises(S.ScenarioError, match='controller.nn'):
        S.validate(data, 'x.yaml')
    data['controller']['nn'] = {'rate_size': 40}
    with pytest.raises(S.ScenarioError, match=r'x.yaml: controller nn.rate_size must be finite and in \[1, 16\]'):
        S.validate(data, 'x.yaml')
    data['controller']['nn'] = {'rate_size': 5, 'deflection_size': 3}
    params = S.validate(data, 'x.yaml').node_parameters()['adaptive_suspension_controller']
    assert params['nn.rate_size'] == 5 and len(params['heave.Gamma']) == 2 * 2 * (5 + 3) + 1


def test_excitation_flag_stays_honest_with_48_weights():
    """The paper's bump, then 30 s of flat road, with nn: the gate holds the estimates (they move by
    less than 1e-6 over t = 10-40 s) and both channels say "not excited" at the end, while the bump
    itself left them within 0.5 % (every hat the road never reached drops out of the measure)."""
    data = dict(copy.deepcopy(S.load('bump').data), duration=40.0)
    data['controller'] = {'regressor': 'nn'}
    sc, r = _run(data)
    sel = r.t >= 10.0
    assert np.ptp(r.mass_hat[sel]) / r.mass_hat[sel][0] < 1e-6
    assert np.ptp(r.inertia_hat[sel]) / r.inertia_hat[sel][0] < 1e-6
    assert r.controller.excited == (False, False)
    eM, eI = _errors(sc, r)
    assert abs(eM) < 0.005 and abs(eI) < 0.005, (eM, eI)
