"""Start one whole stack as processes and watch it: the runner and the tests use this one launcher.

A ``Stack`` starts the recorder (its bag in ``run_dir/bag``), the monitor, controller, road
and plant together; the plant takes its first step once the recorder says that it hears every
other node's publishers, so that nothing of the run is missed. All nodes go under one namespace ('' or e.g. 'car1'). A
watcher node of its own (own rclpy context, so that two stacks of one domain can live in one
process; it sets this process's ROS_DOMAIN_ID and discovery range to the nodes') follows
the stack's ``diagnostics`` (recorder counts, plant counters, controller status), the latest
estimates and, if asked, every ground-truth sample (each step of the plant's blocks). Tests and the
runner read counters from there, not from log text.
"""
from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Callable, Mapping

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from halfcar_sim.messages import PLANT_STATUS
from rclpy.executors import SingleThreadedExecutor
from rosgraph_msgs.msg import Clock
from suspension_common import topics
from suspension_common.blocks import truth_samples
from suspension_common.launching import NODES, start_node, stop_nodes
from suspension_common.status import BAG_STATUS, StatusSchema
from suspension_msgs.msg import ParameterEstimates, PlantTruthBlock

# What the live view subscribes to unless told otherwise (live_view.py's ``topics`` parameter).
# No 1 kHz topic: each costs its publisher a send per step (the ground truth's blocks carry the forces
# applied and the saturation flags).
VIEW_DEFAULT_TOPICS = (topics.TRUTH, topics.ESTIMATES, topics.PERFORMANCE, topics.DIAGNOSTICS, topics.CLOCK)
# [s] how often the recorder reports what it wrote: the drain at the end waits on those counts.
RECORDER_STATUS_PERIOD = 0.1
STOP_ORDER = ('plant', 'road', 'controller', 'monitor', 'recorder')
# What the recorder must hear (matched publishers) before the plant takes its first step.
HEARD_BEFORE_PLANT = (topics.ROAD, topics.COMMAND, topics.ESTIMATES, topics.PERFORMANCE)

SCHEMAS = {PLANT_STATUS.suffix: PLANT_STATUS, BAG_STATUS.suffix: BAG_STATUS}


def local_env(env: Mapping[str, str] | None = None, domain: str = '42') -> dict:
    """The environment for the nodes: this host only, the given domain unless one is set."""
    env = dict(os.environ if env is None else env)
    env.setdefault('ROS_DOMAIN_ID', domain)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    return env


def fork_server(env: Mapping[str, str], prefix: Mapping[str, list] | None, cpus: Mapping[str, set | None] | None):
    """The fork server of a stack (forkserver.py: the nodes' modules imported once, each node forked from it),
    or None with SUSPENSION_FORK=0 (each node its own ``python -m``). Nodes started under a prefix (another
    network namespace) are never forked. The live view's module stays out (it is started rarely). The
    server runs on every CPU the nodes are placed on (the caller may be pinned to the observers' CPUs)."""
    if env.get('SUSPENSION_FORK', '1') == '0':
        return None
    from suspension_common.forkserver import ForkServer, take_early
    modules = [m for k, m in NODES.items() if k != 'live_view' and k not in (prefix or {})]
    early = take_early(modules)       # the script's entry started one before its own imports (run_cli.py)
    if early is not None:
        return early
    placed = list((cpus or {}).values())
    where = set().union(*placed) if placed and all(placed) else None
    return ForkServer(modules, dict(env), cpus=where)


class Stack:
    def __init__(self, run_dir: str | Path, env: Mapping[str, str] | None = None, namespace: str = '',
                 params_file: str | Path | None = None, cpus: Mapping[str, set | None] | None = None,
                 watch_truth: bool = False, prefix: Mapping[str, list] | None = None,
                 fifo: Mapping[str, int] | None = None):
        self.dir = Path(run_dir)
        self.logs = self.dir / 'logs'
        self.logs.mkdir(parents=True, exist_ok=True)
        self.env = local_env(env)
        self.server = fork_server(self.env, prefix, cpus)
        self.ns = topics.namespace_of(namespace)
        self.params_file = str(params_file) if params_file else None
        self.cpus = dict(cpus or {})
        self.prefix = dict(prefix or {})      # kind -> command prefix (e.g. another network namespace)
        self.fifo = dict(fifo or {})          # kind -> SCHED_FIFO priority of its executor (real time)
        self.procs: dict = {}
        self.codes: dict = {}
        self.status: dict[str, dict] = {}      # the latest values of each status ('bag_recorder: bag', ...)
        self.estimates: ParameterEstimates | None = None
        self.truths: list = []
        self.context = rclpy.Context()
        # The watcher joins the stack's domain: the nodes' environment decides it.
        os.environ.update({k: self.env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
        rclpy.init(context=self.context, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        self.node = rclpy.create_node('stack_watcher', namespace=self.ns or '/', context=self.context,
                                      start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diag, 100)
        self.node.create_subscription(ParameterEstimates, topics.ESTIMATES,
                                      lambda m: setattr(self, 'estimates', m), topics.STREAM_QOS)
        if watch_truth:
            self.node.create_subscription(PlantTruthBlock, topics.TRUTH, lambda b: self.truths.extend(truth_samples(b)),
                                          topics.STREAM_QOS)
        self.sim_time = None        # [s] the plant's clock, as last heard
        self.first_clock = None     # wall time (time.time) of the first clock heard: the first step
        self.node.create_subscription(Clock, topics.CLOCK, self._on_clock, topics.CLOCK_QOS)
        self.watch_truth = watch_truth

    # --- watching -------------------------------------------------------------------------
    def _on_clock(self, msg):
        self.sim_time = msg.clock.sec + msg.clock.nanosec * 1e-9
        if self.first_clock is None:
            self.first_clock = time.time()

    def _on_diag(self, msg):
        for st in msg.status:
            self.status[st.name] = {'level': st.level[0] if isinstance(st.level, bytes) else int(st.level),
                                    'message': st.message, **{kv.key: kv.value for kv in st.values}}

    def values(self, suffix: str) -> dict:
        """The latest status whose name ends with ``suffix`` (': plant', ': bag', ': controller'), or {}."""
        return next((v for k, v in self.status.items() if k.endswith(suffix)), {})

    def typed(self, schema: StatusSchema) -> dict:
        """The latest status of ``schema`` (PLANT_STATUS, BAG_STATUS) as typed fields, with its 'level' and
        'message' ({} before the first)."""
        raw = self.values(schema.suffix)
        if not raw:
            return {}
        return {'level': raw['level'], 'message': raw['message'], **schema.decode(raw)}

    def counter(self, suffix: str, key: str, default: int = -1) -> int:
        """An integer field of the latest ': plant' or ': bag' status (``default`` until it is there)."""
        v = self.typed(SCHEMAS[suffix]).get(key)
        return v if isinstance(v, int) else default

    def recorded(self, name: str) -> int:
        """Messages of the stack topic ``name`` the recorder reports written (-1: no report yet)."""
        return self.counter(': bag', self.full(name))

    def full(self, name: str) -> str:
        return topics.full(name, self.ns)

    def spin(self, timeout: float = 0.05):
        self.executor.spin_once(timeout_sec=timeout)

    def spin_until(self, cond: Callable[[], bool], timeout: float, step: float = 0.02) -> bool:
        deadline = time.monotonic() + timeout
        while not cond() and time.monotonic() < deadline:
            self.spin(step)
        return cond()

    def wait_exit(self, label: str = 'plant', timeout: float = 120.0) -> int | None:
        """The exit code of node ``label`` once it has stopped (None if it still runs after ``timeout``),
        spinning the watcher meanwhile: its subscriptions (every truth sample, say) keep up."""
        self.spin_until(lambda: self.procs[label].poll() is not None, timeout)
        return self.procs[label].poll()

    def wait_recorded(self, n: int, names=(topics.STATE, topics.TRUTH), timeout: float = 30.0) -> bool:
        """Until the recorder reports n steps written on each of ``names`` (it may lag behind): n messages,
        but for the ground truth the blocks that hold n steps (the plant's status says its block size)."""
        def wanted(t):
            return -(-n // max(1, self.counter(': plant', 'truth_block', 1))) if t == topics.TRUTH else n
        return self.spin_until(lambda: all(self.recorded(t) >= wanted(t) for t in names), timeout)

    # --- starting and stopping ---------------------------------------------------------------
    def start_node(self, kind: str, params: Mapping | None = None, label: str | None = None):
        """Start one node of the stack (``label``: its key and log name, e.g. 'controller2')."""
        label = label or kind
        self.procs[label] = start_node(kind, params or {}, self.env, str(self.logs / f'{label}.log'),
                                       params_file=None if kind == 'recorder' else self.params_file,
                                       cpus=self.cpus.get(kind), namespace=self.ns, prefix=self.prefix.get(kind, ()),
                                       fifo=self.fifo.get(kind), server=self.server)
        # The node's pid in the run's logs (logs/<label>.pid): what a user or a test signals or looks up in
        # /proc (a forked node's /proc environ and, without setproctitle, its command line are the server's).
        (self.logs / f'{label}.pid').write_text(f'{self.procs[label].pid}\n')
        return self.procs[label]

    def start(self, params: Mapping[str, Mapping] | None = None, recorder: bool = True, timeout: float = 60.0,
              on_wait: Callable[[], None] | None = None, ready: Callable[[], bool] | None = None):
        """Start the stack; the plant (returned) steps once everything it needs is connected.

        With the recorder and no ``ready``: all five nodes at once (discovery among processes that
        start together takes some 0.1-0.4 s; a node joining a settled graph later waits up to ~3 s
        for Fast DDS's next announcement), and the plant waits for the recorder's latched word that
        it hears every node. Else in turn: monitor, controller, road, then the plant once the watcher
        hears them and ``ready()`` holds (e.g. a test's own subscription matched). ``params``: per kind;
        a ``live_view`` entry starts the Foxglove bridge too, before the others."""
        params = params or {}
        if 'live_view' in params:       # the Foxglove bridge (live_view.py), first: it sees the whole run
            self.start_node('live_view', params['live_view'])
        # The plant counts its subscribers: the live view's count too, else it could stand in for the recorder.
        view = set(params['live_view'].get('topics', VIEW_DEFAULT_TOPICS)) if 'live_view' in params else set()
        subs = {'min_truth_subscribers': 1 + recorder + self.watch_truth + (topics.TRUTH in view),
                'min_state_subscribers': 1 + recorder + (topics.STATE in view)}
        if recorder and ready is None:
            # The plant's own topics too: it publishes them from its start, and steps once they are matched.
            heard = list(HEARD_BEFORE_PLANT) + [topics.STATE, topics.TRUTH]
            self.start_node('recorder', {'output': str(self.dir / 'bag'), 'ready_when_heard': heard,
                                         'status_period': RECORDER_STATUS_PERIOD, **params.get('recorder', {})})
            for kind in ('monitor', 'controller', 'road'):
                self.start_node(kind, params.get(kind))
            return self.start_node('plant', {**subs, 'wait_for_recorder': True, **params.get('plant', {})})
        if recorder:
            self.start_node('recorder', {'output': str(self.dir / 'bag'), 'status_period': RECORDER_STATUS_PERIOD,
                                         **params.get('recorder', {})})
        for kind in ('monitor', 'controller', 'road'):
            self.start_node(kind, params.get(kind))
        wanted = [self.full(t) for t in HEARD_BEFORE_PLANT]
        if recorder:
            self._wait(lambda: all(self.counter(': bag', f'publishers {t}', 0) > 0 for t in wanted), timeout,
                       'the recorder did not hear every node', self.procs['recorder'], on_wait)
        else:       # the watcher itself must hear them (a test that subscribes to commands, say)
            self._wait(lambda: all(self.node.count_publishers(t) > 0 for t in wanted), timeout,
                       'the watcher did not hear every node', self.procs['controller'], on_wait)
        self._wait(ready or (lambda: True), timeout, 'the caller\'s condition did not hold', self.procs['controller'],
                   on_wait)
        return self.start_node('plant', {**subs, **params.get('plant', {})})

    def _wait(self, cond, timeout, what, proc, on_wait):
        deadline = time.monotonic() + timeout
        while not cond():
            if proc.poll() is not None:
                raise RuntimeError(f'{what}: it stopped; see {self.logs}')
            if time.monotonic() > deadline:
                raise RuntimeError(f'{what} within {timeout:g} s ({self.values(": bag")}); see {self.logs}')
            self.spin(0.05)
            if on_wait:
                on_wait()

    def stop(self) -> dict:
        """Stop every node still running (the recorder last, so that it closes the bag); their exit codes."""
        order = [k for k in STOP_ORDER if k in self.procs] + [k for k in self.procs if k not in STOP_ORDER]
        order.sort(key=lambda k: k == 'recorder')
        self.codes = dict(zip(order, stop_nodes([self.procs[k] for k in order], while_waiting=lambda: self.spin(0.01))))
        if self.server is not None:
            self.server.close()
        return self.codes

    def close(self) -> dict:
        codes = self.stop()
        if self.context.ok():
            self.executor.shutdown()
            self.node.destroy_node()
            rclpy.shutdown(context=self.context)
        return codes

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
