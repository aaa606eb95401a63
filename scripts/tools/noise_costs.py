#!/usr/bin/env python3
"""What the robust law costs in control: RMS body motion, ISO 2631 weighted accelerations, actuator
force RMS and the share of force power above 100 Hz (chattering), noise-free and with the typical
sensor set, for the default law and proposed_iv (with and without its control-path filter).

In-process closed loop, 20 s, ISO 8608 class C at 60 km/h and bump_random; "last half" is t >= 10 s
(after the start-up from the paper's x(0) and proposed_iv's 1.5 s warm-up).

    python scripts/tools/noise_costs.py      (after: source scripts/env.sh)
"""
from __future__ import annotations

import copy

import numpy as np
from suspension_bringup import scenario as S
from suspension_bringup.analysis import power_share_above
from suspension_bringup.closedloop import run_closed_loop
from suspension_bringup.iso2631 import weighted_rms

WHITE = [1e-4, 1e-3, 1e-4, 1e-3, 1e-4, 1e-3, 1e-4, 1e-3]     # the typical sensor set, state units
ROADS = {'iso C 60 km/h': {'name': 'iso_c', 'duration': 20.0,
                           'road': {'type': 'iso8608', 'iso_class': 'C', 'speed': 60.0 / 3.6, 'seed': 7}},
         'bump_random': dict(S.load('bump_random').data, duration=20.0)}
VARIANTS = (('proposed_normalized', {}), ('proposed_iv', {}), ('proposed_iv', {'control_filter': 0.0}))


def run(data, law, extra, noisy):
    d = S.set_law(copy.deepcopy(data), law)
    d['controller'].update(extra)
    if noisy:
        d['noise'] = {'sigma': WHITE, 'seed': 1}
    return run_closed_loop(S.validate(d, d['name']).loop_spec())


def main():
    print('| road | law | sensors | RMS heave [m] / pitch [rad] | last half: RMS heave / pitch | '
          'last half: Wk heave [m/s^2] / We pitch [rad/s^2] | force RMS u1 / u2 [N] | power above 100 Hz u1 / u2 |')
    print('|---|---|---|---:|---:|---:|---:|---:|')
    for road, data in ROADS.items():
        for law, extra in VARIANTS:
            for noisy in (False, True):
                r = run(data, law, extra, noisy)
                h = len(r.t) // 2
                rms = np.sqrt(np.mean(r.x[:, (0, 2)] ** 2, axis=0))
                late = np.sqrt(np.mean(r.x[h:, (0, 2)] ** 2, axis=0))
                acc = np.gradient(r.x[:, (1, 3)], 1.0 / 1000.0, axis=0)
                wk, we = weighted_rms(acc[h:, 0], 1000.0, 'Wk'), weighted_rms(acc[h:, 1], 1000.0, 'We')
                u = np.sqrt(np.mean(r.u ** 2, axis=0))
                share = [power_share_above(r.u[:, i], 1000.0) for i in (0, 1)]
                name = law + (' (no control filter)' if 'control_filter' in extra else '')
                print(f'| {road} | {name} | {"typical" if noisy else "noise-free"} | {rms[0]:.3e} / {rms[1]:.3e} | '
                      f'{late[0]:.2e} / {late[1]:.2e} | {wk:.4f} / {we:.4f} | {u[0]:.0f} / {u[1]:.0f} | '
                      f'{100 * share[0]:.1f} % / {100 * share[1]:.1f} % |', flush=True)


if __name__ == '__main__':
    main()
