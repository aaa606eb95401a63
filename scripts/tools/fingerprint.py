#!/usr/bin/env python3
"""A fingerprint of the in-process numbers, to hold a refactoring to "nothing moved" (not a test: the
numbers change on purpose when a model or a law does).

    source scripts/env.sh && python scripts/tools/fingerprint.py     # in each of two trees

runs every adaptive law of the paper and the LQR baseline for 3 s on the bump, and proposed_iv on
sensors_typical, and prints a sha256 over the final theta_hat, w1_hat and true state of each run (the
reprs of the floats: every bit counts), then theta_hat of the first and the last run.
"""
from __future__ import annotations

import hashlib

from adaptive_suspension_controller.controller import ControllerConfig
from suspension_bringup import scenario as S
from suspension_bringup.closedloop import LoopSpec, run_closed_loop

LAWS = ('proposed_normalized', 'proposed', 'gradient', 'sigma_modification', 'e_modification', 'lqr')


def main() -> int:
    out = []
    for law in LAWS:
        r = run_closed_loop(LoopSpec(duration=3.0, controller=ControllerConfig(law=law)))
        out.append((law, r.theta[-1].tolist(), r.w1[-1].tolist(), r.x[-1].tolist()))
    r = run_closed_loop(S.load('sensors_typical').with_overrides(law='proposed_iv', duration=3.0).loop_spec())
    out.append(('proposed_iv', r.theta[-1].tolist(), r.x[-1].tolist()))
    print(hashlib.sha256(repr(out).encode()).hexdigest()[:16], repr(out[0][1]), repr(out[-1][1]))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
