#!/usr/bin/env python3
"""How well each adaptive law knows M and I: one table over the cases of the estimation targets.

In-process closed loop (the same classes as the ROS nodes), noise-free, 1 kHz. Cases:
  shipped   every shipped scenario as shipped, with the piecewise regressor (bump_noise is listed
            for reference: measurement noise is another problem, docs/estimation.md);
  paper     the same scenarios with the printed regressor (modelling error);
  iso       ISO 8608 classes A-D at 20, 60 and 100 km/h, 20 s, body (M, I) cycling through
            (1400, 600), (1590, 750), (2000, 1000);
  payload   ISO class C at 60 km/h, 20 s, +300 kg and +25 % inertia at t = 10 s;
  flat      the bump then 30 s more of flat road: how far the estimate moves over t = 10-40 s;
  long      bump_random for 600 s (worst error after 5 s);
  noise     measurement noise (issue targets): bump_noise (Fig. 10); the typical white sensor noise
            (0.1 mm, 1 mm/s, 0.1 mrad, 1 mrad/s) on bump_random and on ISO C at 60 km/h, 20 s, and three
            times that; a 5 % gain error on the body velocity sensor; a 2-step delay.
proposed_iv runs with the settings it was tuned with (controller.IV_SETTINGS) where a case sets no probe.
Columns: error = estimate / truth - 1 at the end (M, I), the worst |error| over the last half
(after the step for payload, after 5 s for long), the time to be within 2 % for good (after the
step for payload), and whether an estimate touched a projection bound.

    python scripts/tools/estimation_study.py [--laws a,b] [--cases shipped,iso,...] [--quadrature cubic]
                                             [--figure docs/figures/estimation_payload.png] [--long-duration 600]
"""
from __future__ import annotations

import argparse
import copy

import numpy as np
from adaptive_suspension_controller.adaptive import LAWS
from suspension_bringup import scenario as S
from suspension_bringup.closedloop import run_closed_loop

ESTIMATING = [law for law in LAWS if law != 'passive']
CASES = ('shipped', 'paper', 'iso', 'payload', 'flat', 'long', 'noise', 'targets')
WHITE = [1e-4, 1e-3, 1e-4, 1e-3, 1e-4, 1e-3, 1e-4, 1e-3]     # the typical sensor set, state units
ISO_SPEEDS = (20.0, 60.0, 100.0)        # [km/h]
BODIES = ((1400.0, 600.0), (1590.0, 750.0), (2000.0, 1000.0))   # (M [kg], I [kg m^2])
PAYLOAD_T = 10.0                        # [s]
NOISE_FIGURE_LAWS = ('proposed', 'gradient', 'proposed_normalized', 'proposed_iv')
# The sensor sets of the targets (the shipped sensors_typical / sensors_poor): state noise, force sensors and
# body accelerometers; 'ideal' the accelerometers alone, noise-free.
SENSORS = {
    'ideal': {'accelerometers': True},
    'typical': {'sigma': WHITE, 'force_sigma': 10.0, 'accelerometers': True, 'accel_sigma': [0.02, 0.02]},
    'poor': {'sigma': [3 * v for v in WHITE], 'quantum': WHITE, 'force_sigma': 30.0, 'accelerometers': True,
             'accel_sigma': [0.06, 0.06]},
}


def iso_cases():
    out, i = [], 0
    for cls in 'ABCD':
        for v in ISO_SPEEDS:
            M, I = BODIES[i % len(BODIES)]
            i += 1
            out.append((f'iso {cls} {v:g} km/h M {M:g} I {I:g}',
                        {'name': f'iso_{cls}_{v:g}', 'duration': 20.0, 'plant': {'M': M, 'I': I},
                         'road': {'type': 'iso8608', 'iso_class': cls, 'speed': v / 3.6, 'seed': 7}}))
    return out


def payload_case():
    """The shipped payload_step scenario (+300 kg, +25 % I at PAYLOAD_T on ISO C at 60 km/h)."""
    data = S.load('payload_step').data
    assert [e['t'] for e in data['plant_events']] == [PAYLOAD_T]
    return 'payload +300 kg +25 % I at 10 s, iso C 60 km/h', data


def noise_cases():
    iso_c = {'type': 'iso8608', 'iso_class': 'C', 'speed': 60.0 / 3.6, 'seed': 7}
    br = dict(S.load('bump_random').data, duration=20.0)
    return [('bump_noise (Fig. 10)', S.load('bump_noise').data),
            ('white noise, bump_random 20 s', dict(br, noise={'sigma': WHITE, 'seed': 1})),
            ('white noise, iso C 60 km/h', {'name': 'iso_c_noise', 'duration': 20.0, 'road': iso_c,
                                             'noise': {'sigma': WHITE, 'seed': 1}}),
            ('3x white noise, bump_random 20 s', dict(br, noise={'sigma': [3 * v for v in WHITE], 'seed': 1})),
            ('3x white noise, iso C 60 km/h', {'name': 'iso_c_noise3', 'duration': 20.0, 'road': iso_c,
                                                'noise': {'sigma': [3 * v for v in WHITE], 'seed': 1}}),
            ('velocity sensor 5 % high, iso C 60 km/h', {'name': 'iso_c_scale', 'duration': 20.0, 'road': iso_c,
                                                         'noise': {'scale': [1.0, 1.05] + [1.0] * 6}}),
            ('2-step sensor delay, iso C 60 km/h', {'name': 'iso_c_delay', 'duration': 20.0, 'road': iso_c,
                                                    'noise': {'delay': 2}}),
            ('2-step sensor delay, known to the controller', {'name': 'iso_c_delay_known', 'duration': 20.0,
                                                              'road': iso_c, 'noise': {'delay': 2},
                                                              'controller': {'measurement_delay': 2}})]


def run_case(data: dict, law: str, quadrature: str | None, regressor: str | None = None, keep=True, observer=None):
    """One in-process run of a case under a law (proposed_iv: with its tuned settings, scenario.set_law)."""
    data = S.set_law(copy.deepcopy(data), law)
    c = data['controller']
    if regressor is not None and regressor != c.get('regressor', 'piecewise'):
        c['regressor'] = regressor
        for ch in ('heave', 'pitch'):
            c.get(ch, {}).pop('Gamma', None)
    if quadrature is not None:
        for ch in ('heave', 'pitch'):
            c.setdefault(ch, {})['quadrature'] = quadrature
    sc = S.validate(data, data['name'])
    spec = sc.loop_spec()
    r = run_closed_loop(spec, observer=observer, keep=keep)
    return sc, spec, r


def truth_series(sc, t):
    """True M and I at each time t (plant events change them)."""
    p = sc.plant_params()
    M = np.full(len(t), p.M)
    I = np.full(len(t), p.I)
    for ev in sc.plant_events():
        p = p.with_overrides(**ev.overrides)
        M[t >= ev.t - 1e-12] = p.M
        I[t >= ev.t - 1e-12] = p.I
    return M, I


def settle_time(t, err, tol, after=0.0):
    """First time >= ``after`` from which |err| <= tol for good (nan if never)."""
    sel = t >= after - 1e-12
    bad = np.nonzero(np.abs(err[sel]) > tol)[0]
    ts = t[sel]
    if len(bad) == 0:
        return ts[0] - after
    if bad[-1] == len(ts) - 1:
        return float('nan')
    return ts[bad[-1] + 1] - after


def row(label, law, sc, spec, r, worst_from=None):
    t = r.t
    M_true, I_true = truth_series(sc, t)
    eM = r.mass_hat / M_true - 1.0
    eI = r.inertia_hat / I_true - 1.0
    events = sc.plant_events()
    if worst_from is not None:
        start = worst_from
    elif events:    # the second half of what follows the last change
        start = 0.5 * (events[-1].t + t[-1])
    else:
        start = t[-1] / 2
    sel = t >= start - 1e-12
    cfg = spec.controller
    th = r.theta
    at_bound = bool(np.any(th[:, 0] <= 1.0 / cfg.mass_range[1] * (1 + 1e-12))
                    or np.any(th[:, 0] >= 1.0 / cfg.mass_range[0] * (1 - 1e-12))
                    or np.any(th[:, 1] <= 1.0 / cfg.inertia_range[1] * (1 + 1e-12))
                    or np.any(th[:, 1] >= 1.0 / cfg.inertia_range[0] * (1 - 1e-12)))
    after = events[-1].t if events else 0.0
    e = np.maximum(np.abs(eM), np.abs(eI))
    return {'case': label, 'law': law, 'M': 100 * eM[-1], 'I': 100 * eI[-1],
            'worst_M': 100 * np.max(np.abs(eM[sel])), 'worst_I': 100 * np.max(np.abs(eI[sel])),
            't2': settle_time(t, e, 0.02, after), 't05': settle_time(t, e, 0.005, after), 'bound': at_bound,
            'rms': (float(np.sqrt(np.mean(r.x[:, 0] ** 2))), float(np.sqrt(np.mean(r.x[:, 2] ** 2)))),
            'series': (t, r.mass_hat, r.inertia_hat, M_true, I_true)}


def flat_row(law, quadrature):
    data = dict(S.load('bump').data, duration=40.0)
    sc, spec, r = run_case(data, law, quadrature)
    sel = r.t >= 10.0
    out = row('flat after the bump, t = 10-40 s', law, sc, spec, r, worst_from=10.0)
    M, I = r.mass_hat[sel], r.inertia_hat[sel]
    out['moved_M'] = 100 * np.ptp(M) / M[0]
    out['moved_I'] = 100 * np.ptp(I) / I[0]
    return out


def long_row(law, quadrature, duration, data=None, label=None):
    """bump_random (or ``data``) for ``duration`` s without keeping the time series: worst error after 5 s."""
    data = dict(data or S.load('bump_random').data, duration=duration)
    p = S.validate(data).plant_params()
    worst = [0.0, 0.0]
    last = [0.0, 0.0]

    def observer(k, y, out, rec, r_k, ctrl):
        if k >= 5000:
            last[0], last[1] = ctrl.mass_hat / p.M - 1.0, ctrl.inertia_hat / p.I - 1.0
            worst[0], worst[1] = max(worst[0], abs(last[0])), max(worst[1], abs(last[1]))
    sc, spec, r = run_case(data, law, quadrature, keep=False, observer=observer)
    return {'case': label or f'bump_random {duration:g} s, worst after 5 s', 'law': law, 'M': 100 * last[0],
            'I': 100 * last[1], 'worst_M': 100 * worst[0], 'worst_I': 100 * worst[1], 't2': float('nan'),
            't05': float('nan'), 'bound': False, 'rms': (float('nan'), float('nan')), 'series': None,
            'estimator': r.controller.estimator}


def sensor_sigma(noise: dict) -> list:
    """What the controller is told of its state sensors (controller.sensor_sigma): the white noise's standard
    deviation with the quantisation's (a uniform error of one quantum: q^2/12) added."""
    sig = noise.get('sigma', [0.0] * 8)
    q = noise.get('quantum', [0.0] * 8)
    return [float(np.sqrt(s * s + v * v / 12.0)) for s, v in zip(sig, q)]


def with_sensors(data: dict, sensors: str, seed: int = 1) -> dict:
    """A case with one of the SENSORS sets (replacing its noise; Fig. 10's sinusoid is kept), the controller
    told the sensors' noise (sensor_sigma; the data sheet's, not the run's)."""
    data = copy.deepcopy(data)
    keep = {k: v for k, v in data.get('noise', {}).items() if k.startswith('sine_')}
    data['noise'] = {**copy.deepcopy(SENSORS[sensors]), **keep, 'seed': seed}
    if any(sensor_sigma(data['noise'])):
        data['controller'] = {**data.get('controller', {}), 'sensor_sigma': sensor_sigma(data['noise'])}
    return data


def target_cases():
    """(group, label, case, tolerance [%], seconds after the last plant event from which it must hold or None:
    the second half) of issue 26's targets, the default law and configuration throughout. Held-out roads:
    ISO D at 80 km/h (seed 11), ISO B at 100 km/h (seed 5), bump_random; sensor seeds 1-3."""
    iso = lambda c, v, seed, dur=20.0: {'name': f'iso_{c}_{v:g}', 'duration': dur, 'road': {  # noqa: E731
        'type': 'iso8608', 'iso_class': c, 'speed': v / 3.6, 'seed': seed}}
    roads = [('iso C 60 km/h', iso('C', 60.0, 7)), ('iso D 80 km/h', iso('D', 80.0, 11)),
             ('iso B 100 km/h', iso('B', 100.0, 5)), ('bump_random 20 s', dict(S.load('bump_random').data,
                                                                               duration=20.0))]
    out = []
    for name in S.shipped():
        data = S.load(name).data
        if data.get('noise'):
            continue
        if not name.startswith('realistic'):
            out.append(('noise-free', f'{name}', with_sensors(data, 'ideal'), 0.5, None))
        else:       # the realistic car: nn within 1 % (issue 25's target); piecewise cannot span its curves
            tol = 1.0 if data['controller'].get('regressor') == 'nn' else None
            out += [('realistic', f'{name}, ideal sensors', with_sensors(data, 'ideal'), tol, None),
                    ('realistic', f'{name}, no accelerometers (law)', data, tol, None)]
    out += [('noise-free', label, with_sensors(d, 'ideal'), 0.5, None) for label, d in iso_cases()]
    br = S.load('bump_random').data
    out += [('noise-free', 'bump_random 600 s, worst after 5 s', with_sensors(dict(br, duration=600.0), 'ideal'), 0.5,
             None),
            ('typical', 'bump_random 600 s, worst after 5 s', with_sensors(dict(br, duration=600.0), 'typical'), 2.0,
             None)]
    for sensors, tol in (('typical', 2.0), ('poor', 5.0)):
        out += [(sensors, f'{label}, seed {seed}', with_sensors(d, sensors, seed), tol, None)
                for label, d in roads for seed in (1, 2, 3)[:3 if sensors == 'typical' else 1]]
    fig10 = dict(with_sensors(S.load('bump_noise').data, 'ideal'), controller={})     # the default law
    out.append(('fig10', 'bump_noise (Fig. 10 sine)', fig10, 2.0, None))
    label, data = payload_case()
    out.append(('payload', label + ', noise-free', with_sensors(data, 'ideal'), 2.0, 3.0))
    out.append(('payload', label + ', typical', with_sensors(data, 'typical'), 2.0, 5.0))
    for label, d in roads[:2]:
        lqr = with_sensors(d, 'typical')
        lqr['controller']['law'] = 'lqr_adaptive'
        out.append(('lqr_adaptive', f'{label}, typical, lqr_adaptive', lqr, 1.0, None))
    return out


def _target_long_row(case):
    """A long case without its time series (``long_row``): worst |error| after 5 s."""
    group, label, data, tol, _ = case
    o = long_row(data.get('controller', {}).get('law', 'proposed_normalized'), None, data['duration'], data, label)
    o.update(group=group, tol=tol, ok=max(o['worst_M'], o['worst_I']) <= tol)
    return o


def _target_row(case):
    group, label, data, tol, after = case
    if data['duration'] > 100.0:
        return _target_long_row(case)
    law = data.get('controller', {}).get('law', 'proposed_normalized')
    sc, spec, r = run_case(data, law, None)
    events = sc.plant_events()
    start = events[-1].t + after if after is not None else None
    o = row(label, law, sc, spec, r, worst_from=start)
    o.update(group=group, tol=tol, ok=None if tol is None else max(o['worst_M'], o['worst_I']) <= tol, series=None,
             estimator=r.controller.estimator)
    return o


def targets(workers: int = 2):
    """Run every target case (in ``workers`` processes) and print one table: worst |error| over the span the
    target names against its tolerance."""
    from concurrent.futures import ProcessPoolExecutor
    cases = target_cases()
    with ProcessPoolExecutor(workers) as pool:
        rows = list(pool.map(_target_row, cases))
    print('| target | case | law (estimator) | err M / I at the end [%] | worst abs err M / I [%] | tolerance [%] '
          '| met |')
    print('|---|---|---|---:|---:|---:|---|')
    for o in rows:
        print(f"| {o['group']} | {o['case']} | {o['law']} ({o['estimator']}) | {o['M']:+.3f} / {o['I']:+.3f} | "
              f"{o['worst_M']:.3f} / {o['worst_I']:.3f} | {fmt(o['tol'], 'g')} | "
              f"{'-' if o['ok'] is None else 'yes' if o['ok'] else 'NO'} |", flush=True)
    judged = [o for o in rows if o['ok'] is not None]
    print(f'{sum(o["ok"] for o in judged)} of {len(judged)} target cases met ({len(rows) - len(judged)} reported only)')
    return rows


def fmt(v, spec='+.3f'):
    return '-' if v is None or (isinstance(v, float) and np.isnan(v)) else format(v, spec)


def print_header():
    print('| case | law | err M [%] | err I [%] | worst abs err M / I [%] | within 2 % after [s] | '
          'within 0.5 % after [s] | at a bound |')
    print('|---|---|---:|---:|---:|---:|---:|---|', flush=True)


def print_rows(rows):
    for o in rows:
        worst = f"{o['worst_M']:.3f} / {o['worst_I']:.3f}"
        if 'moved_M' in o:
            worst += f" (moved {o['moved_M']:.4f} / {o['moved_I']:.4f})"
        print(f"| {o['case']} | {o['law']} | {fmt(o['M'])} | {fmt(o['I'])} | {worst} | {fmt(o['t2'], '.2f')} | "
              f"{fmt(o['t05'], '.2f')} | {'yes' if o['bound'] else 'no'} |", flush=True)


def figure(rows, path, title='Payload step at t = 10 s (+300 kg, +25 % I), ISO 8608 class C, 60 km/h',
           ylim=((1200, 2400), (500, 1300))):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    truth_drawn = False
    for o in rows:
        t, M, I, Mt, It = o['series']
        axes[0].plot(t, M, label=o['law'], lw=1)
        axes[1].plot(t, I, label=o['law'], lw=1)
        if not truth_drawn:
            axes[0].plot(t, Mt, 'k--', lw=1.5, label='truth')
            axes[1].plot(t, It, 'k--', lw=1.5, label='truth')
            truth_drawn = True
    axes[0].set_ylabel('M_hat [kg]')
    axes[1].set_ylabel('I_hat [kg m^2]')
    axes[1].set_xlabel('t [s]')
    axes[0].set_ylim(*ylim[0])
    axes[1].set_ylim(*ylim[1])
    axes[0].set_title(title)
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, ncol=3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f'figure: {path}')


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--laws', default=','.join(ESTIMATING))
    ap.add_argument('--cases', default=','.join(CASES))
    ap.add_argument('--quadrature', choices=('cubic', 'trapezoid'), default=None,
                    help='step means of the regression (default: the channel default, cubic)')
    ap.add_argument('--long-duration', type=float, default=600.0)
    ap.add_argument('--workers', type=int, default=2, help='processes for --cases targets')
    ap.add_argument('--figure', default='', help='write the payload-step figure (PNG) here')
    ap.add_argument('--noise-figure', default='', help='write the figure of the typical sensor noise case '
                    '(white noise, ISO C 60 km/h; the printed law, gradient, the default and proposed_iv) here')
    args = ap.parse_args(argv)
    laws = args.laws.split(',')
    cases = args.cases.split(',')
    bad = sorted(set(cases) - set(CASES)) + sorted(set(laws) - set(LAWS))
    if bad:
        ap.error(f'unknown case or law: {", ".join(bad)}; cases: {", ".join(CASES)}; laws: {", ".join(LAWS)}')
    q = args.quadrature
    if 'targets' in cases:
        return targets(args.workers)
    rows, payload_rows, noise_rows = [], [], []
    print_header()
    for law in laws:
        batch = []
        if 'shipped' in cases or 'paper' in cases:
            for name in S.shipped():
                data = S.load(name).data
                for reg, case in (('piecewise', 'shipped'), ('paper', 'paper')):
                    if case in cases:
                        sc, spec, r = run_case(data, law, q, reg)
                        batch.append(row(f'{name} ({reg})', law, sc, spec, r))
        if 'iso' in cases:
            for label, data in iso_cases():
                sc, spec, r = run_case(data, law, q)
                batch.append(row(label, law, sc, spec, r))
        if 'payload' in cases:
            label, data = payload_case()
            sc, spec, r = run_case(data, law, q)
            o = row(label, law, sc, spec, r, worst_from=PAYLOAD_T + 10.0 - 1e-3)
            batch.append(o)
            payload_rows.append(o)
        if 'flat' in cases:
            batch.append(flat_row(law, q))
        if 'noise' in cases:
            for label, data in noise_cases():
                sc, spec, r = run_case(data, law, q)
                batch.append(row(label, law, sc, spec, r))
                if label == 'white noise, iso C 60 km/h' and law in NOISE_FIGURE_LAWS:
                    noise_rows.append(batch[-1])
        if 'long' in cases:
            batch.append(long_row(law, q, args.long_duration))
        print_rows(batch)
        rows += batch
    if args.figure and payload_rows:
        figure(payload_rows, args.figure)
    if args.noise_figure and noise_rows:
        figure(noise_rows, args.noise_figure, 'Typical sensor noise (0.1 mm, 1 mm/s; 0.1 mrad, 1 mrad/s), '
               'ISO 8608 class C, 60 km/h', ((0, 2500), (0, 1200)))
    return rows


if __name__ == '__main__':
    main()
