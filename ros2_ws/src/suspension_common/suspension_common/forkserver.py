"""One cold start per run, not one per node: a server that imports the nodes' modules once and forks each node.

Every node is a Python process that imports rclpy, numpy and (plant, controller) numba and scipy before it
does anything: about 1 s of CPU each, five of them at once on the same CPUs at start-up. The fork server is
started once (``python -m suspension_common.forkserver MODULE...``): it imports the given modules and calls each
one's ``prewarm()`` where it has one (numeric kernels loaded from numba's cache; nothing of ROS is initialised:
no rclpy context, no DDS participant, no thread), says ``ready``, and then, for each request on
its standard input, forks a child that becomes the node: its own session (process group), its log on stdout
and stderr, its environment, its CPUs, SIGTERM when the server goes (PR_SET_PDEATHSIG), then the module's
``main()`` with ``sys.argv`` set as ``python -m module ...`` would. The server answers each request with the
child's pid and reports each child's exit code when it ends (it is their parent and reaps them).

``ForkServer`` is the starting side (the stack's launcher): ``start(module, argv, env, log, cpus)`` returns a
``ForkedNode`` that answers ``poll``, ``wait``, ``returncode`` and ``pid`` as ``subprocess.Popen`` does, so
stopping, metering and placing a node do not depend on how it was started.

Protocol, one JSON object per line: request ``{"module", "argv", "env", "log", "cpus"}``; answers
``{"pid": N}`` (or ``{"error": text}``) and, later, ``{"exit": N, "code": C}`` (C < 0: killed by signal -C).
"""
from __future__ import annotations

import importlib
import json
import os
import select
import signal
import subprocess
import sys
import threading
import time
import traceback

from .launching import _die_with_parent


# --- the server (its own process) ---------------------------------------------------------------------------
def _child(req: dict, fds: tuple) -> None:
    """In the forked child: become the node of ``req`` and never return (os._exit with its exit code)."""
    code = 1
    try:
        os.setsid()
        _title(req['module'], req['argv'])      # before the environment is replaced (setproctitle reads it)
        # opened before anything is closed or replaced: they must not land on 0-2 and be replaced in turn
        log = os.open(req['log'], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644) if req.get('log') else None
        null = os.open(os.devnull, os.O_RDONLY)
        os.dup2(null, 0)            # the server's request pipe no longer
        if log is not None:
            os.dup2(log, 1)
            os.dup2(log, 2)
        for fd in {null, log, *fds} - {0, 1, 2, None}:
            os.close(fd)
        signal.signal(signal.SIGCHLD, signal.SIG_DFL)
        signal.signal(signal.SIGINT, signal.default_int_handler)    # the server ignores it; a node must not
        os.environ.clear()
        os.environ.update(req['env'])
        if req.get('cpus'):
            try:
                os.sched_setaffinity(0, req['cpus'])
            except OSError:
                pass
        _die_with_parent()
        if os.getppid() != req['server']:      # the server went between the fork and the request above
            raise SystemExit(1)
        sys.argv = [req['module'], *req['argv']]
        code = importlib.import_module(req['module']).main()
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except BaseException:
        traceback.print_exc()
        code = 1
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(int(code or 0))


def _title(module: str, argv: list) -> None:
    """What ps and top show of the node: its own command line, not the server's (setproctitle, when installed;
    else only the short name, PR_SET_NAME). /proc/PID/environ keeps the server's environment either way."""
    text = ' '.join([sys.executable, '-m', module, *argv])
    try:
        import setproctitle
        setproctitle.setproctitle(text)
    except ImportError:
        import ctypes
        try:
            ctypes.CDLL('libc.so.6').prctl(15, module.rsplit('.', 1)[-1][:15].encode(), 0, 0, 0)   # PR_SET_NAME
        except OSError:
            pass


def _reap(out) -> int:
    """Report every child that ended; how many did."""
    n = 0
    while True:
        try:
            pid, status = os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:
            return n
        if pid == 0:
            return n
        out.write(json.dumps({'exit': pid, 'code': os.waitstatus_to_exitcode(status)}) + '\n')
        out.flush()
        n += 1


def serve(modules: list[str]) -> int:
    """The server's body: import ``modules``, then fork on request until stdin closes and every child ended."""
    _die_with_parent()
    # A Ctrl-C meant for the script must not end the server before the nodes it reaps (their exit codes
    # would be lost): it lives in its own session and ignores SIGINT; it ends when its standard input
    # closes and its children have, or with the process that started it.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    out = os.fdopen(os.dup(1), 'w')
    os.dup2(2, 1)         # what the imports print goes to stderr, never into the answers
    for m in modules:
        importlib.import_module(m)
    for m in modules:       # what each node's first call would load (numba's cache), once, for every child
        prewarm = getattr(sys.modules[m], 'prewarm', None)
        if prewarm is not None:
            prewarm()
    out.write('ready\n')
    out.flush()
    children, open_in, buf = 0, True, b''
    fds = (out.fileno(),)
    while open_in or children > 0:
        children -= _reap(out)
        if b'\n' not in buf:
            if not open_in:             # no more requests: wait for the children to end
                time.sleep(0.05)
                continue
            if not select.select([0], [], [], 0.05)[0]:
                continue
            chunk = os.read(0, 65536)
            open_in, buf = bool(chunk), buf + chunk
            continue
        line, buf = buf.split(b'\n', 1)
        req = dict(json.loads(line), server=os.getpid())
        try:
            pid = os.fork()
        except OSError as exc:          # no process to be had (limits, memory): the caller says so
            out.write(json.dumps({'error': f'fork failed: {exc}'}) + '\n')
            out.flush()
            continue
        if pid == 0:
            _child(req, fds)
        children += 1
        out.write(json.dumps({'pid': pid}) + '\n')
        out.flush()
    return 0


# --- the starting side ---------------------------------------------------------------------------------------
class ForkedNode:
    """A node forked by the server, answering as ``subprocess.Popen`` does (poll, wait, returncode, pid)."""

    def __init__(self, pid: int, server: ForkServer):
        self.pid, self.server, self.log_file = pid, server, None

    @property
    def returncode(self) -> int | None:
        return self.server.codes.get(self.pid)

    def poll(self) -> int | None:
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.returncode is None:
            if deadline is not None and time.monotonic() > deadline:
                raise subprocess.TimeoutExpired(f'node pid {self.pid}', timeout)
            if self.server.proc.poll() is not None and self.pid not in self.server.codes:
                # the server is gone (killed): its children got SIGTERM; whether they are gone, /proc says
                if not os.path.exists(f'/proc/{self.pid}'):
                    self.server.codes[self.pid] = -signal.SIGTERM
                    break
            time.sleep(0.01)
        return self.returncode

    def send_signal(self, sig: int) -> None:
        if self.returncode is None:
            os.kill(self.pid, sig)

    def terminate(self) -> None:
        self.send_signal(signal.SIGTERM)

    def kill(self) -> None:
        self.send_signal(signal.SIGKILL)


class ForkServer:
    """Start the server (``modules`` imported once, with ``env``); ``start`` forks nodes from it."""

    def __init__(self, modules: list[str], env: dict, timeout: float = 120.0, cpus=None):
        """``cpus``: where the server runs (its imports; None: where this process may); the nodes go where
        each request says."""
        def parent_death():
            _die_with_parent(cpus)
        self.modules = set(modules)
        self.codes: dict[int, int] = {}
        self._answers: list = []
        self._cond = threading.Condition()
        self.proc = subprocess.Popen([sys.executable, '-m', 'suspension_common.forkserver', *modules], env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                     start_new_session=True, preexec_fn=parent_death)
        self._ready = threading.Event()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        self.timeout = timeout

    def _read(self):
        for line in self.proc.stdout:
            if line.strip() == 'ready':
                self._ready.set()
                continue
            msg = json.loads(line)
            with self._cond:
                if 'exit' in msg:
                    self.codes[msg['exit']] = msg['code']
                else:
                    self._answers.append(msg)
                    self._cond.notify_all()
        self._ready.set()       # the server ended: whoever waits learns it from proc.poll()

    def wait_ready(self) -> None:
        if not self._ready.wait(self.timeout) or self.proc.poll() is not None:
            raise RuntimeError(f'the fork server did not start (exit code {self.proc.poll()})')

    def start(self, module: str, argv: list[str], env: dict, log: str | None, cpus=None) -> ForkedNode:
        """Fork one node: ``python -m module *argv`` with ``env``, output to ``log``, on ``cpus``."""
        self.wait_ready()
        req = {'module': module, 'argv': list(argv), 'env': dict(env), 'log': log,
               'cpus': sorted(cpus) if cpus else None}
        with self._cond:
            self.proc.stdin.write(json.dumps(req) + '\n')
            self.proc.stdin.flush()
            if not self._cond.wait_for(lambda: self._answers, self.timeout):
                raise RuntimeError('the fork server did not answer')
            msg = self._answers.pop(0)
        if 'pid' not in msg:
            raise RuntimeError(f'the fork server could not start {module}: {msg.get("error")}')
        return ForkedNode(msg['pid'], self)

    def close(self) -> None:
        """No more nodes: the server ends once its children have (it reaps them first)."""
        try:
            self.proc.stdin.close()
        except OSError:
            pass


EARLY: ForkServer | None = None    # started by a script's entry before its own imports (start_early)


def start_early(modules: list[str]) -> None:
    """Start the process's fork server now, with this environment, so that its imports overlap the caller's;
    a stack started later in this process takes it (take_early). Nothing is started with SUSPENSION_FORK=0."""
    global EARLY
    if os.environ.get('SUSPENSION_FORK', '1') != '0' and EARLY is None:
        EARLY = ForkServer(modules, dict(os.environ))


def take_early(modules) -> ForkServer | None:
    """The early server, once, if it is alive and has every module of ``modules`` imported."""
    global EARLY
    server, EARLY = EARLY, None
    if server is not None and (server.proc.poll() is not None or not set(modules) <= server.modules):
        server.close()
        return None
    return server


if __name__ == '__main__':
    raise SystemExit(serve(sys.argv[1:]))
