#!/usr/bin/env python3
"""Every law on the paper's plant against the realistic sedan, from a sweep with both plants.

    source scripts/env.sh && python scripts/tools/plant_report.py [runs/sweep-plants] [--figure PNG]

Reads OUT/runs.jsonl of ``scripts/sweep.sh sweeps/plants.yaml`` (or any sweep with ``plants: [paper,
realistic]``) and prints, per road class, one markdown table: each law's median over the seeds of ride
(ISO 2631-1 a_w heave), road holding (RMS dynamic tyre-load ratio, airborne time of both tyres), travel
(peak over the limit), RMS force, mean actuator power (magnitudes) and the final M, I error, on each plant
(paper / realistic). ``--figure`` draws a_w heave and airborne time per law and plant.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

PLANTS = ('paper', 'realistic')
METRICS = (   # (title, how a row gives it, format)
    ('a_w heave [m/s^2]', lambda r: r['aw_heave'], '{:.3f}'),
    ('RMS tyre-load ratio', lambda r: max(r['tyre_ratio_rms_front'], r['tyre_ratio_rms_rear']), '{:.3f}'),
    ('airborne [s]', lambda r: r['airborne_s_front'] + r['airborne_s_rear'], '{:.3f}'),
    ('peak travel / limit', lambda r: max(r['travel_over_limit_front'], r['travel_over_limit_rear']), '{:.2f}'),
    ('RMS force [N]', lambda r: r['force_rms_N'], '{:.0f}'),
    ('power [W]', lambda r: r['power_abs_mean_W'], '{:.0f}'),
    ('M error [%]', lambda r: r['mass_error_pct'], '{:+.1f}'),
    ('I error [%]', lambda r: r['inertia_error_pct'], '{:+.1f}'),
)


def load(out: Path) -> list[dict]:
    rows = [json.loads(line) for line in (out / 'runs.jsonl').read_text().splitlines() if line.strip()]
    return [r for r in rows if r['status'] == 'ok']


def median(rows, fn):
    vals = [fn(r) for r in rows]
    vals = [v for v in vals if v is not None]
    return statistics.median(vals) if vals else None


def table(rows: list[dict], road_class: str) -> str:
    laws = list(dict.fromkeys(r['law'] for r in rows))
    head = '| law | ' + ' | '.join(f'{t} (paper / real.)' for t, _, _ in METRICS) + ' |'
    lines = [f'### ISO 8608 class {road_class}, {rows[0]["speed_kmh"]:g} km/h', '', head,
             '|---|' + '---|' * len(METRICS)]
    for law in laws:
        cells = []
        for _, fn, fmt in METRICS:
            pair = [median([r for r in rows if r['law'] == law and r['road_class'] == road_class
                            and r.get('plant', 'paper') == p], fn) for p in PLANTS]
            cells.append(' / '.join('-' if v is None else fmt.format(v) for v in pair))
        lines.append(f'| {law} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def figure(rows: list[dict], path: Path):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np
    laws = list(dict.fromkeys(r['law'] for r in rows))
    classes = sorted({r['road_class'] for r in rows})
    fig, axes = plt.subplots(2, len(classes), figsize=(4.2 * len(classes), 6.5), squeeze=False)
    for j, cls in enumerate(classes):
        for i, (title, fn) in enumerate((('a_w heave [m/s^2]', METRICS[0][1]), ('airborne, both tyres [s]',
                                                                                   METRICS[2][1]))):
            ax = axes[i, j]
            for k, plant in enumerate(PLANTS):
                vals = [median([r for r in rows if r['law'] == law and r['road_class'] == cls
                                and r.get('plant', 'paper') == plant], fn) or 0.0 for law in laws]
                ax.bar(np.arange(len(laws)) + 0.4 * k, vals, 0.4, label=plant)
            ax.set_xticks(np.arange(len(laws)) + 0.2, laws, rotation=70, fontsize=7)
            ax.set_title(f'class {cls}: {title}', fontsize=9)
            if i == 0 and j == 0:
                ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('out', nargs='?', type=Path, default=Path('runs/sweep-plants'), help='the sweep output directory')
    ap.add_argument('--figure', type=Path, help='write the figure here (PNG)')
    args = ap.parse_args(argv)
    rows = load(args.out)
    if not {r.get('plant', 'paper') for r in rows} >= set(PLANTS):
        print(f'error: {args.out} holds no runs of both plants (plants: [paper, realistic] in the sweep file)',
              file=sys.stderr)
        return 2
    for cls in sorted({r['road_class'] for r in rows}):
        print(table(rows, cls) + '\n')
    if args.figure:
        figure(rows, args.figure)
        print(f'figure: {args.figure}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
