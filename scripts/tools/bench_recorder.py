#!/usr/bin/env python3
"""Recorder throughput: messages per second the bag recorder sustains without loss (a benchmark).

    python scripts/tools/bench_recorder.py [--rates 1000,2000,5000,10000] [--seconds 5]

For each rate, the recorder node (its own process, the stack's ``recorder``) records one
topic of HalfCarState (the plant's state type, reliable, depth 10000 as the stack
publishes it) while this process publishes at that rate for ``--seconds``; then the
recorder is stopped and the bag is read back. A rate is sustained when every message is
in the bag. On two or more CPUs the publisher and the recorder get one CPU each.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path


def one_rate(rate: float, seconds: float, env: dict, cpus) -> dict:
    import rclpy
    from suspension_bringup.bagio import topic_counts
    from suspension_common import topics
    from suspension_common.launching import start_node, stop_nodes
    from suspension_msgs.msg import HalfCarState
    topic = '/bench/recorder_throughput'
    with tempfile.TemporaryDirectory() as d:
        bag = Path(d) / 'bag'
        node = rclpy.create_node('recorder_bench')
        pub = node.create_publisher(HalfCarState, topic, topics.STREAM_QOS)
        rec = start_node('recorder', {'output': str(bag), 'topics': [topic]}, env, str(Path(d) / 'recorder.log'),
                         cpus=cpus[1])
        try:
            deadline = time.monotonic() + 30
            while pub.get_subscription_count() < 1:
                if time.monotonic() > deadline or rec.poll() is not None:
                    raise RuntimeError('the recorder did not subscribe; see ' + str(Path(d) / 'recorder.log'))
                rclpy.spin_once(node, timeout_sec=0.05)
            time.sleep(0.5)
            msg = HalfCarState()
            n = int(rate * seconds)
            burst = max(1, int(rate / 1000))       # publish in bursts, one burst per millisecond
            t0 = time.monotonic()
            for k in range(n):
                msg.step = k
                pub.publish(msg)
                if k % burst == burst - 1:
                    wait = t0 + (k + 1) / rate - time.monotonic()
                    if wait > 0:
                        time.sleep(wait)
            achieved = n / (time.monotonic() - t0)
            time.sleep(2.0)                        # let the recorder drain what is in flight
        finally:
            stop_nodes([rec])
            node.destroy_node()
        got = topic_counts(bag).get(topic, 0)
    return {'rate': rate, 'published': n, 'achieved': achieved, 'recorded': got, 'lost': n - got}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--rates', default='1000,2000,5000,10000', help='messages per second, comma-separated')
    ap.add_argument('--seconds', type=float, default=5.0, help='publishing time per rate [s]')
    args = ap.parse_args(argv)
    import rclpy
    env = dict(os.environ)
    env.setdefault('ROS_DOMAIN_ID', '58')
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    from suspension_bringup.runner import cpu_plan
    plan = cpu_plan('auto')                  # (this publisher's CPU, the recorder's CPUs), as the stack
    if plan[0]:
        os.sched_setaffinity(0, plan[0])
    rclpy.init()
    try:
        print('| rate asked [msg/s] | rate achieved [msg/s] | published | recorded | lost |')
        print('|---:|---:|---:|---:|---:|')
        for r in (float(x) for x in args.rates.split(',')):
            res = one_rate(r, args.seconds, env, plan)
            print(f"| {res['rate']:.0f} | {res['achieved']:.0f} | {res['published']} | {res['recorded']} | "
                  f"{res['lost']} |", flush=True)
    finally:
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
