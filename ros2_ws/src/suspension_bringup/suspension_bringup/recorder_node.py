"""ROS node: records topics into a rosbag2 bag (metadata v9, MCAP) with the rosbags library.

Subscribes raw (serialized CDR) and writes the bytes as received, timestamped with the
receive time, with the publishers' offered QoS profiles and the rosidl type hashes. The
bag is closed cleanly on SIGINT/SIGTERM; any message that could not be written is counted
and reported. A topic whose type is not known yet is looked up in the graph.
"""
from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
from std_msgs.msg import Empty
from suspension_common import topics
from suspension_common.node_main import run
from suspension_common.params import Param, declare
from suspension_common.status import ExitCode

from .bagio import BagWriter, message_class, qos

PARAMS = [
    Param('output', 'bag', 'bag directory to create (must not exist)', read_only=True),
    Param('topics', list(topics.TYPES), 'topics to record (relative names resolve in the node\'s namespace)',
          read_only=True),
    Param('status_period', 0.5, 'wall time between status messages on /diagnostics', 's', 0.01, 3600.0,
          read_only=True),
    Param('ready_when_heard', [''], 'once each of these topics has a matched publisher, say so (latched) on '
          'bag_recorder/ready; [\'\']: nothing to wait for, no ready message', read_only=True),
    Param('discovery_timeout', 10.0, 'how long to look for the type of a topic not in the stack', 's',
          0.0, 3600.0, read_only=True),
]



class RecorderNode(Node):
    def __init__(self):
        super().__init__('bag_recorder')
        p = declare(self, PARAMS)
        self.bag = BagWriter(p['output'])
        self.failed = 0
        # Fully qualified names: the bag and the status say /car1/halfcar/state for a stack in /car1.
        self.pending = [self.resolve_topic_name(t) for t in p['topics']]
        self.known = {self.resolve_topic_name(t): ty for t, ty in topics.TYPES.items()}
        self.types = {}
        self.deadline = time.monotonic() + p['discovery_timeout']
        self.subs = []
        self._subscribe_known()
        self.pub_status = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        self.wanted = [self.resolve_topic_name(t) for t in p['ready_when_heard'] if t]
        if self.wanted:
            self.pub_ready = self.create_publisher(Empty, topics.RECORDER_READY, topics.LATCHED_QOS)
            self.ready_timer = self.create_timer(0.005, self._check_ready)
        self.create_timer(p['status_period'], self.publish_status)
        if self.pending:
            self.timer = self.create_timer(0.1, self._discover)
        self.get_logger().info(f'recording {len(self.subs)} topic(s) into {p["output"]}'
                               + (f'; looking for {self.pending}' if self.pending else ''))

    def _subscribe_known(self):
        graph = dict(self.get_topic_names_and_types())
        for topic in list(self.pending):
            msgtype = self.known.get(topic) or (graph.get(topic) or [None])[0]
            if msgtype is None:
                continue
            self.pending.remove(topic)
            self._subscribe(topic, msgtype)

    def _discover(self):
        self._subscribe_known()
        if not self.pending:
            self.timer.cancel()
        elif time.monotonic() > self.deadline:
            self.get_logger().error(f'no publisher found for {self.pending}; not recorded')
            self.pending = []
            self.timer.cancel()

    def _subscribe(self, topic, msgtype):
        infos = self.get_publishers_info_by_topic(topic)
        # The road's preview and the plant's last 30 s of ground truth are kept for late joiners: asked for even
        # before their publishers are known (a recorder started again mid-run records the steps it missed).
        kept = {self.resolve_topic_name(t) for t in (topics.ROAD, topics.TRUTH)}
        profile = topics.matching_qos(infos, depth=10000, transient_local=topic in kept)
        offered = [qos(reliable=i.qos_profile.reliability != ReliabilityPolicy.BEST_EFFORT,
                       transient_local=i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL,
                       depth=i.qos_profile.depth) for i in infos] or \
            [qos(reliable=profile.reliability == ReliabilityPolicy.RELIABLE,
                 transient_local=profile.durability == DurabilityPolicy.TRANSIENT_LOCAL)]
        self.bag.add_topic(topic, msgtype, offered)
        cls = message_class(msgtype)
        self.types[topic] = msgtype
        self.subs.append(self.create_subscription(cls, topic, lambda data, t=topic: self._on_msg(t, data),
                                                  profile, raw=True))

    def _check_ready(self):
        """Every 5 ms until it holds: each topic to wait for has a publisher matched to this recorder
        (matched, not merely known to the graph: its first message will be recorded)."""
        subs = dict(zip(self.types, self.subs))
        if all(t in subs and subs[t].get_publisher_count() > 0 for t in self.wanted):
            self.pub_ready.publish(Empty())
            self.ready_timer.cancel()

    def _on_msg(self, topic, data):
        try:
            self.bag.write_raw(topic, time.time_ns(), data)
        except Exception as exc:     # a failed write must not stop the recording of the rest
            self.failed += 1
            self.get_logger().error(f'could not write a message of {topic}: {exc}', throttle_duration_sec=1.0)

    def publish_status(self):
        """'bag_recorder: bag' on diagnostics (in the node's namespace): messages written per topic,
        failures (ERROR if any)."""
        st = DiagnosticStatus(level=DiagnosticStatus.ERROR if self.failed else DiagnosticStatus.OK,
                              name=f'{self.get_name()}: bag', hardware_id=str(self.bag.path),
                              message=f'{sum(self.bag.counts.values())} messages written, {self.failed} failed')
        st.values = [KeyValue(key=t, value=str(n)) for t, n in self.bag.counts.items()]
        st.values.append(KeyValue(key='failed', value=str(self.failed)))
        # How many publishers each recorded topic has matched: a launcher starts the plant only
        # once the recorder hears every node, so nothing of the run is missed.
        st.values += [KeyValue(key=f'publishers {topic}', value=str(sub.get_publisher_count()))
                      for topic, sub in zip(self.types, self.subs)]
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [st]
        self.pub_status.publish(arr)

    def close(self):
        self.bag.close()
        total = sum(self.bag.counts.values())
        self.get_logger().info(f'bag closed: {total} messages {self.bag.counts}, {self.failed} failed to write')
        if self.failed:
            self.exit_code = ExitCode.BAG_WRITE_FAILED


def main(args=None):
    return run(RecorderNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
