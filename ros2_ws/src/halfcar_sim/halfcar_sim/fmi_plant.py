"""The half-car plant as an FMI 2.0 co-simulation model (pure, no ROS, no FMI library): what the exported
FMU does, in the project's own classes (``PlantStepper`` with ``HalfCar`` and the actuator model), so that
the FMU stepped by any master at the plant's rate gives the in-process plant's numbers.

Interface (``INPUTS``, ``OUTPUTS``; the parameters are the plant node's, listed by the exporter):
  inputs   u1, u2 [N] the commanded actuator forces (the FMU's actuator model acts on them, as the
           plant node's does); yo1, yo1_dot, yo2, yo2_dot the road at the communication point (front and
           rear elevation [m] and rate [m/s]); yo1_end ... yo2_dot_end the road at the end of the step.
  outputs  the eight states, PlantOutputs (accelerations, deflections, tyre loads, component forces,
           contact), u1_applied, u2_applied: at the communication point, latched at the end of each step
           (and of initialisation); u*_applied the forces applied over the step just ended. The body
           accelerations follow the inputs (direct feedthrough): with the forces the actuators apply from
           the communication point on for u1, u2 as set now (read before new commands are set: with the
           command held, for ideal actuators the force of the step just ended, what an accelerometer reads).
  step     a communication step h must be a whole number n of plant steps 1/rate: n fixed steps of the
           plant's RK4, the forces held, the road across the step the cubic Hermite interpolant of its two
           ends (for n = 1 exactly the plant node's step). With ``road_preview`` false the step's end is not
           an input: the road is extrapolated from the start with its rate (for masters that cannot give
           the end; a small error, not the plant node's numbers).
"""
from __future__ import annotations

import copy
import json
import math

from suspension_common.fmi import INPUT, OUTPUT, PARAMETER, Var, values_by_key
from suspension_common.vehicle import STATE_NAMES, STATE_UNITS

from .actuator import ActuatorLimits
from .components import MAPPED, PlantComponents
from .plant import HalfCar, HalfCarParams, PlantOutputs, _hermite_at
from .stepper import COMMAND_FRESH, PlantStepper

STATE_TEXT = ('body heave', 'body heave rate', 'body pitch', 'body pitch rate', 'front wheel vertical position',
              'front wheel vertical velocity', 'rear wheel vertical position', 'rear wheel vertical velocity')
ROAD = (('yo1', 'm', 'front road elevation'), ('yo1_dot', 'm/s', 'front road elevation rate'),
        ('yo2', 'm', 'rear road elevation'), ('yo2_dot', 'm/s', 'rear road elevation rate'))
# PlantOutputs' fields: unit and description (the comments of halfcar_sim.plant.PlantOutputs)
OUTPUT_TEXT = {
    'heave_accel': ('m/s^2', 'body heave acceleration'), 'pitch_accel': ('rad/s^2', 'body pitch acceleration'),
    'front_deflection': ('m', 'front suspension deflection, eq. (7), positive in extension'),
    'rear_deflection': ('m', 'rear suspension deflection'),
    'front_deflection_rate': ('m/s', 'front suspension deflection rate'),
    'rear_deflection_rate': ('m/s', 'rear suspension deflection rate'),
    'front_tyre_load': ('N', 'front dynamic tyre load Z_f (one-sided tyre in the air: the static load)'),
    'rear_tyre_load': ('N', 'rear dynamic tyre load Z_r'),
    'front_spring_force': ('N', 'front suspension spring force, positive pulling body and wheel together'),
    'rear_spring_force': ('N', 'rear suspension spring force'),
    'front_damper_force': ('N', 'front suspension damper force, same sign convention'),
    'rear_damper_force': ('N', 'rear suspension damper force'),
    'front_bump_stop_force': ('N', 'front bump stop force (0 within its clearance)'),
    'rear_bump_stop_force': ('N', 'rear bump stop force'),
    'front_contact': ('', '1 when the front tyre touches the road, else 0'),
    'rear_contact': ('', '1 when the rear tyre touches the road, else 0'),
}
assert tuple(OUTPUT_TEXT) == PlantOutputs._fields

INPUTS = ([Var('u1', INPUT, 'Real', 0.0, 'N', 'commanded front actuator force (through the actuator model)'),
           Var('u2', INPUT, 'Real', 0.0, 'N', 'commanded rear actuator force (through the actuator model)')]
          + [Var(n, INPUT, 'Real', 0.0, u, f'{d} at the communication point') for n, u, d in ROAD]
          + [Var(f'{n}_end', INPUT, 'Real', 0.0, u, f'{d} at the end of the communication step (used with '
                 'road_preview)') for n, u, d in ROAD])
# The road inputs' names, at the communication point and at the step's end (the plant signals of fmu_as_plant too).
ROAD_INPUTS = tuple(n for n, _, _ in ROAD) + tuple(f'{n}_end' for n, _, _ in ROAD)
OUTPUTS = ([Var(n, OUTPUT, 'Real', 0.0, u, d) for n, u, d in zip(STATE_NAMES, STATE_UNITS, STATE_TEXT)]
           + [Var(n, OUTPUT, 'Real', 0.0, u, d) for n, (u, d) in OUTPUT_TEXT.items()]
           + [Var('u1_applied', OUTPUT, 'Real', 0.0, 'N', 'front actuator force applied over the step just ended'),
              Var('u2_applied', OUTPUT, 'Real', 0.0, 'N', 'rear actuator force applied over the step just ended')])
PREVIEW = Var('road_preview', PARAMETER, 'Boolean', True, '', 'the road at the end of each step is an input '
              '(yo1_end ...); false: extrapolated from the start with its rate', 'road_preview')


def _mapping(text: str, key: str):
    """A component's mapping from its parameter text (JSON, or YAML where PyYAML is installed)."""
    try:
        return json.loads(text)
    except ValueError:
        pass
    try:
        import yaml
    except ImportError:
        raise ValueError(f'parameter {key} is not JSON (and PyYAML is not installed to read YAML)') from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ValueError(f'parameter {key} is not valid YAML: {exc}') from None


class PlantModel:
    """One FMU instance: values by variable name, ``start()`` at the end of initialisation, ``do_step``."""

    def __init__(self, parameters: list[Var]):
        self.vars = list(parameters) + [PREVIEW] + INPUTS + OUTPUTS
        self.values = {v.name: v.start for v in self.vars}
        self.causality = {v.name: v.causality for v in self.vars}
        self.stepper: PlantStepper | None = None

    def set(self, name: str, value):
        if self.stepper is not None and self.causality[name] == PARAMETER:
            raise ValueError(f'{name} is a parameter: it is fixed once initialisation ends')
        self.values[name] = value
        if name in ('u1', 'u2') and self.stepper is not None:
            self._accelerations()

    def _accelerations(self):
        """heave_accel, pitch_accel for the commands as set now (the actuator's next force, previewed on a copy
        of its state; the body's accelerations do not depend on the road)."""
        st, v = self.stepper, self.values
        act = st._act if st._act.ideal and st.actuators.slew_limit == 0.0 else copy.deepcopy(st._act)
        u1, u2, _ = act.step(float(v['u1']), float(v['u2']), st.u_prev)
        d = st.plant.derivative(st.x, u1, u2, (0.0, 0.0, 0.0, 0.0))
        v['heave_accel'], v['pitch_accel'] = d[1], d[3]

    def start(self):
        """Build the plant from the parameters (a bad one is a ValueError naming it) and latch the outputs."""
        p = values_by_key(self.vars, self.values)
        params = HalfCarParams(**{n: float(p[f'plant.{n}']) for n in HalfCarParams.field_names()})
        data = {'tyre_contact': p['plant.tyre_contact']}
        for key in MAPPED:
            text = p[f'plant.{key}'].strip()
            if text:
                data[key] = _mapping(text, f'plant.{key}')
        actuators = ActuatorLimits(float(p['actuator.force_limit']), float(p['actuator.slew_limit']),
                                   float(p['actuator.bandwidth_hz']), int(p['actuator.delay_steps']))
        self.stepper = PlantStepper(HalfCar(params, PlantComponents.from_mapping(data)), float(p['rate']),
                                    p['initial_state'], None, actuators)
        self._latch(self._road(''))

    def _road(self, suffix: str) -> tuple:
        v = self.values
        return tuple(float(v[n + suffix]) for n, _, _ in ROAD)

    def do_step(self, t: float, h: float):
        """The plant over [t, t + h] (see the module docstring)."""
        st = self.stepper
        n = round(h / st.dt)
        if n < 1 or abs(n * st.dt - h) > 1e-9 * max(h, st.dt):
            raise ValueError(f'communication step {h!r} s is not a whole number of plant steps of {st.dt!r} s '
                             f'(parameter rate)')
        r0 = self._road('')
        if self.values['road_preview']:
            r1 = self._road('_end')
        else:
            r1 = (r0[0] + h * r0[1], r0[1], r0[2] + h * r0[3], r0[3])
        u1, u2 = float(self.values['u1']), float(self.values['u2'])
        a = r0
        for i in range(1, n + 1):
            b = r1 if i == n else _hermite_at(r0, r1, h, i / n)
            st.advance(u1, u2, COMMAND_FRESH, a, b)
            a = b
        self._latch(r1)

    def _latch(self, road: tuple):
        st = self.stepper
        u = st.u_prev
        out = st.plant.outputs(st.x, u[0], u[1], road)
        v = self.values
        v.update(zip(STATE_NAMES, st.x))
        v.update(zip(PlantOutputs._fields, out))
        v['u1_applied'], v['u2_applied'] = u
        self._accelerations()
        if not all(math.isfinite(x) for x in st.x):
            raise ValueError(f'the plant state is not finite at t = {st.k * st.dt:.6f} s: {st.x}')
