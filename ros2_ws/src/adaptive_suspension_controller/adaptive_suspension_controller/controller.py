"""Both channels together: the half-car adaptive controller of the paper (pure, no ROS).

Heave uses (x1, x2, u_y) and theta1 = 1/M, pitch uses (x3, x4, u_phi) and theta2 = 1/I.
The lumped actions are split over the actuators by eq. (2),
u1 = (b u_y + u_phi)/(a + b), u2 = (a u_y - u_phi)/(a + b), then each is clipped to the
actuator force limit; the regressors see the lumped forces actually commanded after the
clip (u_y = u1 + u2, u_phi = a u1 - b u2).
"""
from __future__ import annotations

import collections
import dataclasses
import math
import random
from dataclasses import dataclass
from typing import NamedTuple, Sequence

from suspension_common import schema
from suspension_common.schema import group, spec
from suspension_common.vehicle import PHI, PHI_DOT, TABLE2, Y_C, Y_C_DOT

from .adaptive import BACKENDS, LAWS, AdaptiveChannel, ChannelGains
from .baselines import BASELINES, Baseline, BaselineGains
from .estimator import ESTIMATORS, AccelIV
from .regressors import REGRESSORS, NNBasis, make_regressor, z_covariance

# Tuned diagonal Gamma of each regressor, [heave, pitch], the last entry is theta's.
# Each entry is about 1/P_ii of the bump run at t = 1 s (P from eq. (13) with the gains
# below), with P_ii floored at 1e-6 for the cubic-spring features (their P_ii is 1e-12:
# practically unidentifiable, docs/paper-notes.md). One constant diagonal matrix per channel.
DEFAULT_GAMMA = {
    'piecewise': ((50.0, 50.0, 140.0, 140.0, 3.0e4, 1.0e6, 5.0e4, 1.0e6, 2.0e-6),
                  (33.0, 33.0, 50.0, 50.0, 2.0e4, 1.0e6, 1.7e4, 1.0e6, 4.3e-6)),
    'paper': ((25.0, 70.0, 3.0e4, 1.0e6, 6.0e4, 1.0e6, 1.8e-6),
              (17.0, 2.0e4, 1.0e6, 33.0, 2.5e4, 1.0e6, 4.3e-6)),
}
# The nn basis (dimensionless hats, one value for every feature): its Gamma entry of each feature, then theta's.
# A hundredth of the piecewise damper entries: with 48 weights the gradient term Gamma s Phi kicked the
# estimates by 10 % on rough roads (docs/estimation.md); the normalised leakage does the estimating.
NN_GAMMA = ((0.5, 2.0e-8), (0.33, 4.3e-8))
DEFAULT_SIGMA = 100.0
ESTIMATES_EVERY = 10        # publish the estimates every N states (node and scenarios)

# The probe's frequencies [Hz] (heave; pitch at PITCH_PROBE_RATIO times them): below the wheel
# hop, inside the band the regressor filters keep, none a multiple of another.
PROBE_FREQUENCIES = (0.7, 1.1, 1.7, 2.3, 2.9, 3.7)
PITCH_PROBE_RATIO = 1.13
# The scheduled probe (accel_iv): the relative standard deviation of theta_hat it aims at, estimated at each
# excitation check as sqrt(residual mean square * dt / information) / theta_hat; its scale's factor per check
# and the smallest scale it runs at.
PROBE_TARGET = 0.005      # the relative standard deviation aimed at: 2 sigma within 1 %, the strictest noisy target
PROBE_STEP = 1.15
PROBE_START = 0.05
# The settings proposed_iv was tuned with (docs/estimation.md), as a scenario's controller keys: the
# probe, slower regressor filters (2 Hz: the probe's band, less noise) and a 10 s memory, which
# the instrument needs; and the control law on states low-passed at 100 Hz, which keeps most of the
# fed-back sensor noise out of the forces. The shipped noisy scenarios and the estimation study use them.
IV_SETTINGS = {'probe_amplitude': [1500.0, 1500.0], 'control_filter': 0.0016, 'heave': {'filter_k': 0.08, 'l': 0.1},
               'pitch': {'filter_k': 0.08, 'l': 0.1}}

# Every law a controller can run: the adaptive ones of the paper (and proposed_iv), passive, and the
# baselines (baselines.py: skyhook, hybrid sky/groundhook, LQR, LQR on the adaptive estimates).
CONTROLLER_LAWS = LAWS + BASELINES
# The laws whose forces do not use the estimates (no scheduled probe for them; no estimate error in a scorecard).
NOT_ESTIMATING = ('passive', 'skyhook', 'hybrid', 'lqr')

# Measurements beyond these magnitudes are taken as sensor faults, not as states [SI].
DEFAULT_STATE_LIMITS = (1.0, 20.0, 1.0, 20.0, 1.0, 50.0, 1.0, 50.0)


@dataclass
class NodeSettings:
    """How the controller answers and publishes (a group of ``ControllerConfig``, its parameters unprefixed)."""

    estimates_every: int = spec(ESTIMATES_EVERY, description='publish ParameterEstimates every N states', min=1,
                                max=100000, read_only=False)
    # A fault for studies: the controller does not answer the states of steps first <= k < end, so the
    # plant's time-outs, passive steps and the way back are the same in process and over DDS.
    silent_steps: tuple = spec((0.0, 0.0), min=0.0, length=(2,), unit='steps', description='fault study: do not '
                               'answer the states of steps first <= k < end ([first, end]; [0, 0]: answer every '
                               'state)')


@dataclass
class EstimationSettings:
    """What the regression is told and given besides the state: the excitation gate, a known
    measurement delay and a known probe (a group of ``ControllerConfig``, its parameters unprefixed)."""

    # Excitation gate: every excitation_every steps each channel's excitation (AdaptiveChannel.excitation)
    # is compared with its minimum; below it the channel is "not excited" and its estimates are held
    # (P and Q still accumulate) until the next check. 0 disables the gate.
    excitation_every: int = spec(50, description='measure each channel\'s excitation every N states; below its '
                                 'minimum the channel\'s estimates are held (0: no gate)', min=0, max=100000)
    excitation_min: tuple = spec((1e-8, 1e-8), min=0.0, length=(2,), description='minimum excitation, heave '
                                 '[(m/s^2)^2 s] and pitch [(rad/s^2)^2 s]')
    # A known delay of the state measurement [steps]: the state measured at t_k is the state of
    # t_k - delay*dt, and the regression pairs each interval of measured states with the force
    # applied over that interval, delay steps before the force sensors' latest reading.
    measurement_delay: int = spec(0, description='known delay of the state measurement; the regression pairs '
                                  'each measured interval with the force applied over it', unit='steps', min=0,
                                  max=1000)
    # A known probe added to the lumped forces (u_y [N], u_phi [N m]): a multisine over
    # PROBE_FREQUENCIES (pitch at PITCH_PROBE_RATIO times them), RMS amplitude/sqrt(2), with
    # phases from probe_seed. The instrument of proposed_iv; extra excitation for any law.
    probe_amplitude: tuple = spec((0.0, 0.0), min=0.0, length=(2,), description='known multisine added to the '
                                  'lumped forces, heave [N] and pitch [N m] (RMS = value/sqrt(2)); the instrument '
                                  'of proposed_iv (0: none)')
    probe_seed: int = spec(0, description='seed of the probe\'s phases', min=0, max=2**31 - 1)
    # The scheduled probe of accel_iv (when probe_amplitude is 0 and sensor_sigma is told): the same multisine,
    # its scale between 0 and this amplitude following what the estimate lacks (Probe.schedule). Without a
    # sensor_sigma the residual is the model's error, which no probe reduces: no probe; nor for a law that does
    # not use the estimates (passive, skyhook, hybrid, lqr).
    probe_max: tuple = spec((1000.0, 1000.0), min=0.0, length=(2,), description='accel_iv: the largest amplitude '
                            'of the scheduled probe, heave [N] and pitch [N m] (0: none); it runs only while '
                            'the estimate lacks information')
    # The nn regressor's basis (regressors.NNBasis; parameters nn.*, the scenario's controller.nn).
    nn: NNBasis = group(NNBasis, 'nn.')
    # Who estimates W = [w; theta] (estimator.py): 'law' the control law's own adaptive law (the paper's,
    # eq. 12-15, as printed); 'accel_iv' the body accelerometer regression beside any control law; 'auto'
    # accel_iv when the first valid state carries accelerometer readings, except for the laws compared as
    # printed (AS_PRINTED), else law.
    estimator: str = spec('auto', choices=ESTIMATORS, description='who estimates M, I and the weights: law (the '
                          'control law\'s own), accel_iv (body accelerometers; any law) or auto (accel_iv when the '
                          'states carry accelerometer readings and the law is not one compared as printed)')
    estimator_memory: tuple = spec((0.1, 1.2), min=1e-6, max=1e4, length=(2,), unit='1/s', description='accel_iv: '
                                   'forgetting of its moments, [slow, fast]: slow (long memory, low variance) unless '
                                   'the residual says the body changed, then fast for a while')
    sensor_sigma: tuple = spec((0.0,) * 8, min=0.0, max=1e3, length=(8,), description='accel_iv: the standard '
                               'deviations of the state sensors\' white noise (and quantisation), the eight states in '
                               'the plant\'s order [SI]: the features\' noise it implies is compensated (0: none)')
    change_ratio: float = spec(2.0, min=1.0, max=1e6, description='accel_iv: a body change is seen when the '
                               'residual\'s mean square over 0.2 s exceeds this times its long-run level')


# The laws 'auto' leaves with their own estimator (the paper's comparison laws and proposed_iv: studied as
# printed); every other law (the default proposed_normalized, passive, the baselines) gets accel_iv when the
# states carry accelerometer readings.
AS_PRINTED = ('proposed', 'gradient', 'sigma_modification', 'e_modification', 'proposed_iv')


def default_gamma(regressor: str, nn: NNBasis | None = None) -> tuple:
    """The tuned diagonal Gamma of (heave, pitch) for a regressor; nn's is sized by its basis."""
    if regressor != 'nn':
        return DEFAULT_GAMMA[regressor]
    n = 2 * (nn if nn is not None else NNBasis()).per_axle
    return tuple(tuple([g] * n + [t]) for g, t in NN_GAMMA)


def _channel_default():
    # Empty Gamma: the tuned DEFAULT_GAMMA of the regressor (the node declares that one).
    return ChannelGains(sigma=DEFAULT_SIGMA, Gamma=[])


@dataclass
class ControllerConfig:
    """The controller's schema (suspension_common.schema): every field with a spec is a node parameter
    and a scenario key under ``controller``, with its unit, range and description written here once."""

    law: str = spec('proposed_normalized', choices=CONTROLLER_LAWS, what='laws',
                    description='control law: adaptive (the paper\'s and proposed_iv), passive or a baseline')
    regressor: str = spec('piecewise', description='NN regressor', choices=tuple(REGRESSORS), what='regressors')
    rate: float = spec(1000.0, description='control rate = plant step rate (dt = 1/rate)', unit='Hz', min=1.0,
                       max=100000.0)
    # The geometry known to the controller; a scenario gives it the plant's unless it sets its own.
    a: float = spec(TABLE2.a, description='centre of mass to front axle, as the controller knows it', unit='m',
                    min=0.1, max=5.0)
    b: float = spec(TABLE2.b, description='centre of mass to rear axle, as the controller knows it', unit='m',
                    min=0.1, max=5.0)
    theta1_0: float = spec(1.0 / 1200.0, description='theta1_hat(0) = 1/M_hat(0) (the paper\'s)', unit='1/kg',
                           min=1e-5, max=1e-1)
    theta2_0: float = spec(1.0 / 500.0, description='theta2_hat(0) = 1/I_hat(0) (the paper\'s)',
                           unit='1/(kg m^2)', min=1e-5, max=1e-1)
    mass_min: float = spec(500.0, description='lower projection bound of M_hat', unit='kg', min=1.0, max=1e5)
    mass_max: float = spec(5000.0, description='upper projection bound of M_hat', unit='kg', min=1.0, max=1e5)
    inertia_min: float = spec(100.0, description='lower projection bound of I_hat', unit='kg m^2', min=1.0, max=1e5)
    inertia_max: float = spec(5000.0, description='upper projection bound of I_hat', unit='kg m^2', min=1.0,
                              max=1e5)
    force_limit: float = spec(10000.0, description='actuator force saturation |u1|, |u2|', unit='N', min=1.0,
                              max=1e9)
    # Time constant [s] of a first-order low-pass on the measured states that the control law (not
    # the regression) uses: it keeps fed-back sensor noise out of the forces (0: none, the paper's).
    control_filter: float = spec(0.0, description='time constant of the low-pass on the states the control law '
                                 'uses (not the regression); 0: none', unit='s', min=0.0, max=1.0)
    estimation: EstimationSettings = group(EstimationSettings, '')
    node: NodeSettings = group(NodeSettings, '')
    # The baselines' gains (skyhook / groundhook dampers, hybrid share, LQR weights; baselines.py).
    baseline: BaselineGains = group(BaselineGains, '')
    heave: ChannelGains = group(_channel_default, 'heave.')
    pitch: ChannelGains = group(_channel_default, 'pitch.')
    state_limits: Sequence[float] = DEFAULT_STATE_LIMITS
    backend: str | None = None        # 'kernel' (numba) or 'numpy'; None: kernel when numba is in use

    @property
    def estimates_every(self) -> int:
        return self.node.estimates_every

    @property
    def nn(self) -> NNBasis:
        return self.estimation.nn

    @property
    def silent_steps(self) -> tuple:
        return self.node.silent_steps

    @property
    def mass_range(self) -> tuple[float, float]:
        return self.mass_min, self.mass_max

    @property
    def inertia_range(self) -> tuple[float, float]:
        return self.inertia_min, self.inertia_max

    def to_params(self) -> dict:
        """Every parameter under its node parameter name ('mass_min', 'heave.sigma', ...); an empty
        Gamma is written as the regressor's tuned one."""
        out = schema.to_flat(self)
        for idx, ch in enumerate(('heave', 'pitch')):
            out[f'{ch}.Gamma'] = [float(v) for v in (out[f'{ch}.Gamma'] or default_gamma(self.regressor, self.nn)[idx])]
        return out

    @classmethod
    def from_params(cls, p) -> 'ControllerConfig':
        """The inverse of ``to_params``: names it does not know are ignored, missing ones take the defaults
        (an absent Gamma stays empty: the controller then takes its regressor's tuned one)."""
        return schema.from_flat(cls, p)

    def validate(self):
        """Each parameter against its range and choices (the schema), then what relates several."""
        schema.check(self, 'controller ')
        for name, (lo, hi) in (('mass', self.mass_range), ('inertia', self.inertia_range)):
            if not lo < hi:
                raise ValueError(f'controller {name}_min must be below {name}_max, got {lo} and {hi}')
        first, end = self.silent_steps
        if not (first <= end and float(first).is_integer() and float(end).is_integer()):
            raise ValueError(f'controller silent_steps must be [first, end] in whole steps with first <= end, '
                             f'got {list(self.silent_steps)}')
        if self.backend is not None and self.backend not in BACKENDS:
            raise ValueError(f'backend {self.backend!r} is not valid; valid backends: {", ".join(BACKENDS)}')
        if self.law == 'proposed_iv' and not all(v > 0.0 for v in self.estimation.probe_amplitude):
            raise ValueError('law proposed_iv needs a probe: probe_amplitude > 0 for heave and pitch '
                             f'(its instrument), got {self.estimation.probe_amplitude!r}')
        if len(self.state_limits) != 8 or not all(v > 0 for v in self.state_limits):
            raise ValueError('controller state_limits needs 8 values > 0')


class Probe:
    """The known multisine added to the lumped forces: z(t_k) = s A/sqrt(n) sum_i sin(2 pi f_i t_k + phi_i)
    per channel (RMS s A/sqrt(2)); phases drawn from the seed, so a run is reproducible. The scale s is 1
    for a constant probe; a scheduled one (``schedule``) starts at 0 and follows what the estimator lacks."""

    def __init__(self, amplitude: Sequence[float], seed: int, dt: float, scheduled: bool = False):
        rng = random.Random(seed)
        n = len(PROBE_FREQUENCIES)
        self.channels = [(a / math.sqrt(n), [2.0 * math.pi * f * r * dt for f in PROBE_FREQUENCIES],
                          [rng.uniform(0.0, 2.0 * math.pi) for _ in range(n)])
                         for a, r in zip(amplitude, (1.0, PITCH_PROBE_RATIO))]
        self.scheduled = scheduled
        self.scale = [0.0, 0.0] if scheduled else [1.0, 1.0]

    def __call__(self, k: int) -> tuple[float, float]:
        """(z_y [N], z_phi [N m]) of step k."""
        return tuple(s * a * sum(math.sin(w * k + ph) for w, ph in zip(ws, phs)) if s else 0.0
                     for s, (a, ws, phs) in zip(self.scale, self.channels))

    def schedule(self, channel: int, rel_std: float):
        """One check of a scheduled probe: up by PROBE_STEP (from PROBE_START) while the estimate's relative
        standard deviation is above PROBE_TARGET, down by it below; off under PROBE_START, at most 1."""
        s = self.scale[channel]
        if rel_std > PROBE_TARGET:
            s = max(PROBE_START, s * PROBE_STEP)
        else:
            s = s / PROBE_STEP if s / PROBE_STEP >= PROBE_START else 0.0
        self.scale[channel] = min(1.0, s)


class ControlOutput(NamedTuple):
    u1: float            # [N]
    u2: float            # [N]
    u_y: float           # [N]
    u_phi: float         # [N m]
    s1: float            # [m/s]
    s2: float            # [rad/s]
    saturated: bool
    rejected: bool       # the measurement was refused (non-finite or absurd)


class SuspensionController:
    """Adaptive heave and pitch control of the half car, one ``step`` per measured state."""

    def __init__(self, config: ControllerConfig | None = None):
        c = config if config is not None else ControllerConfig()
        c.validate()
        # The gains as this controller uses them, in copies (the config given stays as it is): an
        # empty Gamma becomes the regressor's tuned one, the projection bounds follow the ranges.
        gamma_h, gamma_p = default_gamma(c.regressor, c.nn)
        c = dataclasses.replace(
            c,
            heave=dataclasses.replace(c.heave, Gamma=list(c.heave.Gamma) or list(gamma_h),
                                      theta_min=1.0 / c.mass_range[1], theta_max=1.0 / c.mass_range[0]),
            pitch=dataclasses.replace(c.pitch, Gamma=list(c.pitch.Gamma) or list(gamma_p),
                                      theta_min=1.0 / c.inertia_range[1], theta_max=1.0 / c.inertia_range[0]))
        self.config = c
        self.dt = 1.0 / c.rate
        self.regressor = make_regressor(c.regressor, c.a, c.b, c.nn)
        n = self.regressor.size
        # A baseline sets the forces itself; its channels only estimate (lqr_adaptive) or hold theta(0).
        self.baseline = Baseline(c.law, c.baseline, c.a, c.b) if c.law in BASELINES else None
        law = c.law if self.baseline is None else 'proposed_normalized' if c.law == 'lqr_adaptive' else 'passive'
        self.heave = AdaptiveChannel(law, n, c.heave, self.dt, [0.0] * n, c.theta1_0, 'heave', c.backend)
        self.pitch = AdaptiveChannel(law, n, c.pitch, self.dt, [0.0] * n, c.theta2_0, 'pitch', c.backend)
        self._limits = tuple(c.state_limits)
        self.rejected_count = 0
        self.saturated_count = 0
        self.steps = 0
        self.excitation = (0.0, 0.0)     # at the last check, heave and pitch
        # The lumped forces (u_y, u_phi) applied over the last measurement_delay + 1 steps, newest last.
        self._applied = collections.deque(maxlen=c.estimation.measurement_delay + 1)
        self._commands = collections.deque(maxlen=c.estimation.measurement_delay + 1)   # this controller's, alike
        # The accelerometer estimators (heave, pitch), None while the channels' own law estimates;
        # 'auto' decides at the first valid state (self._mode None until then).
        self.estimators = None
        self._mode = None if c.estimation.estimator == 'auto' else c.estimation.estimator
        self.excited = (False, False)
        est = c.estimation
        self.probe = Probe(est.probe_amplitude, est.probe_seed, self.dt) if any(est.probe_amplitude) else None
        if self._mode == 'accel_iv':
            self._start_estimators()
        # the control path's low-pass (exact first-order step) and its state, None until the first sample
        self._alpha_c = math.exp(-self.dt / c.control_filter) if c.control_filter > 0.0 else 0.0
        self._x_c = None

    def measurement_ok(self, x: Sequence[float]) -> bool:
        # abs(v) <= lim is False for NaN, and a finite limit refuses +-inf: no isfinite needed
        for v, lim in zip(x, self._limits):
            if not abs(v) <= lim:
                return False
        return True

    def step(self, x: Sequence[float], applied: Sequence[float] | None = None, ok: bool | None = None,
             accel: Sequence[float] | None = None) -> ControlOutput:
        """Adapt on the measured state x (eight values, SI) and return the command for it.

        ``applied`` = (u1, u2) [N], the forces the actuators really applied over the last
        step (their force sensors), when known: the regression then uses them instead of
        the forces this controller commanded, so a passive fallback, a refused command or
        the plant's own actuator limits do not corrupt P and Q.

        A non-finite or absurd measurement is neither used for control nor for adaptation:
        the command is zero force (passive) and the estimates stay as they were; the next
        valid sample starts a new regression interval. ``ok``: ``measurement_ok(x)`` when the caller
        has asked it already. ``accel`` = (heave [m/s^2], pitch [rad/s^2]), the body accelerometers'
        reading of this state, when there is one (the accel_iv estimator's rows).
        """
        self.steps += 1
        if not (self.measurement_ok(x) if ok is None else ok):
            self.rejected_count += 1
            self.forget_previous()
            return ControlOutput(0.0, 0.0, 0.0, 0.0, math.nan, math.nan, False, True)
        self._absorb_applied(applied)
        phi1, phi2 = self.regressor(x)      # tuples of floats: both backends take them as they are
        if self._mode is None:
            self._mode = 'accel_iv' if accel is not None and self.config.law not in AS_PRINTED else 'law'
            if self._mode == 'accel_iv':
                self._start_estimators()
        if self.estimators is not None:
            self._estimate(x, phi1, phi2, accel)
        every = self.config.estimation.excitation_every
        if every and self.steps % every == 1 % every:
            self._gate(every)
        s1 = self.heave.sliding(x[Y_C], x[Y_C_DOT])
        s2 = self.pitch.sliding(x[PHI], x[PHI_DOT])
        u_y, u_phi = self._channel_forces(x, phi1, phi2, s1, s2)
        if self.baseline is not None:
            c = self.config
            u1, u2 = self.baseline.forces(self._x_c if self._alpha_c else x, self.mass_hat, self.inertia_hat)
            u_y, u_phi = u1 + u2, c.a * u1 - c.b * u2
        return self._actuate(u_y, u_phi, float(s1), float(s2))

    @property
    def has_work(self) -> bool:
        """True while work off the control path is pending (``work``: a gain update of lqr_adaptive)."""
        return self.baseline is not None and self.baseline.has_work

    def work(self):
        """One share of the pending work (after the command of the step that needed it)."""
        self.baseline.work()

    def _channel_forces(self, x, phi1, phi2, s1, s2) -> tuple[float, float]:
        """(u_y, u_phi) of the channels' control law (eq. 11/25), on the low-passed states if so configured;
        the channels' own regression runs inside unless the accelerometer estimators have estimated."""
        h, p = self.heave, self.pitch
        ctl_h = ctl_p = None
        if self._alpha_c:
            a = self._alpha_c
            xc = self._x_c = list(x) if self._x_c is None else [a * v + (1.0 - a) * w for v, w in zip(self._x_c, x)]
            q1, q2 = self.regressor(xc)
            ctl_h = (h.sliding(xc[Y_C], xc[Y_C_DOT]), xc[Y_C_DOT], q1)
            ctl_p = (p.sliding(xc[PHI], xc[PHI_DOT]), xc[PHI_DOT], q2)
        if self.estimators is None:
            return h.step(s1, x[Y_C_DOT], phi1, ctl_h), p.step(s2, x[PHI_DOT], phi2, ctl_p)
        return h.control_only(s1, x[Y_C_DOT], phi1, ctl_h), p.control_only(s2, x[PHI_DOT], phi2, ctl_p)

    def _start_estimators(self):
        est = self.config.estimation
        self._sz = None
        if (self.probe is None and any(est.probe_max) and any(est.sensor_sigma)
                and self.config.law not in NOT_ESTIMATING):
            self.probe = Probe(est.probe_max, est.probe_seed, self.dt, scheduled=True)
        if any(est.sensor_sigma):
            S = z_covariance(est.sensor_sigma, self.config.a, self.config.b)
            self._sz = (S, tuple(max(math.sqrt(S[i, i]), 1e-12) for i in range(4)))
        self.estimators = tuple(AccelIV(ch, est.estimator_memory, est.change_ratio) for ch in (self.heave, self.pitch))

    @property
    def estimator(self) -> str:
        """Who estimates: 'law', 'accel_iv', or 'auto' until the first valid state decided."""
        return self._mode or 'auto'

    def forget_previous(self):
        """Break every regression chain (a rejected or missing state). The commands kept for the estimators'
        rows go too: their rows wait for delay + 1 commands again, so each pairs with its own interval."""
        self._commands.clear()
        self.heave.forget_previous()
        self.pitch.forget_previous()
        for e in self.estimators or ():
            e.forget_previous()

    def _estimate(self, x, phi1, phi2, accel):
        """The accelerometer rows of this state into both estimators (estimator.AccelIV): the force applied
        over the interval just measured (the sensors' reading, else the command) and the command for it."""
        full = len(self._commands) == self._commands.maxlen
        if accel is None or not all(math.isfinite(v) for v in accel) or not full:
            for e in self.estimators:
                e.forget_previous()
            return
        command = self._commands[0]     # the command for the interval just measured (delay steps ago)
        # the force sensors' reading of that interval, else the command itself
        force = self._applied[0] if len(self._applied) == self._applied.maxlen else command
        noise = self._feature_noise(x)
        for e, phi, f, cmd, a, nz in zip(self.estimators, (phi1, phi2), force, command, accel, noise):
            e.update(phi, f, cmd, a, nz)

    def _feature_noise(self, x):
        """The expected covariance of each channel's feature noise at state x (J S_z J'), from the configured
        sensor_sigma; (None, None) without it or for a regressor that cannot tell its slopes (paper)."""
        if self._sz is None or not hasattr(self.regressor, 'feature_jacobians'):
            return None, None
        S, sz = self._sz
        return tuple(J @ S @ J.T for J in self.regressor.feature_jacobians(x, sz))

    def _absorb_applied(self, applied):
        """The lumped force over the last step into the regression: the force sensors' reading, else
        (only needed with a delay) this controller's last command."""
        c = self.config
        force = None
        if applied is not None and not all(math.isfinite(v) for v in applied):
            self._commands.clear()      # the estimators' rows wait until the readings are aligned again
        elif applied is not None:
            force = (applied[0] + applied[1], c.a * applied[0] - c.b * applied[1])
        elif c.estimation.measurement_delay and self.heave.applied_previous is not None:
            force = self._commands[-1]
        if force is not None:
            self._applied.append(force)
            if len(self._applied) == self._applied.maxlen:      # the force over the interval just measured
                self.heave.use_applied(self._applied[0][0])
                self.pitch.use_applied(self._applied[0][1])
            else:      # that interval lies before this controller's first command: skip it
                self.heave.forget_previous()
                self.pitch.forget_previous()

    def _actuate(self, u_y: float, u_phi: float, s1: float, s2: float) -> ControlOutput:
        """Add the probe, split over the actuators (eq. 2), clip; the channels remember what is applied."""
        c, h, p = self.config, self.heave, self.pitch
        z_y = z_phi = 0.0
        if self.probe is not None:
            z_y, z_phi = self.probe(self.steps - 1)
            u_y += z_y
            u_phi += z_phi
        ab = c.a + c.b
        u1 = (c.b * u_y + u_phi) / ab      # eq. (2)
        u2 = (c.a * u_y - u_phi) / ab
        lim = c.force_limit
        saturated = abs(u1) > lim or abs(u2) > lim
        if saturated:
            self.saturated_count += 1
            u1 = min(lim, max(-lim, u1))
            u2 = min(lim, max(-lim, u2))
            u_y = u1 + u2
            u_phi = c.a * u1 - c.b * u2
        if saturated or self.probe is not None or self.baseline is not None:
            h.remember(u_y, z_y)
            p.remember(u_phi, z_phi)
        self._commands.append((float(u_y), float(u_phi)))
        return ControlOutput(u1, u2, float(u_y), float(u_phi), s1, s2, saturated, False)

    def _gate(self, hold: int):
        """Measure each channel's excitation; hold the estimates of a channel below its minimum; a scheduled
        probe follows what each estimate lacks."""
        ex = (self.heave.excitation(), self.pitch.excitation())
        self.excitation = ex
        if self.estimators is not None and self.probe is not None and self.probe.scheduled:
            for i, (e, x) in enumerate(zip(self.estimators, ex)):
                if not e.warming:       # the memory is being formed: no measure of what it lacks yet
                    self.probe.schedule(i, math.sqrt(e.residual_ms * self.dt / x) if x > 0.0 else math.inf)
        if self.estimators is not None:     # what the last checks brought, not what the 10 s memory holds
            ex = self.excitation = tuple(e.recent(x, hold) for e, x in zip(self.estimators, ex))
        self.excited = tuple(bool(e >= lo) for e, lo in zip(ex, self.config.estimation.excitation_min))
        for ch, ok in zip((self.heave, self.pitch), self.excited):
            if not ok:
                ch.hold(hold)

    # -- estimates ------------------------------------------------------------------------
    @property
    def mass_hat(self) -> float:
        return 1.0 / self.heave.theta_hat

    @property
    def inertia_hat(self) -> float:
        return 1.0 / self.pitch.theta_hat


def warm_up(config: ControllerConfig):
    """What a controller's first steps would otherwise pay, paid now (before a real-time run, and
    before the node locks its memory): one step of a throwaway copy loads the numeric kernels from
    their cache (tens of ms), and one eigenvalue problem and one solve of P's size make LAPACK
    allocate its work buffers. The first of those came with the second estimates message (the first
    with a non-zero P): 4 ms under mlockall, which pages in every new allocation, and four late
    commands in every real-time run."""
    import numpy as np
    c = SuspensionController(config)
    c.step([0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0])
    if c.baseline is not None and c.baseline.K is not None:    # the Lyapunov solver of lqr_adaptive's updates
        from .baselines import lqr_matrices, newton_kleinman_step
        newton_kleinman_step(lqr_matrices(c.baseline.model, c.baseline.g.weights), c.baseline.K)
    for ch in (c.heave, c.pitch):
        n = len(ch.P)
        a = np.eye(n) + np.ones((n, n))
        np.linalg.eigvalsh(a)
        np.linalg.solve(a, np.ones(n))
