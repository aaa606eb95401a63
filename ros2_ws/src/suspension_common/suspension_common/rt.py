"""Real-time scheduling and memory locking of the nodes (Linux; pure: no rclpy).

A real-time run (``run_scenario.sh --realtime``) asks for SCHED_FIFO where it is permitted (root,
CAP_SYS_NICE, or an RLIMIT_RTPRIO at least as high as the priority): the launcher passes each node
its priority, and once the node exists ``node_main.realtime_setup`` gives it to the thread that spins
the executor (and what that thread starts later) and to Fast DDS's receive threads, not to DDS's
other threads (why: its docstring); the plant's stepping thread raises itself above the rest
(``set_fifo`` from that thread). ``lock_memory`` (mlockall) keeps a node's pages in RAM once it has
started, so that a step never waits for a page fault.
Linux throttles SCHED_FIFO at ``sched_rt_runtime_us`` (95 % of a CPU here): a runaway node cannot
lock the machine up.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import os
import threading
from pathlib import Path

# SCHED_FIFO priorities (1-99, higher runs first) of a real-time run, in the order the
# exchange needs them: the plant's stepping thread, then the plant's executor (it receives the
# commands) and the controller's, then the observers, which must never delay the loop.
PRIORITIES = {'plant_stepping': 80, 'plant': 70, 'controller': 70, 'road': 10, 'monitor': 10, 'recorder': 10}

MCL_CURRENT, MCL_FUTURE = 1, 2
POLICY_NAMES = {getattr(os, n): n for n in ('SCHED_OTHER', 'SCHED_FIFO', 'SCHED_RR', 'SCHED_BATCH', 'SCHED_IDLE')
                if hasattr(os, n)}


def set_fifo(priority: int, pid: int = 0) -> str | None:
    """SCHED_FIFO at ``priority`` for ``pid`` (0: the calling thread); None, or why not."""
    if not 1 <= priority <= 99:
        return f'priority {priority} is outside 1-99'
    try:
        os.sched_setscheduler(pid, os.SCHED_FIFO, os.sched_param(priority))
    except (OSError, AttributeError) as exc:
        return f'SCHED_FIFO {priority} not permitted ({exc.__class__.__name__}: {exc})'
    return None


def fifo_permitted(priority: int = max(PRIORITIES.values())) -> str | None:
    """Whether this process may use SCHED_FIFO at ``priority``: None, or why not. Tried on a thread
    of its own, which ends at once: the caller's scheduling stays as it was."""
    out = []
    probe = threading.Thread(target=lambda: out.append(set_fifo(priority)))
    probe.start()
    probe.join()
    return out[0]


def lock_memory() -> str | None:
    """mlockall(MCL_CURRENT | MCL_FUTURE): None, or why not."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library('c') or 'libc.so.6', use_errno=True)
    except OSError as exc:
        return f'no libc ({exc})'
    if libc.mlockall(MCL_CURRENT | MCL_FUTURE) != 0:
        return f'mlockall failed: {os.strerror(ctypes.get_errno())}'
    return None


CPU_LATENCY = '/dev/cpu_dma_latency'


class CpuLatency:
    """A PM QoS request that the CPUs stay out of deep idle states (Linux ``/dev/cpu_dma_latency``): held
    while the file stays open, released when it is closed (or the process ends).

    Measured on these VMs (cpuidle driver haltpoll): a SCHED_FIFO thread sleeping to a 1 ms deadline woke
    p99 2.1 ms / max 5 ms late on an idle machine (the idle virtual CPU halts and is woken late), p99 71 us /
    max 0.9 ms with a request of 0 us held. A busy-wait before each deadline does not help (the sleep before
    it wakes as late); keeping the CPU from halting does: this request, or a busy process beside the loop.
    The cost: idle CPUs poll instead of halting while it is held (real-time runs only)."""

    def __init__(self, max_latency_us: int = 0, path: str = CPU_LATENCY):
        self.fd, self.why = None, None
        try:
            self.fd = os.open(path, os.O_WRONLY)
            os.write(self.fd, int(max_latency_us).to_bytes(4, 'little', signed=True))
        except OSError as exc:
            self.close()
            self.why = f'{path} not writable ({exc.strerror}): idle CPUs may wake the loop late'

    @property
    def held(self) -> bool:
        return self.fd is not None

    def close(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None


def locked_kib(pid: int | str = 'self') -> int:
    """Memory locked by a process [KiB] (VmLck of /proc/PID/status), 0 if unknown."""
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmLck:'):
                return int(line.split()[1])
    except (OSError, ValueError, IndexError):
        pass
    return 0


def threads(pid: int | str = 'self') -> dict[int, str]:
    """{thread id: name} of a process (Linux /proc; {} elsewhere)."""
    out = {}
    for task in Path(f'/proc/{pid}/task').glob('*'):
        try:
            out[int(task.name)] = (task / 'comm').read_text().strip()
        except (OSError, ValueError):
            pass
    return out


# Fast DDS's receive threads ('dds.udp.<port>', 'dds.shm.<port>'): they hand each message to the
# executor, so in a real-time run they get the executor's priority. Its other threads (the
# asynchronous writer 'dds.asyn.*', the shared-memory watchdog, events) keep the default: one of them
# busy-waiting at a real-time priority starves its CPU.
RECEIVE_THREADS = ('dds.udp.', 'dds.shm.')


def receive_thread_ids(pid: int | str = 'self') -> list[int]:
    return [tid for tid, name in threads(pid).items()
            if name.startswith(RECEIVE_THREADS) and name != 'dds.shm.wdog']


def describe(pid: int = 0) -> str:
    """'SCHED_FIFO 80' or 'SCHED_OTHER' of ``pid`` (0: the calling thread)."""
    try:
        policy = os.sched_getscheduler(pid)
        prio = os.sched_getparam(pid).sched_priority
    except (OSError, AttributeError):
        return 'unknown'
    name = POLICY_NAMES.get(policy, str(policy))
    return f'{name} {prio}' if prio else name


def parse_priorities(text: str) -> dict[str, int]:
    """'plant=80,controller=70' -> PRIORITIES with those changed; ValueError naming what is wrong."""
    out = dict(PRIORITIES)
    for item in filter(None, (s.strip() for s in text.split(','))):
        key, sep, val = item.partition('=')
        if not sep or key not in PRIORITIES:
            raise ValueError(f'{item!r}: expected KIND=PRIORITY with KIND one of {", ".join(PRIORITIES)}')
        try:
            out[key] = int(val)
        except ValueError:
            raise ValueError(f'{item!r}: the priority must be an integer 1-99') from None
        if not 1 <= out[key] <= 99:
            raise ValueError(f'{item!r}: the priority must be within 1-99')
    return out
