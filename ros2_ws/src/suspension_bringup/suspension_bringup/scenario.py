"""Scenario files: everything a run depends on, validated before anything starts (pure).

A scenario is a YAML mapping; every key is optional except ``name`` and unknown keys are
refused with their path. Schema (SI units; defaults in brackets):

    name: bump                       # scenario name (used in output names)
    description: ...                 # free text
    duration: 10.0                   # [s] simulated time [10]
    rate: 1000.0                     # [Hz] plant and control rate [1000]
    mode: lockstep                   # lockstep | realtime [lockstep]
    command_timeout: 0.5             # [s] plant's wait for a command (wall time) [0.5]
    lost_pace: 1.0                   # passive steps while the controller is lost, x real time [1.0]
    initial_state: [0.01, 0, 0.01, 0, 0.01, 0, 0.01, 0]   # x1..x8 [the paper's]
    plant:                           # HalfCarParams overrides [Table 2]: M, I, m_f, ...
      M: 1590.0
      tyre_contact: linear           # linear | one_sided (the wheel may leave the road) [linear]
      spring_curve: {deflection: [m...], front: [N...], rear: [N...]}   # replaces k1, kn [none]
      damper_curve: {velocity: [m/s...], front: [N...], rear: [N...]}  # replaces b_e, b_c [none]
      bump_stop: {clearance: m, stiffness: N/m^exponent, exponent: 1}  # [none]
                                     # (halfcar_sim.components: signs, interpolation, the laws)
    road: {type: bump, speed: 11.11, ...}                  # road_profile_publisher keys [bump];
                                     # wheelbase [the plant's a + b]
    controller:
      law: proposed_normalized       # proposed | proposed_normalized | gradient |
                                     # sigma_modification | e_modification | passive | proposed_iv
      regressor: piecewise           # piecewise | paper | nn (its basis: controller.nn below)
      a: 1.18, b: 1.77               # [m] geometry known to the controller [the plant's a, b]
      theta1_0: 0.000833, theta2_0: 0.002      # theta_hat(0)
      mass_min/mass_max: [500, 5000] [kg]; inertia_min/inertia_max: [100, 5000] [kg m^2]
      force_limit: 10000.0           # [N]
      estimates_every: 10
      excitation_every: 50, excitation_min: [1e-8, 1e-8]   # excitation gate (AdaptiveChannel.excitation)
      measurement_delay: 0           # [steps] known delay of the state measurement (noise.delay)
      probe_amplitude: [0.0, 0.0]    # [N, N m] known multisine added to u_y, u_phi; probe_seed: 0
      estimator: auto                # auto | law | accel_iv (estimator.py); sensor_sigma: [8 values],
                                     # estimator_memory: [0.1, 1.2], change_ratio: 2.0, probe_max: [1000, 1000]
      control_filter: 0.0            # [s] low-pass on the states the control law uses (0: none)
                                     # (law proposed_iv without a probe gets controller.IV_SETTINGS)
      heave: {Lambda, k1, filter_k, l, sigma, Gamma, delta, quadrature}   # channel gains
      pitch: {...}
      nn: {deflection_range, deflection_size, deflection_grading,   # the nn regressor's basis
           rate_range, rate_size, rate_grading}
    noise: {sigma: [8 values], bias: [8], scale: [8], quantum: [8], delay: 0, sine_amplitude: 0.0,
            sine_frequency: 50.0, seed: 0, force_sigma: 0.0, accelerometers: false, accel_sigma: [0, 0]}
                                     # the sensor model (halfcar_sim.noise)
    monitor: {deflection_limit: 0.1, warn_fraction: 0.8}
    actuator: {force_limit: 20000.0, slew_limit: 0.0,   # the plant's own limits [N], [N/s] (0: off)
               bandwidth_hz: 0.0, delay_steps: 0}       # first-order lag [Hz] (0: ideal), transport delay
    plant_events: [{t: 10.0, M: 1890.0, I: 937.5}]     # plant parameters changed at simulation time t [s]

A relative ``road.csv_path`` is taken relative to the scenario file.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from adaptive_suspension_controller.controller import CONTROLLER_LAWS as LAWS
from adaptive_suspension_controller.controller import IV_SETTINGS, ControllerConfig
from adaptive_suspension_controller.monitor import DEFLECTION_LIMIT, WARN_FRACTION
from adaptive_suspension_controller.regressors import REGRESSORS
from halfcar_sim import components
from halfcar_sim.components import PlantComponents
from halfcar_sim.events import PlantEvent
from halfcar_sim.noise import FIELDS as NOISE_FIELDS
from halfcar_sim.noise import SensorNoise
from halfcar_sim.plant import HalfCarParams
from halfcar_sim.supervisor import Limits
from road_profile_publisher.config import ROAD_DEFAULTS, ROAD_TYPES, build_road
from suspension_common import yaml_text
from suspension_common.schema import scenario_keys
from suspension_common.timegrid import step_period_ns
from suspension_common.vehicle import Geometry

from .closedloop import PAPER_X0, LoopSpec

# The controller's keys and their types: its schema's (ControllerConfig), the channel gains nested.
_CONTROLLER_SCHEMA = scenario_keys(ControllerConfig)
# The nested sections of controller (heave, pitch: the channel gains; nn: the nn regressor's basis).
CONTROLLER_GROUPS = tuple(k for k, v in _CONTROLLER_SCHEMA.items() if isinstance(v, dict))
CONTROLLER_KEYS = {k: (dict if isinstance(v, dict) else v) for k, v in _CONTROLLER_SCHEMA.items()}
NOISE_KEYS = {name: (list if isinstance(d, list) else bool if isinstance(d, bool) else int if isinstance(d, int)
                     else float) for name, d, *_ in NOISE_FIELDS}
MONITOR_KEYS = {'deflection_limit': float, 'warn_fraction': float}
ACTUATOR_KEYS = {'force_limit': float, 'slew_limit': float, 'bandwidth_hz': float, 'delay_steps': int}
TOP_KEYS = {'name': str, 'description': str, 'duration': float, 'rate': float, 'mode': str,
            'command_timeout': float, 'lost_pace': float, 'initial_state': list, 'plant': dict, 'road': dict,
            'controller': dict, 'noise': dict, 'monitor': dict, 'actuator': dict, 'plant_events': list}
ROAD_KEY_TYPES = {k: (str if isinstance(v, str) else int if isinstance(v, int) else float)
                  for k, v in ROAD_DEFAULTS.items()}
PARAM_KEYS = {k: float for k in HalfCarParams.field_names()}
COMPONENT_KEYS = components.KEYS
PLANT_KEYS = {**PARAM_KEYS, **COMPONENT_KEYS}

SCENARIO_DIR = Path(__file__).resolve().parent.parent / 'scenarios'


class ScenarioError(ValueError):
    """A scenario that cannot run; the message names the file and the key."""


def _check(where: str, data: Any, keys: dict, src: str) -> dict:
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ScenarioError(f'{src}: {where or "scenario"} must be a mapping, got {type(data).__name__}')
    out = {}
    for k, v in data.items():
        path = f'{where}.{k}' if where else str(k)
        if k not in keys:
            raise ScenarioError(f'{src}: unknown key {path!r}; valid keys here: {", ".join(sorted(keys))}')
        want = keys[k]
        if want is float:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ScenarioError(f'{src}: {path} must be a number, got {v!r}')
            v = float(v)
            if not math.isfinite(v):
                raise ScenarioError(f'{src}: {path} must be finite, got {v!r}')
        elif want is int:
            if isinstance(v, bool) or not isinstance(v, int):
                raise ScenarioError(f'{src}: {path} must be an integer, got {v!r}')
        elif want is bool:
            if not isinstance(v, bool):
                raise ScenarioError(f'{src}: {path} must be true or false, got {v!r}')
        elif want is str:
            if not isinstance(v, str):
                raise ScenarioError(f'{src}: {path} must be a string, got {v!r}')
        elif want is list and k == 'plant_events':
            if not isinstance(v, list) or not all(isinstance(e, dict) for e in v):
                raise ScenarioError(f'{src}: {path} must be a list of mappings {{t: s, FIELD: value}}, got {v!r}')
            v = [_check(f'{path}[{i}]', e, {'t': float, **PARAM_KEYS}, src) for i, e in enumerate(v)]
        elif want is list:
            if not isinstance(v, list) or not all(isinstance(e, (int, float)) and not isinstance(e, bool)
                                                  for e in v):
                raise ScenarioError(f'{src}: {path} must be a list of numbers, got {v!r}')
            v = [float(e) for e in v]
        elif want is dict and not isinstance(v, dict):
            raise ScenarioError(f'{src}: {path} must be a mapping, got {v!r}')
        out[k] = v
    return out


@dataclass
class Scenario:
    name: str
    source: str
    data: dict          # the validated mapping, defaults not filled in

    # -- derived views -------------------------------------------------------------------
    @property
    def duration(self) -> float:
        return self.data.get('duration', 10.0)

    @property
    def rate(self) -> float:
        return self.data.get('rate', 1000.0)

    @property
    def mode(self) -> str:
        return self.data.get('mode', 'lockstep')

    @property
    def law(self) -> str:
        return self.data.get('controller', {}).get('law', 'proposed_normalized')

    @property
    def regressor(self) -> str:
        return self.data.get('controller', {}).get('regressor', 'piecewise')

    def plant_params(self) -> HalfCarParams:
        return HalfCarParams().with_overrides(**{k: v for k, v in self.data.get('plant', {}).items()
                                                 if k not in COMPONENT_KEYS})

    def plant_components(self) -> PlantComponents:
        """The plant's real components (one-sided tyres, curves, bump stops); the paper's model by default."""
        return PlantComponents.from_mapping(self.data.get('plant', {}))

    def plant_events(self) -> list[PlantEvent]:
        return PlantEvent.parse(self.data.get('plant_events', []))

    def final_plant_params(self) -> HalfCarParams:
        """The plant's parameters after the last plant event (the truth at the end of the run)."""
        p = self.plant_params()
        for ev in self.plant_events():
            p = p.with_overrides(**ev.overrides)
        return p

    def road_config(self) -> dict:
        """The road keys; the wheelbase is the plant's a + b unless the scenario sets road.wheelbase."""
        road = dict(self.data.get('road', {'type': 'bump'}))
        road.setdefault('wheelbase', self.plant_params().wheelbase)
        return road

    def geometry(self) -> Geometry:
        """The plant's a, b, the controller's and the road's wheelbase as this scenario runs them."""
        p, c = self.plant_params(), self.controller_config()
        return Geometry(p.a, p.b, c.a, c.b, float(self.road_config()['wheelbase']))

    def initial_state(self) -> list:
        return list(self.data.get('initial_state', PAPER_X0))

    def controller_config(self) -> ControllerConfig:
        """The controller's configuration: the scenario's ``controller`` keys over the defaults; the known
        geometry a, b is the plant's unless the scenario sets controller.a / controller.b."""
        c = self.data.get('controller', {})
        p = self.plant_params()
        flat = {'a': p.a, 'b': p.b, **{k: v for k, v in c.items() if k not in CONTROLLER_GROUPS}}
        for g in CONTROLLER_GROUPS:
            flat.update({f'{g}.{k}': v for k, v in c.get(g, {}).items()})
        flat['rate'] = self.rate
        return ControllerConfig.from_params(flat)

    def noise(self) -> SensorNoise | None:
        n = self.data.get('noise')
        if not n:
            return None
        return SensorNoise.from_mapping(n)

    def actuators(self):
        from halfcar_sim.stepper import ActuatorLimits
        a = self.data.get('actuator', {})
        return ActuatorLimits(a.get('force_limit', ActuatorLimits.FORCE_LIMIT), a.get('slew_limit', 0.0),
                              a.get('bandwidth_hz', 0.0), a.get('delay_steps', 0))

    def loop_spec(self) -> LoopSpec:
        return LoopSpec(plant=self.plant_params(), components=self.plant_components(), road=self.road_config(),
                        controller=self.controller_config(),
                        x0=self.initial_state(), rate=self.rate, duration=self.duration, noise=self.noise(),
                        actuators=self.actuators(), plant_events=self.plant_events(),
                        command_timeout=self.data.get('command_timeout', Limits.command_timeout),
                        lost_pace=self.data.get('lost_pace', Limits.lost_pace))

    # -- node parameters -----------------------------------------------------------------
    def node_parameters(self) -> dict[str, dict]:
        """ROS parameters of each node, keyed by node name (for --params-file)."""
        p = self.plant_params()
        n = self.data.get('noise', {})
        plant = {'mode': self.mode, 'rate': self.rate, 'duration': self.duration,
                 'command_timeout': self.data.get('command_timeout', Limits.command_timeout),
                 'lost_pace': self.data.get('lost_pace', Limits.lost_pace),
                 'initial_state': [float(v) for v in self.initial_state()],
                 'plant_events': yaml.safe_dump(self.data['plant_events'], default_flow_style=True).strip()
                 if self.data.get('plant_events') else ''}
        plant.update({f'noise_{k}': n.get(k, d) for k, d, *_ in NOISE_FIELDS})
        plant.update({f'plant.{k}': float(getattr(p, k)) for k in HalfCarParams.field_names()})
        act = self.actuators()
        plant.update({'actuator.force_limit': act.force_limit, 'actuator.slew_limit': act.slew_limit,
                      'actuator.bandwidth_hz': act.bandwidth_hz, 'actuator.delay_steps': act.delay_steps})
        plant.update(component_parameters(self.plant_components()))
        road = {**ROAD_DEFAULTS, **self.road_config(), 'rate': self.rate, 'duration': self.duration}
        road = {k: (float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) and k != 'seed' else v)
                for k, v in road.items()}
        ctrl = self.controller_config().to_params()
        mon = self.monitor_settings()
        return {'road_profile_publisher': road, 'halfcar_sim': plant, 'adaptive_suspension_controller': ctrl,
                'suspension_monitor': mon}

    def estimates_every(self) -> int:
        return self.controller_config().estimates_every

    def monitor_settings(self) -> dict:
        """deflection_limit [m] and warn_fraction, the monitor's defaults where the scenario says nothing."""
        return {'deflection_limit': DEFLECTION_LIMIT, 'warn_fraction': WARN_FRACTION, **self.data.get('monitor', {})}

    def with_overrides(self, law=None, regressor=None, duration=None, mode=None) -> 'Scenario':
        data = copy.deepcopy(self.data)
        if law is not None:
            set_law(data, law)
        if regressor is not None:
            c = data.setdefault('controller', {})
            if c.get('regressor', 'piecewise') != regressor:
                for ch in ('heave', 'pitch'):        # a Gamma sized for the other regressor cannot carry over
                    c.get(ch, {}).pop('Gamma', None)
            c['regressor'] = regressor
        if duration is not None:
            data['duration'] = float(duration)
        if mode is not None:
            data['mode'] = mode
        return validate(data, self.source)

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.data, sort_keys=False)


# The paper's fields a component replaces: a plant event that changes one of them would change nothing.
REPLACED_BY = {'spring_curve': ('k_f1', 'k_r1', 'k_nf1', 'k_nr1'), 'damper_curve': ('b_e', 'b_c')}


def _check_replaced(comp: PlantComponents, events: list):
    for i, ev in enumerate(events):
        for key, fields in REPLACED_BY.items():
            hit = sorted(set(ev) & set(fields))
            if hit and getattr(comp, key) is not None:
                raise ValueError(f'plant_events[{i}] changes {", ".join(hit)}, which plant.{key} replaces: '
                                 'the event would change nothing (change the curve instead)')


def component_parameters(comp: PlantComponents) -> dict:
    """The plant node's component parameters: plant.tyre_contact, and each curve and the bump stop as a
    YAML mapping ('' where the paper's model is kept)."""
    m = comp.to_mapping()
    out = {'plant.tyre_contact': comp.tyre_contact}
    for k in components.MAPPED:
        out[f'plant.{k}'] = yaml.safe_dump(m[k], default_flow_style=True).strip() if k in m else ''
    out['plant.fmu'] = yaml.safe_dump(comp.fmu.to_mapping(), default_flow_style=True).strip() if comp.fmu else ''
    return out


def set_law(data: dict, law: str) -> dict:
    """Set controller.law in a scenario mapping (in place). proposed_iv gets the settings it was tuned
    with (controller.IV_SETTINGS: its probe, filters, memory) where the scenario sets no probe; another
    law leaves out those of the settings that a proposed_iv scenario holds as tuned."""
    c = data.setdefault('controller', {})
    if law == 'proposed_iv' and not any(c.get('probe_amplitude', [0.0])):
        for k, v in IV_SETTINGS.items():
            c[k] = {**c.get(k, {}), **v} if isinstance(v, dict) else copy.deepcopy(v)
    elif law != 'proposed_iv' and c.get('law') == 'proposed_iv':
        for k, v in IV_SETTINGS.items():
            if isinstance(v, dict):
                ch = c.get(k, {})
                for key in [key for key, val in v.items() if ch.get(key) == val]:
                    del ch[key]
            elif c.get(k) == v:
                del c[k]
    c['law'] = law
    return data


def _check_keys(data: Any, src: str) -> dict:
    """Every key known and of its type, each section checked (defaults not filled in)."""
    top = _check('', data, TOP_KEYS, src)
    if 'name' not in top:
        raise ScenarioError(f'{src}: missing key "name"')
    top['plant'] = _check('plant', top.get('plant'), PLANT_KEYS, src)
    top['road'] = _check('road', top.get('road'), ROAD_KEY_TYPES, src)
    ctrl = _check('controller', top.get('controller'), CONTROLLER_KEYS, src)
    for g in CONTROLLER_GROUPS:
        if g in ctrl:
            ctrl[g] = _check(f'controller.{g}', ctrl[g], _CONTROLLER_SCHEMA[g], src)
    top['controller'] = ctrl
    for k, keys in (('noise', NOISE_KEYS), ('monitor', MONITOR_KEYS), ('actuator', ACTUATOR_KEYS)):
        if k in top:
            top[k] = _check(k, top[k], keys, src)
    for k in ('plant', 'road', 'controller'):
        if not top[k]:
            top.pop(k)
    return top


def _check_choices(top: dict, src: str):
    """The names (mode, law, regressor, road type) and the simple bounds, with the valid values."""
    ctrl = top.get('controller', {})
    mode = top.get('mode', 'lockstep')
    if mode not in ('lockstep', 'realtime'):
        raise ScenarioError(f'{src}: mode {mode!r} is not valid; valid modes: lockstep, realtime')
    law = ctrl.get('law', 'proposed_normalized')
    if law not in LAWS:
        raise ScenarioError(f'{src}: controller.law {law!r} is not valid; valid laws: {", ".join(LAWS)}')
    reg = ctrl.get('regressor', 'piecewise')
    if reg not in REGRESSORS:
        raise ScenarioError(f'{src}: controller.regressor {reg!r} is not valid; valid regressors: '
                            f'{", ".join(REGRESSORS)}')
    road = top.get('road', {})
    if road.get('type', 'bump') not in ROAD_TYPES:
        raise ScenarioError(f'{src}: road.type {road.get("type")!r} is not valid; valid types: {", ".join(ROAD_TYPES)}')
    if 'csv_path' in road and road['csv_path'] and not Path(road['csv_path']).is_absolute():
        road['csv_path'] = str((Path(src).parent / road['csv_path']).resolve())
    for k, lo in (('duration', 0.0), ('rate', 0.0), ('command_timeout', 0.0)):
        if k in top and not top[k] > lo:
            raise ScenarioError(f'{src}: {k} must be > {lo:g}, got {top[k]}')
    if top.get('lost_pace', 0.0) < 0.0:
        raise ScenarioError(f'{src}: lost_pace must be >= 0 (0: as fast as possible), got {top["lost_pace"]}')
    plant = top.get('plant', {})
    if isinstance(plant.get('fmu'), str) and plant['fmu'] and not Path(plant['fmu']).expanduser().is_absolute():
        plant['fmu'] = str((Path(src).parent / plant['fmu']).resolve())
    if 'fmu' in plant and ('initial_state' in top or top.get('plant_events')):
        raise ScenarioError(f'{src}: an FMU plant starts from its own state and takes no plant_events: set '
                            'its parameters in plant.fmu_parameters instead of initial_state / plant_events')
    if 'initial_state' in top and len(top['initial_state']) != 8:
        raise ScenarioError(f'{src}: initial_state needs 8 values (x1..x8), got {len(top["initial_state"])}')


def validate(data: Any, src: str = '<scenario>') -> Scenario:
    """Check a scenario mapping completely; raise ScenarioError naming file and key."""
    top = _check_keys(data, src)
    _check_choices(top, src)
    sc = Scenario(top['name'], src, top)
    # Values: let the cores judge them (their schemas and constructors), and say where the value came from.
    try:
        step_period_ns(sc.rate)
        sc.plant_params()
        comp = sc.plant_components()
        _check_replaced(comp, top.get('plant_events', []))
        if comp.fmu is not None:
            comp.fmu.connect()      # the file, its FMI version and kind, the mapping's names: before anything starts
        build_road(sc.road_config())
        from adaptive_suspension_controller.controller import SuspensionController
        SuspensionController(sc.controller_config())
        sc.noise()
        sc.actuators()
        sc.plant_events()
        from adaptive_suspension_controller.monitor import PerformanceMonitor
        PerformanceMonitor(**sc.monitor_settings())
    except ValueError as exc:
        text = str(exc)
        if text.startswith(('controller a ', 'controller b ')) and text[11] not in top.get('controller', {}):
            text += ' (controller.a and controller.b are the plant\'s unless set: plant.a, plant.b)'
        raise ScenarioError(f'{src}: {text}') from None
    return sc


def shipped() -> dict[str, Path]:
    return {p.stem: p for p in sorted(scenario_dir().glob('*.yaml'))}


def scenario_dir() -> Path:
    """The shipped scenarios: the package's share directory, or the source tree."""
    try:
        from ament_index_python.packages import get_package_share_directory
        d = Path(get_package_share_directory('suspension_bringup')) / 'scenarios'
        if d.is_dir():
            return d
    except Exception:   # not installed: run from the source tree
        pass
    return SCENARIO_DIR


def load(name_or_path: str) -> Scenario:
    """A shipped scenario by name, or a YAML file by path."""
    path = Path(name_or_path)
    if not path.suffix and not path.exists():
        ships = shipped()
        if name_or_path not in ships:
            raise ScenarioError(f'no scenario {name_or_path!r}: not a file, and not one of the shipped scenarios '
                                f'({", ".join(ships)})')
        path = ships[name_or_path]
    if not path.is_file():
        raise ScenarioError(f'{path}: scenario file not found')
    try:
        data = yaml_text.load(path.read_text())
    except yaml.YAMLError as exc:
        raise ScenarioError(f'{path}: not valid YAML: {exc}') from None
    return validate(data, str(path))
