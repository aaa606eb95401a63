"""Print the messages of a topic as ``ros2 topic echo`` does (YAML, ``---`` between them).

    echo.sh TOPIC [--once] [--field PATH] [--csv] [--timeout S] [--count N]

The type is looked up in the ROS graph; the subscription takes the publishers' QoS
(reliability, durability) so that e.g. transient-local road samples are seen too.
"""
from __future__ import annotations

import argparse
import sys
import time

import yaml

from .bagio import message_class


def to_plain(value):
    """Nested plain Python (dicts in field order, lists, scalars) of a message or field."""
    if hasattr(value, 'get_fields_and_field_types'):
        return {name: to_plain(getattr(value, name)) for name in value.get_fields_and_field_types()}
    if hasattr(value, 'tolist'):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [to_plain(v) for v in value]
    if isinstance(value, bytes):
        return list(value)
    return value


def flatten(value) -> list:
    if isinstance(value, dict):
        return [x for v in value.values() for x in flatten(v)]
    if isinstance(value, list):
        return [x for v in value for x in flatten(v)]
    return [value]


class _Dumper(yaml.SafeDumper):
    pass


_Dumper.add_representer(dict, lambda d, data: d.represent_mapping('tag:yaml.org,2002:map', data.items()))


def render(msg, field: str | None, csv: bool) -> str:
    value = msg
    if field:
        for part in field.split('.'):
            if not hasattr(value, part):
                raise KeyError(part)
            value = getattr(value, part)
    plain = to_plain(value)
    if csv:
        return ','.join(str(v) for v in flatten(plain))
    if not isinstance(plain, (dict, list)):
        return yaml.dump(plain, Dumper=_Dumper, allow_unicode=True).replace('\n...\n', '\n').rstrip('\n') + '\n---'
    return yaml.dump(plain, Dumper=_Dumper, default_flow_style=False, allow_unicode=True, width=10**6) + '---'



def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='echo.sh', description=__doc__.splitlines()[0])
    ap.add_argument('topic')
    ap.add_argument('--once', action='store_true', help='print one message and exit')
    ap.add_argument('--count', type=int, default=0, help='exit after N messages')
    ap.add_argument('--field', help='print only this field, e.g. mass_hat or header.stamp')
    ap.add_argument('--csv', action='store_true', help='one comma-separated line per message')
    ap.add_argument('--timeout', type=float, default=10.0, help='how long to wait for a publisher [s]')
    args = ap.parse_args(argv)
    import rclpy
    from suspension_common import topics
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node('echo', start_parameter_services=False)
    try:
        deadline = time.monotonic() + args.timeout
        msgtype = None
        while msgtype is None and time.monotonic() < deadline:
            types = dict(node.get_topic_names_and_types()).get(args.topic)
            if types and node.count_publishers(args.topic) > 0:
                msgtype = types[0]
            else:
                rclpy.spin_once(node, timeout_sec=0.1)
        if msgtype is None:
            print(f'error: no publisher of {args.topic} within {args.timeout:g} s', file=sys.stderr)
            return 1
        qos = topics.matching_qos(node.get_publishers_info_by_topic(args.topic), depth=100)
        limit = 1 if args.once else args.count
        seen = [0]

        def on_msg(msg):
            try:
                print(render(msg, args.field, args.csv), flush=True)
            except KeyError as exc:
                print(f'error: {msgtype} has no field {exc.args[0]!r} (in {args.field!r})', file=sys.stderr)
                seen[0] = -1
                return
            seen[0] += 1

        node.create_subscription(message_class(msgtype), args.topic, on_msg, qos)
        while rclpy.ok() and seen[0] >= 0 and not (limit and seen[0] >= limit):
            rclpy.spin_once(node, timeout_sec=0.1)
        return 1 if seen[0] < 0 else 0
    except KeyboardInterrupt:
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
