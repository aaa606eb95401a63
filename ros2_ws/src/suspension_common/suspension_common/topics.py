"""Topic names and QoS profiles of the stack, in one place."""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

ROAD = '/road/profile'
STATE = '/halfcar/state'
TRUTH = '/halfcar/truth'
COMMAND = '/suspension/command'
ESTIMATES = '/suspension/estimates'
PERFORMANCE = '/suspension/performance'
DIAGNOSTICS = '/diagnostics'
CLOCK = '/clock'

# The state/command loop: reliable, and deep enough (10 s at 1 kHz) that a recorder lagging
# behind a fast lockstep run misses no sample.
STREAM_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                        reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)

# /clock as rclpy's time source subscribes to it: best effort, depth 1.
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)


def road_qos(depth: int) -> QoSProfile:
    """Road samples are published ahead of time: late joiners get the whole preview window."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(1, depth),
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


SENSOR_QOS = qos_profile_sensor_data
