"""Placement of a real-time run chosen from what the machine does: the loop's CPU measured, not assumed.

``--pin auto`` starts the plant and the controller on one CPU (they take turns: in lockstep they never
wait for each other's CPU) and the observers on the others. In real time both work in every step, and on
a slow machine their sum can exceed one CPU: then the steps queue behind each other and every command is
late. ``Placement`` measures the CPU each loop process used over the last ``WINDOW`` seconds of stepping
(/proc, as the run's summary does) and, when the shared CPU is over-committed (above ``OVERCOMMITTED`` of
it), moves the controller (every thread) to the observers' CPUs if they can take it (below ``FULL`` with
it: the observers run at a lower priority, they need only keep up on average); when the controller's new CPU is
over-committed in turn (the observers plus the controller) and the first one is not, it moves it back. Each
move is said in one line and counted in the summary (``placement``). Pure rule: ``replan``.
"""
from __future__ import annotations

import os

WINDOW = 1.0          # [s] of stepping the CPU shares are measured over
OVERCOMMITTED = 0.85  # the loop's CPU busier than this share of the window: its steps wait for each other
FULL = 0.95           # a CPU whose nodes would take more than this could not keep up at all


def replan(shares: dict, cpus: dict) -> tuple[str, set] | None:
    """Where the controller should go, from the CPU share of each node over the last window (``shares``:
    {kind: CPU seconds per wall second}) and where each node is (``cpus``: {kind: set of CPUs or None}):
    (reason, the controller's new CPUs), or None to stay."""
    ctrl, plant = cpus.get('controller'), cpus.get('plant')
    if not ctrl or not plant or any(k not in shares for k in ('plant', 'controller')):
        return None
    observers = cpus.get('recorder')
    if not observers or observers == plant:
        return None

    def load(on: set) -> float:        # the share of one CPU the nodes placed on ``on`` take
        return sum(v for k, v in shares.items() if cpus.get(k) == on) / len(on)
    if ctrl == plant and load(plant) > OVERCOMMITTED:
        # The observers run at a lower priority than the controller in real time (sched_plan): they only
        # need to keep up on average beside it.
        if load(observers) + shares['controller'] / len(observers) < FULL:
            return (f'the plant and the controller took {100 * load(plant):.0f} % of CPU {_names(plant)}: '
                    f'the controller moves to CPU {_names(observers)}', observers)
    elif ctrl == observers and load(observers) > OVERCOMMITTED and \
            load(plant) + shares['controller'] / len(plant) < OVERCOMMITTED:
        return (f'the controller and the observers took {100 * load(observers):.0f} % of CPU '
                f'{_names(observers)}: the controller moves back to CPU {_names(plant)}', plant)
    return None


def _names(cpus: set) -> str:
    return ','.join(str(c) for c in sorted(cpus))


def set_process_affinity(pid: int, cpus: set) -> None:
    """Every thread of process ``pid`` onto ``cpus`` (sched_setaffinity on a pid moves its main thread only)."""
    for tid in os.listdir(f'/proc/{pid}/task'):
        try:
            os.sched_setaffinity(int(tid), cpus)
        except (ProcessLookupError, PermissionError):
            pass


class Placement:
    """The runner's re-placement during a real-time run: ``sample(procs, used, now)`` every spin, with the CPU
    seconds each node has used so far (the runner's Meter reads them from /proc)."""

    def __init__(self, cpus: dict, log):
        self.cpus, self.log = cpus, log
        self.moves: list[str] = []
        self.start: tuple | None = None      # (time, {kind: CPU seconds}) at the window's start

    def sample(self, procs: dict, used: dict, now: float):
        used = {k: c for k, c in used.items() if k in procs and procs[k].poll() is None}     # the nodes alive
        if self.start is None:
            self.start = (now, used)
            return
        t0, used0 = self.start
        if now - t0 < WINDOW:
            return
        self.start = (now, used)
        shares = {k: (used[k] - used0[k]) / (now - t0) for k in used if k in used0}
        plan = replan(shares, self.cpus)
        if plan is None or len(self.moves) >= 4:     # never oscillate for a whole run
            return
        why, target = plan
        set_process_affinity(procs['controller'].pid, target)
        self.cpus = dict(self.cpus, controller=target)
        self.moves.append(why)
        self.log(f'[run] placement: {why}')

