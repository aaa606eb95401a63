#!/usr/bin/env python3
"""Table of final M_hat, I_hat and RMS per law, regressor and road (in-process closed loop).

Table 2 vehicle, the paper's x(0) and theta_hat(0), 10 s at 1 kHz, gains of
adaptive_suspension_controller/config/controller.yaml (the ControllerConfig defaults).
Also prints the peaks of the dynamic tyre load and of the suspension deflection beside
the limits of eq. (5) and eq. (8).
    python scripts/tools/law_table.py [--roads bump,sine_sweep,bump_random] [--duration 10]
"""
import argparse

import numpy as np
from adaptive_suspension_controller.controller import ControllerConfig
from suspension_bringup.closedloop import LoopSpec, run_closed_loop

LAWS = ('proposed_normalized', 'proposed', 'sigma_modification', 'gradient', 'e_modification', 'passive')


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--roads', default='bump,sine_sweep,bump_random')
    ap.add_argument('--regressors', default='piecewise,paper')
    ap.add_argument('--laws', default=','.join(LAWS))
    ap.add_argument('--duration', type=float, default=10.0)
    ap.add_argument('--deflection-limit', type=float, default=0.1)
    args = ap.parse_args()
    print(f'M = 1590 kg, I = 750 kg m^2; {args.duration:g} s at 1 kHz; |Z|/F_static must stay < 1 (eq. 5), '
          f'|dy| <= {args.deflection_limit} m (eq. 8)\n')
    print('| road | regressor | law | M_hat [kg] | err M | I_hat [kg m^2] | err I | RMS y_c [m] | RMS phi [rad] '
          '| peak abs(Z_f)/F_f | peak abs(Z_r)/F_r | peak abs(dy_f) [m] | peak abs(dy_r) [m] | peak abs(u) [N] |')
    print('|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|')
    for road in args.roads.split(','):
        for reg in args.regressors.split(','):
            for law in args.laws.split(','):
                if law == 'passive' and reg != args.regressors.split(',')[0]:
                    continue
                r = run_closed_loop(LoopSpec(road={'type': road}, duration=args.duration,
                                             controller=ControllerConfig(law=law, regressor=reg)))
                ff, fr = r.static_loads
                o = r.outputs
                m, i = r.mass_hat[-1], r.inertia_hat[-1]
                est = (f'{m:.1f} | {100 * (m / 1590 - 1):+.2f} % | {i:.1f} | {100 * (i / 750 - 1):+.2f} %'
                       if law != 'passive' else '- | - | - | -')
                print(f'| {road} | {reg if law != "passive" else "-"} | {law} | {est} '
                      f'| {np.sqrt(np.mean(r.x[:, 0] ** 2)):.3e} | {np.sqrt(np.mean(r.x[:, 2] ** 2)):.3e} '
                      f'| {np.max(np.abs(o[:, 6])) / ff:.3f} | {np.max(np.abs(o[:, 7])) / fr:.3f} '
                      f'| {np.max(np.abs(o[:, 2])):.4f} | {np.max(np.abs(o[:, 3])):.4f} | {np.max(np.abs(r.u)):.0f} |',
                      flush=True)


if __name__ == '__main__':
    main()
