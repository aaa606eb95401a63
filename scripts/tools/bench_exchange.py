"""The bare exchange: two rclpy processes, the project's two messages, nothing computed.

    python scripts/tools/bench_exchange.py [--steps N] [--mode lockstep|realtime] [--rate HZ] [--json]

The "plant" process publishes a HalfCarState and waits for the ActuatorCommand that answers it (lockstep:
at once the next; realtime: at the next deadline of ``--rate``); the "answer" process (``--answer``, started
by the plant side) answers every state it takes. Both spin the executor the nodes use (node_main.make_executor)
with the topics' QoS. What it prints is the ceiling of any lockstep run of the stack on this machine (steps per
second of the exchange alone) and, in real time, the share of answers back before the next step: the figure a
run of the whole stack is measured against in the same run (scripts/bench.sh).
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time

import rclpy
from rclpy.task import Future
from suspension_common import topics
from suspension_common.launching import _die_with_parent
from suspension_common.node_main import make_executor, realtime_setup
from suspension_msgs.msg import ActuatorCommand, HalfCarState


def realtime_threads(node, prio: int) -> None:
    """What a node of the stack does (node_main.realtime_setup, as the launcher asks it to): SCHED_FIFO ``prio``
    for this (the executor's) thread and DDS's receive threads only (0: nothing)."""
    if prio:
        os.environ['SUSPENSION_FIFO_PRIORITY'] = str(prio)
        realtime_setup(node)


def answer_main(wait: str, prio: int = 0) -> int:
    """The answering side: every state it takes gets its command (step and stamp copied)."""
    signal.signal(signal.SIGTERM, lambda *_: os._exit(0))
    _die_with_parent()          # never an orphan answering nobody (one once spun for an hour)
    rclpy.init()
    node = rclpy.create_node('bench_answer')
    pub = node.create_publisher(ActuatorCommand, topics.COMMAND, topics.STREAM_QOS)
    cmd = ActuatorCommand()

    def on_state(msg):
        cmd.header.stamp, cmd.step = msg.header.stamp, msg.step
        pub.publish(cmd)
    node.create_subscription(HalfCarState, topics.STATE, on_state, topics.LATEST_QOS)
    ex = make_executor()
    ex.add_node(node)
    realtime_threads(node, prio)
    while True:
        ex.spin_once(timeout_sec=0.0 if wait == 'poll' else 0.1)


def exchange(steps: int, mode: str, rate: float, wait: str, prio: int = 0) -> dict:
    """Run ``steps`` exchanges against a started answering process; the figures. ``prio``: both sides' executor
    and receive threads SCHED_FIFO (as a real-time run of the stack); real time also holds the CPU latency
    request the plant holds (rt.CpuLatency)."""
    from suspension_common.rt import CpuLatency
    child = subprocess.Popen([sys.executable, __file__, '--answer', '--wait', wait, '--fifo', str(prio)],
                             env=os.environ.copy())
    rclpy.init()
    hold = CpuLatency(0) if mode == 'realtime' else None
    try:
        node = rclpy.create_node('bench_plant')
        lat, wall = _steps(node, steps, mode, 1.0 / rate, wait, prio)
        node.destroy_node()
    finally:
        if hold is not None:
            hold.close()
        rclpy.try_shutdown()
        child.terminate()
        child.wait(10)
    finite = sorted(x for x in lat if x != float('inf'))

    def q(p):
        return 1e6 * finite[min(len(finite) - 1, int(p * len(finite)))] if finite else float('nan')
    return {'mode': mode, 'wait': wait, 'steps': steps, 'wall_s': wall, 'steps_per_s': steps / wall,
            'on_time': sum(1 for x in lat if x < 1.0 / rate) / len(lat),
            'rtt_median_us': q(0.5), 'rtt_p99_us': q(0.99), 'rtt_max_us': q(1.0)}


def _steps(node, steps: int, mode: str, dt: float, wait: str, prio: int) -> tuple[list, float]:
    """The plant's side: 200 steps of warm-up (not counted), then ``steps``; each step's round trip [s]
    (inf: no answer before the next step in real time, or within 1 s in lockstep) and the wall time."""
    pub = node.create_publisher(HalfCarState, topics.STATE, topics.STREAM_QOS)
    msg, fut, got = HalfCarState(), [Future()], {}

    def on_command(m):
        got.setdefault(m.step, time.monotonic())
        if m.step == msg.step:
            fut[0].set_result(True)
    node.create_subscription(ActuatorCommand, topics.COMMAND, on_command, topics.LATEST_QOS)
    ex = make_executor()
    ex.add_node(node)
    realtime_threads(node, prio)
    deadline = time.monotonic() + 30
    while (pub.get_subscription_count() < 1 or node.count_publishers(topics.COMMAND) < 1) \
            and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.01)
    lat = []
    t0 = time.monotonic()
    for k in range(-200, steps):
        msg.step = k if k >= 0 else 10**6 + k
        fut[0] = Future()
        t_send = time.monotonic()
        pub.publish(msg)
        end = t0 + (k + 201) * dt if mode == 'realtime' else t_send + 1.0
        if wait == 'block':
            ex.spin_until_future_complete(fut[0], timeout_sec=max(0.0, end - time.monotonic()))
        while msg.step not in got and time.monotonic() < end:
            ex.spin_once(timeout_sec=0.0)
        if k >= 0:
            lat.append(got[k] - t_send if k in got else float('inf'))
        while mode == 'realtime' and time.monotonic() < end:
            time.sleep(max(0.0, end - time.monotonic()))
        if k == -1:
            t_start = time.monotonic()
            t0 = t_start - 201 * dt
    return lat, time.monotonic() - t_start


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--steps', type=int, default=5000)
    ap.add_argument('--mode', choices=('lockstep', 'realtime'), default='lockstep')
    ap.add_argument('--rate', type=float, default=1000.0, help='real time: the step rate [Hz]')
    ap.add_argument('--wait', choices=('block', 'poll'), default='block',
                    help='how both sides wait for the other: block in the executor, or poll it without a time-out')
    ap.add_argument('--fifo', type=int, default=0, help='SCHED_FIFO priority of both sides\' executor and DDS '
                    'receive threads, as a real-time run of the stack sets them (0: none)')
    ap.add_argument('--json', action='store_true')
    ap.add_argument('--answer', action='store_true', help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.answer:
        return answer_main(a.wait, a.fifo)
    r = exchange(a.steps, a.mode, a.rate, a.wait, a.fifo)
    if a.json:
        print(json.dumps(r))
    else:
        print(f"{r['mode']} ({r['wait']}): {r['steps']} exchanges in {r['wall_s']:.3f} s = {r['steps_per_s']:.0f} /s; "
              f"round trip median {r['rtt_median_us']:.0f} us, p99 {r['rtt_p99_us']:.0f} us; "
              f"answered within one step of {1e6 / a.rate:.0f} us: {100 * r['on_time']:.2f} %")
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
