"""The soak: the stack in real time and in lockstep for N minutes with the faults together (scripts/soak.sh).

    scripts/soak.sh [--minutes 30] [--seed 1] [--out runs/soak-...] [--no-netns]

Half the minutes in real time, half in lockstep, each a "segment": the default law with typical sensors on an
ISO 8608 class D road at 80 km/h, the controller in a network namespace of its own (as on another computer:
root and iproute2; ``--no-netns`` or without them it runs beside the others and the link is never cut).
On a schedule drawn from ``--seed`` (``schedule``): the controller is SIGKILLed and started again (resuming
the estimates the monitor kept), the monitor and the recorder are SIGKILLed and started again (the recorder
into a new bag, the killed one recovered), a CPU hog comes and goes, the link to the controller is cut for
300 ms, and two intruders publish false states for 3 s: one claiming the plant's node name (``intruder.py
--kind far``: the held-out attack), one under a name of its own publishing plausible states. Then a pair of
short lockstep runs, one with both intruders and one without, tells whether any false state was taken.
The report (a table of targets, what was measured, pass or not) is printed and written to ``report.md``
beside ``report.json``; the exit code is 0 when every target holds. Not part of the test suite (the suite
runs a 2-minute soak: test_soak.py); figures, not proofs: they depend on the machine.
"""
from __future__ import annotations

import argparse
import copy
import json
import math
import os
import random
import signal
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from . import netns
from . import scenario as scn

KINDS = ('kill_controller', 'kill_monitor', 'kill_recorder', 'link_cut', 'impostor', 'intruder')
LENGTH = {'kill_controller': 1.0, 'kill_monitor': 0.5, 'kill_recorder': 0.5, 'link_cut': 0.3, 'impostor': 3.0,
          'intruder': 3.0}           # [s] down time of a killed node (then started again), of the cut, of an intrusion
WARMUP = 8.0                         # [s] of stepping before the first fault: the estimates converge
GAP = (6.0, 14.0)                    # [s] between the end of one fault and the next (> the 3 s DDS lease)
HOG_ON, HOG_OFF = (15.0, 30.0), (20.0, 45.0)   # [s] a CPU hog's spells, and between them
TAIL = 5.0                           # [s] at the end without a new fault
ROAD_PREVIEW = 1.0                   # [s] the road node's lead on the clock in the soak


@dataclass(frozen=True)
class Event:
    at: float        # [s] wall time after the plant's first step
    kind: str        # one of KINDS, or 'hog'
    length: float    # [s]


def schedule(seconds: float, seed: int, link: bool = True) -> list[Event]:
    """The faults of one segment of ``seconds``, drawn from ``seed``: the kinds of KINDS one after the other
    (each once in every round, in a drawn order; ``link`` False: no link cut), GAP apart, from WARMUP to TAIL
    before the end; and, overlapping them, the CPU hog's spells."""
    rng = random.Random(seed)
    kinds = [k for k in KINDS if link or k != 'link_cut']
    # A short segment still gets every kind once: the gaps shrink to fit (down to 4 s).
    room = (seconds - TAIL - WARMUP - sum(LENGTH[k] for k in kinds)) / len(kinds)
    hi = max(4.0, min(GAP[1], room))
    gap = (min(GAP[0], hi), hi)
    events, t = [], WARMUP
    while True:
        for k in rng.sample(kinds, len(kinds)):
            if t + LENGTH[k] > seconds - TAIL:
                return sorted(events + _hog_spells(seconds, rng), key=lambda e: e.at)
            events.append(Event(round(t, 3), k, LENGTH[k]))
            t += LENGTH[k] + rng.uniform(*gap)


def _hog_spells(seconds: float, rng: random.Random) -> list[Event]:
    out, t = [], WARMUP + rng.uniform(0.0, HOG_OFF[0])
    while t < seconds - TAIL:
        length = min(rng.uniform(*HOG_ON), seconds - TAIL - t)
        out.append(Event(round(t, 3), 'hog', round(length, 3)))
        t += length + rng.uniform(*HOG_OFF)
    return out


def soak_scenario(mode: str, seconds: float, seed: int) -> scn.Scenario:
    """sensors_typical (the default law and estimator, typical sensors) on an ISO 8608 class D road at 80 km/h;
    lockstep runs until stopped (its duration a bound), real time for ``seconds`` and a little more."""
    data = copy.deepcopy(scn.load('sensors_typical').data)
    data.update({'name': 'soak', 'description': f'soak, {mode}', 'mode': mode,
                 'duration': float(math.ceil(seconds * (20 if mode == 'lockstep' else 1) + 30))})
    data['road'] = {'type': 'iso8608', 'iso_class': 'D', 'speed': 80 / 3.6, 'seed': seed}
    data['noise'] = {**data['noise'], 'seed': seed}
    return scn.validate(data, '<soak>')


# --- one segment (runs inside the vehicle's namespace) ----------------------------------------------------
class Segment:
    """One segment's stack, its faults as they fall due, and what is sampled of it."""

    def __init__(self, mode: str, seconds: float, seed: int, out: Path, link: netns.Hosts | None):
        from .runner import node_cpus, online_env, sched_plan, write_inputs
        from .stack import Stack
        self.mode, self.seconds, self.out, self.link = mode, seconds, out, link
        self.sc = soak_scenario(mode, seconds, seed)
        self.events = schedule(seconds, seed, link is not None)
        out.mkdir(parents=True, exist_ok=True)
        params = write_inputs(self.sc, out)
        prio, self.sched = sched_plan(self.sc, 'auto', '')
        cpus, env = online_env(out, 'auto', prio) if mode == 'realtime' else (node_cpus('auto'), dict(os.environ))
        prefix = {'controller': ['ip', 'netns', 'exec', link.ecu]} if link else None
        self.stack = Stack(out, env, params_file=params, cpus=cpus, prefix=prefix, fifo=prio)
        self.plant_params = {'stepping_priority': prio['plant_stepping']} if prio else {}
        self.current = {}           # kind -> label of the running process
        self.incarnations = {'controller': 1, 'monitor': 1, 'recorder': 1}
        self.bags = [out / 'bag']
        self.actions: list[tuple[float, str, object]] = []     # (when [s after t0], what, argument)
        self.hog = None
        self.down: set[str] = set()     # the kinds killed and not started again yet
        self.link_down = False
        self.intruders = []
        self.log: list[dict] = []   # what was done, when
        self.samples = {'estimates': [], 'plant': [], 'rss': []}
        self.restarts: list[dict] = []

    # the faults ----------------------------------------------------------------------------------------
    def plan(self):
        for e in self.events:
            if e.kind.startswith('kill_'):
                self.actions += [(e.at, 'kill', e.kind[5:]), (e.at + e.length, 'start', e.kind[5:])]
            elif e.kind == 'hog':
                self.actions += [(e.at, 'hog', True), (e.at + e.length, 'hog', False)]
            elif e.kind == 'link_cut':
                self.actions += [(e.at, 'link', False), (e.at + e.length, 'link', True)]
            else:
                self.actions.append((e.at, 'intrude', e))
        self.actions.sort(key=lambda a: a[0])

    def do(self, what: str, arg, t: float):
        self.log.append({'t': round(t, 3), 'what': what, 'arg': arg if not isinstance(arg, Event) else arg.kind})
        st = self.stack
        if what in ('kill', 'start'):
            (self.down.add if what == 'kill' else self.down.discard)(arg)
        if what == 'link':
            self.link_down = not arg
        if what == 'kill':
            p = st.procs[self.current[arg]]
            p.send_signal(signal.SIGKILL)
            p.wait()
            if arg == 'controller':
                self.restarts.append({'t_kill': t, 'steps_before': _int(st.values(': controller').get('steps'))})
        elif what == 'start':
            n = self.incarnations[arg] = self.incarnations[arg] + 1
            label = f'{arg}.{n}'
            params = {}
            if arg == 'controller':
                params = {'resume_estimates': True, 'resume_hold': 1.0}
                self.restarts[-1]['t_start'] = t
            elif arg == 'recorder':
                self.bags.append(self.out / f'bag.{n}')
                params = {'output': str(self.bags[-1]), 'status_period': 0.1}
            st.start_node(arg, params, label)
            self.current[arg] = label
        elif what == 'hog':
            if arg:
                self.hog = subprocess.Popen([sys.executable, '-c', 'while True: pass'])
            elif self.hog is not None:
                self.hog.kill()
                self.hog.wait()
                self.hog = None
        elif what == 'link':
            netns.set_link(self.link, arg, inside=True)
        elif what == 'intrude':
            name, kind = ('halfcar_sim', 'far') if arg.kind == 'impostor' else ('soak_intruder', 'plausible')
            self.intruders.append(subprocess.Popen(
                [sys.executable, '-m', 'suspension_bringup.intruder', '--name', name, '--kind', kind, '--seconds',
                 str(arg.length)], env=st.env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True))

    # the run ---------------------------------------------------------------------------------------------
    def run(self) -> dict:
        st = self.stack
        self.plan()
        try:
            # The road 1 s ahead of the clock, not 0.1 s: a node started again, or the hog, must not make road
            # samples late (the plant holds at most 100 and then stops: test_faults.py's road test)
            plant = st.start({'plant': self.plant_params, 'road': {'preview': ROAD_PREVIEW}})
            self.current = {k: k for k in ('plant', 'controller', 'monitor', 'road', 'recorder')}
            st.spin_until(lambda: st.first_clock is not None, 60)
            t0 = time.monotonic()
            next_plant = next_rss = 0.0
            while (t := time.monotonic() - t0) < self.seconds and plant.poll() is None:
                st.spin(0.02)
                while self.actions and self.actions[0][0] <= t:
                    _, what, arg = self.actions.pop(0)
                    self.do(what, arg, t)
                self.sample_estimates(t)
                if t >= next_plant:
                    next_plant += 1.0
                    self.samples['plant'].append({'t': round(t, 3), **_counters(st)})
                    self.check_resumed(t)
                if t >= next_rss:
                    next_rss += 10.0
                    self.samples['rss'].append({'t': round(t, 3), **self.rss()})
            # What is still down comes back (a node killed, the link cut), nothing else of the schedule: the
            # plant may have stopped early.
            for kind in sorted(self.down):
                self.do('start', kind, time.monotonic() - t0)
            if self.link_down:
                self.do('link', True, time.monotonic() - t0)
            final = _counters(st)
            exit_plant = plant.poll()
            from suspension_common.launching import stop_nodes
            stop_nodes([plant], while_waiting=lambda: st.spin(0.01))
            st.spin_until(lambda: False, 1.0)
            final = {**final, **_counters(st)}
        finally:
            if self.hog is not None:
                self.hog.kill()
            for p in self.intruders:
                p.wait(30)
            codes = st.close()
        return self.result(final, exit_plant, codes)

    def sample_estimates(self, t: float):
        e = self.stack.estimates
        s = self.samples['estimates']
        if e is None:
            return
        stamp = e.header.stamp.sec + e.header.stamp.nanosec * 1e-9
        if not s or s[-1]['sim_t'] != stamp:
            s.append({'t': round(t, 3), 'sim_t': stamp, 'M': e.mass_hat, 'I': e.inertia_hat})

    def check_resumed(self, t: float):
        """After a controller restart, its first status says whether it resumed (a new incarnation: fewer steps)."""
        if not self.restarts or 'resumed' in self.restarts[-1] or 't_start' not in self.restarts[-1]:
            return
        v = self.stack.values(': controller')
        r = self.restarts[-1]
        if v and _int(v.get('steps')) < r['steps_before']:
            r['resumed'] = 'resumed_from_s' in v
            r['resumed_mass_kg'] = float(v['resumed_mass_kg']) if 'resumed_mass_kg' in v else None
            r['status_after_s'] = round(t - r['t_start'], 3)

    def rss(self) -> dict:
        from .runner import rss_kib
        return {label: rss_kib(self.stack.procs[label].pid) for label in self.current.values()
                if self.stack.procs[label].poll() is None}

    def result(self, final: dict, exit_plant, codes) -> dict:
        return {'mode': self.mode, 'seconds': self.seconds, 'scheduling': self.sched,
                'netns': self.link is not None, 'true': _truth(self.sc),
                'events': [asdict(e) for e in self.events], 'log': self.log, 'final': final,
                'plant_exit_before_stop': exit_plant, 'plant_errors': _errors(self.stack.logs / 'plant.log'),
                'exit_codes': dict(codes),
                'bags': [str(b) for b in self.bags], 'restarts': self.restarts,
                'intruders': [_last_json(p) for p in self.intruders], **self.samples}


def _truth(sc) -> dict:
    p = sc.final_plant_params()
    return {'M': p.M, 'I': p.I}


def _int(v, default: int = -1) -> int:
    try:
        return int(v)
    except (TypeError, ValueError):
        return default


def _counters(stack) -> dict:
    from halfcar_sim.messages import PLANT_STATUS
    st = stack.typed(PLANT_STATUS)
    keys = ('step', 'on_time_commands', 'fallback_steps', 'controller_lost', 'late_commands', 'states_doubled',
            'refused_steps', 'stale_commands', 'superseded_commands', 'latency_p99_us')
    return {k: st[k] for k in keys if k in st}


def _errors(log: Path, keep: int = 5) -> list[str]:
    """The last ERROR lines of a node's log (why a plant stopped early)."""
    try:
        return [ln.strip() for ln in log.read_text(errors='replace').splitlines() if ln.startswith('[ERROR]')][-keep:]
    except OSError:
        return []


def _last_json(p) -> dict:
    try:
        return json.loads(p.stdout.read().strip().splitlines()[-1])
    except (ValueError, IndexError, AttributeError):
        return {}


def segment_main(a) -> int:
    link = netns.Hosts(*a.hosts.split(',')) if a.hosts else None
    res = Segment(a.segment, a.seconds, a.seed, Path(a.out), link).run()
    (Path(a.out) / 'segment.json').write_text(json.dumps(res, indent=1) + '\n')
    return 0


# --- the whole soak ----------------------------------------------------------------------------------------
def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='soak.sh', description=__doc__.splitlines()[0])
    ap.add_argument('--minutes', type=float, default=30.0, help='half in real time, half in lockstep')
    ap.add_argument('--seed', type=int, default=1, help='the faults\' schedule, the road and the sensor noise')
    ap.add_argument('--out', type=Path, help='output directory (default runs/soak-<date>)')
    ap.add_argument('--no-netns', action='store_true', help='the controller beside the others (no link to cut)')
    ap.add_argument('--no-pair', action='store_true', help='skip the intruder pair')
    ap.add_argument('--segment', choices=('realtime', 'lockstep'), help=argparse.SUPPRESS)
    ap.add_argument('--seconds', type=float, help=argparse.SUPPRESS)
    ap.add_argument('--hosts', default='', help=argparse.SUPPRESS)
    return ap


def run_segments(a, out: Path, env: dict) -> list[dict]:
    """Each segment in a process of its own, inside the vehicle's namespace when there is one."""
    why = 'asked not to (--no-netns)' if a.no_netns else netns.unavailable()
    hosts = None
    if why is None:
        try:
            hosts = netns.make(str(os.getpid())[-5:])
        except subprocess.CalledProcessError as exc:
            why = f'network namespaces refused: {exc.stderr.strip()}'
    if why:
        print(f'[soak] the controller runs beside the others, the link is never cut: {why}', flush=True)
    segs = []
    try:
        for mode in ('realtime', 'lockstep'):
            seg_out = out / mode
            cmd = [sys.executable, '-m', 'suspension_bringup.soak', '--segment', mode, '--seconds',
                   str(a.minutes * 30.0), '--seed', str(a.seed), '--out', str(seg_out)]
            e = dict(env)
            if hosts:
                cmd = ['ip', 'netns', 'exec', hosts.host, *cmd, '--hosts', ','.join(hosts)]
                e['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SUBNET'
            print(f'[soak] {mode}: {a.minutes * 0.5:g} min -> {seg_out}', flush=True)
            with open(out / f'{mode}.log', 'w') as log:
                code = subprocess.run(cmd, env=e, stdout=log, stderr=subprocess.STDOUT).returncode
            if code != 0:
                raise RuntimeError(f'the {mode} segment failed (exit {code}); see {out / (mode + ".log")}')
            segs.append(json.loads((seg_out / 'segment.json').read_text()))
    finally:
        if hosts:
            netns.remove(hosts)
    return segs


def main(argv=None) -> int:
    from . import soak_report as R
    a = parser().parse_args(argv)
    if a.segment:
        return segment_main(a)
    out = a.out or Path(os.environ.get('SUSPENSION_ROOT', '.')) / 'runs' / f'soak-{R.stamp()}'
    if out.exists() and any(out.iterdir()):
        print(f'error: output directory {out} exists and is not empty', file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.setdefault('ROS_DOMAIN_ID', '71')
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    t0 = time.monotonic()
    try:
        segs = [R.analyse(s) for s in run_segments(a, out, env)]
        print('[soak] the intruder pair (lockstep, with and without the intruders)', flush=True)
        pr = None if a.no_pair else R.pair(out / 'pair', a.seed)
    except RuntimeError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 1
    header = (f'# Soak report\n\n`scripts/soak.sh --minutes {a.minutes:g} --seed {a.seed}`, {R.stamp()}, '
              f'{os.cpu_count()} CPUs; wall {time.monotonic() - t0:.0f} s. Scenario: sensors_typical (the default law, '
              f'typical sensors) on ISO 8608 class D at 80 km/h. Faults per segment: see report.json.')
    text = R.report(segs, pr, header)
    (out / 'report.md').write_text(text)
    (out / 'report.json').write_text(json.dumps({'segments': segs, 'pair': pr}, indent=1, default=str) + '\n')
    print(text + f'\nreport: {out / "report.md"}', flush=True)
    return 0 if R.all_met(segs, pr) else 1


if __name__ == '__main__':
    sys.exit(main())
