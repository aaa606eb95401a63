"""Real-time scheduling helpers: priorities parsed and refused, the probe leaves the caller alone,
a thread obtains SCHED_FIFO where permitted, a node's set-up gives it to the executor thread only
and locks memory."""
import os
import subprocess
import sys
import threading

import pytest
from suspension_common import rt

PERMITTED = rt.fifo_permitted() is None


def child_lines(code: str, **env) -> list[str]:
    """The output lines of ``code`` run in a fresh Python process with ``env`` added to the environment."""
    res = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=60,
                         env={**os.environ, **env})
    assert res.returncode == 0, res.stderr
    return res.stdout.strip().splitlines()


def test_priorities_default_order_and_overrides():
    p = rt.parse_priorities('')
    # The exchange first: stepping thread above the plant's and controller's executors, observers last.
    assert p['plant_stepping'] > p['plant'] == p['controller'] > max(p['road'], p['monitor'], p['recorder'])
    assert rt.parse_priorities('controller=75, road=5') == {**p, 'controller': 75, 'road': 5}
    for bad, why in (('plant=100', 'within 1-99'), ('gpu=5', 'KIND one of'), ('plant=high', 'integer'),
                     ('plant', 'KIND=PRIORITY')):
        with pytest.raises(ValueError, match=why):
            rt.parse_priorities(bad)
    assert 'outside 1-99' in rt.set_fifo(0)


def test_probe_leaves_the_callers_scheduling_as_it_was():
    before = (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)
    rt.fifo_permitted(50)
    assert (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority) == before


@pytest.mark.skipif(not PERMITTED, reason='SCHED_FIFO not permitted here (needs root, CAP_SYS_NICE or RLIMIT_RTPRIO)')
def test_a_thread_obtains_fifo_and_the_rest_of_the_process_does_not():
    seen = []

    def body():
        seen.append(rt.set_fifo(42))
        seen.append(rt.describe())
    t = threading.Thread(target=body)
    t.start()
    t.join()
    assert seen == [None, 'SCHED_FIFO 42']
    assert rt.describe() == 'SCHED_OTHER'


@pytest.mark.skipif(not PERMITTED, reason='SCHED_FIFO not permitted here')
def test_node_setup_gives_the_executor_thread_fifo_not_the_threads_made_before_and_locks_memory():
    # What node_main.run does once the node exists (the launcher sets the variables): the spinning
    # thread and what it starts later get SCHED_FIFO; a thread made before (as DDS's are) keeps
    # SCHED_OTHER; the memory is locked.
    code = ('import threading, time\n'
            'from suspension_common import rt\n'
            'from suspension_common.node_main import realtime_setup\n'
            'class Log:\n    def warn(self, text): print("WARN", text)\n'
            'class Node:\n    def get_logger(self): return Log()\n'
            'seen = {}\n'
            'go = threading.Event()\n'
            'def early():\n    go.wait(); seen["early"] = rt.describe()\n'
            'e = threading.Thread(target=early); e.start()\n'
            'node = Node(); realtime_setup(node)\n'
            'late = threading.Thread(target=lambda: seen.update(late=rt.describe())); late.start(); late.join()\n'
            'go.set(); e.join()\n'
            'print(rt.describe(), seen["early"], seen["late"], node.memory_locked, rt.locked_kib() > 1024)\n')
    lines = child_lines(code, SUSPENSION_FIFO_PRIORITY='7', SUSPENSION_LOCK_MEMORY='1')
    assert lines[-1] == 'SCHED_FIFO 7 SCHED_OTHER SCHED_FIFO 7 True True', lines


@pytest.mark.skipif(not PERMITTED, reason='SCHED_FIFO not permitted here')
def test_in_a_real_node_dds_receive_threads_get_fifo_and_the_asynchronous_writer_does_not():
    code = ('import os, rclpy\n'
            'from suspension_common import rt\n'
            'from suspension_common.node_main import realtime_setup\n'
            'rclpy.init(); node = rclpy.create_node("rt_probe")\n'
            'realtime_setup(node)\n'
            'for tid, name in sorted(rt.threads().items()):\n'
            '    print(name, rt.describe(tid))\n'
            'node.destroy_node(); rclpy.shutdown()\n')
    lines = child_lines(code, SUSPENSION_FIFO_PRIORITY='9')
    receive = [ln for ln in lines if ln.startswith(('dds.udp.', 'dds.shm.')) and not ln.startswith('dds.shm.wdog')]
    assert len(receive) >= 2 and all(ln.endswith(' SCHED_FIFO 9') for ln in receive), lines
    others = [ln for ln in lines if ln.startswith(('dds.asyn', 'dds.ev', 'dds.shm.wdog'))]
    assert others and all(ln.endswith(' SCHED_OTHER') for ln in others), lines
    assert lines[0].endswith(' SCHED_FIFO 9'), lines     # the main thread: the executor's


def test_the_cpu_latency_request_writes_the_bound_and_says_why_when_it_cannot(tmp_path):
    from suspension_common.rt import CpuLatency
    dev = tmp_path / 'cpu_dma_latency'
    dev.write_bytes(b'')
    req = CpuLatency(0, str(dev))
    assert req.held and req.why is None
    req.close()
    assert not req.held and dev.read_bytes() == (0).to_bytes(4, 'little')      # the s32 the kernel reads
    CpuLatency(25, str(dev)).close()
    assert dev.read_bytes() == (25).to_bytes(4, 'little')
    missing = CpuLatency(0, str(tmp_path / 'absent'))
    assert not missing.held and 'not writable' in missing.why and 'absent' in missing.why
