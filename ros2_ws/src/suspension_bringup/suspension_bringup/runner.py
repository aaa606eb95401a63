"""Run a scenario: every node as its own process (or --offline in-process), a bag, a summary.

    python -m suspension_bringup.runner SCENARIO [--law NAME] [--regressor NAME] [--out DIR]
                                        [--offline] [--realtime] [--duration S]

SCENARIO is a shipped name (bump, sine_sweep, bump_random, bump_noise, heavy_payload) or
a YAML file. The output directory gets: bag/ (rosbag2, MCAP), summary.json, scenario.yaml
(the scenario as run), params.yaml (the nodes' parameters, ROS format) and logs/.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import time
from pathlib import Path

import yaml

from . import scenario as scn
from .analysis import load_run, summary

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


def default_out(sc: scn.Scenario, offline: bool) -> Path:
    root = Path(os.environ.get('SUSPENSION_ROOT', '.')) / 'runs'
    stamp = time.strftime('%Y%m%d-%H%M%S')
    kind = 'offline' if offline else sc.mode
    return root / f'{sc.name}-{sc.law}-{sc.regressor}-{kind}-{stamp}'


def write_inputs(sc: scn.Scenario, out: Path):
    (out / 'scenario.yaml').write_text(sc.to_yaml())
    params = {node: {'ros__parameters': p} for node, p in sc.node_parameters().items()}
    (out / 'params.yaml').write_text(yaml.safe_dump(params, sort_keys=False))
    return out / 'params.yaml'


def make_summary(sc: scn.Scenario, out: Path, mode: str, wall: float, extra=None) -> dict:
    try:
        run = load_run(out / 'bag')
    except ValueError as exc:
        raise RuntimeError(f'{exc}: the plant did not run; see {out / "logs"}') from None
    p = sc.final_plant_params()
    m = sc.data.get('monitor', {})
    s = {'scenario': sc.name, 'law': sc.law, 'regressor': sc.regressor, 'mode': mode,
         'duration_s': sc.duration, 'wall_time_s': round(wall, 3), 'bag': str((out / 'bag').resolve()),
         'true': {'mass_kg': p.M, 'inertia_kgm2': p.I}}
    s.update(summary(run, m.get('deflection_limit', 0.1)))
    s.update(extra or {})
    (out / 'summary.json').write_text(json.dumps(s, indent=2) + '\n')
    return s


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
        run_closed_loop(spec, observer=bag.observe, keep=False)
    wall = time.perf_counter() - t0
    return make_summary(sc, out, 'offline', wall)


# --- online --------------------------------------------------------------------------------
def run_online(sc: scn.Scenario, out: Path, params_file: Path, quiet=False, pin='auto') -> dict:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from suspension_common import topics
    from suspension_common.launching import start_node, stop_nodes
    from suspension_common.node_main import StopRequest
    from suspension_msgs.msg import ParameterEstimates
    logs = out / 'logs'
    logs.mkdir()
    env = dict(os.environ)
    env.setdefault('ROS_DOMAIN_ID', '42')
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env['SUSPENSION_RUN_DIR'] = str(out.resolve())    # marks this run's node processes
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    procs = {}
    rss = {}                  # resident memory of each node [KiB]: 5 s after the start, and the last sample
    rss_last_at = [0.0]
    cpu = {}                  # CPU time of each node [s], the last reading while it ran
    cpu_start = {}            # ... and when the plant was started (the rest is start-up)
    crit, obs = cpu_plan(pin)
    interrupted = False
    t0 = time.monotonic()
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node('scenario_runner')
    latest = {}
    node.create_subscription(ParameterEstimates, topics.ESTIMATES, lambda m: latest.__setitem__('est', m),
                             topics.STREAM_QOS)

    def on_diag(msg):
        for st in msg.status:
            if st.name.startswith('bag_recorder'):
                latest['recorded'] = {kv.key: kv.value for kv in st.values}
    node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, on_diag, 10)
    prev = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM))
    stop = StopRequest().install()

    def spin(timeout):
        """One spin of the runner's node; Ctrl-C (or SIGTERM) ends the run between two spins."""
        rclpy.spin_once(node, timeout_sec=timeout)
        if stop:
            raise KeyboardInterrupt

    try:
        procs['recorder'] = start_node('recorder', {'output': str(out / 'bag')}, env, str(logs / 'recorder.log'),
                                       cpus=obs)
        deadline = time.monotonic() + 20
        while not (out / 'bag').exists() and time.monotonic() < deadline:
            if procs['recorder'].poll() is not None:
                raise RuntimeError('the recorder stopped at start; see ' + str(logs / 'recorder.log'))
            spin(0.05)
        for kind in ('monitor', 'controller', 'road'):
            procs[kind] = start_node(kind, {}, env, str(logs / f'{kind}.log'), params_file=str(params_file),
                                     cpus=crit if kind == 'controller' else obs)
        # The plant starts once the recorder hears the other nodes' publishers.
        wanted = [f'publishers {t}' for t in (topics.ROAD, topics.COMMAND, topics.ESTIMATES, topics.PERFORMANCE)]
        deadline = time.monotonic() + 60
        while not all(int(latest.get('recorded', {}).get(w, 0)) > 0 for w in wanted):
            if time.monotonic() > deadline:
                raise RuntimeError(f'the recorder did not see every node within 60 s: {latest.get("recorded")}')
            spin(0.05)
        procs['plant'] = start_node('plant', {'min_truth_subscribers': 2, 'min_state_subscribers': 2}, env,
                                    str(logs / 'plant.log'), params_file=str(params_file), cpus=crit)
        plant = procs['plant']
        cpu_start = {k: cpu_seconds(p.pid) for k, p in procs.items() if k != 'plant'}
        next_print = time.monotonic() + 1.0
        reported = set()
        rss_first_at = time.monotonic() + 5.0
        while plant.poll() is None:
            if rss_first_at and time.monotonic() >= rss_first_at:
                rss_first_at = None
                rss['after_5s'] = {k: rss_kib(p.pid) for k, p in procs.items()}
            if time.monotonic() >= rss_last_at[0]:
                rss_last_at[0] = time.monotonic() + 5.0
                rss['last'] = {k: rss_kib(p.pid) for k, p in procs.items()}
            spin(0.1)
            for kind, p in procs.items():
                c = cpu_seconds(p.pid) if p.poll() is None else None
                if c is not None:
                    cpu[kind] = c
                if kind == 'plant' or kind in reported or p.poll() is None:
                    continue
                reported.add(kind)
                # A dead controller is a fault the plant rides out passively (and counts);
                # without the recorder nothing of the run would be kept.
                print(f'[run] the {kind} node exited with code {p.returncode}; see {logs / (kind + ".log")}',
                      file=sys.stderr, flush=True)
                if kind == 'recorder':
                    raise RuntimeError(f'the recorder stopped; see {logs / "recorder.log"}')
            if not quiet and time.monotonic() >= next_print:
                next_print += 1.0
                est = latest.get('est')
                if est is not None:
                    t = est.header.stamp.sec + est.header.stamp.nanosec * 1e-9
                    print(f'[run] t = {t:6.2f} / {sc.duration:g} s   M_hat {est.mass_hat:8.1f} kg   '
                          f'I_hat {est.inertia_hat:7.1f} kg m^2   wall {time.monotonic() - t0:6.1f} s', flush=True)
                else:
                    print(f'[run] waiting for the nodes ... wall {time.monotonic() - t0:5.1f} s', flush=True)
        # Let the recorder drain what is in flight (its status on /diagnostics counts the
        # states, ground truth and commands written), then stop everyone.
        n = round(sc.duration * sc.rate)
        end = time.monotonic() + 15.0
        while time.monotonic() < end and min(int(latest.get('recorded', {}).get(t, -1))
                                             for t in (topics.STATE, topics.TRUTH, topics.COMMAND)) < n:
            spin(0.05)
        cpu.update({k: c for k, p in procs.items() if (c := cpu_seconds(p.pid)) is not None})
        end = time.monotonic() + 0.3
        while time.monotonic() < end:
            spin(0.05)
    except KeyboardInterrupt:
        interrupted = True
        print('\n[run] interrupted: stopping the nodes; the bag is closed and summarised', file=sys.stderr)
    finally:
        order = [k for k in ('plant', 'road', 'controller', 'monitor', 'recorder') if k in procs]
        codes = dict(zip(order, stop_nodes([procs[k] for k in order])))
        node.destroy_node()
        rclpy.try_shutdown()
        signal.signal(signal.SIGINT, prev[0])
        signal.signal(signal.SIGTERM, prev[1])
    wall = time.monotonic() - t0
    if not (out / 'bag' / 'metadata.yaml').exists():
        raise RuntimeError(f'no bag was written; see {logs}')
    return make_summary(sc, out, sc.mode, wall, {'interrupted': interrupted, 'exit_codes': codes,
                                                 'rss_kib': rss, 'cpu_s': cpu, 'cpu_s_at_plant_start': cpu_start,
                                                 'cpus': {'plant_controller': sorted(crit or []),
                                                          'observers': sorted(obs or [])}})


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='run_scenario.sh', description=__doc__.splitlines()[0])
    ap.add_argument('scenario', help='shipped scenario name or YAML file')
    ap.add_argument('--law')
    ap.add_argument('--regressor')
    ap.add_argument('--out', type=Path, help='output directory (must not exist)')
    ap.add_argument('--offline', action='store_true', help='in-process closed loop, no ROS graph')
    ap.add_argument('--realtime', action='store_true', help='plant on the wall clock instead of lockstep')
    ap.add_argument('--duration', type=float, help='override the simulated duration [s]')
    ap.add_argument('--quiet', action='store_true', help='no progress lines')
    ap.add_argument('--pin', choices=('auto', 'off'), default='auto',
                    help='CPU affinity: auto (2+ CPUs) puts plant and controller on one CPU and the road, '
                         'monitor and recorder on the others; off leaves it to the scheduler')
    args = ap.parse_args(argv)
    try:
        sc = scn.load(args.scenario).with_overrides(law=args.law, regressor=args.regressor, duration=args.duration,
                                                    mode='realtime' if args.realtime else None)
    except scn.ScenarioError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.offline and args.realtime:
        print('error: --offline and --realtime exclude each other', file=sys.stderr)
        return EXIT_BAD_INPUT
    out = args.out or default_out(sc, args.offline)
    if out.exists() and any(out.iterdir()):
        print(f'error: output directory {out} exists and is not empty', file=sys.stderr)
        return EXIT_BAD_INPUT
    out.mkdir(parents=True, exist_ok=True)
    params_file = write_inputs(sc, out)
    print(f'[run] {sc.name}: law {sc.law}, regressor {sc.regressor}, '
          f'{"offline" if args.offline else sc.mode}, {sc.duration:g} s at {sc.rate:g} Hz -> {out}', flush=True)
    try:
        s = run_offline(sc, out) if args.offline else run_online(sc, out, params_file, args.quiet, args.pin)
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
