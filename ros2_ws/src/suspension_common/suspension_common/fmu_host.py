"""Load and step an FMI 2.0 co-simulation FMU with fmpy (pure, no ROS): the checks a scenario's FMU gets
before anything starts, and one instance stepped by variable names.

``read(path)`` refuses, with one line naming the file and what is wrong, a missing or unreadable file, an
FMU of another FMI version (1.0, 3.0) or of model exchange only, and one without a binary for this
platform; ``check_names`` refuses variables the FMU does not have or of the wrong causality, naming the
FMU's own variables of the kind wanted.
"""
from __future__ import annotations

import os
import shutil
from typing import Iterable, Mapping


class FmuError(ValueError):
    """A bad FMU or mapping: the message is one line."""


def read(path: str):
    """The model description of the FMU at ``path`` (an FmuError when it cannot be used here)."""
    try:
        import fmpy
        from fmpy import read_model_description
    except ImportError:
        raise FmuError('fmpy is not installed (scripts/setup.sh installs it)') from None
    if not os.path.isfile(path):
        raise FmuError(f'FMU {path}: no such file')
    try:
        md = read_model_description(path, validate=False)
    except Exception as exc:      # a zip without modelDescription.xml, bad XML: fmpy's own exceptions
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise FmuError(f'FMU {path}: not a readable FMU ({why})') from None
    if md.fmiVersion != '2.0':
        raise FmuError(f'FMU {path}: FMI {md.fmiVersion}, not 2.0 (the version this project hosts and exports)')
    if md.coSimulation is None:
        raise FmuError(f'FMU {path}: model exchange only; a co-simulation FMU is needed (it integrates itself)')
    platform = fmpy.platform
    if platform not in fmpy.supported_platforms(path):
        raise FmuError(f'FMU {path}: no binary for {platform} (it has: {", ".join(fmpy.supported_platforms(path))})')
    return md


def check_names(md, path: str, names: Iterable[str], causalities: tuple, what: str):
    """Every name must be a variable of one of ``causalities``; else an FmuError listing the FMU's ones."""
    have = {v.name: v.causality for v in md.modelVariables}
    for name in names:
        if have.get(name) not in causalities:
            fit = sorted(n for n, c in have.items() if c in causalities)
            got = f'a {have[name]}' if name in have else 'not a variable of it'
            raise FmuError(f'FMU {path}: {what} {name!r} is {got}; its {"/".join(causalities)} variables: '
                           f'{", ".join(fit) if fit else "none"}')


class FmuInstance:
    """One instance of a co-simulation FMU: parameters set during initialisation, then ``set``/``get`` by
    name and ``step``. ``close`` frees it (and its unpacked files)."""

    _SETTERS = {'Real': 'setReal', 'Integer': 'setInteger', 'Boolean': 'setBoolean', 'String': 'setString',
                'Enumeration': 'setInteger'}
    _GETTERS = {'Real': 'getReal', 'Integer': 'getInteger', 'Boolean': 'getBoolean', 'String': 'getString',
                'Enumeration': 'getInteger'}

    def __init__(self, path: str, parameters: Mapping[str, object] = (), name: str = 'instance',
                 start_time: float = 0.0):
        from fmpy import extract
        from fmpy.fmi2 import FMU2Slave
        self.md = md = read(path)
        parameters = dict(parameters)
        check_names(md, path, parameters, ('parameter', 'input'), 'parameter')
        self.vars = {v.name: v for v in md.modelVariables}
        self.dir = extract(path)
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.dir, modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=start_time)
        self.fmu.enterInitializationMode()
        self.set(parameters)
        self.fmu.exitInitializationMode()

    def set(self, values: Mapping[str, object]):
        fmu, vars_ = self.fmu, self.vars
        for name, value in values.items():
            v = vars_[name]
            getattr(fmu, self._SETTERS[v.type])([v.valueReference], [value])

    def get(self, names: Iterable[str]) -> list:
        fmu, vars_ = self.fmu, self.vars
        return [getattr(fmu, self._GETTERS[vars_[n].type])([vars_[n].valueReference])[0] for n in names]

    def getter(self, names: Iterable[str]):
        """A function returning the Real variables ``names`` as a list (one FMI call: the stepping path)."""
        refs = [self.vars[n].valueReference for n in names]
        get = self.fmu.getReal
        return lambda: get(refs)

    def setter(self, names: Iterable[str]):
        """A function setting the Real variables ``names`` from a sequence (one FMI call)."""
        refs = [self.vars[n].valueReference for n in names]
        put = self.fmu.setReal
        return lambda values: put(refs, list(values))

    def step(self, t: float, h: float):
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def close(self):
        fmu, self.fmu = self.fmu, None
        if fmu is not None:
            try:
                fmu.terminate()
            finally:
                fmu.freeInstance()
                shutil.rmtree(self.dir, ignore_errors=True)
