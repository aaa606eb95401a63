"""Reproduce the paper's set of simulations and write a report directory.

    reproduce_paper.sh [--out DIR] [--online] [--duration S]

Groups (each law as printed, with proposed_normalized beside it):
  roads        Figs. 5-8: bump, bounce sine sweep, bump + random road, law 'proposed'
  sigma_mod    Fig. 9: proposed against sigma-modification on the bump road
  noise        Fig. 10: passive, gradient and proposed on the bump with velocity noise, and the
               robust law proposed_iv (bump_noise_iv: the same scenario with its probe)
The report holds runs/ (bag, summary.json, scenario.yaml of every run), figures/<group>/
and report.md with one table. Runs are offline (the in-process loop, the same numbers
as the ROS graph) unless --online.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from . import runner
from . import scenario as scn
from .analysis import load_run, summary
from .compare import figures, table

GROUPS = {
    'roads': [('bump', 'proposed'), ('bump', 'proposed_normalized'),
              ('sine_sweep', 'proposed'), ('sine_sweep', 'proposed_normalized'),
              ('bump_random', 'proposed'), ('bump_random', 'proposed_normalized')],
    'sigma_mod': [('bump', 'proposed'), ('bump', 'proposed_normalized'), ('bump', 'sigma_modification')],
    'noise': [('bump_noise', 'passive'), ('bump_noise', 'gradient'), ('bump_noise', 'proposed'),
              ('bump_noise', 'proposed_normalized'), ('bump_noise_iv', 'proposed_iv')],
}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='reproduce_paper.sh', description=__doc__.splitlines()[0])
    ap.add_argument('--out', type=Path, help='report directory (default runs/paper-<time>)')
    ap.add_argument('--online', action='store_true', help='run every case over the ROS graph')
    ap.add_argument('--duration', type=float, help='override the simulated duration [s]')
    ap.add_argument('--regressor', default='piecewise')
    args = ap.parse_args(argv)
    import os
    out = args.out or Path(os.environ.get('SUSPENSION_ROOT', '.')) / 'runs' / f'paper-{time.strftime("%Y%m%d-%H%M%S")}'
    if out.exists() and any(out.iterdir()):
        print(f'error: {out} exists and is not empty', file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    done = {}
    code = run_cases(args, out, done)
    if code:
        return code
    report(args, out, done)
    return 0


def run_cases(args, out: Path, done: dict) -> int:
    """Run every case of GROUPS once (into ``done``: (name, law) -> run directory); a failed run's code."""
    for cases in GROUPS.values():
        for name, law in cases:
            key = (name, law)
            if key in done:
                continue
            run_dir = out / 'runs' / f'{name}-{law}'
            cmd = [name, '--law', law, '--regressor', args.regressor, '--out', str(run_dir), '--quiet']
            if not args.online:
                cmd.append('--offline')
            if args.duration:
                cmd += ['--duration', str(args.duration)]
            code = runner.main(cmd)
            if code not in (0, 1):
                print(f'error: {name} with {law} failed ({code})', file=sys.stderr)
                return code
            done[key] = run_dir
    return 0


def report(args, out: Path, done: dict):
    """report.md: a table and figures per group of cases."""
    lines = [f'# Reproduction of the paper\'s simulations ({args.regressor} regressor, '
             f'{"ROS graph, lockstep" if args.online else "in-process closed loop"})', '',
             'Table 2 vehicle, x(0) = [0.01, 0, 0.01, 0, 0.01, 0, 0.01, 0], theta_hat(0) = [1/1200, 1/500]; '
             'true M = 1590 kg (1890 kg in heavy_payload), I = 750 kg m^2. Scenario files: runs/*/scenario.yaml.', '']
    titles = {'roads': 'Three roads, the printed law (Figs. 5-8)', 'sigma_mod': 'Proposed against sigma-modification '
              'on the bump road (Fig. 9)',
              'noise': 'Passive, gradient, proposed and the robust proposed_iv with a 0.01 m/s, '
              '50 Hz sinusoid on the measured heave velocity (Fig. 10)'}
    for group, cases in GROUPS.items():
        runs, sums, metas, labels = [], [], [], []
        for name, law in cases:
            r = load_run(done[(name, law)] / 'bag')
            sc = scn.load(str(done[(name, law)] / 'scenario.yaml'))
            p = sc.final_plant_params()
            runs.append(r)
            sums.append(summary(r))
            metas.append({'true': {'mass_kg': p.M, 'inertia_kgm2': p.I}})
            labels.append(f'{name} {law}')
        made = figures(labels, runs, metas, out / 'figures' / group)
        lines += [f'## {titles[group]}', '', table(labels, sums), '',
                  ' '.join(f'![{p.stem}](figures/{group}/{p.name})' for p in made), '']
    (out / 'report.md').write_text('\n'.join(lines) + '\n')
    print('\n'.join(lines))
    print(f'\nreport: {out / "report.md"}')


if __name__ == '__main__':
    sys.exit(main())
