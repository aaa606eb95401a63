"""How late a thread that sleeps to 1 ms deadlines wakes on this machine (what the plant's stepping thread does).

    python scripts/tools/wake_latency.py [--fifo PRIO] [--cpu-latency] [--spin-us US] [--steps N]

``--fifo``: SCHED_FIFO at PRIO (needs the permission a real-time run needs); ``--cpu-latency``: hold the 0 us
PM QoS request the plant holds in real time (rt.CpuLatency, /dev/cpu_dma_latency); ``--spin-us``: sleep to US
before each deadline and busy-wait the rest. Prints the median, p99 and max lateness (docs/realtime.md).
"""
from __future__ import annotations

import argparse
import os
import time

from suspension_common.rt import CpuLatency


def measure(steps: int, period_ns: int, spin_ns: int) -> list[int]:
    late, t = [], time.monotonic_ns()
    for _ in range(steps):
        t += period_ns
        while (left := t - spin_ns - time.monotonic_ns()) > 0:
            time.sleep(left * 1e-9)
        while spin_ns and time.monotonic_ns() < t:
            pass
        late.append(time.monotonic_ns() - t)
    return sorted(late)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--fifo', type=int, default=0)
    ap.add_argument('--cpu-latency', action='store_true')
    ap.add_argument('--spin-us', type=float, default=0.0)
    ap.add_argument('--steps', type=int, default=5000)
    a = ap.parse_args(argv)
    if a.fifo:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(a.fifo))
    hold = CpuLatency(0) if a.cpu_latency else None
    held = hold is not None and hold.held
    if hold is not None and not held:
        print(hold.why)
    try:
        late = measure(a.steps, 1_000_000, round(a.spin_us * 1000))
    finally:
        if hold is not None:
            hold.close()
    n = len(late)
    print(f'SCHED_FIFO {a.fifo or "-"}, CPU latency request {"held" if held else "-"}, spin {a.spin_us:g} us: '
          f'woken late by median {late[n // 2] / 1e3:.0f} us, p99 {late[int(0.99 * n)] / 1e3:.0f} us, '
          f'max {late[-1] / 1e3:.0f} us over {n} deadlines of 1 ms')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
