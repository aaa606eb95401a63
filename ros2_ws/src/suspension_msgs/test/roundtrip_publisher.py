"""Publish one filled message of every suspension_msgs type, repeatedly, until killed."""
import sys
import time

import rclpy
import suspension_msgs.msg as m
from msg_fill import fill

TYPES = sys.argv[1].split(',')


def main():
    rclpy.init()
    node = rclpy.create_node('roundtrip_publisher')
    pubs = [(node.create_publisher(getattr(m, t), f'/roundtrip/{t}', 10), getattr(m, t)) for t in TYPES]
    try:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline:
            for pub, cls in pubs:
                pub.publish(fill(cls()))
            time.sleep(0.05)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
