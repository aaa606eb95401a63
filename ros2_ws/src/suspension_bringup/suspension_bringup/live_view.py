"""ROS node: the stack's topics live in Foxglove (or Lichtblick), over the Foxglove SDK's WebSocket server.

Each forwarded stack topic (``topics``) is subscribed raw (no decode, no re-encode) and advertised as a channel
with its ``ros2msg`` schema, the full definition text with its dependencies as rosbag2 writes it
into MCAP, and ``cdr`` encoding; each message goes out as received, with its own stamp (the header
stamp, or the clock's) as the log time. The 1 kHz topics (state, command) are thinned by ``thin``
(every thin-th message); they and the blocks of road and ground truth (100 Hz with the default
block sizes) are read best effort; the rest go out whole. By default the view forwards no 1 kHz
topic: the ground truth's blocks carry the forces applied and the saturation flags. The SDK queues per
client and drops what a slow client cannot take (``backlog`` messages at most): the bridge never
holds the loop back.
The plant's clock is broadcast as the server's time. The nodes' parameters (``parameter_nodes``) are
offered through the protocol's parameters capability (param_bridge.py): read from each node, and set
through the node's own set_parameters service, so that its checks decide; a refusal comes back to the
client as a status message with the node's reason. Listening on 127.0.0.1:8765 by default; see the
README before binding anything else (the protocol has no authentication: whoever reaches the port can
set the nodes' parameters).
"""
from __future__ import annotations

import struct

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from suspension_common import topics
from suspension_common.node_main import run
from suspension_common.params import Param, declare

from .bagio import message_class, typestore
from .param_bridge import ParameterBridge
from .stack import VIEW_DEFAULT_TOPICS

FAST = (topics.STATE, topics.COMMAND)   # 1 kHz: thinned
# The streams best effort: a view that falls behind loses samples instead of holding the plant's
# writers back (a reliable reader that lags keeps the writer's history and its final flush waiting).
STREAMS = FAST + (topics.TRUTH, topics.ROAD)
FAST_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)
PARAMS = [
    Param('host', '127.0.0.1', 'address to listen on (anything but 127.0.0.1 exposes the stream to that network)',
          read_only=True),
    Param('port', 8765, 'WebSocket port (0: any free port, said in the log)', '', 0, 65535, read_only=True),
    Param('thin', 10, 'forward every thin-th message of the 1 kHz topics (state, command)', '',
          1, 100000, read_only=True),
    Param('topics', list(VIEW_DEFAULT_TOPICS), 'stack topics to forward (relative names; also halfcar/state, '
          'suspension/command, road/profile_block); each 1 kHz one costs the loop (README, "Live view")',
          read_only=True),
    Param('backlog', 4096, 'messages queued per client before the oldest are dropped', '', 16, 10**7,
          read_only=True),
    Param('parameter_nodes', ['halfcar_sim', 'adaptive_suspension_controller', 'suspension_monitor'],
          'nodes (in this namespace) whose parameters the view offers; [\'\']: none', read_only=True),
]


def schema_text(msgtype: str) -> str:
    """The ros2msg schema of a type as rosbag2 writes it into MCAP: the definition, then each dependency
    after a line of '=' and 'MSG: pkg/Type'."""
    text, _ = typestore().generate_msgdef(msgtype, ros_version=2)
    return text


def stamp_ns(data: bytes) -> int | None:
    """The first field's time (std_msgs/Header's stamp or the clock's) of a little-endian CDR message [ns]."""
    if len(data) < 12 or data[1] != 1:      # encapsulation CDR_LE
        return None
    sec, nsec = struct.unpack_from('<iI', data, 4)
    return sec * 1_000_000_000 + nsec


class Listener:
    """The server's callbacks (its own thread): the parameters capability, answered by the bridge."""

    def __init__(self, node):
        self.node = node

    def on_get_parameters(self, client, param_names, request_id=None):
        from foxglove.websocket import Parameter
        if self.node.params is None:
            return []
        return [Parameter(n, value=v) for n, v in self.node.params.get(list(param_names))]

    def on_set_parameters(self, client, parameters, request_id=None):
        from foxglove.websocket import Parameter, StatusLevel
        if self.node.params is None:
            return []
        values, reasons = self.node.params.set([(p.name, p.get_value()) for p in parameters])
        for why in reasons:
            self.node.get_logger().warn(f'parameter not set: {why}')
            self.node.server.publish_status(f'parameter not set: {why}', StatusLevel.Warning)
        for name, value in values:
            self.node.get_logger().info(f'parameter {name} = {value!r} (asked by a view client)')
        return [Parameter(n, value=v) for n, v in values]


class LiveViewNode(Node):
    def __init__(self):
        super().__init__('live_view')
        import foxglove
        p = self.p = declare(self, PARAMS)
        self.ctx = foxglove.Context()
        targets = [n for n in p['parameter_nodes'] if n]
        self.params = ParameterBridge(self, targets) if targets else None
        caps = [foxglove.Capability.Time] + ([foxglove.Capability.Parameters] if targets else [])
        self.server = foxglove.start_server(name='suspension', host=p['host'], port=p['port'], context=self.ctx,
                                            capabilities=caps, server_listener=Listener(self),
                                            supported_encodings=['cdr'], message_backlog_size=p['backlog'])
        self.channels, self.counts, self.sent = {}, {}, {}
        known = {**topics.TYPES, topics.CLOCK: 'rosgraph_msgs/msg/Clock'}
        unknown = [t for t in p['topics'] if t not in known]
        if unknown:
            raise ValueError(f'live_view topics {unknown} are not stack topics; valid: {", ".join(known)}')
        wanted = {t: known[t] for t in p['topics']}
        fast = {self.resolve_topic_name(t) for t in FAST}
        streams = {self.resolve_topic_name(t) for t in STREAMS}
        for rel, msgtype in wanted.items():
            name = self.resolve_topic_name(rel)
            ch = foxglove.Channel(name, schema=foxglove.Schema(name=msgtype, encoding='ros2msg',
                                                               data=schema_text(msgtype).encode()),
                                  message_encoding='cdr', context=self.ctx)
            self.channels[name], self.counts[name], self.sent[name] = ch, 0, 0
            every = p['thin'] if name in fast else 1
            qos = topics.CLOCK_QOS if rel == topics.CLOCK else FAST_QOS if name in streams else 100
            self.create_subscription(message_class(msgtype), name,
                                     lambda data, n=name, e=every, c=rel == topics.CLOCK: self._on_msg(n, data, e, c),
                                     qos, raw=True)
        self.get_logger().info(f'live view on ws://{p["host"]}:{self.server.port} ({len(self.channels)} channels, '
                               f'1 kHz topics every {p["thin"]}th message)')

    def _on_msg(self, name: str, data: bytes, every: int, clock: bool):
        k = self.counts[name]
        self.counts[name] = k + 1
        t = stamp_ns(data)
        if clock and t is not None:
            self.server.broadcast_time(t)
        if k % every:
            return
        self.channels[name].log(bytes(data), log_time=t)
        self.sent[name] += 1

    def close(self):
        self.server.stop()
        self.get_logger().info(f'live view stopped; forwarded {sum(self.sent.values())} of '
                               f'{sum(self.counts.values())} messages')


def main(args=None):
    return run(LiveViewNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
