"""Suspension performance checks, eq. (5) road holding and eq. (8) suspension space (pure).

Fed one ground-truth sample at a time; keeps the running RMS of body motion, the peaks,
the counts of limit violations and the worst violation (time and value) of each check.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

OK, WARN, ERROR = 0, 1, 2   # the levels of diagnostic_msgs/DiagnosticStatus
LEVEL_NAMES = {OK: 'OK', WARN: 'WARN', ERROR: 'ERROR'}


@dataclass
class Worst:
    ratio: float = 0.0        # [1] largest |value| / limit so far
    value: float = 0.0        # signed value at that sample (SI)
    time: float = math.nan    # [s] when


DEFLECTION_LIMIT = 0.1      # [m] dy_max of eq. (8), the default of the node and of scenarios
WARN_FRACTION = 0.8         # WARN above this fraction of a limit
# The ground-truth fields the checks read (PlantTruthBlock arrays), in the order update_monitored takes them.
MONITORED = ('y_c', 'phi', 'heave_accel', 'pitch_accel', 'front_deflection', 'rear_deflection', 'front_tyre_load',
             'rear_tyre_load', 'front_static_load', 'rear_static_load', 'command_source', 'command_saturated',
             'command_measurement_rejected', 'front_tyre_contact', 'rear_tyre_contact')
AXLES = ('front', 'rear')


class PerformanceMonitor:
    """Road holding |Z| < F_static (eq. 5), suspension space |dy| <= dy_max (eq. 8), RMS, peaks."""

    def __init__(self, deflection_limit: float = DEFLECTION_LIMIT, warn_fraction: float = WARN_FRACTION):
        if not (math.isfinite(deflection_limit) and deflection_limit > 0.0):
            raise ValueError(f'deflection_limit must be > 0 m, got {deflection_limit!r}')
        if not (0.0 < warn_fraction < 1.0):
            raise ValueError(f'warn_fraction must lie in (0, 1), got {warn_fraction!r}')
        self.deflection_limit = float(deflection_limit)
        self.warn_fraction = float(warn_fraction)
        self.samples = 0
        self._sq = [0.0, 0.0, 0.0, 0.0]           # heave, pitch, heave accel, pitch accel
        self.violations = {'tyre_load_front': 0, 'tyre_load_rear': 0, 'deflection_front': 0, 'deflection_rear': 0}
        self.worst = {k: Worst() for k in self.violations}
        self.peak = {'heave': 0.0, 'pitch': 0.0, 'deflection_front': 0.0, 'deflection_rear': 0.0,
                     'tyre_load_ratio_front': 0.0, 'tyre_load_ratio_rear': 0.0}
        self.ratios = {'tyre_load_front': 0.0, 'tyre_load_rear': 0.0, 'deflection_front': 0.0, 'deflection_rear': 0.0}
        self.airborne_steps = {'front': 0, 'rear': 0}    # samples with the tyre off the road
        self.flights = {'front': 0, 'rear': 0}           # lift-offs
        self._in_air = {'front': False, 'rear': False}
        self._t_first = self._t_last = math.nan
        self.period_s: float | None = None              # [s] between two truth samples (the plant's step)
        self.fallback_steps = 0
        self.saturated_steps = 0
        self.rejected_measurements = 0
        self.last_fallback_time = math.nan

    def update(self, t: float, heave: float, pitch: float, heave_accel: float, pitch_accel: float,
               deflection_front: float, deflection_rear: float, tyre_load_front: float, tyre_load_rear: float,
               static_front: float, static_rear: float, fallback: bool = False, saturated: bool = False,
               rejected: bool = False, contact: tuple = (True, True)):
        """Check one ground-truth sample at time t [s] (SI units throughout); ``fallback``, ``saturated``,
        ``rejected``: the step ran passive, its command was saturated, its measurement was refused;
        ``contact``: (front, rear) the tyre is on the road (the truth's tyre contact flags)."""
        self.samples += 1
        if self.samples == 1:
            self._t_first = t
        self._t_last = t
        if not (contact[0] and contact[1]) or self._in_air['front'] or self._in_air['rear']:
            for axle, on in zip(AXLES, contact):
                if not on:
                    self.airborne_steps[axle] += 1
                    if not self._in_air[axle]:
                        self.flights[axle] += 1
                self._in_air[axle] = not on
        self.saturated_steps += bool(saturated)
        self.rejected_measurements += bool(rejected)
        for i, v in enumerate((heave, pitch, heave_accel, pitch_accel)):
            self._sq[i] += v * v
        self.peak['heave'] = max(self.peak['heave'], abs(heave))
        self.peak['pitch'] = max(self.peak['pitch'], abs(pitch))
        checks = (('tyre_load_front', tyre_load_front, static_front, False),
                  ('tyre_load_rear', tyre_load_rear, static_rear, False),
                  ('deflection_front', deflection_front, self.deflection_limit, True),
                  ('deflection_rear', deflection_rear, self.deflection_limit, True))
        for name, value, limit, inclusive in checks:
            r = abs(value) / limit
            self.ratios[name] = r
            violated = r > 1.0 if inclusive else r >= 1.0    # eq. (8) allows equality, eq. (5) does not
            if violated:
                self.violations[name] += 1
            w = self.worst[name]
            if r > w.ratio:
                w.ratio, w.value, w.time = r, value, t
        self.peak['deflection_front'] = max(self.peak['deflection_front'], abs(deflection_front))
        self.peak['deflection_rear'] = max(self.peak['deflection_rear'], abs(deflection_rear))
        self.peak['tyre_load_ratio_front'] = self.worst['tyre_load_front'].ratio
        self.peak['tyre_load_ratio_rear'] = self.worst['tyre_load_rear'].ratio
        if fallback:
            self.fallback_steps += 1
            self.last_fallback_time = t

    def update_monitored(self, t: float, values, fallback_source: int):
        """One ground-truth sample given as the MONITORED fields in their order (a row of a truth block,
        the monitor node's and the in-process bus's); ``fallback_source``: the command source of a
        passive step."""
        *checked, source, saturated, rejected, contact_f, contact_r = values
        self.update(t, *checked, fallback=source == fallback_source, saturated=saturated, rejected=rejected,
                    contact=(contact_f, contact_r))

    def airborne_s(self, axle: str) -> float:
        """Time [s] the tyre of ``axle`` was off the road: its samples times the sample period (``period_s``,
        the truth blocks' period, where the feeder set it; else the mean spacing of the samples received)."""
        if self.period_s is not None:
            return self.airborne_steps[axle] * self.period_s
        if self.samples < 2:
            return 0.0
        return self.airborne_steps[axle] * (self._t_last - self._t_first) / (self.samples - 1)

    def rms(self) -> dict:
        n = max(self.samples, 1)
        keys = ('heave', 'pitch', 'heave_accel', 'pitch_accel')
        return {k: math.sqrt(s / n) for k, s in zip(keys, self._sq)}

    def status(self, check: str) -> tuple[int, str]:
        """(level, message) of one check: 'road_holding', 'suspension_space' or 'actuation'."""
        if check == 'actuation':
            if self.fallback_steps:
                return ERROR, (f'{self.fallback_steps} passive fallback step(s): no command in time '
                               f'(last at t = {self.last_fallback_time:.3f} s)')
            if self.saturated_steps:
                return WARN, f'actuator force saturated in {self.saturated_steps} command(s)'
            return OK, 'commands fresh, no saturation'
        names = {'road_holding': ('tyre_load_front', 'tyre_load_rear'),
                 'suspension_space': ('deflection_front', 'deflection_rear')}[check]
        level, parts = OK, []
        for name in names:
            w = self.worst[name]
            if self.violations[name]:
                level = ERROR
                parts.append(f'{name} violated {self.violations[name]} time(s), worst {w.value:.4g} '
                             f'({w.ratio:.3f} of the limit) at t = {w.time:.3f} s')
            elif w.ratio > self.warn_fraction:
                level = max(level, WARN)
                parts.append(f'{name} reached {w.ratio:.3f} of the limit at t = {w.time:.3f} s')
        if check == 'road_holding':
            parts += [f'{axle} tyre off the road {self.airborne_s(axle):.3f} s in {self.flights[axle]} flight(s)'
                      for axle in AXLES if self.flights[axle]]
        if not parts:
            parts.append('within limits (peak ratios ' + ', '.join(f'{self.worst[n].ratio:.3f}' for n in names) + ')')
        return level, '; '.join(parts)


def estimation_status(heave_excited: bool, pitch_excited: bool, mass_hat: float, inertia_hat: float) -> tuple[int, str]:
    """Level and text of the estimation check from the controller's last estimates.

    A channel the road does not excite holds its estimate: that value is the last one learnt,
    not a converged one, and the status says so (WARN) instead of reporting convergence.
    """
    quiet = [name for name, ok in (('heave', heave_excited), ('pitch', pitch_excited)) if not ok]
    values = f'M_hat {mass_hat:.1f} kg, I_hat {inertia_hat:.1f} kg m^2'
    if quiet:
        return WARN, f'not excited ({", ".join(quiet)}): estimates held, not converged; {values}'
    return OK, f'excited: {values}'
