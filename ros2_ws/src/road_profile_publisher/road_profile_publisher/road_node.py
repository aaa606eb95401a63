"""ROS node: publishes the road on the simulation time grid, ahead of /clock, in RoadProfileBlock
messages of ``block`` consecutive samples.

The plant must never wait on the road: samples k = 0 .. preview are published at start
(transient-local, so a late plant still gets them) and then, at each /clock tick t, every block
that starts at or before t + preview. In lockstep runs /clock advances as fast as the loop runs; in
real-time runs it follows the wall clock, and so does the road.
"""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header
from suspension_common import topics
from suspension_common.blocks import ROAD_BLOCK, ROAD_COLUMNS, BlockFiller
from suspension_common.node_main import run
from suspension_common.params import Param, declare
from suspension_common.timegrid import stamp_to_ns, step_period_ns
from suspension_common.trust import TopicSource
from suspension_msgs.msg import RoadProfileBlock

from .config import ROAD_DEFAULTS, ROAD_TYPES, build_road
from .sampler import RoadSampler

D = ROAD_DEFAULTS
PARAMS = [
    Param('rate', 1000.0, 'sample rate, equal to the plant rate', 'Hz', 1.0, 100000.0, read_only=True),
    Param('preview', 0.1, 'how far ahead of /clock samples are published', 's', 0.002, 10.0, read_only=True),
    Param('block', ROAD_BLOCK, 'samples per RoadProfileBlock message (fewer, larger messages cost the plant less)', '',
          1, 1000, read_only=True),
    Param('duration', 10.0, 'last sample time published (0: no end)', 's', 0.0, 1e6, read_only=True),
    Param('type', D['type'], 'road profile type', choices=ROAD_TYPES, read_only=True),
    Param('speed', D['speed'], 'vehicle speed V', 'm/s', 0.1, 100.0, read_only=True),
    Param('wheelbase', D['wheelbase'], 'a + b: rear delay in distance', 'm', 0.5, 10.0, read_only=True),
    Param('bump_height', D['bump_height'], 'bump height h', 'm', -0.5, 0.5, read_only=True),
    Param('bump_length', D['bump_length'], 'bump length l_b', 'm', 0.01, 20.0, read_only=True),
    Param('bump_position', D['bump_position'], 'bump start distance', 'm', 0.0, 1e5, read_only=True),
    Param('sweep_amplitude', D['sweep_amplitude'], 'sine sweep amplitude', 'm', 0.0, 0.5, read_only=True),
    Param('sweep_f_start', D['sweep_f_start'], 'sine sweep start frequency', 'Hz', 0.01, 100.0, read_only=True),
    Param('sweep_f_end', D['sweep_f_end'], 'sine sweep end frequency', 'Hz', 0.01, 100.0, read_only=True),
    Param('sweep_start', D['sweep_start'], 'sine sweep start distance', 'm', 0.0, 1e5, read_only=True),
    Param('sweep_span', D['sweep_span'], 'sine sweep length', 'm', 0.1, 1e6, read_only=True),
    Param('iso_class', D['iso_class'], 'ISO 8608 class', choices=tuple('ABCDEFGH'), read_only=True),
    Param('seed', D['seed'], 'random road seed', '', 0, 2**31 - 1, read_only=True),
    Param('random_start', D['random_start'], 'random road start (< 0: after the bump)', 'm', -1.0, 1e5,
          read_only=True),
    Param('csv_path', D['csv_path'], 'road file (distance,elevation or time,elevation)', read_only=True),
    Param('plant_node', 'halfcar_sim', 'the only node whose clock paces the road (in this node\'s namespace)',
          read_only=True),
]


class RoadProfileNode(Node):
    def __init__(self):
        super().__init__('road_profile_publisher')
        p = declare(self, PARAMS)
        self.dt_ns = step_period_ns(p['rate'])
        self.sampler = RoadSampler(build_road({k: p[k] for k in ROAD_DEFAULTS}), self.dt_ns)
        self.preview_steps = max(2, round(p['preview'] * 1e9 / self.dt_ns))
        self.last_step = round(p['duration'] * 1e9 / self.dt_ns) if p['duration'] > 0 else None
        self.next_k = 0
        self.filler = BlockFiller(ROAD_COLUMNS, p['block'], self.dt_ns)
        # Deep history (in blocks): a reader that lags behind a burst of samples must not lose any.
        depth = -(-max(2 * self.preview_steps + 8, 10000) // p['block'])
        self.pub = self.create_publisher(RoadProfileBlock, topics.ROAD, topics.road_qos(depth))
        self.clock_source = TopicSource(self, self.create_subscription(Clock, topics.CLOCK, self.on_clock,
                                                                       topics.CLOCK_QOS), p['plant_node'])
        self.create_timer(0.2, self.clock_source.refresh)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        self.create_timer(1.0, self.publish_diagnostics)
        self.publish_until(self.preview_steps)
        self.get_logger().info(
            f'road {p["type"]} at {p["speed"]:.3f} m/s, {p["rate"]:g} Hz, preview {self.preview_steps} steps, '
            f'blocks of {p["block"]} samples')

    def publish_until(self, k_end: int):
        """Publish every block that starts at or before sample k_end (the last block ends at the last sample)."""
        last = self.last_step + 1 if self.last_step is not None else None
        while self.next_k <= (k_end if last is None else min(k_end, last)):
            stop = self.next_k + self.filler.size if last is None else min(self.next_k + self.filler.size, last + 1)
            for k in range(self.next_k, stop):
                self.filler.add(k, self.sampler.sample(k))
            msg = self.filler.fill(RoadProfileBlock())
            msg.speed = self.sampler.road.speed
            self.pub.publish(msg)
            self.next_k = stop

    def publish_diagnostics(self):
        """'<node>: road' on diagnostics every 1 s: how far the road is published, refused clocks."""
        g = self.clock_source.guard
        st = DiagnosticStatus(level=DiagnosticStatus.ERROR if g.refused else DiagnosticStatus.OK,
                              name=f'{self.get_name()}: road', hardware_id='road',
                              message=f'published to step {self.next_k - 1}, {g.refused} clock message(s) refused')
        st.values = [KeyValue(key='published_until_step', value=str(self.next_k - 1))] + \
            [KeyValue(key=k, value=str(v)) for k, v in self.clock_source.status_values().items()]
        self.pub_diag.publish(DiagnosticArray(header=Header(stamp=self.get_clock().now().to_msg()), status=[st]))

    def on_clock(self, msg: Clock):
        if not self.clock_source.trusted():      # another clock must not pull the road ahead
            return
        k_now = stamp_to_ns(msg.clock) // self.dt_ns
        self.publish_until(k_now + self.preview_steps)


def main(args=None):
    return run(RoadProfileNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
