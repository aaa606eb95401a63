"""What both exported FMUs share (pythonfmu glue): the variables come from ``variables.json`` in the FMU's
resources (written by the exporter from the project's parameter tables), the behaviour from a pure model
(``halfcar_sim.fmi_plant.PlantModel``, ``adaptive_suspension_controller.fmi_controller.ControllerModel``); the
model description gains the units (UnitDefinitions, with their SI base-unit exponents) and the outputs'
InitialUnknowns, which pythonfmu does not write."""
import json
import os
import sys
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String

if 'suspension_common.jit' not in sys.modules:
    # Not inside a process that runs the project already (there the kernels are what it compiled): plain Python
    # kernels. numba's compiled code aborts the host at exit when the interpreter is embedded (seen in a plain C
    # host: "free(): corrupted unsorted chunks" after fmi2FreeInstance); both give the same numbers.
    _was = os.environ.get('SUSPENSION_JIT')
    os.environ['SUSPENSION_JIT'] = '0'
    import suspension_common.jit  # noqa: F401,E402
    if _was is None:
        del os.environ['SUSPENSION_JIT']
    else:
        os.environ['SUSPENSION_JIT'] = _was

from suspension_common.fmi import BASE_UNITS, INPUT, OUTPUT, PARAMETER, UNITS, Var  # noqa: E402

_TYPES = {'Real': Real, 'Integer': Integer, 'Boolean': Boolean, 'String': String}
_CAUSALITY = {PARAMETER: Fmi2Causality.parameter, INPUT: Fmi2Causality.input, OUTPUT: Fmi2Causality.output}


class ProjectSlave(Fmi2Slave):
    author = 'adaptive active-suspension stack'
    license = 'Apache-2.0 (the project\'s licence)'

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        spec = json.loads((Path(self.resources) / 'variables.json').read_text())
        self.description = spec['description']
        self.version = spec['version']
        self.model = self.make_model([Var(*v) for v in spec['parameters']])
        for v in self.model.vars:
            self._register(v)

    def make_model(self, parameters):
        raise NotImplementedError

    def _register(self, v: Var):
        model, name = self.model, v.name
        if v.causality == PARAMETER:
            variability = Fmi2Variability.fixed
        elif v.type == 'Real':
            variability = Fmi2Variability.continuous
        else:
            variability = Fmi2Variability.discrete
        self.register_variable(_TYPES[v.type](name, causality=_CAUSALITY[v.causality], variability=variability,
                                              description=v.description or None,
                                              getter=lambda: model.values[name],
                                              setter=lambda value: model.set(name, value)), nested=False)

    def exit_initialization_mode(self):
        self.model.start()

    def do_step(self, current_time, step_size):
        self.model.do_step(current_time, step_size)
        return True

    def to_xml(self, model_options=None):
        root = super().to_xml(model_options or {})
        used = sorted({v.unit for v in self.model.vars if v.unit and v.type == 'Real'})   # FMI 2: Real only
        units = Element('UnitDefinitions')
        for u in used:
            exps, factor = UNITS[u]
            base = {b: str(e) for b, e in zip(BASE_UNITS, exps) if e}
            if factor != 1.0:
                base['factor'] = repr(factor)
            SubElement(SubElement(units, 'Unit', name=u), 'BaseUnit', base)
        root.insert(list(root).index(root.find('CoSimulation')) + 1, units)
        for v, element in zip(self.model.vars, root.find('ModelVariables')):
            if v.unit and v.type == 'Real':
                element.find('Real').set('unit', v.unit)
        structure = root.find('ModelStructure')
        outputs = [i + 1 for i, v in enumerate(self.model.vars) if v.causality == OUTPUT]
        if outputs:
            initial = SubElement(structure, 'InitialUnknowns')
            for i in outputs:
                SubElement(initial, 'Unknown', index=str(i))
        return root
