"""The road node over DDS: a late subscriber gets the preview window, in blocks, equal to the pure sampler."""
import time
from pathlib import Path

import rclpy
from ament_index_python.packages import get_package_share_directory
from diagnostic_msgs.msg import DiagnosticArray
from road_profile_publisher.config import build_road
from road_profile_publisher.sampler import RoadSampler
from rosgraph_msgs.msg import Clock
from suspension_common import topics
from suspension_common.blocks import ROAD_BLOCK, ROAD_COLUMNS, rows
from suspension_common.launching import start_node, stop_nodes
from suspension_msgs.msg import RoadProfileBlock


def test_preview_window_and_clock_following(ros_env, tmp_path):
    cfg = Path(get_package_share_directory('road_profile_publisher')) / 'config' / 'road_profile_publisher.yaml'
    # This test's node stands in for the plant: the road follows its clock only.
    proc = start_node('road', {'plant_node': 'road_listener'}, ros_env, str(tmp_path / 'road.log'),
                      params_file=str(cfg))
    got = {}
    rclpy.init()
    try:
        time.sleep(1.0)   # join late: transient-local durability must deliver what was published
        node = rclpy.create_node('road_listener')
        node.create_subscription(RoadProfileBlock, topics.ROAD,
                                 lambda m: got.update({ns: (m.speed, *v) for _, ns, *v in rows(m, ROAD_COLUMNS)}),
                                 topics.road_qos(10000))
        clock = node.create_publisher(Clock, topics.CLOCK, topics.CLOCK_QOS)
        deadline = time.monotonic() + 20
        while len(got) < 101 + ROAD_BLOCK - 1 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        # preview 0.1 s at 1 kHz: samples 0-100, in whole blocks (the last block starts at 100)
        assert ROAD_BLOCK == 10 and sorted(got) == [k * 1_000_000 for k in range(110)]
        # A clock from another node does not pull the road ahead (refused, named in the road's log).
        other = rclpy.create_node('other_clock')
        spoof = other.create_publisher(Clock, topics.CLOCK, topics.CLOCK_QOS)
        far = Clock()
        far.clock.nanosec = 900_000_000
        end = time.monotonic() + 1.5
        while time.monotonic() < end:
            spoof.publish(far)
            rclpy.spin_once(node, timeout_sec=0.02)
        assert len(got) == 110
        other.destroy_node()
        status = {}
        node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, lambda m: status.update(
            {kv.key: kv.value for st in m.status if st.name.endswith(': road') for kv in st.values}), 10)
        deadline = time.monotonic() + 10
        while 'intruders /clock' not in status and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        assert int(status['refused_untrusted /clock']) > 0 and status['intruders /clock'] == '/other_clock'
        # Advance the clock to t = 0.5 s: the road follows up to 0.6 s.
        msg = Clock()
        msg.clock.nanosec = 500_000_000
        deadline = time.monotonic() + 20
        while len(got) < 610 and time.monotonic() < deadline:
            clock.publish(msg)
            rclpy.spin_once(node, timeout_sec=0.05)
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
        stop_nodes([proc])
    assert sorted(got) == [k * 1_000_000 for k in range(610)]
    sampler = RoadSampler(build_road({'type': 'bump', 'speed': 11.1111111111}), 1_000_000)   # as in the file
    for k in range(610):
        assert got[k * 1_000_000] == (sampler.road.speed, *sampler.sample(k))
    peak = max(v[2] for v in got.values())
    assert abs(peak - 0.035) < 1e-4    # the 3.5 cm bump passes under the front tyre by t = 0.6 s
