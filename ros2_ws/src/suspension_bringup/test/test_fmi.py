"""Co-simulation (FMI 2.0): the exported plant and controller FMUs against the project's own in-process classes
(stepped by fmpy, alone and connected), an FMU as the plant of a scenario (in process and behind the plant
node), the FMUs run where neither ROS nor the project can be imported, and bad FMUs refused in one line."""
import copy
import json
import os
import shutil
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from fmpy.validation import validate_fmu
from halfcar_sim.plant import HalfCar
from halfcar_sim.stepper import PlantStepper
from suspension_bringup import fmu_export
from suspension_bringup import scenario as S
from suspension_bringup.bagio import read_messages
from suspension_bringup.closedloop import run_closed_loop
from suspension_bringup.cosim import ROAD_INPUTS, cosimulate
from suspension_common.fmu_host import FmuInstance
from suspension_common.vehicle import STATE_NAMES

ROOT = Path(__file__).resolve().parents[4]
ONE_SIDED = {'tyre_contact': 'one_sided', 'bump_stop': {'clearance': 0.02, 'stiffness': 2.0e6, 'exponent': 1.5},
             'damper_curve': {'velocity': [-1.0, -0.1, 0.0, 0.1, 1.0], 'front': [-3000.0, -600.0, 0.0, 900.0, 4000.0],
                              'rear': [-3200.0, -650.0, 0.0, 950.0, 4200.0]}}
HELD_OUT = {'name': 'fmi_held_out', 'duration': 4.0, 'plant': {'M': 1750.0, 'I': 820.0},
            'road': {'type': 'iso8608', 'iso_class': 'C', 'speed': 60 / 3.6, 'seed': 11}}


@pytest.fixture(scope='module')
def fmus(tmp_path_factory):
    plant, ctrl = fmu_export.export(tmp_path_factory.mktemp('fmu'))
    return str(plant), str(ctrl)


def _description(path):
    with zipfile.ZipFile(path) as z:
        return ET.fromstring(z.read('modelDescription.xml'))


def _fmu_plant_parameters(sc) -> dict:
    """The plant FMU's parameters for a scenario's plant (its node parameters of the same names)."""
    node = sc.node_parameters()['halfcar_sim']
    out = {k: v for k, v in node.items() if k.startswith(('plant.', 'actuator.')) and k != 'plant.fmu'}
    for key in ('plant.spring_curve', 'plant.damper_curve', 'plant.bump_stop'):
        out[key] = json.dumps(yaml.safe_load(out[key])) if out[key] else ''
    out.update({f'initial_state[{i + 1}]': float(v) for i, v in enumerate(sc.loop_spec().x0)})
    return out


def test_exported_fmus_validate_and_carry_the_projects_units_and_descriptions(fmus):
    plant, ctrl = fmus
    assert validate_fmu(plant) == [] and validate_fmu(ctrl) == []
    md = _description(plant)
    assert md.get('fmiVersion') == '2.0' and md.find('CoSimulation') is not None
    var = {v.get('name'): v for v in md.iter('ScalarVariable')}
    assert var['plant.M'].find('Real').get('unit') == 'kg' and 'sprung (body) mass' in var['plant.M'].get('description')
    assert float(var['plant.k_f1'].find('Real').get('start')) == 15000.0
    assert var['actuator.force_limit'].find('Real').get('unit') == 'N'
    assert var['initial_state[3]'].find('Real').get('unit') == 'rad'
    assert var['u1'].get('causality') == 'input' and var['front_tyre_load'].get('causality') == 'output'
    units = {u.get('name'): u.find('BaseUnit').attrib for u in md.iter('Unit')}
    assert units['N/m'] == {'kg': '1', 's': '-2'} and units['rad/s^2'] == {'s': '-2', 'rad': '1'}
    cv = {v.get('name'): v for v in _description(ctrl).iter('ScalarVariable')}
    assert cv['heave.Lambda'].find('Real').get('unit') == '1/s'
    assert cv['law'].find('String').get('start') == 'proposed_normalized'
    assert 'e_modification' in cv['law'].get('description')
    assert cv['mass_hat'].get('causality') == 'output' and cv['mass_hat'].find('Real').get('unit') == 'kg'


def _commands(spec):
    """The in-process run and the commands its controller gave (before the plant's actuator model)."""
    cmds = {}
    r = run_closed_loop(spec, observer=lambda k, y, out, rec, r_k, ctrl: cmds.__setitem__(k, (out.u1, out.u2)))
    return r, np.array([cmds[k] for k in range(len(r.t))])


@pytest.mark.parametrize('data', [
    S.load('bump').data,
    # a plant of our own: one-sided tyres, a bump stop, a damper curve and a lagging actuator on a rough road
    dict(HELD_OUT, plant={**HELD_OUT['plant'], **ONE_SIDED}, actuator={'bandwidth_hz': 25.0, 'slew_limit': 2e5},
         road={'type': 'iso8608', 'iso_class': 'E', 'speed': 60 / 3.6, 'seed': 3}),
], ids=['paper_bump', 'one_sided_bump_stop_lag_iso_e'])
def test_plant_fmu_stepped_by_fmpy_equals_the_in_process_plant(fmus, data):
    """fmpy steps the plant FMU at 1 kHz with the in-process run's commands and road: every state, tyre load
    and deflection and the applied forces within 1e-9 of the in-process plant (they are equal)."""
    sc = S.validate(copy.deepcopy(data), data['name'])
    r, cmd = _commands(sc.loop_spec())
    fmu = FmuInstance(fmus[0], _fmu_plant_parameters(sc))
    try:
        put = fmu.setter(('u1', 'u2') + ROAD_INPUTS)
        get = fmu.getter(STATE_NAMES + ('front_tyre_load', 'rear_tyre_load', 'front_deflection', 'rear_deflection',
                                        'u1_applied', 'u2_applied'))
        assert np.array_equal(get()[:8], r.x[0])
        worst = np.zeros(3)
        for k in range(len(r.t) - 1):
            put([cmd[k, 0], cmd[k, 1], *r.road[k], *r.road[k + 1]])
            fmu.step(k * 1e-3, 1e-3)
            y = np.array(get())
            o = r.outputs[k + 1]
            worst = np.maximum(worst, [np.max(np.abs(y[:8] - r.x[k + 1])),
                                       np.max(np.abs(y[8:12] - o[[6, 7, 2, 3]])), np.max(np.abs(y[12:] - r.u[k]))])
    finally:
        fmu.close()
    assert np.all(worst <= 1e-9), worst
    if 'actuator' in data:      # the lag acted: applied forces are not the commands
        assert np.max(np.abs(r.u - cmd)) > 10.0


@pytest.mark.parametrize('data,controller', [
    (S.load('bump').data, {}),
    (HELD_OUT, {'law': 'sigma_modification', 'heave.Lambda': 8.0}),
], ids=['paper_bump', 'held_out_sigma_modification'])
def test_plant_and_controller_fmus_connected_by_fmpy_equal_the_in_process_closed_loop(fmus, data, controller):
    """The two FMUs, Gauss-Seidel at 1 kHz: M_hat, I_hat, the forces and the states within 1e-9 of the
    in-process closed loop of the same scenario (they are equal)."""
    data = copy.deepcopy(data)
    ctrl = data.setdefault('controller', {})
    ctrl.update({k: v for k, v in controller.items() if '.' not in k})
    for k, v in controller.items():
        if '.' in k:
            g, name = k.split('.')
            ctrl.setdefault(g, {})[name] = v
    sc = S.validate(data, data['name'])
    spec = sc.loop_spec()
    r = run_closed_loop(spec)
    c = cosimulate(fmus[0], fmus[1], spec.road, spec.duration, plant_parameters=_fmu_plant_parameters(sc),
                   controller_parameters=controller)
    assert np.max(np.abs(c.mass_hat - r.mass_hat)) <= 1e-9 and np.max(np.abs(c.inertia_hat - r.inertia_hat)) <= 1e-9
    assert np.max(np.abs(c.u - r.u)) <= 1e-9 and np.max(np.abs(c.x - r.x)) <= 1e-9
    assert np.max(np.abs(r.u)) > 100.0 and abs(r.mass_hat[-1] - r.mass_hat[0]) > 1.0    # it did control and adapt


CHILD = textwrap.dedent('''
    import importlib.abc, json, sys
    class NoRos(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path, target=None):
            if name.split('.')[0] in ('rclpy', 'rcl_interfaces', 'suspension_msgs', 'std_msgs'):
                raise ImportError(name + ' is blocked: the FMU must not need ROS')
    sys.meta_path.insert(0, NoRos())
    for pkg in ('halfcar_sim', 'suspension_common', 'adaptive_suspension_controller', 'suspension_bringup'):
        try:
            __import__(pkg)
        except ImportError:
            continue
        sys.exit(pkg + ' can be imported: the test would not show the FMU self-contained')
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    def start(path, name):
        md = read_model_description(path)
        vr = {v.name: v.valueReference for v in md.modelVariables}
        f = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
        f.instantiate(); f.setupExperiment(startTime=0.0); f.enterInitializationMode(); f.exitInitializationMode()
        return f, vr
    plant, pv = start(sys.argv[1], 'plant')
    ctrl, cv = start(sys.argv[2], 'controller')
    states = [pv[n] for n in ('y_c', 'y_c_dot', 'phi', 'phi_dot', 'y_1', 'y_1_dot', 'y_2', 'y_2_dot',
                              'u1_applied', 'u2_applied')]
    cin = [cv[n] for n in ('y_c', 'y_c_dot', 'phi', 'phi_dot', 'y_1', 'y_1_dot', 'y_2', 'y_2_dot',
                           'u1_applied', 'u2_applied')]
    rows = []
    for k in range(500):
        y = plant.getReal(states)
        ctrl.setReal(cin, y)
        ctrl.doStep(k * 1e-3, 1e-3)
        u = ctrl.getReal([cv['u1'], cv['u2'], cv['theta1_hat'], cv['theta2_hat']])
        plant.setReal([pv['u1'], pv['u2']], u[:2])
        plant.doStep(k * 1e-3, 1e-3)
        rows.append(y[:8] + u)
    print(json.dumps(rows))
''')


def test_the_exported_fmus_run_where_neither_ros_nor_the_project_can_be_imported(fmus, tmp_path):
    """A plain Python (no PYTHONPATH: the project's packages cannot be imported; ROS imports blocked) loads both
    FMUs with fmpy and closes the loop on a flat road for 0.5 s: the states, commands and estimates of the
    in-process loop (the FMUs carry the code they run; there they run the plain Python kernels, which agree with
    numba's to the last bits: 3e-13 m, 3e-9 N seen)."""
    env = {k: v for k, v in os.environ.items() if k not in ('PYTHONPATH', 'AMENT_PREFIX_PATH')}
    (tmp_path / 'child.py').write_text(CHILD)
    res = subprocess.run([sys.executable, str(tmp_path / 'child.py'), *fmus], env=env, cwd=tmp_path,
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    rows = np.array(json.loads(res.stdout))
    r = run_closed_loop(S.validate({'name': 'flat', 'duration': 0.5, 'road': {'type': 'flat'}}, 'flat').loop_spec())
    assert np.max(np.abs(rows[:, :8] - r.x)) <= 1e-10 and np.max(np.abs(rows[:, 8:10] - r.u)) <= 1e-6
    assert np.max(np.abs(rows[:, 10:] / r.theta - 1.0)) <= 1e-10 and np.max(np.abs(r.u)) > 100.0


def test_the_plant_fmu_runs_in_a_plain_c_host(fmus, tmp_path):
    """A C program (fmi_host.c: dlopen, the FMI 2.0 calls, nothing else) steps the plant FMU 1000 times with no
    input: the states equal the project's plant, passive on a flat road, bit for bit. What a tool that is not
    Python (OpenModelica, Simulink) needs of the machine: the CPython library loadable (LD_PRELOAD, pythonfmu's
    binary does not link it), PYTHONHOME and numpy on PYTHONPATH (README, Co-simulation)."""
    import sysconfig

    import numpy
    from fmpy import extract, read_model_description
    lib = Path(sysconfig.get_config_var('LIBDIR')) / (sysconfig.get_config_var('INSTSONAME') or '')
    if shutil.which('gcc') is None or not lib.is_file():
        pytest.skip('needs gcc and a shared libpython')
    host = tmp_path / 'fmi_host'
    subprocess.run(['gcc', '-O1', '-I', str(Path(numpy.__file__).parents[1] / 'fmpy' / 'c-code'), '-o', str(host),
                    str(Path(__file__).with_name('fmi_host.c')), '-ldl'], check=True, timeout=120)
    md = read_model_description(fmus[0])
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = Path(extract(fmus[0]))
    env = {'PATH': '/usr/bin:/bin', 'LD_PRELOAD': str(lib), 'PYTHONHOME': sys.base_prefix,
           'PYTHONPATH': str(Path(numpy.__file__).parents[1])}
    res = subprocess.run([str(host), str(unzipped / 'binaries' / 'linux64' / 'HalfCarPlant.so'),
                          (unzipped / 'resources').as_uri(), md.guid, '1000', '0.001',
                          *(str(vr[n]) for n in STATE_NAMES)],
                         env=env, capture_output=True, text=True, timeout=300)
    shutil.rmtree(unzipped, ignore_errors=True)
    assert res.returncode == 0, res.stderr[-3000:]
    st = PlantStepper(HalfCar(), 1000.0, (0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0))
    for _ in range(1000):
        st.advance(0.0, 0.0, 0, (0.0,) * 4, (0.0,) * 4)
    assert [float(v) for v in res.stdout.split()] == list(st.x) and abs(st.x[0]) > 1e-4


def _fmu_scenario(plant_fmu, data, **plant):
    d = copy.deepcopy(data)
    d['name'] = d['name'] + '_fmu'
    d.pop('initial_state', None)
    d['plant'] = {**d.get('plant', {}), 'fmu': plant_fmu, **plant}
    return d


@pytest.mark.parametrize('data', [S.load('bump').data, dict(HELD_OUT, noise={'sigma': [1e-4, 1e-3] * 4, 'seed': 2})],
                         ids=['paper_bump', 'held_out_noisy'])
def test_an_fmu_plant_in_a_scenario_gives_the_in_process_loop_bit_for_bit(fmus, data):
    """plant: {fmu: HalfCarPlant.fmu} (every signal connected by name; the vehicle's parameters told the FMU in
    fmu_parameters): the in-process loop's states, commands, estimates and ground truth equal the native
    plant's bit for bit, sensor noise included."""
    native = S.validate(copy.deepcopy(data), data['name'])
    params = {k: v for k, v in _fmu_plant_parameters(native).items() if not k.startswith('initial_state')}
    sc = S.validate(_fmu_scenario(fmus[0], data, fmu_parameters=params), 'fmu')
    assert sc.plant_components().fmu is not None
    a, b = run_closed_loop(native.loop_spec()), run_closed_loop(sc.loop_spec())
    for name in ('x', 'y', 'u', 'theta', 'outputs', 'road'):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


@pytest.mark.parametrize('plant,pattern', [
    ({'fmu': 'no/such.fmu'}, r'FMU .*no/such.fmu: no such file'),
    ({'fmu': 'FMI3'}, r'FMI 3.0, not 2.0'),
    ({'fmu': 'ME'}, r'model exchange only; a co-simulation FMU is needed'),
    ({'fmu': 'PLANT', 'outputs': {'y_c': 'z_body'}}, r"output 'z_body' is not a variable of it; its output/local "
                                                     r"variables: front_bump_stop_force"),
    ({'fmu': 'PLANT', 'inputs': {'u1': 'y_c'}}, r"input 'y_c' is a output"),
    ({'fmu': 'PLANT', 'outputs': {'heave': 'y_c'}}, r"plant.outputs names 'heave', not plant signals; valid: u1|y_c"),
    ({'fmu': 'PLANT', 'fmu_parameters': {'plant.mass': 1.0}}, r"parameter 'plant.mass' is not a variable of it"),
    ({'fmu': 'PLANT', 'outputs': {'heave_accel': 'heave_accel'}}, r"gives none of the plant's states"),
], ids=['missing', 'fmi3', 'model_exchange', 'no_variable', 'wrong_causality', 'no_signal', 'no_parameter',
        'no_state'])
def test_bad_fmus_and_mappings_are_refused_in_one_line_before_anything_starts(fmus, tmp_path, plant, pattern):
    kinds = {'FMI3': ('3.0', '<CoSimulation modelIdentifier="x"/>'),
             'ME': ('2.0', '<ModelExchange modelIdentifier="x"/>')}
    if plant['fmu'] in kinds:
        version, kind = kinds[plant['fmu']]
        path = tmp_path / f'{plant["fmu"]}.fmu'
        with zipfile.ZipFile(path, 'w') as z:
            z.writestr('modelDescription.xml', f'<?xml version="1.0"?><fmiModelDescription fmiVersion="{version}" '
                       f'modelName="x" guid="{{0}}" instantiationToken="{{0}}">{kind}<ModelVariables/>'
                       '<ModelStructure/></fmiModelDescription>')
        plant = dict(plant, fmu=str(path))
    elif plant['fmu'] == 'PLANT':
        plant = dict(plant, fmu=fmus[0])
    f = tmp_path / 'bad.yaml'
    f.write_text(yaml.safe_dump({'name': 'bad', 'plant': plant}))
    with pytest.raises(S.ScenarioError, match=pattern) as exc:
        S.load(str(f))
    assert str(f) in str(exc.value) and '\n' not in str(exc.value)


def test_run_scenario_refuses_a_bad_fmu_with_exit_2_and_one_line(tmp_path, ros_env):
    f = tmp_path / 'bad.yaml'
    f.write_text('name: bad\nplant: {fmu: missing.fmu}\n')
    res = subprocess.run(['bash', str(ROOT / 'scripts/run_scenario.sh'), str(f), '--out', str(tmp_path / 'out')],
                         env=ros_env, capture_output=True, text=True, timeout=300)
    err = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert res.returncode == 2 and len(err) == 1 and 'missing.fmu: no such file' in err[0], res.stderr
    assert not (tmp_path / 'out').exists()


def test_an_fmu_plant_runs_behind_the_plant_node(fmus, tmp_path, ros_env):
    """The exported plant FMU as the plant of the ROS graph (lockstep, 2 s of the bump): the bag's states equal
    the in-process native run's bit for bit, and the controller's estimates too."""
    data = dict(S.load('bump').data, duration=2.0)
    f = tmp_path / 'fmu_bump.yaml'
    f.write_text(yaml.safe_dump(_fmu_scenario(fmus[0], data)))
    out = tmp_path / 'run'
    res = subprocess.run(['bash', str(ROOT / 'scripts/run_scenario.sh'), str(f), '--out', str(out)], env=ros_env,
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    r = run_closed_loop(S.validate(copy.deepcopy(data), 'bump').loop_spec())
    states, est = {}, {}
    for topic, _, msg in read_messages(out / 'bag', ['/halfcar/state', '/suspension/estimates']):
        if topic == '/halfcar/state':
            states[msg.step] = [getattr(msg, n) for n in STATE_NAMES]
        else:
            est[(msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec) // 10**6] = msg.theta1_hat, msg.theta2_hat
    assert sorted(states) == list(range(2000))
    assert np.array_equal(np.array([states[k] for k in range(2000)]), r.x)
    assert len(est) >= 190 and all(np.array_equal(v, r.theta[k]) for k, v in est.items())


REFERENCE = os.environ.get('SUSPENSION_REFERENCE_FMUS', '')


@pytest.mark.skipif(not os.path.isfile(os.path.join(REFERENCE, 'BouncingBall.fmu')),
                    reason='SUSPENSION_REFERENCE_FMUS: a folder of the FMI Reference FMUs (FMI 2.0), built by the user '
                           '(README, Co-simulation)')
def test_an_outside_fmu_drives_the_stack_through_the_mapping():
    """The FMI Reference FMUs (C, their own solvers and events; not made by this project) as plants:
    BouncingBall's h, v as the body's heave and rate through the in-process loop give fmpy's own simulation of
    it step for step, and its physics (first impact at sqrt(2 h0 / g)); Feedthrough's output, connected as the
    heave, is the front force command of the step before (the input path, step by step)."""
    import fmpy
    ball = os.path.join(REFERENCE, 'BouncingBall.fmu')
    sc = S.validate({'name': 'ball', 'duration': 2.0, 'road': {'type': 'flat'}, 'controller': {'law': 'passive'},
                     'plant': {'fmu': ball, 'outputs': {'y_c': 'h', 'y_c_dot': 'v'}}}, 'ball')
    r = run_closed_loop(sc.loop_spec())
    ref = fmpy.simulate_fmu(ball, stop_time=2.0, output_interval=1e-3, step_size=1e-3, output=['h', 'v'])
    n = min(len(ref), len(r.t))
    assert np.array_equal(r.x[:n, 0], ref['h'][:n]) and np.array_equal(r.x[:n, 1], ref['v'][:n])
    assert np.all(r.x[:, 2:] == 0.0)
    first = int(np.argmax(np.diff(r.x[:, 1]) > 0))          # the first bounce: the velocity turns upwards
    assert abs(first * 1e-3 - np.sqrt(2 * 1.0 / 9.81)) < 2e-3
    feed = os.path.join(REFERENCE, 'Feedthrough.fmu')
    sc = S.validate({'name': 'feed', 'duration': 0.5, 'road': {'type': 'flat'},
                     'controller': {'law': 'passive', 'probe_amplitude': [0.01, 0.01]},
                     'plant': {'fmu': feed, 'inputs': {'u1': 'Float64_continuous_input'},
                               'outputs': {'y_c': 'Float64_continuous_output'}}}, 'feed')
    r, cmd = _commands(sc.loop_spec())
    assert np.max(np.abs(cmd[:, 0])) > 1e-3 and np.array_equal(r.x[1:, 0], r.u[:-1, 0])
