"""The plant node's parameter table (one row per parameter, with its unit and range).

Kept apart from the node so that the table can be read (defaults, the parameter files' test)
without starting anything.
"""
from __future__ import annotations

from suspension_common.blocks import TRUTH_BLOCK
from suspension_common.params import Param

from .components import TYRE_CONTACTS
from .noise import FIELDS as NOISE_FIELDS
from .plant import HalfCarParams
from .stepper import ActuatorLimits, parse_events  # noqa: F401 (parse_events: re-exported)
from .supervisor import Limits

_DEFAULTS = HalfCarParams()

PARAMS = [
    Param('mode', 'lockstep', 'stepping mode', choices=('lockstep', 'realtime'), read_only=True),
    Param('rate', 1000.0, 'plant step rate', 'Hz', 1.0, 100000.0, read_only=True),
    Param('duration', 10.0, 'simulated time to run (0: forever)', 's', 0.0, 1e7, read_only=True),
    Param('command_timeout', Limits.command_timeout, 'wait for a command before the step runs passive', 's',
          1e-4, 60.0),
    Param('wait_for_command', True, 'lockstep: wait for a controller (false: passive open loop)',
          read_only=True),
    Param('startup_timeout', 30.0, 'how long to wait for road, controller and subscribers', 's',
          0.0, 3600.0, read_only=True),
    Param('min_truth_subscribers', 0, 'start only once this many subscribers (monitor, recorder) '
          'are matched on the ground truth', '', 0, 100, read_only=True),
    Param('min_state_subscribers', 1, 'lockstep: start only once this many subscribers (controller, '
          'recorder) are matched on the state', '', 0, 100, read_only=True),
    Param('stepping_priority', 0, 'realtime: SCHED_FIFO priority of the stepping thread (0: as the process; '
          'scripts/run_scenario.sh --realtime sets it where permitted)', '', 0, 99, read_only=True),
    Param('cpu_latency_request', True, 'realtime: hold a 0 us CPU wake-up latency request '
          '(/dev/cpu_dma_latency) while stepping, so that idle CPUs do not halt and wake the loop late',
          read_only=True),
    Param('wait_for_recorder', False, 'start only once the recorder says (bag_recorder/ready) that it hears '
          'every node it waits for, so that a stack started all at once loses nothing', read_only=True),
    Param('initial_state', [0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0],
          'x(0) = [y_c, y_c_dot, phi, phi_dot, y_1, y_1_dot, y_2, y_2_dot]', 'SI', read_only=True),
    Param('plant_events', '', 'changes of plant parameters during the run (a payload), YAML list of mappings '
          'with a simulation time t [s] and plant fields, e.g. "[{t: 10.0, M: 1890.0, I: 937.5}]"',
          read_only=True),
    Param('exit_when_done', True, 'shut the node down after the last step', read_only=True),
    Param('controller_node', 'adaptive_suspension_controller', 'the only node allowed to publish commands '
          '(a command topic with another publisher is refused: passive)', read_only=True),
    Param('road_node', 'road_profile_publisher', 'the only node whose road samples are taken', read_only=True),
    Param('lost_after', 3, 'lockstep: after this many consecutive time-outs the controller counts as lost and '
          'steps run passive without waiting, until a command arrives again', '', 1, 100000),
    Param('resend_after', 0.05, 'lockstep: publish the state of step k again on /halfcar/state/retry when its '
          'command has not come after this wall time (a lost sample is otherwise repaired only by the next '
          'DDS heartbeat)', 's', 1e-3, 60.0),
    Param('lost_pace', 1.0, 'lockstep, controller lost: passive steps run at this multiple of real time, so a '
          'restarted controller finds the run still going (0: as fast as possible)', '', 0.0, 1000.0),
    Param('road_timeout', 1.0, 'wall time to wait for road sample k+1 before holding the last one', 's',
          1e-3, 3600.0),
    Param('max_held_road_steps', 100, 'stop after holding the last road sample for this many steps '
          '(the road preview window)', '', 0, 10**9, read_only=True),
    Param('actuator.force_limit', ActuatorLimits.FORCE_LIMIT, 'plant actuator force limit |u1|, |u2|', 'N', 1.0, 1e7,
          read_only=True),
    Param('actuator.slew_limit', 0.0, 'plant actuator slew-rate limit (0: off)', 'N/s', 0.0, 1e12, read_only=True),
    Param('actuator.bandwidth_hz', 0.0, 'plant actuator first-order lag corner frequency (0: ideal, no lag)', 'Hz',
          0.0, 1e5, read_only=True),
    Param('actuator.delay_steps', 0, 'plant actuator transport delay: a command acts this many steps late', 'steps',
          0, 10000, read_only=True),
    Param('plant.tyre_contact', 'linear', 'tyre model: linear (the paper\'s two-sided spring) or one_sided (the '
          'wheel leaves the road when the total tyre force would be negative)', choices=TYRE_CONTACTS,
          read_only=True),
    Param('plant.spring_curve', '', 'spring force [N] against deflection from static equilibrium [m] per axle, '
          'replacing k1, kn: YAML "{deflection: [...], front: [...], rear: [...]}" (\'\': the paper\'s spring)',
          read_only=True),
    Param('plant.damper_curve', '', 'damper force [N] against deflection rate [m/s] per axle, replacing b_e, b_c: '
          'YAML "{velocity: [...], front: [...], rear: [...]}" (\'\': the paper\'s damper)', read_only=True),
    Param('plant.bump_stop', '', 'elastic stop beyond +-clearance: YAML "{clearance: m, stiffness: N/m^exponent, '
          'exponent: 1}" (\'\': none)', read_only=True),
    Param('plant.fmu', '', 'an FMU as the plant (FMI 2.0 co-simulation): YAML "{path: file.fmu, inputs: {u1: var, '
          '...}, outputs: {y_c: var, ...}, parameters: {var: value}}" (empty mappings: the FMU\'s variables of the '
          'plant signals\' names; \'\': the project\'s model; halfcar_sim.fmu_as_plant)', read_only=True),
    Param('clock_every', 0, 'publish /clock every this many steps (0: 10 in lockstep, fewer wake-ups; 1 in real '
          'time, where the road node then publishes one sample per tick instead of bursts)', '', 0, 100000,
          read_only=True),
    Param('truth_block', TRUTH_BLOCK, 'ground-truth steps per PlantTruthBlock message (fewer, larger messages cost the '
          'plant and its observers less; the last block of a run may be shorter)', '', 1, 1000, read_only=True),
    Param('diagnostics_period', 0.5, 'wall time between plant status messages on /diagnostics', 's', 0.01, 3600.0,
          read_only=True),
] + [Param(f'noise_{name}', default, desc, unit, lo, hi, read_only=True)
     for name, default, desc, unit, lo, hi in NOISE_FIELDS] + [
    Param(f'plant.{name}', float(getattr(_DEFAULTS, name)), f'{HalfCarParams.DESCRIPTIONS[name]} (Table 2)',
          HalfCarParams.UNITS[name], 0.0, 1e9, read_only=True) for name in HalfCarParams.field_names()]
