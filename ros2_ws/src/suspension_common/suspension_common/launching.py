"""Start the stack's nodes as separate processes (no ros2 launch here): scripts and tests."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from typing import Any, Callable, Mapping, Sequence


def free_port(host: str = '127.0.0.1') -> int:
    """A TCP port free on ``host`` now (for a live view or a Dask scheduler a script or test starts)."""
    import socket
    with socket.socket() as s:
        s.bind((host, 0))
        return s.getsockname()[1]


NODES = {
    'road': 'road_profile_publisher.road_node',
    'plant': 'halfcar_sim.sim_node',
    'controller': 'adaptive_suspension_controller.controller_node',
    'monitor': 'adaptive_suspension_controller.monitor_node',
    'recorder': 'suspension_bringup.recorder_node',
    'live_view': 'suspension_bringup.live_view',
}


def ros_arg(name: str, value: Any) -> str:
    """One ``-p name:=value`` argument, with the value in ROS's YAML syntax."""
    if isinstance(value, bool):
        text = 'true' if value else 'false'
    elif isinstance(value, float):
        text = repr(value)
        if 'e' in text and '.' not in text.split('e')[0]:
            text = text.replace('e', '.0e')
    elif isinstance(value, (list, tuple)):
        text = '[' + ','.join(ros_arg('x', v).split(':=', 1)[1] for v in value) + ']'
    elif isinstance(value, str):
        text = "'" + value.replace("'", "''") + "'"
    else:
        text = str(value)
    return f'{name}:={text}'


def node_command(module: str, params: Mapping[str, Any] | None = None,
                 params_file: str | None = None, name: str | None = None, namespace: str = '') -> list[str]:
    """``python -m module --ros-args ...``; ``namespace`` ('car1'): the node and its relative topics go there."""
    cmd = [sys.executable, '-m', module, '--ros-args']
    if name:
        cmd += ['-r', f'__node:={name}']
    if namespace.strip('/'):
        cmd += ['-r', f'__ns:=/{namespace.strip("/")}']
    if params_file:
        cmd += ['--params-file', params_file]
    for k, v in (params or {}).items():
        cmd += ['-p', ros_arg(k, v)]
    return cmd


def _die_with_parent(cpus=None):
    """In the child: ask Linux to SIGTERM this node when the process that started it dies.

    A script killed with SIGKILL then leaves no orphan nodes behind (no-op elsewhere).
    ``cpus``: the CPUs the node may run on (None: any).
    """
    if cpus:
        try:
            os.sched_setaffinity(0, cpus)
        except (OSError, AttributeError):
            pass            # not Linux, or those CPUs are not ours: run anywhere
    try:
        import ctypes
        libc = ctypes.CDLL('libc.so.6', use_errno=True)
        PR_SET_PDEATHSIG = 1
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except OSError:
        pass


def start_node(kind_or_module: str, params: Mapping[str, Any] | None = None,
               env: Mapping[str, str] | None = None, log_path: str | None = None,
               params_file: str | None = None, name: str | None = None,
               cpus: Sequence[int] | None = None, namespace: str = '',
               prefix: Sequence[str] = (), fifo: int | None = None, server=None) -> subprocess.Popen:
    """Start one node in its own process group; its output goes to ``log_path`` (or inherits).

    Its own process group: a Ctrl-C in the terminal reaches the script only, which then
    stops the nodes in order (the recorder last, so that it closes the bag). ``cpus``
    restricts the node to those CPUs (``sched_setaffinity``; None: any); ``namespace``
    ('car1') starts it under /car1; ``prefix`` comes before the command (e.g. ``ip netns exec ns2``:
    the node runs in another network namespace, as on another host); ``fifo``: the SCHED_FIFO priority of
    the thread that spins its executor (node_main.realtime_setup; None: the default scheduling); ``server``: a
    forkserver.ForkServer that has the node's module imported forks it (no prefix only; a ForkedNode answers
    as the Popen would).
    """
    module = NODES.get(kind_or_module, kind_or_module)
    env = dict(env) if env is not None else dict(os.environ)
    if fifo:
        env['SUSPENSION_FIFO_PRIORITY'] = str(fifo)
    if server is not None and not prefix and module in server.modules:
        return server.start(module, node_command(module, params, params_file, name, namespace)[3:], env, log_path,
                            cpus)
    out = open(log_path, 'w') if log_path else None
    proc = subprocess.Popen([*prefix, *node_command(module, params, params_file, name, namespace)], env=env,
                            stdout=out, stderr=subprocess.STDOUT if out else None,
                            start_new_session=True, preexec_fn=lambda: _die_with_parent(cpus))
    proc.log_file = out  # type: ignore[attr-defined]
    return proc


def stop_nodes(procs: Sequence[subprocess.Popen], timeout: float = 10.0,
               while_waiting: Callable[[], None] | None = None) -> list[int]:
    """SIGINT each still-running node, then SIGKILL what did not stop; return the exit codes.

    ``while_waiting``: called (briefly) while nodes are still stopping, e.g. to spin the caller's
    own subscriptions: a reader that is not taken from makes a node's last reliable writes wait."""
    for p in procs:
        if p.poll() is None:
            try:
                os.killpg(p.pid, signal.SIGINT)
            except ProcessLookupError:
                pass
    deadline = time.monotonic() + timeout
    while while_waiting is not None and time.monotonic() < deadline and any(p.poll() is None for p in procs):
        while_waiting()
    codes = []
    for p in procs:
        try:
            codes.append(p.wait(timeout=max(0.0, deadline - time.monotonic())))
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            codes.append(p.wait())
        if getattr(p, 'log_file', None):
            p.log_file.close()
    return codes
