"""What a soak (soak.py) measured, against its targets: the bags, the restarts, the estimates, memory, timing.

``analyse(segment)`` reads a segment's record (segment.json) and its bags; ``pair_run`` runs the intruder pair
(two short lockstep runs, with and without the intruders); ``report`` turns both into the table of targets.
"""
from __future__ import annotations

import math
import subprocess
import sys
import time
from pathlib import Path

TOL = 0.02              # M, I within 2 % once converged
SAME = 0.001            # the estimates' error with the intruders equals the one without within 0.1 % (points)
WALL = 1.2              # lockstep wall time with the intruders within 20 % of the run without
RSS_GROWTH = 0.10       # RSS flat within 10 % from minute 2 to the end
RSS_FROM = 120.0        # [s] of a process's life


def bag_steps(bags: list[str]) -> tuple[set, list[dict]]:
    """The plant steps in the ground truth of every bag (a bag whose recorder was killed: recovered first), and
    per bag what was read (or why it could not be)."""
    from suspension_common import topics

    from .bagio import read_messages
    from .recover import recover
    steps, info = set(), []
    for b in map(Path, bags):
        row = {'bag': b.name}
        try:
            if not (b / 'metadata.yaml').exists():
                fixed = b.with_name(b.name + '.recovered')
                if not fixed.exists():
                    recover(b, fixed)
                row['recovered'], b = True, fixed
            n = 0
            for _, _, m in read_messages(b, [topics.full(topics.TRUTH)]):
                steps.update(range(int(m.first_step), int(m.first_step) + int(m.count)))
                n += int(m.count)
            row.update(readable=True, truth_steps=n)
        except Exception as exc:        # an unreadable bag is a finding, not a crash of the report
            row.update(readable=False, error=f'{type(exc).__name__}: {exc}')
        info.append(row)
    return steps, info


SETTLE = 5.0            # [s] converged: within TOL for this long in a row


def estimate_errors(samples: list[dict], M: float, I: float) -> dict:
    """When M_hat and I_hat converged (from then on within TOL for SETTLE seconds in a row: a first pass through
    the band is not convergence), and their largest error after that."""
    ok = [abs(s['M'] / M - 1) < TOL and abs(s['I'] / I - 1) < TOL for s in samples]
    conv, start = None, None
    for s, good in zip(samples, ok):
        start = (s if start is None else start) if good else None
        if start is not None and s['t'] - start['t'] >= SETTLE:
            conv = start
            break
    if conv is None:
        return {'converged_at_s': None, 'max_err_M': math.nan, 'max_err_I': math.nan}
    after = [s for s in samples if s['t'] >= conv['t']]
    return {'converged_at_s': conv['t'], 'max_err_M': max(abs(s['M'] / M - 1) for s in after),
            'max_err_I': max(abs(s['I'] / I - 1) for s in after), 'last_M': after[-1]['M'], 'last_I': after[-1]['I']}


def per_minute(plant: list[dict], events: list[dict]) -> list[dict]:
    """Real time: commands on time over the steps of each wall minute, and whether a CPU hog ran in it."""
    out = []
    for m in range(int(max((p['t'] for p in plant), default=0) // 60) + 1):
        inside = [p for p in plant if m * 60 <= p['t'] < (m + 1) * 60 and 'step' in p]
        before = [p for p in plant if p['t'] < m * 60 and 'step' in p]
        if not inside:
            continue
        a, b = (before[-1] if before else {'step': 0, 'on_time_commands': 0}), inside[-1]
        steps = b['step'] - a['step']
        hog = any(e['kind'] == 'hog' and e['at'] < (m + 1) * 60 and e['at'] + e['length'] > m * 60 for e in events)
        on_time = b.get('on_time_commands', 0) - a.get('on_time_commands', 0)
        out.append({'minute': m + 1, 'steps': steps, 'hog': hog, 'on_time': on_time / steps if steps else None})
    return out


def rss_growth(rss: list[dict], log: list[dict]) -> dict:
    """Per process (label): its RSS from RSS_FROM after its start to its last sample, when it lived that long."""
    out = {}
    for label in sorted({k for s in rss for k in s if k != 't'}):
        t0 = _birth(label, log)
        pts = [(s['t'], s[label]) for s in rss if s.get(label)]
        base = next((v for t, v in pts if t >= t0 + RSS_FROM), None)
        if base is None or pts[-1][0] < t0 + RSS_FROM + 60:
            out[label] = {'kib_last': pts[-1][1] if pts else None, 'growth': None}
            continue
        out[label] = {'kib_at_2min': base, 'kib_last': pts[-1][1], 'growth': pts[-1][1] / base - 1}
    return out


def _birth(label: str, log: list[dict]) -> float:
    """When the process ``label`` ('controller' the first, 'controller.3' the third) started [s after t0]."""
    if '.' not in label:
        return 0.0
    kind, n = label.split('.')
    starts = [e['t'] for e in log if e['what'] == 'start' and e['arg'] == kind]
    return starts[int(n) - 2] if int(n) - 2 < len(starts) else 0.0


def analyse(seg: dict) -> dict:
    steps, bags = bag_steps(seg['bags'])
    taken = int(seg['final'].get('step', 0))
    kills = {k: sum(1 for e in seg['log'] if e['what'] == 'kill' and e['arg'] == k)
             for k in ('controller', 'monitor', 'recorder')}
    starts = {k: sum(1 for e in seg['log'] if e['what'] == 'start' and e['arg'] == k) for k in kills}
    errors = seg.get('plant_errors') or ['']
    return {'mode': seg['mode'], 'plant_exit': seg['plant_exit_before_stop'], 'plant_error': errors[-1],
            'steps': taken, 'missing_steps': len(set(range(taken)) - steps), 'bags': bags,
            'kills': kills, 'restarts': starts,
            'resumed': sum(1 for r in seg['restarts'] if r.get('resumed')),
            'controller_lost': int(seg['final'].get('controller_lost', 0)),
            'link_cuts': sum(1 for e in seg['log'] if e['what'] == 'link' and e['arg'] is False),
            'hog_spells': sum(1 for e in seg['events'] if e['kind'] == 'hog'),
            'intrusions': [i for i in seg['intruders']],
            'estimates': estimate_errors(seg['estimates'], seg['true']['M'], seg['true']['I']),
            'per_minute': per_minute(seg['plant'], seg['events']) if seg['mode'] == 'realtime' else [],
            'rss': rss_growth(seg['rss'], seg['log'])}


# --- the intruder pair -------------------------------------------------------------------------------------
def pair_run(out: Path, seed: int, intruders: bool | str, seconds: float = 20.0) -> dict:
    """One lockstep run of the soak's scenario for ``seconds`` of simulation, with both intruders publishing for 3 s
    from its first second on (``intruders`` True), or the same two processes publishing on a topic nobody reads
    ('decoy': their load without the intrusion), or none: its wall time of stepping and its estimates."""
    from halfcar_sim.messages import PLANT_STATUS

    from .analysis import load_run
    from .runner import node_cpus, write_inputs
    from .soak import soak_scenario
    from .stack import Stack
    sc = soak_scenario('lockstep', seconds, seed).with_overrides(duration=seconds)
    out.mkdir(parents=True, exist_ok=True)
    st = Stack(out, params_file=write_inputs(sc, out), cpus=node_cpus('auto'))     # placed as run_scenario.sh does
    procs = []
    try:
        plant = st.start()
        if intruders:
            st.spin_until(lambda: st.counter(': plant', 'step') >= 1000, 120)
            where = ['--topic', '/soak/decoy'] if intruders == 'decoy' else []
            procs = [subprocess.Popen([sys.executable, '-m', 'suspension_bringup.intruder', '--name', name, '--kind',
                                       kind, '--seconds', '3', *where], env=st.env, stdout=subprocess.DEVNULL)
                     for name, kind in (('halfcar_sim', 'far'), ('soak_intruder', 'plausible'))]
        st.wait_exit('plant', 600)
        st.wait_recorded(round(seconds * sc.rate))
        st.spin_until(lambda: st.typed(PLANT_STATUS).get('step', 0) >= round(seconds * sc.rate), 5)
        wall = st.typed(PLANT_STATUS).get('stepping_wall_s', math.nan)
        code = plant.poll()
    finally:
        for p in procs:
            p.wait(60)
        st.close()
    run = load_run(out / 'bag')
    p = sc.final_plant_params()
    return {'intruders': intruders, 'plant_exit': code, 'stepping_wall_s': wall, 'state': run.state,
            'err_M': abs(run.mass_hat[-1] / p.M - 1), 'err_I': abs(run.inertia_hat[-1] / p.I - 1)}


def pair(out: Path, seed: int, seconds: float = 10.0) -> dict:
    """Without, with, decoy, decoy, with, without the intruders (alternated: the machine's speed drifts within
    minutes; the decoy is the intruders' own load without the intrusion): the estimates' errors and states with
    and without, and the wall times of the two runs of each."""
    import numpy as np
    order = (False, True, 'decoy', 'decoy', True, False)
    runs = [pair_run(out / f'{i}-{ {False: "without", True: "with"}.get(w, w)}', seed, w, seconds)
            for i, w in enumerate(order)]
    pairs = ((runs[1], runs[0]), (runs[4], runs[5]))
    same = all(a['state'].shape == b['state'].shape and bool(np.array_equal(a['state'], b['state'])) for a, b in pairs)
    wall = {w: sum(r['stepping_wall_s'] for r in runs if r['intruders'] == w) for w in (False, True, 'decoy')}
    return {'runs': [{k: v for k, v in r.items() if k != 'state'} for r in runs], 'states_equal': same,
            'err_diff_M': max(abs(a['err_M'] - b['err_M']) for a, b in pairs),
            'err_diff_I': max(abs(a['err_I'] - b['err_I']) for a, b in pairs),
            'wall_with_s': wall[True], 'wall_without_s': wall[False], 'wall_decoy_s': wall['decoy'],
            'wall_ratio': wall[True] / wall[False], 'wall_ratio_decoy': wall[True] / wall['decoy']}


# --- the report ----------------------------------------------------------------------------------------------
def rows(segs: list[dict], pr: dict | None) -> list[tuple[str, str, str, bool | None]]:
    """(target, what was measured, segment, met: True / False / None for a figure without a target)."""
    out = []
    for a in segs:
        m = a['mode']
        out.append(('the plant steps until the segment ends', f'plant exit code before the stop: {a["plant_exit"]}'
                    + (f' ({a["plant_error"]})' if a['plant_error'] else ''), m, a['plant_exit'] is None))
        readable = all(b.get('readable') for b in a['bags'])
        out.append(('no plant step lost from the bags; every bag readable', f'{a["steps"]} steps, {a["missing_steps"]} '
                    f'missing; {len(a["bags"])} bags, {sum(1 for b in a["bags"] if b.get("recovered"))} recovered, '
                    f'{"all" if readable else "NOT all"} readable', m, a['missing_steps'] == 0 and readable))
        k, r = a['kills'], a['restarts']
        ok = k == r and a['resumed'] == k['controller'] and a['controller_lost'] >= k['controller']
        out.append(('every restart counted; the controller resumes the latched estimates',
                    f'killed/started: controller {k["controller"]}/{r["controller"]} (resumed {a["resumed"]}, plant '
                    f'counted controller_lost {a["controller_lost"]}), monitor {k["monitor"]}/{r["monitor"]}, recorder '
                    f'{k["recorder"]}/{r["recorder"]}; link cuts {a["link_cuts"]}, hog spells {a["hog_spells"]}, '
                    f'intrusions {len(a["intrusions"])}', m, ok))
        e = a['estimates']
        out.append((f'M and I within {100 * TOL:g} % of the truth once converged',
                    f'converged at {e["converged_at_s"]} s; worst after: M {100 * e["max_err_M"]:.3f} %, '
                    f'I {100 * e["max_err_I"]:.3f} %', m,
                    e['converged_at_s'] is not None and max(e['max_err_M'], e['max_err_I']) < TOL))
        grown = {k: v for k, v in a['rss'].items() if v.get('growth') is not None}
        out.append((f'RSS of every node flat within {100 * RSS_GROWTH:g} % from minute 2',
                    ', '.join(f'{k} {100 * v["growth"]:+.1f} %' for k, v in grown.items()) or
                    'no process lived 3 minutes (segment too short)', m,
                    all(v['growth'] <= RSS_GROWTH for v in grown.values()) if grown else None))
        if a['per_minute']:
            out.append(('real time: commands on time per minute (* a CPU hog ran)', ', '.join(
                f'{p["minute"]}{"*" if p["hog"] else ""}: {100 * p["on_time"]:.2f} %' for p in a['per_minute']
                if p['on_time'] is not None), m, None))
    if pr is not None:
        out.append(('no false state accepted: the estimates\' error with the intruders equals it without (0.1 %)',
                    f'M {100 * pr["err_diff_M"]:.4f} points, I {100 * pr["err_diff_I"]:.4f} points; states bit for '
                    f'bit {"equal" if pr["states_equal"] else "NOT equal"}', 'pair',
                    max(pr['err_diff_M'], pr['err_diff_I']) <= SAME))
        out.append((f'lockstep wall time with the intruders within {100 * (WALL - 1):g} % of the run without',
                    f'{pr["wall_with_s"]:.2f} s against {pr["wall_without_s"]:.2f} s (two runs each, alternated): '
                    f'{pr["wall_ratio"]:.3f}x', 'pair', pr['wall_ratio'] <= WALL))
        out.append(('same, against the two intruder processes publishing on a topic nobody reads (their CPU alone)',
                    f'{pr["wall_with_s"]:.2f} s against {pr["wall_decoy_s"]:.2f} s: {pr["wall_ratio_decoy"]:.3f}x',
                    'pair', None))
    return out


def report(segs: list[dict], pr: dict | None, header: str) -> str:
    lines = [header, '', '| target | measured | segment | met |', '|---|---|---|---|']
    for target, measured, seg, ok in rows(segs, pr):
        lines.append(f'| {target} | {measured} | {seg} | {"-" if ok is None else "yes" if ok else "**NO**"} |')
    return '\n'.join(lines) + '\n'


# The targets that are figures of speed or memory: the soak reports them (and its exit code counts them), but a test
# does not assert them (they depend on the machine; test_soak.py checks the others).
FIGURES = ('lockstep wall time', 'RSS of every node')


def all_met(segs: list[dict], pr: dict | None, figures: bool = True) -> bool:
    """Every target met (``figures`` False: leaving out the speed and memory figures, FIGURES)."""
    return all(ok is not False for target, _, _, ok in rows(segs, pr) if figures or not target.startswith(FIGURES))


def stamp() -> str:
    return time.strftime('%Y%m%d-%H%M%S')
