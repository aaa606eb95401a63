"""Run a scenario: every node as its own process (or --offline in-process), a bag, a summary.

    python -m suspension_bringup.runner SCENARIO [--law NAME] [--regressor NAME] [--out DIR]
                                        [--offline] [--realtime] [--duration S] [--namespace NS]
                                        [--prefix KIND=COMMAND]

SCENARIO is a shipped name (bump, sine_sweep, bump_random, bump_noise, heavy_payload) or
a YAML file. The output directory gets: bag/ (rosbag2, MCAP), summary.json, scenario.yaml
(the scenario as run), params.yaml (the nodes' parameters, ROS format) and logs/.
"""
from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import shlex
import signal
import sys
import threading
import time
from pathlib import Path

import yaml
from halfcar_sim.messages import PLANT_STATUS, rate_verdict
from suspension_common import rt
from suspension_common.launching import NODES

from . import scenario as scn
from .placement import Placement

EXIT_BAD_INPUT = 2


def rss_kib(pid: int) -> int | None:
    """Resident set size of a process [KiB] (Linux /proc), None when it is gone."""
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def cpu_seconds(pid: int) -> float | None:
    """User + system CPU time a process has used so far [s] (Linux /proc), None when it is gone."""
    try:
        fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    except (OSError, IndexError):
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def cpu_plan(pin: str) -> tuple[set | None, set | None]:
    """CPUs of (the critical path: plant and controller, the observers: road, monitor, recorder).

    ``auto`` with two or more CPUs: plant and controller share the first CPU (they take
    turns in lockstep, so they never wait for each other's CPU) and the observers get the
    others; woken observers then never preempt the loop. ``off``: the scheduler decides.
    """
    try:
        cpus = sorted(os.sched_getaffinity(0))
    except AttributeError:      # not Linux
        return None, None
    if pin == 'off' or len(cpus) < 2:
        return None, None
    return {cpus[0]}, set(cpus[1:])


def node_cpus(pin: str) -> dict:
    """{kind: CPUs or None} of the --pin choice: ``auto`` and ``shared`` as cpu_plan; ``split`` (2+ CPUs):
    the plant alone on the first CPU, the controller and the observers on the others."""
    crit, obs = cpu_plan('off' if pin == 'off' else 'auto')
    plan = {'plant': crit, 'controller': crit, 'road': obs, 'monitor': obs, 'recorder': obs, 'live_view': obs}
    if pin == 'split' and crit:
        plan['controller'] = obs
    return plan


def sched_plan(sc: scn.Scenario, sched: str, priorities: str) -> tuple[dict, str]:
    """({kind: SCHED_FIFO priority}, what was obtained) of the --sched choice. Real time only; ``auto``:
    SCHED_FIFO where permitted, else one warning and the default scheduling; ``fifo``: an error if
    not permitted; ``other``: never. ValueError: a bad --priorities or SCHED_FIFO refused under ``fifo``."""
    prio = rt.parse_priorities(priorities)
    if sc.mode != 'realtime' or sched == 'other':
        return {}, 'SCHED_OTHER (no real-time scheduling requested)'
    why = rt.fifo_permitted(max(prio.values()))
    if why:
        if sched == 'fifo':
            raise ValueError(f'--sched fifo: {why}; run as root, with CAP_SYS_NICE or an RLIMIT_RTPRIO (ulimit -r)')
        print(f'warning: real-time scheduling not available ({why}); the run goes on with SCHED_OTHER: expect '
              'late commands (docs/realtime.md)', file=sys.stderr)
        return {}, f'SCHED_OTHER ({why})'
    return prio, 'SCHED_FIFO ' + ', '.join(f'{k} {v}' for k, v in prio.items()) + ', memory locked'


def default_out(sc: scn.Scenario, offline: bool) -> Path:
    root = Path(os.environ.get('SUSPENSION_ROOT', '.')) / 'runs'
    stamp = time.strftime('%Y%m%d-%H%M%S')
    kind = 'offline' if offline else sc.mode
    return root / f'{sc.name}-{sc.law}-{sc.regressor}-{kind}-{stamp}'


def write_inputs(sc: scn.Scenario, out: Path, namespace: str = ''):
    """scenario.yaml and params.yaml (keys: the nodes' fully qualified names, e.g. /car1/halfcar_sim)."""
    (out / 'scenario.yaml').write_text(sc.to_yaml())
    ns = namespace.strip('/')
    params = {(f'/{ns}/{node}' if ns else node): {'ros__parameters': p} for node, p in sc.node_parameters().items()}
    (out / 'params.yaml').write_text(yaml.safe_dump(params, sort_keys=False))
    return out / 'params.yaml'


def make_summary(sc: scn.Scenario, out: Path, mode: str, wall: float, extra=None) -> dict:
    from adaptive_suspension_controller.regressors import make_regressor

    from .analysis import approximation_error, load_run, scorecard, summary  # scipy.signal: 0.4-1.6 s of imports

    try:
        run = load_run(out / 'bag')
    except ValueError as exc:
        raise RuntimeError(f'{exc}: the plant did not run; see {out / "logs"}') from None
    p = sc.final_plant_params()
    s = {'scenario': sc.name, 'law': sc.law, 'regressor': sc.regressor, 'mode': mode,
         'duration_s': sc.duration, 'wall_time_s': round(wall, 3), 'bag': str((out / 'bag').resolve()),
         'true': {'mass_kg': p.M, 'inertia_kgm2': p.I}, 'geometry': geometry_summary(sc)}
    limit = sc.monitor_settings()['deflection_limit']
    s.update(summary(run, limit))
    s['scorecard'] = scorecard(run, limit, p.a, p.b, p.M, p.I)
    c = sc.controller_config()      # epsilon of Lemma 1: the learned lumped forces against the truth's
    s['approximation_error'] = approximation_error(run, make_regressor(c.regressor, c.a, c.b, c.nn), p.a, p.b)
    s.update(extra or {})
    (out / 'summary.json').write_text(json.dumps(s, indent=2) + '\n')
    return s


def geometry_summary(sc: scn.Scenario) -> dict:
    """The axle geometry of plant, controller and road, and what differs from the plant ([]: nothing)."""
    g = sc.geometry()
    return {'plant_a_m': g.plant_a, 'plant_b_m': g.plant_b, 'controller_a_m': g.controller_a,
            'controller_b_m': g.controller_b, 'road_wheelbase_m': g.road_wheelbase, 'mismatch': g.mismatch()}


def print_summary(s: dict, file=sys.stdout):
    fe, tr, r = s['final_estimates'], s['true'], s['rms']

    def err(a, b):
        return f'{100 * (a / b - 1):+.2f} %' if a is not None else '-'
    rows = [
        ('scenario / law / regressor', f"{s['scenario']} / {s['law']} / {s['regressor']} ({s['mode']})"),
        ('steps, simulated / wall time', f"{s['steps']}, {s['duration_s']:g} s / {s['wall_time_s']:.2f} s"),
        ('M_hat (true M)', f"{fe['mass_kg'] or float('nan'):.1f} kg ({tr['mass_kg']:g} kg, "
                           f"{err(fe['mass_kg'], tr['mass_kg'])})"),
        ('I_hat (true I)', f"{fe['inertia_kgm2'] or float('nan'):.1f} kg m^2 ({tr['inertia_kgm2']:g} kg m^2, "
                           f"{err(fe['inertia_kgm2'], tr['inertia_kgm2'])})"),
        ('RMS heave / pitch', f"{s['rms']['heave_m']:.3e} m / {s['rms']['pitch_rad']:.3e} rad"),
        ('RMS heave accel (Wk) / pitch accel (We)',
         f"{r['heave_accel_mps2']:.3f} ({r['heave_accel_wk_mps2']:.3f}) m/s^2 / "
         f"{r['pitch_accel_radps2']:.3f} ({r['pitch_accel_we_radps2']:.3f}) rad/s^2"),
        ('peak abs(Z)/F_static front / rear (< 1, eq. 5)', f"{s['peak']['tyre_load_ratio_front']:.3f} / "
                                                         f"{s['peak']['tyre_load_ratio_rear']:.3f}"),
        ('peak abs(dy) front / rear (<= 0.1 m, eq. 8)', f"{s['peak']['deflection_front_m']:.4f} m / "
                                                       f"{s['peak']['deflection_rear_m']:.4f} m"),
        ('peak abs(u1) / abs(u2)', f"{s['peak']['u1_N']:.0f} N / {s['peak']['u2_N']:.0f} N"),
        ('violations tyre load f/r, deflection f/r',
         '{tyre_load_front} / {tyre_load_rear}, {deflection_front} / {deflection_rear}'.format(**s['violations'])),
        ('fallback steps, saturated commands', f"{s['fallback_steps']}, {s['saturated_commands']}"),
        ('bag', s['bag']),
    ]
    if s.get('stepping_wall_s') is not None:      # online runs: where the wall time went
        up = '-' if s['startup_s'] is None else s['startup_s']
        rows.insert(2, ('start-up / stepping / shut-down', f"{up} s / {s['stepping_wall_s']:.2f} s "
                        f"({s['realtime_factor']}x real time) / {s['shutdown_s']:.2f} s"))
    if 'realtime' in s:
        rtb = s['realtime']
        rows.insert(3, ('real time: on time, latency median / p99 / max',
                        f"{100 * rtb['on_time_share']:.2f} %, {rtb.get('latency_median_us', '-')} / "
                        f"{rtb.get('latency_p99_us', '-')} / {rtb.get('latency_max_us', '-')} us "
                        f"({rtb['scheduling']})"))
        if rtb.get('verdict'):      # never silently late
            rows.insert(4, ('real time: rate NOT held', rtb['verdict']))
    if s.get('geometry', {}).get('mismatch'):     # set on purpose by the scenario: say so
        rows.insert(1, ('geometry differs from the plant', '; '.join(s['geometry']['mismatch'])))
    w = max(len(r[0]) for r in rows)
    print('\n| ' + 'summary'.ljust(w) + ' | value |', file=file)
    print('|' + '-' * (w + 2) + '|-------|', file=file)
    for k, v in rows:
        print(f'| {k.ljust(w)} | {v} |', file=file)


# --- offline -------------------------------------------------------------------------------
def run_offline(sc: scn.Scenario, out: Path) -> dict:
    from .closedloop import run_closed_loop
    from .offline_bag import OfflineBag
    spec = sc.loop_spec()
    t0 = time.perf_counter()
    with OfflineBag(out / 'bag', sc) as bag:
        run_closed_loop(spec, keep=False, listen=bag.listen)
    wall = time.perf_counter() - t0
    return make_summary(sc, out, 'offline', wall)


# --- online --------------------------------------------------------------------------------
class Meter:
    """Resident memory [KiB] and CPU time [s] of each node: RSS 5 s after the plant starts and the
    last sample (every 5 s), CPU at the plant's start (the rest is the run) and the last reading."""

    def __init__(self):
        self.rss, self.cpu, self.cpu_start = {}, {}, {}
        self.first_at = self.next_at = 0.0

    def plant_started(self, procs):
        self.cpu_start = {k: cpu_seconds(p.pid) for k, p in procs.items() if k != 'plant'}
        self.first_at = time.monotonic() + 5.0

    def sample(self, procs, final=False):
        now = time.monotonic()
        if self.first_at and now >= self.first_at:
            self.first_at = 0.0
            self.rss['after_5s'] = {k: rss_kib(p.pid) for k, p in procs.items()}
        if now >= self.next_at:
            self.next_at = now + 5.0
            self.rss['last'] = {k: rss_kib(p.pid) for k, p in procs.items()}
        self.cpu.update({k: c for k, p in procs.items() if p.poll() is None and (c := cpu_seconds(p.pid)) is not None})


def progress_line(sc: scn.Scenario, stack, wall: float) -> str:
    """The plant's simulation time (its clock), the latest estimates, and whether the plant runs passive."""
    t, est = stack.sim_time, stack.estimates
    if t is None:
        return f'[run] waiting for the nodes ... wall {wall:5.1f} s'
    line = f'[run] t = {t:6.2f} / {sc.duration:g} s'
    if est is not None:
        line += f'   M_hat {est.mass_hat:8.1f} kg   I_hat {est.inertia_hat:7.1f} kg m^2'
    if stack.typed(PLANT_STATUS).get('controller_is_lost'):
        line += '   CONTROLLER LOST: the plant steps passive'
    return line + f'   wall {wall:6.1f} s'


def timings(sc: scn.Scenario, stack, invoked: float, plant_done: float, end: float, sched_text: str = '') -> dict:
    """startup_s (invocation to the first step), stepping_wall_s, shutdown_s (last step to the bag closed),
    realtime_factor of the stepping and, for real-time runs, the ``realtime`` block (wall times: time.time)."""
    st = stack.typed(PLANT_STATUS)
    stepping = st.get('stepping_wall_s', math.nan)
    out = {'startup_s': round(stack.first_clock - invoked, 3) if stack.first_clock else None,
           'stepping_wall_s': stepping, 'shutdown_s': round(end - plant_done, 3),
           'realtime_factor': round(sc.duration / stepping, 3) if stepping > 0 else None}
    if sc.mode == 'realtime':
        steps = max(st.get('step', 0), 1)
        verdict = rate_verdict(st.get('on_time_commands', 0), steps, st.get('latency_p99_us'), sc.rate)
        out['realtime'] = {'on_time_share': st.get('on_time_commands', 0) / steps,
                           'rate_held': verdict is None, 'verdict': verdict,
                           **{k: st.get(k, 0) for k in ('late_commands', 'stale_commands', 'fallback_steps',
                                                        'superseded_commands')},
                           **{k: st[k] for k in ('latency_median_us', 'latency_p99_us', 'latency_max_us') if k in st},
                           'scheduling': sched_text, 'plant_scheduling': st.get('scheduling', 'unknown'),
                           'plant_memory_locked': st.get('memory_locked', False)}
    return out


def check_nodes(stack, reported: set):
    """Say once of each node (but the plant) that exited; without the recorder the run is lost."""
    for kind, p in stack.procs.items():
        if kind == 'plant' or kind in reported or p.poll() is None:
            continue
        reported.add(kind)
        # A dead controller is a fault the plant rides out passively (and counts).
        print(f'[run] the {kind} node exited with code {p.returncode}; see {stack.logs / (kind + ".log")}',
              file=sys.stderr, flush=True)
        if kind == 'recorder':
            raise RuntimeError(f'the recorder stopped; see {stack.logs / "recorder.log"}')


def drain(sc: scn.Scenario, stack):
    """Let the recorder drain what is in flight (its status counts what it wrote), then stop. In real
    time the controller answers only the states it sees (it controls the present), so commands and
    estimates may be fewer than the steps: wait for the plant's own topics only."""
    from suspension_common import topics
    n = round(sc.duration * sc.rate)
    if sc.mode == 'realtime':
        stack.wait_recorded(n, (topics.STATE, topics.TRUTH), 15.0)
    else:
        stack.wait_recorded(n, (topics.STATE, topics.TRUTH, topics.COMMAND), 15.0)
        stack.wait_recorded(-(-n // sc.estimates_every()), (topics.ESTIMATES,), 15.0)   # steps 0, every, ...
    stack.spin_until(lambda: stack.counter(': plant', 'step') >= n, 2.0)     # its final status, for timings


def _prepare_summary():
    importlib.import_module('suspension_bringup.analysis')
    from .bagio import typestore
    typestore()


def watch(sc: scn.Scenario, stack, plant, meter, check_stop, t0: float | None, placement=None):
    """Spin the watcher until the plant exits: the nodes' exits reported, a progress line every second
    (``t0``: the run's start; None: quiet); ``placement``: re-placed from the CPU measured (real time)."""
    reported, analysis = set(), None
    next_print = time.monotonic() + 1.0
    while plant.poll() is None:
        # Messages end the wait at once while the plant steps; after its last step none come, and this bound
        # is how late its exit is seen (0.1 s cost a run.sh 0.05-0.1 s).
        stack.spin(0.02)
        check_stop()
        meter.sample(stack.procs)
        if analysis is None and stack.first_clock:
            # The summary's imports (scipy.signal: 1.6 s on a slow machine) and the bag's type store (0.2-0.4 s:
            # rosbags builds the message classes) while the plant steps, on this process's CPU (the observers'),
            # rather than after the last step.
            analysis = threading.Thread(target=_prepare_summary, daemon=True)
            analysis.start()
        if placement is not None and stack.first_clock:
            placement.sample(stack.procs, meter.cpu, time.monotonic())
        check_nodes(stack, reported)
        if t0 is not None and time.monotonic() >= next_print:
            next_print += 1.0
            print(progress_line(sc, stack, time.monotonic() - t0), flush=True)


def make_placement(sc: scn.Scenario, pin: str, cpus: dict, prefix) -> Placement | None:
    """Real time with --pin auto (and no node under a prefix): the loop's placement follows the CPU it is
    measured to take (placement.py); else None."""
    if sc.mode == 'realtime' and pin == 'auto' and cpus.get('plant') and not prefix:
        return Placement(cpus, lambda text: print(text, flush=True))
    return None


def online_env(out: Path, pin: str, prio: dict) -> tuple[dict, dict]:
    """The nodes' CPUs (node_cpus) and environment; this process pinned with the observers."""
    cpus = node_cpus(pin)
    if cpus.get('recorder'):
        # This process watches the stack (diagnostics, estimates, clock: hundreds of messages a second in
        # lockstep): an observer too. Unpinned, the scheduler moved it onto the loop's CPU whenever the
        # observers' CPU was busy (a live view with a client: lockstep 5.3x -> 3.9x); pinned, it never is.
        os.sched_setaffinity(0, cpus['recorder'])
    # Each node's environment names its run (a forked node's /proc environ is the fork server's, though:
    # the run's node pids are in logs/<node>.pid).
    env = dict(os.environ, SUSPENSION_RUN_DIR=str(out.resolve()))
    if prio:
        env['SUSPENSION_LOCK_MEMORY'] = '1'
    return cpus, env


def run_online(sc: scn.Scenario, out: Path, params_file: Path, quiet=False, pin='auto', namespace='',
               prefix=None, sched=({}, 'SCHED_OTHER (no real-time scheduling requested)'), view=None) -> dict:
    """``sched``: ({kind: SCHED_FIFO priority}, its description) from sched_plan; ``view``: the live view
    node's parameters (host, port), None: no live view."""
    from suspension_common.node_main import StopRequest

    from .stack import Stack
    (prio, sched_text), (cpus, env) = sched, online_env(out, pin, sched[0])
    meter, interrupted, t0, plant_done = Meter(), False, time.monotonic(), None
    prev = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM))
    stop = StopRequest().install()

    def check_stop():       # Ctrl-C (or SIGTERM) ends the run between two spins
        if stop:
            raise KeyboardInterrupt
    stack = Stack(out, env, namespace, params_file, cpus, prefix=prefix, fifo={k: prio[k] for k in NODES if k in prio})
    placement = make_placement(sc, pin, cpus, prefix)
    try:
        params = {'plant': {'stepping_priority': prio['plant_stepping']}} if prio else {}
        if view is not None:
            params['live_view'] = view
        plant = stack.start(params, on_wait=check_stop)
        meter.plant_started(stack.procs)
        watch(sc, stack, plant, meter, check_stop, None if quiet else t0, placement)
        plant_done = time.time()
        drain(sc, stack)
        meter.sample(stack.procs)
    except KeyboardInterrupt:
        interrupted = True
        print('\n[run] interrupted: stopping the nodes; the bag is closed and summarised', file=sys.stderr)
    finally:
        codes = stack.close()
        ended = time.time()
        signal.signal(signal.SIGINT, prev[0])
        signal.signal(signal.SIGTERM, prev[1])
    if not (out / 'bag' / 'metadata.yaml').exists():
        raise RuntimeError(f'no bag was written; see {stack.logs}')
    invoked = float(os.environ.get('SUSPENSION_INVOKED_AT', time.time() - (time.monotonic() - t0)))
    return make_summary(sc, out, sc.mode, time.monotonic() - t0, {
        **timings(sc, stack, invoked, plant_done or ended, ended, sched_text), 'namespace': stack.ns,
        'interrupted': interrupted, 'exit_codes': codes, 'rss_kib': meter.rss, 'cpu_s': meter.cpu,
        'cpu_s_at_plant_start': meter.cpu_start,
        'cpus': {k: sorted(v) if v else 'any' for k, v in (placement.cpus if placement else cpus).items()},
        'placement': placement.moves if placement is not None else []})


def parse_prefixes(items) -> dict | None:
    """{kind: command prefix} from --prefix KIND=COMMAND items; None if one is malformed."""
    out = {}
    for item in items:
        kind, sep, cmd = item.partition('=')
        if not sep or kind not in NODES or not cmd.split():
            return None
        out[kind] = shlex.split(cmd)
    return out


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='run_scenario.sh', description=__doc__.splitlines()[0])
    ap.add_argument('scenario', help='shipped scenario name or YAML file')
    ap.add_argument('--law')
    ap.add_argument('--regressor')
    ap.add_argument('--out', type=Path, help='output directory (must not exist)')
    ap.add_argument('--offline', action='store_true', help='in-process closed loop, no ROS graph')
    ap.add_argument('--realtime', action='store_true', help='plant on the wall clock instead of lockstep')
    ap.add_argument('--duration', type=float, help='override the simulated duration [s]')
    ap.add_argument('--quiet', action='store_true', help='no progress lines')
    ap.add_argument('--prefix', action='append', default=[], metavar='KIND=COMMAND',
                    help='start the node KIND (plant, controller, road, monitor, recorder) under COMMAND, e.g. '
                    '--prefix "controller=ip netns exec car1_ecu" (repeatable)')
    ap.add_argument('--namespace', default='', help='run the whole stack under this namespace (e.g. car1: '
                    '/car1/halfcar/state, ...), so that several stacks can share one ROS domain')
    ap.add_argument('--pin', choices=('auto', 'split', 'off'), default='auto',
                    help='CPU affinity: auto (2+ CPUs) puts plant and controller on one CPU and the road, '
                         'monitor and recorder on the others; split puts the plant alone on the first CPU; '
                         'off leaves it to the scheduler')
    ap.add_argument('--sched', choices=('auto', 'fifo', 'other'), default='auto',
                    help='with --realtime: SCHED_FIFO priorities for the nodes (auto: where permitted, else a '
                         'warning; fifo: an error if not permitted; other: never)')
    ap.add_argument('--priorities', default='', metavar='KIND=N,...',
                    help='SCHED_FIFO priorities (1-99) instead of ' +
                         ', '.join(f'{k}={v}' for k, v in rt.PRIORITIES.items()))
    ap.add_argument('--view', action='store_true', help='watch the run live in Foxglove: the live view on '
                    'ws://127.0.0.1:8765 (--view-port, --view-host; see the README before using another host)')
    ap.add_argument('--view-port', type=int, default=8765, help='the live view\'s port')
    ap.add_argument('--view-host', default='127.0.0.1', help='the live view\'s address (127.0.0.1: this host only)')
    return ap


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        sc = scn.load(args.scenario).with_overrides(law=args.law, regressor=args.regressor, duration=args.duration,
                                                    mode='realtime' if args.realtime else None)
    except scn.ScenarioError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return EXIT_BAD_INPUT
    prefix = parse_prefixes(args.prefix)
    if prefix is None:
        print(f'error: --prefix needs KIND=COMMAND with KIND one of plant, controller, road, monitor, recorder; '
              f'got {args.prefix}', file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.offline and args.realtime:
        print('error: --offline and --realtime exclude each other', file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        sched = sched_plan(sc, args.sched, args.priorities)
    except ValueError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return EXIT_BAD_INPUT
    out = args.out or default_out(sc, args.offline)
    if out.exists() and any(out.iterdir()):
        print(f'error: output directory {out} exists and is not empty', file=sys.stderr)
        return EXIT_BAD_INPUT
    out.mkdir(parents=True, exist_ok=True)
    params_file = write_inputs(sc, out, args.namespace)
    print(f'[run] {sc.name}: law {sc.law}, regressor {sc.regressor}, '
          f'{"offline" if args.offline else sc.mode}, {sc.duration:g} s at {sc.rate:g} Hz -> {out}', flush=True)
    try:
        s = run_offline(sc, out) if args.offline else \
            run_online(sc, out, params_file, args.quiet, args.pin, args.namespace, prefix, sched,
                       {'host': args.view_host, 'port': args.view_port} if args.view else None)
    except RuntimeError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 1
    print_summary(s)
    print(f'\nsummary: {out / "summary.json"}')
    bad = s.get('interrupted') or any(c not in (0, None) for k, c in s.get('exit_codes', {}).items())
    if s['steps'] < round(sc.duration * sc.rate) and not s.get('interrupted'):
        print(f'warning: {s["steps"]} ground-truth samples in the bag, {round(sc.duration * sc.rate)} steps run',
              file=sys.stderr)
        bad = True
    if not math.isfinite(s['rms']['heave_m']):
        bad = True
    return 130 if s.get('interrupted') else (1 if bad else 0)


if __name__ == '__main__':
    sys.exit(main())
