"""The plant as one component that owns its whole per-step protocol (pure: no ROS, the clock is passed in).

``PlantComponent`` holds the stepper, the command supervisor and the road buffer, and every piece of
the lockstep state that used to be spread over the node and its driver (started, the road wait, the
road held, done, the exit code). Each call takes what arrived (a command, road samples, the intruders
on the command topic, a watchdog tick) with the time ``now`` [s, monotonic] and returns, in order, the
records to deliver:

    StateOut(step, x, forces, accel)  the measured state of step k (the controller answers it)
    RetryOut(step)                    the state of step k again (its command is late)
    ClockOut(step)                    t_k on the clock
    TruthOut(step, row)               the ground truth of step k (a PlantTruthBlock row)
    LogOut(level, text, throttle)     what an operator should read (suspension_common.status)
    DoneOut(exit_code)                the run is over (the last truth block is to be flushed)

The ROS node converts messages to calls and records to messages; the in-process run and the tests
deliver the same records over a synchronous bus (``suspension_bringup.bus``). Real time: the node's
stepping thread keeps the deadlines and calls ``realtime_step``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, NamedTuple, Sequence

from suspension_common.status import ExitCode, LogOut
from suspension_common.vehicle import STATE_NAMES

from .components import MAPPED, PlantComponents
from .fmu_as_plant import make_plant
from .messages import truth_row
from .noise import FIELDS as NOISE_FIELDS
from .noise import SensorNoise
from .plant import HalfCarParams
from .stepper import COMMAND_FRESH, ActuatorLimits, PlantStepper, parse_events
from .supervisor import (
    ERROR,
    INFO,
    NO_FLAGS,
    WARN,
    CommandSupervisor,
    Limits,
    RoadBuffer,
    RoadSilent,
    new_counters,
    plant_status,
)

SILENT = ('road publisher silent: the last sample was held for {held} steps, the preview window; '
          'stopping{where}')


class StateOut(NamedTuple):
    step: int
    x: tuple              # measured x1..x8 [SI]
    forces: tuple         # (u1, u2) [N] applied over the last step, as the force sensors read them
    accel: tuple | None   # (heave [m/s^2], pitch [rad/s^2]) from the accelerometers, or None


class RetryOut(NamedTuple):
    step: int


class ClockOut(NamedTuple):
    step: int


class TruthOut:
    """The ground truth of step k: the stepper's StepRecord, the applied command's flags and whether road
    sample k+1 was held. ``row`` (suspension_common.blocks.TRUTH_COLUMNS order, messages.truth_row) is built
    when first asked, by whoever delivers it: after the next state has gone out, off the critical path."""

    __slots__ = ('step', 'rec', 'flags', 'road_held', '_row')

    def __init__(self, step: int, rec, flags: tuple, road_held: bool):
        self.step, self.rec, self.flags, self.road_held, self._row = step, rec, flags, road_held, None

    @property
    def row(self) -> tuple:
        if self._row is None:
            self._row = truth_row(self.rec, self.flags, self.road_held)
        return self._row


class DoneOut(NamedTuple):
    exit_code: int


@dataclass(frozen=True)
class RunSettings:
    """The protocol's own settings (the node's parameters of the same names)."""

    n_steps: int | None = None        # steps to run (None: forever)
    road_timeout: float = 1.0         # [s] wall time to wait for road sample k+1 before holding the last one
    startup_timeout: float = 30.0     # [s] wait for road, controller and subscribers
    max_held_road_steps: int = 100    # stop after holding the last road sample this many steps
    clock_every: int = 10             # publish t_k every this many steps


class PlantComponent:
    """The plant's per-step protocol over PlantStepper, CommandSupervisor and RoadBuffer."""

    def __init__(self, stepper: PlantStepper, limits: Limits, run: RunSettings, now: float):
        self.stepper = stepper
        self.run = run
        self.counters = new_counters()
        self.out: list = []
        self.sup = CommandSupervisor(limits, stepper.dt_ns, self.counters, self._log)
        self.road = RoadBuffer(stepper.dt_ns, run.max_held_road_steps, self.counters)
        self.started = False
        self.road_wait_start = None      # since when road sample k+1 is awaited
        self.road_lost = False           # the road stopped: holding the last sample
        self.held_now = False            # this step's road sample k+1 was held
        self.done = False
        self.exit_code = ExitCode.OK
        self.t_start = now               # creation, then the first step
        self.events_logged = 0
        # Another node publishes on the state topic (the controller takes none of it then): each state goes out
        # on the retry topic at once too, so that the run does not wait resend_after for every step.
        self.double_states = False

    # --- inputs ---------------------------------------------------------------------------
    def on_command(self, step: int, stamp_ns: int, u1: float, u2: float, flags: Sequence[bool], now: float) -> list:
        """A command arrived (lockstep): it answers step k, or is counted stale."""
        self.sup.command(step, stamp_ns, self.stepper.k, u1, u2, tuple(flags), now, self.done)
        if self.sup.pending is not None:
            self._try_advance(now)
        return self._flush()

    def on_road(self, samples: Sequence[tuple], now: float, refused: Sequence[tuple] = ()) -> list:
        """Road samples (stamp_ns, (zf, vf, zr, vr)) offered to the buffer; ``refused``: (stamp_ns, reason, count)
        of samples the caller refused already (a malformed block). The samples taken count even when others
        of the same block are refused."""
        why = [(ns, reason) for ns, reason, _ in refused]
        self.counters['road_refused'] += sum(n for _, _, n in refused)
        taken = 0
        for ns, values in samples:
            reason = self.road.offer(ns, values, self.stepper.k)
            if reason:
                why.append((ns, reason))
            else:
                taken += 1
        for ns, reason in why[:1]:
            self._log(ERROR, f'road sample at {ns} ns refused: {reason} ({len(why)} of this block, '
                             f'{self.counters["road_refused"]} so far)', throttle=2.0, key='road_refused')
        if taken:
            if self.road_lost:
                self.road_lost = False
                self._log(INFO, 'road samples arrive again')
            if self.sup.pending is not None:
                self._try_advance(now)
        return self._flush()

    def on_intruders(self, names: Sequence[str], topic: str, source: str, now: float) -> list:
        """The publishers on the command topic other than ``source`` (checked every 0.2 s)."""
        self.sup.set_intruders(names, topic, source)
        if self.sup.pending is not None:
            self._try_advance(now)
        return self._flush()

    def on_state_publishers(self, others: Sequence[str]) -> list:
        """The other publishers on the state topic now (checked every 0.2 s; the plant's own is not among
        them): while there are any, each state goes out on the retry topic too (``double_states``)."""
        doubled = bool(others)
        if doubled != self.double_states:
            self.double_states = doubled
            if doubled:
                self._log(WARN, f'another publisher on the state topic ({", ".join(others)}): the controller takes '
                                'none of its messages, so each state goes out on the retry topic at once too')
            else:
                self._log(INFO, 'the plant alone publishes on the state topic again: states go out once')
        return self._flush()

    def road_ready(self) -> bool:
        return self.road.has(0) and self.road.has(1)

    # --- lockstep ---------------------------------------------------------------------------
    def tick(self, now: float, graph_ready: bool) -> list:
        """The watchdog: the start once the graph and the road are ready, time-outs, state resends,
        passive steps while the controller is lost, road waits."""
        if self.done:
            return self._flush()
        if not self.started:
            self._start(now, graph_ready)
            return self._flush()
        k = self.stepper.k
        resend, timed_out = self.sup.tick(now, k)
        if resend:
            self.out.append(RetryOut(k))
        if timed_out:
            self._try_advance(now)
        elif due := self.sup.passive_due(now, k):
            for _ in range(min(due, 1000)):      # passive steps at lost_pace while no controller answers
                if self.done or self.sup.passive_due(now, self.stepper.k) == 0:
                    break
                self.sup.step_passive()
                self._try_advance(now)
        elif self.road_wait_start is not None and now - self.road_wait_start > self.run.road_timeout:
            if not self.road_lost:
                self.road_lost = True
                self._log(ERROR, f'no road sample for step {k + 1} within {self.run.road_timeout} s: '
                                 'holding the last one')
            self._try_advance(now)
        return self._flush()

    def _start(self, now: float, graph_ready: bool):
        if graph_ready and self.road_ready():
            self.started = True
            self.t_start = now
            self._begin_step(now)
            self._try_advance(now)
        elif now - self.t_start > self.run.startup_timeout:
            self.fail_startup(now)

    def fail_startup(self, now: float):
        self._log(ERROR, 'no road samples or no controller within startup_timeout; stopping')
        self.exit_code = ExitCode.STARTUP_TIMEOUT
        self._finish(now)

    def _begin_step(self, now: float):
        """Publish the state of step k, then wait for its command (or decide at once)."""
        k = self.stepper.k
        n = self.run.n_steps
        if n is not None and k >= n:
            self._finish(now)
            return
        self._state(k)
        self.sup.begin(now)

    def _state(self, k: int):
        self.out.append(self.measured_state(k))
        if self.double_states:
            self.out.append(RetryOut(k))
            self.counters['states_doubled'] += 1
        if k % self.run.clock_every == 0:
            self.out.append(ClockOut(k))

    def _try_advance(self, now: float):
        """Step once a force is decided and road k+1 is there; then begin the next step."""
        while self.sup.pending is not None and not self.done:
            k = self.stepper.k
            try:
                pair = self.road.take(k, hold=self.road_lost)
            except RoadSilent as held:
                self._road_silent(held, f' at step {k} rather than stepping on invented road data', now)
                return
            if pair is None:
                self.held_now = False
                if self.road_wait_start is None:
                    self.road_wait_start = now
                    self.counters['road_waits'] += 1    # the step waits for the road (it should be ahead)
                    self.out.append(ClockOut(k))          # the road publishes ahead of the clock
                return      # wait for the road publisher: on_road or tick calls back
            r0, r1, self.held_now = pair
            self.road_wait_start = None
            d = self.sup.take()
            rec = self.stepper.advance(d.u1, d.u2, d.source, r0, r1)
            flags = d.flags if d.source == COMMAND_FRESH else NO_FLAGS
            if self.run.n_steps is not None and self.stepper.k >= self.run.n_steps:
                self._truth(rec, flags)
                self._begin_step(now)       # finishes
            else:
                # The next state goes out first: the controller works on it while the ground truth of
                # this step is delivered (off the critical path).
                self._begin_step(now)
                self._truth(rec, flags)

    def _truth(self, rec, flags):
        applied = self.stepper.applied
        if len(applied) > self.events_logged:
            for k, ev in applied[self.events_logged:]:
                self._log(INFO, f'plant event at step {k} (t = {ev.t:g} s): {ev.overrides}')
            self.events_logged = len(applied)
        if rec.limited:
            self.counters['actuator_limited_steps'] += 1
        self.out.append(TruthOut(rec.step, rec, flags, self.held_now))

    def _road_silent(self, held, where: str, now: float):
        self._log(ERROR, SILENT.format(held=held, where=where))
        self.exit_code = ExitCode.ROAD_SILENT
        self._finish(now)

    def _finish(self, now: float):
        if self.done:
            return
        self.done = True
        wall = now - self.t_start
        sim = self.stepper.k * self.stepper.dt
        self._log(INFO, f'done: {self.stepper.k} steps, {sim:.3f} s simulated in {wall:.3f} s wall '
                        f'({sim / wall if wall > 0 else float("inf"):.2f}x real time); {self.counters}')
        self.out.append(DoneOut(int(self.exit_code)))

    def measured_state(self, k: int) -> StateOut:
        """The measured state of step k (noise drawn once per step: lockstep publishes it when step k begins,
        real time when its deadline comes)."""
        st = self.stepper
        return StateOut(k, st.measured(), st.measured_forces(), st.measured_accelerations())

    # --- real time --------------------------------------------------------------------------
    def realtime_road(self, now: float):
        """Real time, under the caller's lock (the road arrives on another thread): road samples k and
        k+1 (the last one held when k+1 is missing), or None when the road fell silent (then ``done``)."""
        try:
            return self.road.take(self.stepper.k, hold=True)
        except RoadSilent as held:
            self._road_silent(held, '', now)
            return None

    def realtime_step(self, road, latest, now: float) -> list:
        """Apply what the real-time rule makes of the newest command ``latest`` = (step, u1, u2, arrival time,
        flags) over step k on ``road`` (from realtime_road; None: the plant stopped): the records of step k,
        its ground truth last."""
        if road is not None:
            r0, r1, self.held_now = road
            d = self.sup.realtime(latest, self.stepper.k, now)
            rec = self.stepper.advance(d.u1, d.u2, d.source, r0, r1)
            self._truth(rec, d.flags)
        return self._flush()

    def realtime_end(self, now: float) -> list:
        self._finish(now)
        return self._flush()

    # --- status -------------------------------------------------------------------------------
    def status(self, now: float) -> tuple[int, str, dict]:
        """(diagnostic level, message, the plant's fields of PLANT_STATUS)."""
        sup, k = self.sup, self.stepper.k
        level, text = plant_status(sup, self.road, self.road_lost)
        values = {'step': k, **self.counters, 'controller_back_at_step': sup.back_at, 'controller_is_lost': sup.lost,
                  'road_is_held': self.road_lost, 'intruders_refused': bool(sup.intruders),
                  'stepping_wall_s': round(now - self.t_start, 6) if k else 0.0,
                  'refused_publishers': ' '.join(sup.refused_from)}
        return level, text, values

    # -----------------------------------------------------------------------------------------
    def _log(self, level: str, text: str, throttle: float | None = None, key: str = ''):
        """A record to log; the supervisor's warnings (a time-out per step) at most every 2 s."""
        if throttle is None:
            throttle, key = (2.0, 'supervisor') if level == WARN else (0.0, key)
        self.out.append(LogOut(level, text, throttle, key))

    def _flush(self) -> list:
        out, self.out = self.out, []
        return out


def components_from_params(p: Mapping) -> PlantComponents:
    """The plant's components from the node's parameters (plant.tyre_contact; the curves and the bump stop as
    YAML mappings, '' for none); a bad one is a ValueError naming the parameter and what is wrong."""
    import yaml
    from suspension_common import yaml_text
    data = {'tyre_contact': p['plant.tyre_contact']}
    for key in MAPPED + ('fmu',):
        text = p.get(f'plant.{key}', '')
        if text.strip():
            try:
                data[key] = yaml_text.load(text)
            except yaml.YAMLError as exc:
                raise ValueError(f'parameter plant.{key} is not valid YAML: {exc}') from None
    if 'fmu' in data and not isinstance(data['fmu'], dict):
        raise ValueError('parameter plant.fmu must be a YAML mapping {path, inputs, outputs, parameters}, '
                         f'got {data["fmu"]!r}')
    return PlantComponents.from_mapping(data)


def plant_from_params(p: Mapping, now: float) -> PlantComponent:
    """The plant component from the node's parameters (``halfcar_sim`` of a scenario's node_parameters, or
    the node's declared values): the node and the in-process run build the very same one."""
    if len(p['initial_state']) != 8:
        raise ValueError(f'initial_state needs 8 values, one per state ({", ".join(STATE_NAMES)})')
    params = HalfCarParams(**{n: p[f'plant.{n}'] for n in HalfCarParams.field_names()})
    noise = SensorNoise.from_mapping({f[0]: p[f'noise_{f[0]}'] for f in NOISE_FIELDS})
    actuators = ActuatorLimits(p['actuator.force_limit'], p['actuator.slew_limit'], p['actuator.bandwidth_hz'],
                               p['actuator.delay_steps'])
    plant = make_plant(params, components_from_params(p))
    stepper = PlantStepper(plant, p['rate'], getattr(plant, 'initial_state', p['initial_state']), noise, actuators,
                           parse_events(p['plant_events']))
    n_steps = round(p['duration'] * 1e9 / stepper.dt_ns) if p['duration'] > 0 else None
    limits = Limits(p['command_timeout'], p['lost_after'], p['resend_after'], p['lost_pace'], p['wait_for_command'])
    run = RunSettings(n_steps, p['road_timeout'], p['startup_timeout'], p['max_held_road_steps'],
                      p['clock_every'] or (10 if p['mode'] == 'lockstep' else 1))
    return PlantComponent(stepper, limits, run, now)
