"""The adaptive controller as an FMI 2.0 co-simulation model (pure, no ROS, no FMI library): what the exported
FMU does, in the project's own classes (``ControllerComponent`` and its gates), so that a master that steps it
beside a plant gives the in-process closed loop's numbers.

Interface (the parameters are the controller's schema, ``ControllerConfig``, listed by ``parameter_vars``):
  inputs   the eight measured states (SI); u1_applied, u2_applied [N] the forces the actuators applied over
           the step before (the force sensors; with ``measured_force`` false the controller's own commands
           are regressed on); heave_accel [m/s^2], pitch_accel [rad/s^2] the body accelerometers (read only
           with ``accelerometers`` true).
  step     doStep(t, h) with h = 1/rate takes the inputs as the measurement of step k = t * rate and computes
           the command for [t, t + h]: u1, u2 [N] and the estimates are outputs from then on. A master steps
           the controller before the plant in each communication step and gives the plant u1, u2 (Gauss-Seidel:
           the in-process loop's order; a Jacobi master applies each command one step late).
  outputs  u1, u2, the lumped u_y [N] and u_phi [N m], the sliding variables s1, s2, saturated, the estimates
           theta1_hat [1/kg], theta2_hat [1/(kg m^2)], mass_hat [kg], inertia_hat [kg m^2], heave_excited,
           pitch_excited.
"""
from __future__ import annotations

from suspension_common import schema
from suspension_common.fmi import INPUT, OUTPUT, PARAMETER, Var, param_vars, values_by_key
from suspension_common.timegrid import step_period_ns
from suspension_common.vehicle import STATE_NAMES, STATE_UNITS

from .component import CommandOut, ControllerComponent
from .controller import ControllerConfig

# node-only parameters (a fault study's silence, the estimates' publishing rate) are not the FMU's
NOT_FMU = ('silent_steps', 'estimates_every')
INPUTS = ([Var(n, INPUT, 'Real', 0.0, u, f'measured {n}') for n, u in zip(STATE_NAMES, STATE_UNITS)]
          + [Var('u1_applied', INPUT, 'Real', 0.0, 'N', 'front actuator force applied over the step before'),
             Var('u2_applied', INPUT, 'Real', 0.0, 'N', 'rear actuator force applied over the step before'),
             Var('heave_accel', INPUT, 'Real', 0.0, 'm/s^2', 'body heave accelerometer'),
             Var('pitch_accel', INPUT, 'Real', 0.0, 'rad/s^2', 'body pitch accelerometer')])
OUTPUTS = [Var('u1', OUTPUT, 'Real', 0.0, 'N', 'front actuator force command'),
           Var('u2', OUTPUT, 'Real', 0.0, 'N', 'rear actuator force command'),
           Var('u_y', OUTPUT, 'Real', 0.0, 'N', 'lumped heave force of the command'),
           Var('u_phi', OUTPUT, 'Real', 0.0, 'N m', 'lumped pitch moment of the command'),
           Var('s1', OUTPUT, 'Real', 0.0, 'm/s', 'heave sliding variable s1, eq. (9)'),
           Var('s2', OUTPUT, 'Real', 0.0, 'rad/s', 'pitch sliding variable s2'),
           Var('saturated', OUTPUT, 'Boolean', False, '', 'the command was clipped to force_limit'),
           Var('theta1_hat', OUTPUT, 'Real', 0.0, '1/kg', 'estimate of theta1 = 1/M'),
           Var('theta2_hat', OUTPUT, 'Real', 0.0, '1/(kg m^2)', 'estimate of theta2 = 1/I'),
           Var('mass_hat', OUTPUT, 'Real', 0.0, 'kg', 'M_hat = 1/theta1_hat'),
           Var('inertia_hat', OUTPUT, 'Real', 0.0, 'kg m^2', 'I_hat = 1/theta2_hat'),
           Var('heave_excited', OUTPUT, 'Boolean', False, '', 'the heave channel is excited (estimates move)'),
           Var('pitch_excited', OUTPUT, 'Boolean', False, '', 'the pitch channel is excited')]
SWITCHES = [Var('measured_force', PARAMETER, 'Boolean', True, '', 'regress on u1_applied, u2_applied (force '
                'sensors); false: on the controller\'s own commands', 'measured_force'),
            Var('accelerometers', PARAMETER, 'Boolean', False, '', 'heave_accel, pitch_accel are measured (the '
                'default estimator then regresses on them)', 'accelerometers')]


def parameter_vars() -> list[Var]:
    """The controller's schema (``ControllerConfig``) as FMU parameters, with the schema's units and
    descriptions; empty lists (Gamma: the regressor's tuned one) are not parameters."""
    flat = schema.to_flat(ControllerConfig())
    out = []
    for e in schema.entries(ControllerConfig):
        value = flat[e.flat]
        if e.flat in NOT_FMU or (isinstance(value, list) and not value):
            continue
        out += param_vars(e.flat, value, e.spec.unit, e.spec.description, e.spec.choices)
    return out


class ControllerModel:
    """One FMU instance: values by variable name, ``start()`` at the end of initialisation, ``do_step``."""

    def __init__(self, parameters: list[Var]):
        self.vars = list(parameters) + SWITCHES + INPUTS + OUTPUTS
        self.values = {v.name: v.start for v in self.vars}
        self.causality = {v.name: v.causality for v in self.vars}
        self.comp: ControllerComponent | None = None
        self.dt_ns = 0

    def set(self, name: str, value):
        if self.comp is not None and self.causality[name] == PARAMETER:
            raise ValueError(f'{name} is a parameter: it is fixed once initialisation ends')
        self.values[name] = value

    def start(self):
        """Build the controller from the parameters; a bad one is a ValueError with the schema's reason."""
        p = values_by_key(self.vars, self.values)
        config = ControllerConfig.from_params({k: v for k, v in p.items() if k not in ('measured_force',
                                                                                      'accelerometers')})
        config.validate()
        self.dt_ns = step_period_ns(config.rate)
        self.comp = ControllerComponent(config, self.dt_ns)
        self.comp.publish_estimates = False
        self._latch_estimates()

    def do_step(self, t: float, h: float):
        v, dt_ns = self.values, self.dt_ns
        if abs(h * 1e9 - dt_ns) > 1e-6 * dt_ns:
            raise ValueError(f'communication step {h!r} s is not the controller\'s step {dt_ns * 1e-9!r} s '
                             '(parameter rate)')
        step = round(t * 1e9 / dt_ns)
        x = tuple(float(v[n]) for n in STATE_NAMES)
        applied = (float(v['u1_applied']), float(v['u2_applied'])) if v['measured_force'] else None
        accel = (float(v['heave_accel']), float(v['pitch_accel'])) if v['accelerometers'] else None
        cmd = next((r for r in self.comp.on_state(step, step * dt_ns, x, applied, accel)
                    if type(r) is CommandOut), None)
        if cmd is None:         # refused by the gates (a repeated step): no force
            v.update(u1=0.0, u2=0.0, u_y=0.0, u_phi=0.0, s1=0.0, s2=0.0, saturated=False)
        else:
            v.update(u1=cmd.u1, u2=cmd.u2, u_y=cmd.u_y, u_phi=cmd.u_phi, s1=cmd.s1, s2=cmd.s2,
                     saturated=bool(cmd.saturated))
        self._latch_estimates()

    def _latch_estimates(self):
        c, v = self.comp.ctrl, self.values
        v.update(theta1_hat=c.heave.theta_hat, theta2_hat=c.pitch.theta_hat, mass_hat=c.mass_hat,
                 inertia_hat=c.inertia_hat, heave_excited=bool(c.excited[0]), pitch_excited=bool(c.excited[1]))
