"""The ``main()`` pattern of ros2/demos: init, spin, clean shutdown on Ctrl-C or SIGTERM."""
from __future__ import annotations

import gc
import os
import signal
import sys
import time
import traceback

import rclpy
import rclpy.executors
import rclpy.experimental
import rclpy.signals
from rclpy.executors import ExternalShutdownException
from rclpy.task import Future

from .status import ExitCode


def make_executor():
    """The executor the nodes spin in: SUSPENSION_EXECUTOR=events|single (default events).

    rclpy's EventsExecutor handles the 1 kHz state/command ping-pong with less than half the
    CPU of the SingleThreadedExecutor (docs/paper-notes.md); MultiThreadedExecutor is never used.
    """
    kind = os.environ.get('SUSPENSION_EXECUTOR', 'events')
    if kind == 'events':
        return rclpy.experimental.EventsExecutor()
    if kind == 'single':
        return rclpy.executors.SingleThreadedExecutor()
    raise ValueError(f'SUSPENSION_EXECUTOR={kind!r} is not valid; valid: events, single')


def flush_publishers(node, timeout_s: float = 3.0) -> None:
    """Wait until every reliable publisher's samples are acknowledged, before the node goes.

    A sample lost on the way (a full shared-memory queue, say) is repaired by the writer's
    retransmission, which needs the writer alive: a node that exits right after its last
    publish would leave a lagging recorder without the tail of the stream. A reader that
    died without leaving the graph never acknowledges; the wait is bounded for that.
    """
    from rclpy.duration import Duration
    from rclpy.qos import ReliabilityPolicy
    deadline = time.monotonic() + timeout_s
    for pub in list(node.publishers):
        if pub.qos_profile.reliability != ReliabilityPolicy.RELIABLE:
            continue
        left = deadline - time.monotonic()
        if left <= 0 or not pub.wait_for_all_acked(Duration(seconds=left)):
            print(f'{node.get_name()}: {pub.topic_name}: not every sample acknowledged within {timeout_s:g} s',
                  file=sys.stderr)


class StopRequest:
    """SIGINT/SIGTERM set a flag; the spinning loops look at it between two spin_once calls.

    Raising KeyboardInterrupt from the handler itself can land inside an rclpy (pybind)
    call and come out as "RuntimeError: Unable to convert call argument"; a flag cannot.
    """

    def __init__(self):
        self.signum = None

    def install(self):
        signal.signal(signal.SIGINT, self._set)
        signal.signal(signal.SIGTERM, self._set)
        return self

    def _set(self, signum, frame):
        self.signum = signum

    def __bool__(self):
        return self.signum is not None


def realtime_setup(node):
    """Real-time runs (the launcher sets the variables): SCHED_FIFO for the thread that spins the
    executor (SUSPENSION_FIFO_PRIORITY), the threads it starts and DDS's receive threads;
    mlockall (SUSPENSION_LOCK_MEMORY=1).

    DDS's other threads keep the default scheduling on purpose: one of them busy-waiting at a
    real-time priority (seen: Fast DDS's asynchronous writer thread under load, with the whole
    process started SCHED_FIFO) starves every thread of equal priority on its CPU, the node's own
    included, and the run hangs. rmw_fastrtps publishes synchronously by default (from the publishing
    thread), so that thread is not on the way of a message (RMW_FASTRTPS_PUBLICATION_MODE=ASYNCHRONOUS
    puts it there: lockstep 1.1x instead of 4x real time, docs/realtime.md)."""
    from .rt import lock_memory, receive_thread_ids, set_fifo
    prio = int(os.environ.get('SUSPENSION_FIFO_PRIORITY', '0') or 0)
    if os.environ.get('SUSPENSION_LOCK_MEMORY') == '1':     # no page faults from here on
        # Before SCHED_FIFO, not after: locking faults in every mapped page (about 600 MB of a node here, a
        # second or more), and at a real-time priority that starved every thread of equal priority on the
        # node's CPU: a controller started again mid-run kept the plant's executor from taking commands and
        # road samples for a second (the soak's real-time segment: the plant held the road and stopped).
        why = lock_memory()
        node.memory_locked = why is None
        if why:
            node.get_logger().warn(f'memory not locked: {why}; the run goes on')
    why = set_fifo(prio) if prio else None
    if why:
        node.get_logger().warn(f'executor thread: {why}; it runs with the default scheduling')
    elif prio:
        for tid in receive_thread_ids():
            set_fifo(prio, tid)


def _spin(node, executor, stop) -> None:
    """Spin in the executor for up to 0.1 s at a time (it returns to Python only then, not after every
    event); the stop request and the node's own end (``node.finished``) are checked in between. With
    ``SUSPENSION_PROFILE_DIR`` set, the spin runs under cProfile (``<dir>/<node name>.prof``)."""
    profile_dir = os.environ.get('SUSPENSION_PROFILE_DIR')
    if profile_dir:
        import cProfile
        profiler = cProfile.Profile(time.thread_time)    # CPU time of this thread
        profiler.enable()
    never = Future()
    try:
        while rclpy.ok() and not stop and not getattr(node, 'finished', False):
            executor.spin_until_future_complete(never, timeout_sec=0.1)
    finally:
        if profile_dir:
            profiler.disable()
            os.makedirs(profile_dir, exist_ok=True)
            profiler.dump_stats(os.path.join(profile_dir, f'{node.get_name()}.prof'))


def _prepare(node, executor):
    executor.add_node(node)
    # Everything built at start-up (imports, numba, the node) moves out of the garbage
    # collector's generations: a full collection then no longer walks it, which would
    # stall a real-time step for tens of milliseconds.
    gc.collect()
    gc.freeze()
    realtime_setup(node)


def _close(node) -> None:
    # A second Ctrl-C must not interrupt the clean-up (closing a bag, say).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    if node is not None:
        close = getattr(node, 'close', None)
        if close is not None:
            close()
        flush_publishers(node)      # after close(): what it published last is delivered too
        node.destroy_node()
    rclpy.try_shutdown()


_LOGGED: dict = {}      # (logger name, record key) -> when a throttled record of that kind was last logged


def log_record(logger, rec, now: float | None = None) -> None:
    """Log a component's LogOut record (suspension_common.status) with a node's logger; a throttled one
    at most once per ``rec.throttle`` seconds for each kind (``rec.key``). The throttling is done here, not
    by rclpy: rclpy keeps one window per call site, which all records would share."""
    if rec.throttle:
        now = time.monotonic() if now is None else now
        kind = (logger.name, rec.key or rec.level)
        last = _LOGGED.get(kind)
        if last is not None and now - last < rec.throttle:
            return
        _LOGGED[kind] = now
    if rec.level == 'error':
        logger.error(rec.text)
    elif rec.level == 'warn':
        logger.warn(rec.text)
    else:
        logger.info(rec.text)


def run(node_factory, args=None, executor=None) -> int:
    """Create the node with ``node_factory()``, spin it, and shut down cleanly; return its exit code.

    SIGTERM is handled like Ctrl-C. A ValueError from the factory (a refused parameter) is printed as
    one line and gives ``ExitCode.BAD_PARAMETER``; an exception raised in a callback while the node
    runs is printed with its traceback and gives ``ExitCode.CALLBACK_ERROR`` (the node is still closed
    and flushed). The node may define ``close()``, called once before its publishers are flushed and
    it is destroyed (e.g. to close a bag), and may end the spin itself by setting ``node.finished =
    True``; its ``exit_code`` attribute (an ``ExitCode``), when not OK, is returned.
    """
    # Our own handlers: the context stays valid until the node has closed its files and logged.
    rclpy.init(args=args, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    stop = StopRequest().install()
    node = None
    code = ExitCode.OK
    try:
        try:
            node = node_factory()
        except ValueError as exc:
            print(f'error: {exc}', file=sys.stderr)
            code = ExitCode.BAD_PARAMETER
        else:
            executor = executor if executor is not None else make_executor()
            _prepare(node, executor)
            _spin(node, executor, stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if node is None:        # the factory itself failed (not a refused parameter): as it is
            raise
        # a callback's error at run time: say what it is, and still close and flush the node
        print(f'error in a callback of {node.get_name()}:\n{traceback.format_exc()}', file=sys.stderr)
        code = ExitCode.CALLBACK_ERROR
    finally:
        _close(node)
    if node is not None and getattr(node, 'exit_code', 0) and code == ExitCode.OK:
        code = node.exit_code
    return int(code)
