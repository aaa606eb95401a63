"""What one stack topic costs its publisher and its subscribers, per message and per plant step.

    python scripts/tools/topic_cost.py [--messages N] [--repeats R]     (after: source scripts/env.sh)

For each topic form (the per-step messages of earlier versions and today's blocks), this process
publishes N filled messages (reliable, as the stack does) to two subscriber processes, one that
takes them typed (as the plant, controller and monitor do) and one raw (as the recorder does);
each reports the CPU time it spent per message from its first message to its last, the publisher
the CPU time of its publishing thread. Per step = per message / samples per message. Figures, not
a test: the machine decides them (BENCHMARKS.md says which).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

FORMS = [      # (label, type, samples per message, publisher, subscribers in the stack)
    ('state (HalfCarState)', 'HalfCarState', 1, 'plant', 'controller, recorder'),
    ('command (ActuatorCommand)', 'ActuatorCommand', 1, 'controller', 'plant, recorder'),
    ('truth per step (PlantTruth, before)', 'PlantTruth', 1, 'plant', 'monitor, recorder'),
    ('truth block of 10 (PlantTruthBlock)', 'PlantTruthBlock', 10, 'plant', 'monitor, recorder'),
    ('road per step (RoadProfile, before)', 'RoadProfile', 1, 'road', 'plant, recorder'),
    ('road block of 10 (RoadProfileBlock)', 'RoadProfileBlock', 10, 'road', 'plant, recorder'),
]


def message(type_name: str, samples: int):
    """A filled message: blocks with ``samples`` samples in each array, the rest with non-zero values."""
    import array

    import suspension_msgs.msg as m
    msg = getattr(m, type_name)()
    for name, typ in msg.get_fields_and_field_types().items():
        if typ == 'sequence<double>':
            setattr(msg, name, array.array('d', [0.125 * (i + 1) for i in range(samples)]))
        elif typ == 'sequence<uint8>':
            setattr(msg, name, array.array('B', [0] * samples))
        elif typ == 'sequence<boolean>':
            setattr(msg, name, [False] * samples)
        elif typ == 'double':
            setattr(msg, name, 0.5)
    if hasattr(msg, 'count'):
        msg.count, msg.period_ns = samples, 1_000_000
    return msg


def subscriber(type_name: str, topic: str, n: int, raw: bool):
    """Child: take n messages, print the CPU time per message [us] between the first and the last."""
    import rclpy
    import suspension_msgs.msg as m
    from suspension_common import topics
    rclpy.init()
    node = rclpy.create_node(f'cost_sub_{"raw" if raw else "typed"}')
    seen = {'n': 0, 't0': None, 't1': None}

    def cb(_msg):
        seen['n'] += 1
        if seen['n'] == 1:
            seen['t0'] = time.process_time()
        elif seen['n'] == n:
            seen['t1'] = time.process_time()
    node.create_subscription(getattr(m, type_name), topic, cb, topics.STREAM_QOS, raw=raw)
    deadline = time.monotonic() + 120
    while seen['t1'] is None and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
    per = (seen['t1'] - seen['t0']) / (n - 1) * 1e6 if seen['t1'] is not None else float('nan')
    print(json.dumps({'us_per_message': per, 'received': seen['n']}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


def one_form(type_name: str, samples: int, n: int, env: dict) -> dict:
    """Publish n messages of one form to a typed and a raw subscriber: CPU per message [us] of each."""
    import rclpy
    from suspension_common import topics
    topic = f'/topic_cost/{type_name}'
    subs = [subprocess.Popen([sys.executable, __file__, '--sub', type_name, topic, str(n), str(int(raw))],
                             stdout=subprocess.PIPE, text=True, env=env) for raw in (False, True)]
    rclpy.init()
    try:
        node = rclpy.create_node('cost_pub')
        pub = node.create_publisher(getattr(__import__('suspension_msgs.msg', fromlist=[type_name]), type_name),
                                    topic, topics.STREAM_QOS)
        deadline = time.monotonic() + 60
        while pub.get_subscription_count() < 2 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        time.sleep(0.5)
        msg = message(type_name, samples)
        t0 = time.thread_time()
        for k in range(n):
            pub.publish(msg)
            if k % 100 == 99:
                time.sleep(0.002)     # 100 messages per burst: the readers keep up, as in the loop
        pub_us = (time.thread_time() - t0) / n * 1e6
        outs = [json.loads(p.communicate(timeout=180)[0].strip().splitlines()[-1]) for p in subs]
        node.destroy_node()
    finally:
        rclpy.shutdown()
    return {'publish': pub_us, 'typed': outs[0]['us_per_message'], 'raw': outs[1]['us_per_message']}


def measure(n: int = 3000, repeats: int = 3, env: dict | None = None) -> list[dict]:
    """Each form in a child of its own (rclpy initialised once per process): median and range per figure."""
    env = dict(os.environ if env is None else env)
    env.setdefault('ROS_DOMAIN_ID', '77')
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    out = []
    for label, type_name, samples, pub, subs in FORMS:
        runs = []
        for _ in range(repeats):
            res = subprocess.run([sys.executable, __file__, '--form', type_name, str(samples), str(n)], env=env,
                                 capture_output=True, text=True, timeout=600, check=True)
            runs.append(json.loads(res.stdout.strip().splitlines()[-1]))
        fig = {k: (statistics.median(r[k] for r in runs), min(r[k] for r in runs), max(r[k] for r in runs))
               for k in ('publish', 'typed', 'raw')}
        out.append({'label': label, 'samples': samples, 'publisher': pub, 'subscribers': subs, **fig})
    return out


def table(results: list[dict]) -> str:
    lines = ['| topic form | publisher: per message / per step | typed subscriber | raw subscriber (recorder) |',
             '|---|---:|---:|---:|']
    def cell(r, key):
        med, lo, hi = r[key]
        return f'{med:.1f} us ({lo:.1f}-{hi:.1f}) / {med / r["samples"]:.1f} us'
    for r in results:
        lines.append(f'| {r["label"]}, {r["publisher"]} -> {r["subscribers"]} | {cell(r, "publish")} | '
                     f'{cell(r, "typed")} | {cell(r, "raw")} |')
    return '\n'.join(lines)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ['--sub']:
        subscriber(argv[1], argv[2], int(argv[3]), argv[4] == '1')
        return 0
    if argv[:1] == ['--form']:
        print(json.dumps(one_form(argv[1], int(argv[2]), int(argv[3]), dict(os.environ))), flush=True)
        return 0
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--messages', type=int, default=3000)
    ap.add_argument('--repeats', type=int, default=3)
    args = ap.parse_args(argv)
    print(table(measure(args.messages, args.repeats)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
