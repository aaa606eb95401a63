"""An intruder on the state topic, for the fault tests and the soak (scripts/soak.sh): false HalfCarStates.

    python -m suspension_bringup.intruder [--name halfcar_sim] [--kind far|plausible] [--seconds 3] [--rate 1000]

``--kind far`` (the held-out attack): steps counted up from ``--first-step`` (1,000,000), each stamp off its step
except once every ``--match-every`` (1000) messages, where it matches; all values the plant's x(0).
``--kind plausible``: it listens to the true states and publishes the newest one nudged (body velocity
+0.01 m/s) as the next step, with the right stamp: what passes every check but the source's.
``--topic``: another topic than the state's gives the same load without the intrusion (the soak's control).
``--name``: the node name it claims (the plant's own, ``halfcar_sim``, for the impostor). It publishes for
``--seconds`` of wall time from when it is started (``--wait-for-state``: from the first true state it hears)
and prints one JSON line: what it published.
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import rclpy
from suspension_common import topics
from suspension_common.timegrid import ns_to_stamp_fields
from suspension_msgs.msg import HalfCarState

X0 = (0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0)
FIELDS = ('y_c', 'y_c_dot', 'phi', 'phi_dot', 'y_1', 'y_1_dot', 'y_2', 'y_2_dot')


def false_state(kind: str, sent: int, true: HalfCarState | None, dt_ns: int, first_step: int,
                match_every: int) -> HalfCarState | None:
    """The ``sent``-th false state of ``kind`` (None: a plausible one before any true state was heard)."""
    m = HalfCarState()
    if kind == 'far':
        m.step = first_step + sent
        for f, v in zip(FIELDS, X0):
            setattr(m, f, v)
        off = 0 if sent % match_every == 0 else 7       # [ns] off the grid but once every match_every
        m.header.stamp.sec, m.header.stamp.nanosec = ns_to_stamp_fields(m.step * dt_ns + off)
        return m
    if true is None:
        return None
    for f in FIELDS:
        setattr(m, f, getattr(true, f))
    m.y_c_dot += 0.01
    m.step = true.step + 1
    m.header.stamp.sec, m.header.stamp.nanosec = ns_to_stamp_fields(m.step * dt_ns)
    return m


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--name', default='intruder', help='the node name it claims')
    ap.add_argument('--namespace', default='')
    ap.add_argument('--kind', choices=('far', 'plausible'), default='far')
    ap.add_argument('--seconds', type=float, default=3.0)
    ap.add_argument('--rate', type=float, default=1000.0, help='messages per second')
    ap.add_argument('--first-step', type=int, default=1_000_000)
    ap.add_argument('--match-every', type=int, default=1000)
    ap.add_argument('--dt', type=float, default=1e-3, help='the plant\'s step [s] (for the stamps)')
    ap.add_argument('--wait-for-state', action='store_true')
    ap.add_argument('--topic', default=topics.STATE,
                    help='where to publish (another topic: the same load, no intrusion)')
    a = ap.parse_args(argv)
    rclpy.init()
    node = rclpy.create_node(a.name, namespace=a.namespace or '/', start_parameter_services=False)
    pub = node.create_publisher(HalfCarState, a.topic, topics.STREAM_QOS)
    newest = []
    if a.kind == 'plausible' or a.wait_for_state:
        node.create_subscription(HalfCarState, topics.STATE,
                                 lambda m: newest.append(m) if m.step < a.first_step else None, topics.LATEST_QOS)
    dt_ns = round(a.dt * 1e9)
    sent = 0
    try:
        if a.wait_for_state:
            while not newest:
                rclpy.spin_once(node, timeout_sec=0.05)
        end = time.monotonic() + a.seconds
        period = 1.0 / a.rate
        t_next = time.monotonic()
        while time.monotonic() < end:
            m = false_state(a.kind, sent, newest[-1] if newest else None, dt_ns, a.first_step, a.match_every)
            if m is None:
                rclpy.spin_once(node, timeout_sec=period)
                continue
            pub.publish(m)
            sent += 1
            t_next += period
            rclpy.spin_once(node, timeout_sec=max(0.0, t_next - time.monotonic()))
    except KeyboardInterrupt:
        pass
    finally:
        print(json.dumps({'name': a.name, 'kind': a.kind, 'sent': sent}), flush=True)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
