#!/usr/bin/env python3
"""What the nn regressor learns: M, I and the spring and damper curves of a plant it was not told.

In-process closed loop (the same classes as the ROS nodes), noise-free unless a case says otherwise.

    python scripts/tools/learned_forces.py table  [--laws lqr_adaptive,proposed_normalized]
                                                  [--regressors nn,piecewise,paper] [--plants realistic,paper]
                                                  [--duration 20] [--jobs 2]
    python scripts/tools/learned_forces.py curves [--scenario realistic_sedan_nn] [--road C:70]
                                                  [--figure docs/figures/learned_forces.png]
    python scripts/tools/learned_forces.py noise  [--laws lqr_adaptive,proposed_normalized]
    python scripts/tools/learned_forces.py drift  [--duration 300]

``table``: M and I errors (at the end, and the worst over the second half) on ISO 8608 B, C, D at 40, 70
and 100 km/h (seed 7) and bump_random, for each plant, law and regressor, with epsilon of Lemma 1 (the RMS
of learned less true lumped heave force over the second half, against the true RMS; analysis.approximation_error).
The realistic plant is realistic_sedan.yaml's (curves, bump stops, one-sided tyres, 20 Hz actuators);
the paper plant is Table 2's with ideal actuators; 'other' is a second car no scenario ships
(OTHER_CAR). Settings of the nn runs: those of realistic_sedan_nn.yaml.
``curves``: per axle, the damper force against the deflection rate and the spring (with bump stop) force
against the deflection as learned at the end of the run (heave channel's weights), beside the truth's
component forces over the samples the run visited; the error over the 1st-99th percentile of the
visited rates, as max |learned - true| / max |true| there and as RMS ratio.
``noise``: the nn scenario with typical, shipped typical and 3x sensor noise.
``drift``: one long run on bump_random, worst error over the last 90 %.
"""
from __future__ import annotations

import argparse
import copy
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from adaptive_suspension_controller.regressors import make_regressor
from halfcar_sim.plant import PlantOutputs
from suspension_bringup import analysis
from suspension_bringup import scenario as S
from suspension_bringup.closedloop import run_closed_loop

SPEEDS = (40.0, 70.0, 100.0)          # [km/h]
CLASSES = 'BCD'
NN_SCENARIO = 'realistic_sedan_nn'    # the nn runs' controller settings come from here
# A second car, shipped in no scenario (plant 'other'): a heavier body, a damper with its knee at 0.15 m/s,
# other springs and bump stops; the rest (tyre contact, actuators) as realistic_sedan_nn. The check that the
# nn defaults were not tuned to the shipped sedan.
OTHER_CAR = {'M': 1900.0, 'I': 3400.0, 'a': 1.35, 'b': 1.55, 'm_f': 110.0, 'm_r': 100.0, 'k_f2': 500000.0,
             'k_r2': 500000.0,
             'spring_curve': {'deflection': [-0.1, -0.05, -0.02, 0.0, 0.04, 0.08, 0.12],
                              'front': [-9500.0, -4000.0, -1500.0, 0.0, 3100.0, 6000.0, 8800.0],
                              'rear': [-8800.0, -3700.0, -1400.0, 0.0, 2900.0, 5600.0, 8200.0]},
             'damper_curve': {'velocity': [-1.5, -0.8, -0.3, -0.15, 0.0, 0.15, 0.3, 0.8, 1.5],
                              'front': [-2600.0, -1700.0, -900.0, -600.0, 0.0, 1500.0, 2300.0, 4000.0, 5600.0],
                              'rear': [-2400.0, -1550.0, -820.0, -550.0, 0.0, 1350.0, 2100.0, 3700.0, 5200.0]},
             'bump_stop': {'clearance': 0.08, 'stiffness': 5.0e7, 'exponent': 2.0}}
WHITE = [1e-4, 1e-3] * 4     # the typical white sensor noise, state units


def roads():
    out = [(f'ISO {c} {v:g} km/h', {'type': 'iso8608', 'iso_class': c, 'speed': v / 3.6, 'seed': 7})
           for c in CLASSES for v in SPEEDS]
    out.append(('bump_random', dict(S.load('bump_random').data['road'])))
    return out


def case_data(plant: str, law: str, regressor: str, road: dict, duration: float) -> dict:
    """A scenario mapping: the plant ('realistic', 'other': OTHER_CAR, or 'paper'), the road, and the
    controller of the nn scenario with the law and regressor set (another regressor: its own tuned Gamma)."""
    nn = S.load(NN_SCENARIO).data
    if plant in ('realistic', 'other'):
        d = copy.deepcopy(nn)
        if plant == 'other':
            d['plant'].update(copy.deepcopy(OTHER_CAR))
    else:
        d = {'name': 'paper_plant', 'controller': copy.deepcopy(nn['controller'])}
    d.update(name=f'{plant}_{law}_{regressor}', duration=duration, road=copy.deepcopy(road))
    d.pop('description', None)
    c = d['controller']
    c['regressor'] = regressor
    if regressor != 'nn':
        c.pop('nn', None)
        for ch in ('heave', 'pitch'):
            c.get(ch, {}).pop('Gamma', None)
    return S.set_law(d, law)


def run(data: dict):
    sc = S.validate(data, data['name'])
    spec = sc.loop_spec()
    r = run_closed_loop(spec, keep=True)
    return sc, spec, r


def errors(sc, r) -> dict:
    p = sc.plant_params()
    eM, eI = r.mass_hat / p.M - 1.0, r.inertia_hat / p.I - 1.0
    half = r.t >= 0.5 * r.t[-1]
    c = sc.controller_config()
    eps = analysis.approximation_error(analysis.from_loop(r, c.law, c.regressor),
                                       make_regressor(c.regressor, c.a, c.b, c.nn), p.a, p.b)
    h = eps['heave'] if eps else None
    return {'M': 100 * eM[-1], 'I': 100 * eI[-1], 'worst_M': 100 * np.max(np.abs(eM[half])),
            'worst_I': 100 * np.max(np.abs(eI[half])),
            'eps': None if h is None else 100 * h['rms_ratio_second_half']}


def _one(job):
    plant, law, reg, label, road, duration = job
    sc, _, r = run(case_data(plant, law, reg, road, duration))
    return plant, law, reg, label, errors(sc, r)


def table(args):
    jobs = [(plant, law, reg, label, road, args.duration) for plant in args.plants.split(',')
            for law in args.laws.split(',') for reg in args.regressors.split(',') for label, road in roads()]
    print('| plant | law | regressor | road | err M [%] | err I [%] | worst M / I over 2nd half [%] | '
          'epsilon heave RMS / force RMS [%] |')
    print('|---|---|---|---|---:|---:|---:|---:|', flush=True)
    worst = {}
    with ProcessPoolExecutor(args.jobs) as ex:
        for plant, law, reg, label, e in ex.map(_one, jobs):
            eps = '-' if e['eps'] is None else f"{e['eps']:.2f}"
            print(f"| {plant} | {law} | {reg} | {label} | {e['M']:+.2f} | {e['I']:+.2f} | "
                  f"{e['worst_M']:.2f} / {e['worst_I']:.2f} | {eps} |", flush=True)
            k = (plant, law, reg)
            worst[k] = max(worst.get(k, 0.0), abs(e['M']), abs(e['I']))
    print('\nworst |error| at the end over the roads:')
    for (plant, law, reg), w in worst.items():
        print(f'  {plant} {law} {reg}: {w:.2f} %')


def learned_curves(sc, r, channel: int = 0) -> dict:
    """Per axle: the visited deflection rates and deflections, the truth's damper and spring (+ bump stop)
    forces there, and the learned curves at the same points (the channel's weights at the end)."""
    c = sc.controller_config()
    reg = make_regressor(c.regressor, c.a, c.b, c.nn)
    w = (r.w1, r.w2)[channel][-1]
    th = r.theta[-1, channel]
    o = r.outputs

    def col(name):
        return o[:, PlantOutputs._fields.index(name)]
    out = {}
    for axle in ('front', 'rear'):
        v, d = col(f'{axle}_deflection_rate'), col(f'{axle}_deflection')
        damper, spring = col(f'{axle}_damper_force'), col(f'{axle}_spring_force') + col(f'{axle}_bump_stop_force')
        out[axle] = {'rate': v, 'deflection': d, 'damper': damper, 'spring': spring,
                     'damper_learned': np.array(reg.axle_force(w, th, axle, 'rate', v)),
                     'spring_learned': np.array(reg.axle_force(w, th, axle, 'deflection', d))}
    return out


def curve_error(x, true, learned) -> dict:
    """Over the 1st-99th percentile of the visited x: max |learned - true| / max |true| and the RMS ratio."""
    lo, hi = np.percentile(x, [1, 99])
    sel = (x >= lo) & (x <= hi)
    e = learned[sel] - true[sel]
    return {'range': (float(lo), float(hi)), 'max_rel': float(np.max(np.abs(e)) / np.max(np.abs(true[sel]))),
            'rms_rel': float(np.sqrt(np.mean(e ** 2)) / np.sqrt(np.mean(true[sel] ** 2)))}


def curves(args):
    data = copy.deepcopy(S.load(args.scenario).data)
    cls, speed = args.road.split(':')
    data['road'] = {'type': 'iso8608', 'iso_class': cls, 'speed': float(speed) / 3.6, 'seed': args.seed}
    data['duration'] = args.duration
    sc, _, r = run(data)
    p = sc.plant_params()
    print(f'{sc.name}, ISO {cls} {speed} km/h seed {args.seed}, {args.duration:g} s, law {sc.law}: '
          f'M {100 * (r.mass_hat[-1] / p.M - 1):+.2f} %, I {100 * (r.inertia_hat[-1] / p.I - 1):+.2f} %')
    cv = learned_curves(sc, r)
    for axle, a in cv.items():
        for which, x in (('damper', a['rate']), ('spring', a['deflection'])):
            e = curve_error(x, a[which], a[f'{which}_learned'])
            unit = 'm/s' if which == 'damper' else 'm'
            print(f'  {axle} {which}: over {e["range"][0]:+.3f} .. {e["range"][1]:+.3f} {unit} (1st-99th '
                  f'percentile visited) max |error| {100 * e["max_rel"]:.1f} % of the peak force, RMS error '
                  f'{100 * e["rms_rel"]:.1f} % of the RMS force')
    if args.figure:
        figure(cv, args.figure, f'{sc.name}: ISO {cls} {speed} km/h, {args.duration:g} s, {sc.law}, nn regressor')


def figure(cv, path, title):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    for i, (axle, a) in enumerate(cv.items()):
        for j, (which, x, unit) in enumerate((('damper', a['rate'], 'deflection rate [m/s]'),
                                               ('spring', a['deflection'], 'deflection [m]'))):
            ax = axes[j, i]
            o = np.argsort(x)
            ax.plot(x[o], a[which][o], 'k-', lw=2.5, alpha=0.5, label='truth (plant components)')
            ax.plot(x[o], a[f'{which}_learned'][o], 'r-', lw=1.2, label='learned online (nn, heave channel)')
            ax.set_xlabel(unit)
            ax.set_ylabel(f'{axle} {which} force [N]')
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f'figure: {path}')


def noise(args):
    """realistic_sedan_nn (20 s, ISO C 70 km/h) with sensor noise: the typical white set, the shipped
    sensors_typical set (force sensors, accelerometers) and three times the white one; no probe."""
    cases = (('white 0.1 mm, 1 mm/s, 0.1 mrad, 1 mrad/s', {'sigma': WHITE, 'seed': 1}),
             ('sensors_typical set', S.load('sensors_typical').data['noise']),
             ('3x white', {'sigma': [3 * v for v in WHITE], 'seed': 1}))
    for law in args.laws.split(','):
        for label, n in cases:
            d = S.set_law(copy.deepcopy(S.load(NN_SCENARIO).data), law)
            d['noise'] = copy.deepcopy(n)
            sc, _, r = run(d)
            e = errors(sc, r)
            print(f"{law}, {label}: M {e['M']:+.2f} %, I {e['I']:+.2f} % at 20 s", flush=True)


def drift(args):
    data = case_data('realistic', args.law, 'nn', dict(S.load('bump_random').data['road']), args.duration)
    sc = S.validate(data, data['name'])
    p = sc.plant_params()
    worst, last = [0.0, 0.0], [0.0, 0.0]
    start = int(0.1 * args.duration * sc.rate)

    def observer(k, y, out, rec, r_k, ctrl):
        if k >= start:
            last[:] = ctrl.mass_hat / p.M - 1.0, ctrl.inertia_hat / p.I - 1.0
            worst[:] = max(worst[0], abs(last[0])), max(worst[1], abs(last[1]))
    run_closed_loop(sc.loop_spec(), observer=observer, keep=False)
    print(f'realistic plant, bump_random {args.duration:g} s, {args.law}, nn: at the end M {100 * last[0]:+.2f} %, '
          f'I {100 * last[1]:+.2f} %; worst after {start / sc.rate:g} s: M {100 * worst[0]:.2f} %, '
          f'I {100 * worst[1]:.2f} %')


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest='what', required=True)
    t = sub.add_parser('table')
    t.add_argument('--laws', default='lqr_adaptive,proposed_normalized')
    t.add_argument('--regressors', default='nn,piecewise,paper')
    t.add_argument('--plants', default='realistic,paper')
    t.add_argument('--duration', type=float, default=20.0)
    t.add_argument('--jobs', type=int, default=2)
    c = sub.add_parser('curves')
    c.add_argument('--scenario', default=NN_SCENARIO)
    c.add_argument('--road', default='C:70', help='ISO 8608 class and speed [km/h], e.g. C:70')
    c.add_argument('--seed', type=int, default=7)
    c.add_argument('--duration', type=float, default=20.0)
    c.add_argument('--figure', default='')
    n = sub.add_parser('noise')
    n.add_argument('--laws', default='lqr_adaptive,proposed_normalized')
    d = sub.add_parser('drift')
    d.add_argument('--duration', type=float, default=300.0)
    d.add_argument('--law', default='lqr_adaptive')
    args = ap.parse_args(argv)
    {'table': table, 'curves': curves, 'noise': noise, 'drift': drift}[args.what](args)


if __name__ == '__main__':
    sys.exit(main())
