"""Topic names and QoS profiles of the stack, in one place."""
from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# The names live in a module without rclpy (bag tools use them too); here with the QoS profiles.
from .topic_names import (
    CLOCK,
    COMMAND,
    DIAGNOSTICS,
    ESTIMATES,
    ESTIMATES_LATEST,
    PERFORMANCE,
    RECORDER_READY,
    ROAD,
    ROAD_PER_STEP,
    STATE,
    STATE_RETRY,
    TRUTH,
    TRUTH_PER_STEP,
    TYPES,
    full,
    namespace_of,
    split_namespace,
    stack_topics,
)

__all__ = ['CLOCK', 'COMMAND', 'DIAGNOSTICS', 'ESTIMATES', 'ESTIMATES_LATEST', 'PERFORMANCE', 'RECORDER_READY', 'ROAD',
           'ROAD_PER_STEP', 'STATE', 'STATE_RETRY', 'TRUTH', 'TRUTH_PER_STEP', 'TYPES', 'full', 'namespace_of',
           'split_namespace', 'stack_topics',
           'STREAM_QOS', 'TRUTH_QOS', 'LATEST_QOS', 'CLOCK_QOS', 'LATCHED_QOS', 'road_qos', 'matching_qos']

# The state/command loop: reliable, and deep enough (10 s at 1 kHz) that a recorder lagging
# behind a fast lockstep run misses no sample.
STREAM_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                        reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)

# The plant's ground truth (PlantTruthBlock, 10 steps a block by default): as the stream, but the last 3000
# blocks (30 s at 1 kHz) kept for a late joiner that asks for them (transient local), so that a recorder
# restarted after a crash records the steps it missed (readers that do not ask, the monitor, get none).
TRUTH_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=3000, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)

# What the controller reads the state with: only the newest sample. In lockstep there is one
# state in flight at a time anyway; when the plant does not wait (real time, controller
# lost) a controller that fell behind must control the present, not work off a backlog.
LATEST_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)

# /clock as rclpy's time source subscribes to it: best effort, depth 1.
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)


# The last estimates, kept for a controller that is started again (transient local, depth 1).
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


def road_qos(depth: int) -> QoSProfile:
    """Road samples are published ahead of time: late joiners get the whole preview window."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(1, depth),
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)



def matching_qos(publisher_infos, depth: int, transient_local: bool = False) -> QoSProfile:
    """A subscription QoS that receives from every given publisher (echo, recorder).

    Best effort only when every publisher is best effort (none known: reliable); transient
    local when any publisher offers it (or when asked), so late joiners get the history.
    """
    infos = list(publisher_infos)
    best_effort = bool(infos) and all(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for i in infos)
    transient = transient_local or any(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE)
