"""Compare runs offline: a markdown table of the metrics side by side, and PNG figures.

    compare.sh RUN_DIR... [--out DIR] [--labels A,B,...]

Each RUN_DIR holds a bag/ (and summary.json) written by run_scenario.sh, online or
offline. The metrics are recomputed from the bags with the same code as the summaries.
Figures: heave and pitch, dynamic tyre loads with the static limits of eq. (5),
suspension deflections with the limit of eq. (8), M_hat and I_hat with the true values,
actuator forces.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .analysis import load_run, summary

ROWS = [
    ('M_hat [kg]', lambda s: s['final_estimates']['mass_kg'], '{:.1f}'),
    ('I_hat [kg m^2]', lambda s: s['final_estimates']['inertia_kgm2'], '{:.1f}'),
    ('RMS heave [m]', lambda s: s['rms']['heave_m'], '{:.4e}'),
    ('RMS pitch [rad]', lambda s: s['rms']['pitch_rad'], '{:.4e}'),
    ('RMS heave accel [m/s^2]', lambda s: s['rms']['heave_accel_mps2'], '{:.4f}'),
    ('RMS pitch accel [rad/s^2]', lambda s: s['rms']['pitch_accel_radps2'], '{:.4f}'),
    ('RMS heave accel, Wk [m/s^2]', lambda s: s['rms']['heave_accel_wk_mps2'], '{:.4f}'),
    ('RMS pitch accel, We [rad/s^2]', lambda s: s['rms']['pitch_accel_we_radps2'], '{:.4f}'),
    ('peak abs(heave) [m]', lambda s: s['peak']['heave_m'], '{:.4e}'),
    ('peak abs(pitch) [rad]', lambda s: s['peak']['pitch_rad'], '{:.4e}'),
    ('peak abs(Z_f)/F_f (< 1)', lambda s: s['peak']['tyre_load_ratio_front'], '{:.4f}'),
    ('peak abs(Z_r)/F_r (< 1)', lambda s: s['peak']['tyre_load_ratio_rear'], '{:.4f}'),
    ('peak abs(dy_f) [m] (<= 0.1)', lambda s: s['peak']['deflection_front_m'], '{:.4f}'),
    ('peak abs(dy_r) [m] (<= 0.1)', lambda s: s['peak']['deflection_rear_m'], '{:.4f}'),
    ('peak abs(u1) [N]', lambda s: s['peak']['u1_N'], '{:.1f}'),
    ('peak abs(u2) [N]', lambda s: s['peak']['u2_N'], '{:.1f}'),
    ('tyre-load violations f / r', lambda s: f"{s['violations']['tyre_load_front']} / "
                                             f"{s['violations']['tyre_load_rear']}", '{}'),
    ('deflection violations f / r', lambda s: f"{s['violations']['deflection_front']} / "
                                              f"{s['violations']['deflection_rear']}", '{}'),
    ('fallback steps', lambda s: s['fallback_steps'], '{}'),
    ('steps', lambda s: s['steps'], '{}'),
]


def fmt(value, pattern):
    return '-' if value is None else pattern.format(value)


def table(labels, summaries) -> str:
    lines = ['| metric | ' + ' | '.join(labels) + ' |', '|---|' + '---:|' * len(labels)]
    for name, get, pattern in ROWS:
        lines.append(f'| {name} | ' + ' | '.join(fmt(get(s), pattern) for s in summaries) + ' |')
    return '\n'.join(lines)


def figures(labels, runs, meta, out: Path) -> list[Path]:
    """Five two-panel figures (front/heave on top, rear/pitch below) as PNG files in ``out``."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    out.mkdir(parents=True, exist_ok=True)
    r0 = runs[0]
    truth = meta[0].get('true', {})
    dy_max = meta[0].get('deflection_limit_m', 0.1) * 1000
    specs = [
        # file, title, (ylabel top, ylabel bottom), data(run, panel) -> (t, y), limits per panel
        ('body_motion.png', 'Body motion', ('heave y_c [mm]', 'pitch phi [mrad]'),
         lambda r, i: (r.t, r.state[:, 2 * i] * 1000), None),
        ('tyre_loads.png', 'Dynamic tyre loads and the road-holding limit of eq. (5)',
         ('front Z_f [N]', 'rear Z_r [N]'),
         lambda r, i: (r.t, r.tyre_load[:, i]), [('static load (eq. 6)', r0.static_load[0, i], True) for i in (0, 1)]),
        ('deflections.png', 'Suspension deflections and the limit of eq. (8)', ('front dy_f [mm]', 'rear dy_r [mm]'),
         lambda r, i: (r.t, r.deflection[:, i] * 1000), [('limit (eq. 8)', dy_max, True)] * 2),
        ('estimates.png', 'Parameter estimates', ('M_hat [kg]', 'I_hat [kg m^2]'),
         lambda r, i: (r.est_t, (r.mass_hat, r.inertia_hat)[i]),
         [('true M', truth['mass_kg'], False), ('true I', truth['inertia_kgm2'], False)] if truth else None),
        ('control_forces.png', 'Actuator forces applied', ('u1 [N]', 'u2 [N]'), lambda r, i: (r.t, r.u[:, i]), None),
    ]
    made = []
    for name, title, ylabels, data, limits in specs:
        fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
        for i in (0, 1):
            for lab, r in zip(labels, runs):
                t, y = data(r, i)
                if len(t):
                    ax[i].plot(t, y, label=lab, lw=1)
            if limits:
                text, value, symmetric = limits[i]
                ax[i].axhline(value, color='k', ls='--', lw=0.8, label=text)
                if symmetric:
                    ax[i].axhline(-value, color='k', ls='--', lw=0.8)
            ax[i].set_ylabel(ylabels[i])
        ax[1].set_xlabel('t [s]')
        ax[0].legend(fontsize=8)
        ax[0].set_title(title)
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        made.append(out / name)
    return made


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='compare.sh', description=__doc__.splitlines()[0])
    ap.add_argument('runs', nargs='+', type=Path)
    ap.add_argument('--out', type=Path, help='where the figures go (default: ./compare)')
    ap.add_argument('--labels', help='comma-separated labels (default: law/mode of each run)')
    ap.add_argument('--no-figures', action='store_true')
    args = ap.parse_args(argv)
    runs, meta, sums = [], [], []
    for d in args.runs:
        bag = d / 'bag'
        if not (bag / 'metadata.yaml').exists():
            print(f'error: {d}: no bag (expected {bag}/metadata.yaml)', file=sys.stderr)
            return 2
        m = json.loads((d / 'summary.json').read_text()) if (d / 'summary.json').exists() else {}
        r = load_run(bag)
        runs.append(r)
        meta.append(m)
        sums.append(summary(r, m.get('deflection_limit_m', 0.1)))
    labels = args.labels.split(',') if args.labels else [
        f"{m.get('scenario', d.name)} {m.get('law', r.law)} ({m.get('mode', '?')})"
        for d, m, r in zip(args.runs, meta, runs)]
    if len(labels) != len(runs):
        print('error: --labels needs one label per run', file=sys.stderr)
        return 2
    print(table(labels, sums))
    if not args.no_figures:
        made = figures(labels, runs, meta, args.out or Path('compare'))
        print('\nfigures: ' + ', '.join(str(p) for p in made))
    return 0


if __name__ == '__main__':
    sys.exit(main())
