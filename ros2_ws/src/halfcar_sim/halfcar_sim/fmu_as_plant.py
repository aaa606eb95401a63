"""An FMU as the plant (pure, no ROS): a co-simulation FMU behind the plant's own stepping (``PlantStepper``),
so that the plant node, the in-process loop and every tool run it unchanged.

A scenario names it in ``plant:`` (the other plant keys still say what the stack knows of the vehicle:
its static loads, its geometry)::

    plant:
      fmu: runs/fmu/HalfCarPlant.fmu        # path (relative: to the scenario file's folder)
      inputs: {u1: F_front, u2: F_rear, yo1: road_front}     # plant signal -> FMU input
      outputs: {y_c: z_body, y_c_dot: v_body}               # plant signal -> FMU output
      fmu_parameters: {m_body: 1590.0}                       # FMU parameter -> value, set at initialisation

Without ``inputs`` / ``outputs`` every plant signal the FMU has a variable of that name for is connected
(the exported plant FMU: all of them). Signals: inputs ``INPUTS`` (the applied forces, after the scenario's
actuator model; the road at t_k and at t_k+1), outputs the eight states and the ``PlantOutputs`` fields.

Each plant step k is one communication step [t_k, t_k+1] of the FMU: the inputs set, doStep, the mapped
outputs read as the state at t_k+1. A state the mapping leaves out stays 0; ground-truth outputs it leaves
out are computed from the FMU's states and the road by the project's formulas with the scenario's vehicle
parameters (``HalfCar.outputs``; deflections are geometry, the tyre loads assume the scenario's tyres), so
the monitor always has its checks. The initial state is the FMU's (its outputs after initialisation).
"""
from __future__ import annotations

import os
from dataclasses import dataclass

from suspension_common.vehicle import STATE_NAMES

from .fmi_plant import ROAD_INPUTS
from .plant import HalfCar, PlantOutputs

INPUTS = ('u1', 'u2') + ROAD_INPUTS     # the exported plant FMU's input names (fmi_plant)
OUTPUTS = STATE_NAMES + PlantOutputs._fields
SCENARIO_KEYS = {'fmu': str, 'inputs': dict, 'outputs': dict, 'fmu_parameters': dict}


@dataclass(frozen=True)
class FmuPlantSpec:
    """Which FMU and how it is connected: (signal, FMU variable) pairs and (FMU parameter, value) pairs."""

    path: str
    inputs: tuple = ()
    outputs: tuple = ()
    parameters: tuple = ()

    @classmethod
    def parse(cls, data) -> 'FmuPlantSpec':
        """From the node's form {path, inputs, outputs, parameters} or a scenario's plant mapping (``fmu`` the
        path beside ``inputs``, ``outputs``, ``fmu_parameters``); a ValueError names what is wrong. The
        connections are those the FMU has (``connect``) when the mapping names none."""
        if isinstance(data, FmuPlantSpec):
            return data
        node_form = isinstance(data.get('fmu'), dict)
        d = data['fmu'] if node_form else {'path': data.get('fmu'), 'inputs': data.get('inputs'),
                                            'outputs': data.get('outputs'), 'parameters': data.get('fmu_parameters')}
        if not isinstance(d.get('path'), str) or not d['path'].strip():
            raise ValueError(f'plant.fmu must be the path of an FMU file, got {d.get("path")!r}')
        pairs = {}
        for key, valid in (('inputs', INPUTS), ('outputs', OUTPUTS), ('parameters', None)):
            m = d.get(key) or {}
            if not isinstance(m, dict):
                raise ValueError(f'plant.{"fmu_" if key == "parameters" else ""}{key} must be a mapping, got {m!r}')
            bad = sorted(k for k in m if valid is not None and k not in valid)
            if bad:
                raise ValueError(f'plant.{key} names {", ".join(map(repr, bad))}, not plant signals; valid: '
                                 f'{", ".join(valid)}')
            if valid is not None and not all(isinstance(v, str) for v in m.values()):
                raise ValueError(f'plant.{key} maps plant signals to FMU variable names (strings), got {m!r}')
            pairs[key] = tuple(m.items())
        return cls(os.path.abspath(os.path.expanduser(d['path'])), pairs['inputs'], pairs['outputs'],
                   pairs['parameters'])

    def to_mapping(self) -> dict:
        """The node's form (``plant.fmu`` parameter, YAML)."""
        return {'path': self.path, 'inputs': dict(self.inputs), 'outputs': dict(self.outputs),
                'parameters': dict(self.parameters)}

    def connect(self) -> 'FmuPlantSpec':
        """Checked against the FMU (an FmuError, one line, for a missing file, another FMI version or kind,
        a variable it lacks); an empty mapping filled with the signals the FMU has by name."""
        from suspension_common.fmu_host import check_names, read
        md = read(self.path)
        have = {v.name: v.causality for v in md.modelVariables}
        ins = self.inputs or tuple((s, s) for s in INPUTS if have.get(s) == 'input')
        outs = self.outputs or tuple((s, s) for s in OUTPUTS if have.get(s) == 'output')
        check_names(md, self.path, [v for _, v in ins], ('input',), 'input')
        check_names(md, self.path, [v for _, v in outs], ('output', 'local'), 'output')
        check_names(md, self.path, [k for k, _ in self.parameters], ('parameter', 'input'), 'parameter')
        if not any(s in STATE_NAMES for s, _ in outs):
            raise ValueError(f'FMU {self.path}: the mapping gives none of the plant\'s states '
                             f'({", ".join(STATE_NAMES)}) from it')
        return FmuPlantSpec(self.path, ins, outs, self.parameters)


class FmuHalfCar:
    """The plant ``PlantStepper`` steps, made of an FMU instance: ``step``, ``outputs`` and ``derivative``
    as ``HalfCar``'s (see the module docstring); ``params`` and ``components`` the scenario's."""

    def __init__(self, params, components, spec: FmuPlantSpec):
        from suspension_common.fmu_host import FmuInstance
        self.params, self.components = params, components
        self.native = HalfCar(params, components.without_fmu())
        self.spec = spec = spec.connect()
        self.fmu = FmuInstance(spec.path, dict(spec.parameters), 'plant')
        self.put = self.fmu.setter([v for _, v in spec.inputs])
        self.in_index = [INPUTS.index(s) for s, _ in spec.inputs]
        now = [(s, v) for s, v in spec.inputs if not s.endswith('_end')]   # the inputs known at t_k
        self.put_now = self.fmu.setter([v for _, v in now])
        self.now_index = [INPUTS.index(s) for s, _ in now]
        self.take = self.fmu.getter([v for _, v in spec.outputs])
        self.state_at = [(i, STATE_NAMES.index(s)) for i, (s, _) in enumerate(spec.outputs) if s in STATE_NAMES]
        self.output_at = [(i, PlantOutputs._fields.index(s)) for i, (s, _) in enumerate(spec.outputs)
                          if s in PlantOutputs._fields]
        self.k = 0
        self.initial_state = self._state(self.take())

    def _state(self, y) -> tuple:
        x = [0.0] * 8
        for i, j in self.state_at:
            x[j] = float(y[i])
        return tuple(x)

    def step(self, x, u1: float, u2: float, road0, road1, dt: float) -> tuple:
        signals = (u1, u2, *road0, *road1)
        self.put([signals[i] for i in self.in_index])
        self.fmu.step(self.k * dt, dt)
        self.k += 1
        return self._state(self.take())

    def _set_now(self, u1: float, u2: float, road):
        signals = (u1, u2, *road)
        self.put_now([signals[i] for i in self.now_index])

    def outputs(self, x, u1: float, u2: float, road) -> PlantOutputs:
        """At t_k with the force applied over [t_k, t_k+1): the inputs known at t_k are set first (an FMU
        whose outputs follow its inputs, as the exported plant's accelerations, then gives them for it)."""
        out = self.native.outputs(x, u1, u2, road)
        if not self.output_at:
            return out
        self._set_now(u1, u2, road)
        y, vals = self.take(), list(out)
        for i, j in self.output_at:
            vals[j] = float(y[i])
        return PlantOutputs._make(vals)

    def derivative(self, x, u1: float, u2: float, road) -> tuple:
        d = list(self.native.derivative(x, u1, u2, road))
        if not any(j < 2 for _, j in self.output_at):
            return tuple(d)
        self._set_now(u1, u2, road)
        y = self.take()
        for i, j in self.output_at:
            if j < 2:       # heave_accel, pitch_accel: the FMU's own where mapped
                d[2 * j + 1] = float(y[i])
        return tuple(d)

    def close(self):
        self.fmu.close()


def make_plant(params, components):
    """``HalfCar`` of the project's model, or ``FmuHalfCar`` where the components name an FMU."""
    if components.fmu is None:
        return HalfCar(params, components)
    return FmuHalfCar(params, components, components.fmu)
