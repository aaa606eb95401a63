"""The fork server: a node forked from it behaves as the ``python -m`` process it replaces."""
import os
import signal
import subprocess
import time

import pytest
from suspension_common.forkserver import ForkServer

NODE = '''
import os, signal, sys, time
IMPORTED_AT = time.monotonic()

def main():
    print('argv', sys.argv[1:], 'X', os.environ.get('X'), 'cpus', sorted(os.sched_getaffinity(0)),
          'session', os.getsid(0) == os.getpid(), flush=True)
    if '--sleep' in sys.argv:
        signal.signal(signal.SIGINT, lambda *a: sys.exit(7))
        time.sleep(60)
    if '--raise' in sys.argv:
        raise RuntimeError('boom')
    return 3
'''


@pytest.fixture
def server(tmp_path):
    (tmp_path / 'fake_node.py').write_text(NODE)
    env = dict(os.environ, PYTHONPATH=f'{tmp_path}{os.pathsep}{os.environ.get("PYTHONPATH", "")}')
    s = ForkServer(['fake_node'], env)
    yield s, env, tmp_path
    s.close()
    s.proc.wait(10)


def test_a_forked_node_gets_its_argv_environment_cpus_session_log_and_exit_code(server):
    s, env, tmp = server
    cpu = sorted(os.sched_getaffinity(0))[-1]
    node = s.start('fake_node', ['--ros-args', '-p', 'a:=1'], dict(env, X='y'), str(tmp / 'n.log'), {cpu})
    assert node.wait(30) == 3 and node.poll() == 3 and node.returncode == 3
    assert (tmp / 'n.log').read_text().strip() == \
        f"argv ['--ros-args', '-p', 'a:=1'] X y cpus [{cpu}] session True"


def test_an_exception_is_printed_to_the_log_and_gives_exit_code_1(server):
    s, env, tmp = server
    node = s.start('fake_node', ['--raise'], env, str(tmp / 'r.log'))
    assert node.wait(30) == 1
    assert 'RuntimeError: boom' in (tmp / 'r.log').read_text()


def test_signals_reach_the_node_by_its_process_group_and_wait_times_out_as_popen(server):
    s, env, tmp = server
    node = s.start('fake_node', ['--sleep'], env, str(tmp / 's.log'))
    deadline = time.monotonic() + 30
    log = tmp / 's.log'
    while not (log.exists() and 'session' in log.read_text()) and time.monotonic() < deadline:
        time.sleep(0.01)
    with pytest.raises(subprocess.TimeoutExpired):
        node.wait(0.1)
    os.killpg(node.pid, signal.SIGINT)         # as launching.stop_nodes stops a node
    assert node.wait(30) == 7
    other = s.start('fake_node', ['--sleep'], env, None)
    other.kill()
    assert other.wait(30) == -signal.SIGKILL


def test_the_module_is_imported_once_by_the_server_not_by_each_node(server):
    """The node's module-level code ran in the server, before the request (the monotonic clock is the
    machine's, the same in every process)."""
    s, env, tmp = server
    (tmp / 'probe.py').write_text('import fake_node\n'
                                  'def main():\n    print(repr(fake_node.IMPORTED_AT))\n    return 0\n')
    s2 = ForkServer(['fake_node', 'probe'], env)
    try:
        s2.wait_ready()
        requested = time.monotonic()
        assert s2.start('probe', [], env, str(tmp / 'p.log')).wait(30) == 0
        assert s2.start('probe', [], env, str(tmp / 'q.log')).wait(30) == 0
    finally:
        s2.close()
    imported = [float((tmp / f).read_text()) for f in ('p.log', 'q.log')]
    assert imported[0] == imported[1] < requested
