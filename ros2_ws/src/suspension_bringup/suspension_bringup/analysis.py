"""Metrics of a run, computed from its bag (pure): online and offline runs use the same code."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from adaptive_suspension_controller.controller import NOT_ESTIMATING
from halfcar_sim.messages import PLANT_STATUS
from halfcar_sim.plant import PlantOutputs
from halfcar_sim.sources import COMMAND_FALLBACK
from suspension_common import topic_names as tn
from suspension_common.blocks import STATE_FIELDS, rows
from suspension_common.timegrid import stamp_to_ns
from suspension_common.vehicle import PHI, Y_C, deflections

from .bagio import namespace_of, read_messages
from .iso2631 import weight, weighted_rms


@dataclass
class RunData:
    t: np.ndarray            # [s] truth stamps
    state: np.ndarray        # (n, 8) true states
    accel: np.ndarray        # (n, 2) heave [m/s^2], pitch [rad/s^2]
    deflection: np.ndarray   # (n, 2) [m]
    tyre_load: np.ndarray    # (n, 2) [N]
    static_load: np.ndarray  # (n, 2) [N]
    u: np.ndarray            # (n, 2) applied [N]
    source: np.ndarray       # (n,) command source
    est_t: np.ndarray        # [s]
    mass_hat: np.ndarray     # [kg]
    inertia_hat: np.ndarray  # [kg m^2]
    law: str
    regressor: str
    saturated: int
    plant_counters: dict     # the plant's counters from its last status on /diagnostics ({} if none)
    # The truth's component forces (n, 6) [N], FORCES' order (NaN in bags older than the components), and
    # the estimates' theta1_hat, theta2_hat (m, 2) and weights w1_hat, w2_hat (m, n_w): the learned forces.
    forces: np.ndarray | None = None
    est_theta: np.ndarray | None = None
    est_w1: np.ndarray | None = None
    est_w2: np.ndarray | None = None


def from_loop(result, law: str, regressor: str) -> RunData:
    """The RunData of an in-process closed loop (closedloop.LoopResult kept with keep=True), without a bag:
    the sweeps use it (the same numbers as the bag of the same run: test_scorecard.py)."""
    n = len(result.t)
    o = result.outputs
    mass, inertia = result.mass_hat, result.inertia_hat
    return RunData(result.t, result.x, o[:, 0:2], o[:, 2:4], o[:, 6:8], np.tile(result.static_loads, (n, 1)),
                   result.u, np.zeros(n, dtype=int), result.t, mass, inertia, law, regressor,
                   int(np.sum(result.saturated)), {}, o[:, [PlantOutputs._fields.index(f) for f in FORCES]],
                   result.theta, result.w1, result.w2)


ANALYSED = STATE_FIELDS[:8] + ('heave_accel', 'pitch_accel', 'front_deflection', 'rear_deflection', 'front_tyre_load',
                                'rear_tyre_load', 'front_static_load', 'rear_static_load', 'u1_applied', 'u2_applied',
                                'command_source')      # the ground truth a RunData holds, in its column order
# The component forces of the truth, in RunData.forces' column order (named as in PlantOutputs and the truth).
FORCES = ('front_spring_force', 'rear_spring_force', 'front_damper_force', 'rear_damper_force',
          'front_bump_stop_force', 'rear_bump_stop_force')


def load_run_tables(parquet_dir: str | Path, ns: str = '') -> RunData:
    """The run from the Parquet tables of ``export.sh`` (one per topic), as ``load_run`` reads the bag
    (the plant's counters are not in them: {}). The ground truth: the table of the block topic (one row
    per step), or of the per-step topic of earlier bags (``state/y_c`` ... for the state)."""
    from .export import file_stem, read_table
    d = Path(parquet_dir)

    def table(name):
        path = d / f'{file_stem(tn.full(name, ns))}.parquet'
        return read_table(path) if path.exists() else {}
    tr, es, cmd = table(tn.TRUTH), table(tn.ESTIMATES), table(tn.COMMAND)
    cols = ANALYSED
    if not tr:
        tr = table(tn.TRUTH_PER_STEP)
        cols = tuple(f'state/{c}' for c in ANALYSED[:8]) + ANALYSED[8:]
    if not tr:
        raise ValueError(f'{d}: no ground-truth table')
    order = np.argsort(tr['__time'], kind='stable')
    a = np.column_stack([np.asarray(tr[c], dtype=float) for c in cols])[order]
    nan = np.full(len(order), np.nan)
    forces = np.column_stack([np.asarray(tr.get(c, nan), dtype=float) for c in FORCES])[order]
    e_t = np.asarray(es.get('__time', []), dtype=float)
    eo = np.argsort(e_t, kind='stable')
    law = es['law'][-1] if es else ''
    regressor = es['regressor'][-1] if es else ''
    return RunData(np.asarray(tr['__time'], dtype=float)[order], a[:, 0:8], a[:, 8:10], a[:, 10:12], a[:, 12:14],
                   a[:, 14:16], a[:, 16:18], a[:, 18].astype(int), e_t[eo],
                   np.asarray(es.get('mass_hat', []), dtype=float)[eo],
                   np.asarray(es.get('inertia_hat', []), dtype=float)[eo], law, regressor,
                   int(sum(tr['command_saturated'] if 'command_saturated' in tr else cmd.get('saturated', []))),
                   {}, forces)


def _truth_rows(m, per_step: bool) -> list[tuple]:
    """(t [s], *ANALYSED, *FORCES, command_saturated) of each step in a ground-truth message: a PlantTruthBlock
    or a PlantTruth."""
    if not per_step:
        return [(ns * 1e-9, *vals) for _, ns, *vals in rows(m, ANALYSED + FORCES + ('command_saturated',))]
    s = m.state
    return [(stamp_to_ns(m.header.stamp) * 1e-9, *(getattr(s, f) for f in ANALYSED[:8]),
             *(getattr(m, f) for f in ANALYSED[8:]), *(getattr(m, f, math.nan) for f in FORCES),
             bool(getattr(m, 'command_saturated', False)))]


def load_run(bag: str | Path) -> RunData:
    """The run in a bag: the stack's topics in whatever namespace the bag's ground truth is (blocks, or the
    per-step PlantTruth of earlier bags). Saturated commands are those the plant applied, as the truth flags them
    (``command_saturated``: what the monitor counts, and the in-process loop), not the commands published (a
    command that came after its step had gone passive was published, never applied); the 10,000 command
    messages of a 10 s run are not read (0.15 s of the summary)."""
    truth, est = [], []
    law = regressor = ''
    counters, names = {}, []

    def pick(connections):      # the stack's topics in the bag's namespace (the bag opened once)
        ns = namespace_of(connections)
        names[:] = [tn.full(t, ns) for t in (tn.DIAGNOSTICS, tn.TRUTH, tn.ESTIMATES, tn.TRUTH_PER_STEP)]
        return names
    for topic, _, m in read_messages(bag, pick):
        diag, truth_t, est_t, truth_step_t = names[:4]
        if topic == diag:
            for st in m.status:
                if PLANT_STATUS.matches(st.name):      # the plant's counters: its integer fields
                    counters = {k: v for k, v in PLANT_STATUS.decode((kv.key, kv.value) for kv in st.values).items()
                                if PLANT_STATUS.type_of(k) is int}
            continue
        if topic in (truth_t, truth_step_t):
            truth.extend(_truth_rows(m, topic == truth_step_t))
        elif topic == est_t:
            est.append((stamp_to_ns(m.header.stamp) * 1e-9, m.mass_hat, m.inertia_hat, m.theta1_hat, m.theta2_hat,
                        tuple(m.w1_hat), tuple(m.w2_hat)))
            law, regressor = m.law, m.regressor
    if not truth:
        raise ValueError(f'{bag}: no ground truth ({names[1] if names else tn.TRUTH}) in the bag')
    a = np.array(sorted(truth))
    est.sort(key=lambda r: r[0])
    e = np.array([r[:5] for r in est]) if est else np.zeros((0, 5))
    n_w = {len(r[5]) for r in est}
    w1, w2 = ((np.array([r[i] for r in est]) if len(n_w) == 1 else None) for i in (5, 6))   # one regressor
    return RunData(a[:, 0], a[:, 1:9], a[:, 9:11], a[:, 11:13], a[:, 13:15], a[:, 15:17], a[:, 17:19],
                   a[:, 19].astype(int), e[:, 0], e[:, 1], e[:, 2], law, regressor, int(np.sum(a[:, 26])), counters,
                   a[:, 20:26], e[:, 3:5], w1, w2)


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else 0.0


def power_share_above(x, fs: float, f_cut: float = 100.0) -> float:
    """The share of the power of x (its mean removed) at frequencies above f_cut [Hz]: a force that
    chatters at the control rate has much of its power near Nyquist (fs/2)."""
    x = np.asarray(x, dtype=float) - np.mean(x)
    if len(x) < 4 or not np.any(x):
        return 0.0
    p = np.abs(np.fft.rfft(x)) ** 2
    f = np.fft.rfftfreq(len(x), 1.0 / fs)
    return float(p[f > f_cut].sum() / p.sum())


def airborne_s(run: RunData, fs: float) -> tuple[float, float]:
    """Time [s] each tyre (front, rear) carried nothing: Z >= F_static, the truth's contact flag false."""
    off = np.sum(run.tyre_load >= run.static_load, axis=0)
    return float(off[0] / fs), float(off[1] / fs)


def approximation_error(run: RunData, regressor, a: float, b: float) -> dict | None:
    """epsilon of Lemma 1 as the run shows it: the lumped suspension force the estimates say,
    w_hat' phi(x) / theta_hat (the newest estimates at or before each step, phi of the true state), less
    the true one from the truth's component forces, -(F_f + F_r) in heave [N] and -(a F_f - b F_r)
    in pitch [N m], F = spring + damper + bump stop of an axle. RMS and peak over the whole run and over
    its second half, beside the true force's RMS over the same span, and their ratios. None without
    component forces or weights of this regressor (older bags, Parquet tables, a law that does not estimate)."""
    if (run.forces is None or run.est_w1 is None or run.est_theta is None or not len(run.est_t)
            or not np.all(np.isfinite(run.forces)) or run.law in NOT_ESTIMATING):
        return None
    if run.est_w2 is None or run.est_w1.shape[1] != regressor.size or run.est_w2.shape[1] != regressor.size:
        return None         # weights of another regressor than the one given
    f = run.forces
    ff, fr = f[:, 0] + f[:, 2] + f[:, 4], f[:, 1] + f[:, 3] + f[:, 5]
    true = (-(ff + fr), -(a * ff - b * fr))
    k = np.searchsorted(run.est_t, run.t + 1e-9, side='right') - 1       # the newest estimates at each step
    sel = k >= 0
    if not np.any(sel):
        return None
    phi = [regressor(x) for x in run.state[sel]]
    out = {}
    for ch, (name, unit) in enumerate((('heave', 'N'), ('pitch', 'Nm'))):
        w = (run.est_w1, run.est_w2)[ch][k[sel]]
        learned = np.einsum('ij,ij->i', w, np.array([p[ch] for p in phi])) / run.est_theta[k[sel], ch]
        err = learned - true[ch][sel]
        half = run.t[sel] >= 0.5 * run.t[-1]
        t_all, t_half = _rms(true[ch][sel]), _rms(true[ch][sel][half])
        out[name] = {f'rms_{unit}': _rms(err), f'peak_{unit}': float(np.max(np.abs(err))),
                     f'rms_second_half_{unit}': _rms(err[half]),
                     f'peak_second_half_{unit}': float(np.max(np.abs(err[half]))) if np.any(half) else 0.0,
                     f'true_rms_{unit}': t_all, f'true_rms_second_half_{unit}': t_half,
                     'rms_ratio': _rms(err) / t_all if t_all > 0 else None,
                     'rms_ratio_second_half': _rms(err[half]) / t_half if t_half > 0 else None}
    return out


def summary(run: RunData, deflection_limit: float = 0.1) -> dict:
    """The metrics of summary.json (SI units) from a run's data."""
    fs = 1.0 / float(np.median(np.diff(run.t))) if len(run.t) > 1 else 1000.0
    ratio = np.abs(run.tyre_load) / run.static_load
    absdy = np.abs(run.deflection)
    return {
        'final_estimates': {'mass_kg': float(run.mass_hat[-1]) if len(run.mass_hat) else None,
                            'inertia_kgm2': float(run.inertia_hat[-1]) if len(run.inertia_hat) else None},
        'rms': {'heave_m': _rms(run.state[:, Y_C]), 'pitch_rad': _rms(run.state[:, PHI]),
                'heave_accel_mps2': _rms(run.accel[:, 0]), 'pitch_accel_radps2': _rms(run.accel[:, 1]),
                'heave_accel_wk_mps2': weighted_rms(run.accel[:, 0], fs, 'Wk'),
                'pitch_accel_we_radps2': weighted_rms(run.accel[:, 1], fs, 'We')},
        'peak': {'heave_m': float(np.max(np.abs(run.state[:, Y_C]))),
                 'pitch_rad': float(np.max(np.abs(run.state[:, PHI]))),
                 'tyre_load_ratio_front': float(ratio[:, 0].max()), 'tyre_load_ratio_rear': float(ratio[:, 1].max()),
                 'deflection_front_m': float(absdy[:, 0].max()), 'deflection_rear_m': float(absdy[:, 1].max()),
                 'u1_N': float(np.max(np.abs(run.u[:, 0]))), 'u2_N': float(np.max(np.abs(run.u[:, 1])))},
        # chattering: the share of each actuator force's power above 100 Hz
        'force_power_above_100hz': {'u1': power_share_above(run.u[:, 0], fs), 'u2': power_share_above(run.u[:, 1], fs)},
        'violations': {'tyre_load_front': int(np.sum(ratio[:, 0] >= 1.0)),
                       'tyre_load_rear': int(np.sum(ratio[:, 1] >= 1.0)),
                       'deflection_front': int(np.sum(absdy[:, 0] > deflection_limit)),
                       'deflection_rear': int(np.sum(absdy[:, 1] > deflection_limit))},
        # the tyre off the road (Z >= F_static: the truth's tyre contact flag false) [s]
        'airborne_s': dict(zip(('front', 'rear'), airborne_s(run, fs))),
        'fallback_steps': int(np.sum(run.source == COMMAND_FALLBACK)),
        'saturated_commands': run.saturated,
        'steps': int(len(run.t)),
        'plant_counters': dict(run.plant_counters),
    }


# Laws whose estimates mean something (the rest hold theta(0)): the adaptive ones and lqr_adaptive.


def vdv(x, fs: float) -> float:
    """Vibration dose value (ISO 2631-1 eq. (5)) of an already weighted signal [m/s^1.75 or rad/s^1.75]."""
    return float((np.sum(np.asarray(x, dtype=float) ** 4) / fs) ** 0.25) if len(x) else 0.0


def scorecard(run: RunData, deflection_limit: float, a: float, b: float, true_mass: float,
              true_inertia: float) -> dict:
    """The comparison metrics of a run (summary.json's ``scorecard``, a sweep's columns), SI units.

    Ride: ISO 2631-1 weighted RMS a_w (Wk heave, We pitch), VDV and crest factor (peak / RMS of the
    weighted signal). Road holding: the dynamic tyre load over the static one, peak and RMS, and the
    airborne time, with Z >= F_static (the total tyre force F_static - Z not positive: a one-sided tyre off
    the road, or the paper's linear tyre pulling the wheel down; the truth's tyre contact flag). Space: peak
    suspension travel over its limit.
    Actuation: RMS and peak force, mean power u_i * (deflection rate) summed over both actuators (net:
    positive is energy into the vehicle; and of the magnitudes). Estimation: final M_hat, I_hat error.
    """
    fs = 1.0 / float(np.median(np.diff(run.t))) if len(run.t) > 1 else 1000.0
    out = {}
    for name, col, w in (('heave', 0, 'Wk'), ('pitch', 1, 'We')):
        aw = weight(run.accel[:, col], fs, w)
        rms = _rms(aw)
        out[f'aw_{name}'] = rms
        out[f'vdv_{name}'] = vdv(aw, fs)
        out[f'crest_{name}'] = float(np.max(np.abs(aw)) / rms) if rms > 0 else 0.0
    ratio = np.abs(run.tyre_load) / run.static_load
    air = airborne_s(run, fs)
    for i, axle in enumerate(('front', 'rear')):
        out[f'tyre_ratio_peak_{axle}'] = float(ratio[:, i].max())
        out[f'tyre_ratio_rms_{axle}'] = _rms(ratio[:, i])
        out[f'airborne_s_{axle}'] = air[i]
        out[f'travel_over_limit_{axle}'] = float(np.max(np.abs(run.deflection[:, i])) / deflection_limit)
    _, _, rate_f, rate_r = deflections(run.state.T, a, b, np.sin, np.cos)      # eq. (7)
    p1, p2 = run.u[:, 0] * rate_f, run.u[:, 1] * rate_r
    out['force_rms_N'] = _rms(run.u)
    out['force_peak_N'] = float(np.max(np.abs(run.u))) if len(run.u) else 0.0
    out['power_mean_W'] = float(np.mean(p1 + p2))
    out['power_abs_mean_W'] = float(np.mean(np.abs(p1) + np.abs(p2)))
    estimating = run.law not in NOT_ESTIMATING and len(run.mass_hat)
    out['mass_error_pct'] = float(100 * (run.mass_hat[-1] / true_mass - 1)) if estimating else None
    out['inertia_error_pct'] = float(100 * (run.inertia_hat[-1] / true_inertia - 1)) if estimating else None
    return out
