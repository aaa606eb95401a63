"""The stack's topic names and the message type of each (pure: no rclpy, so that bag tools can use them)."""
from __future__ import annotations

# Relative names: a node started in a namespace (``--ros-args -r __ns:=/car1``, or
# ``run_scenario.sh --namespace car1``) uses /car1/halfcar/state and so on, so that two vehicles
# can share one graph. Without a namespace they resolve to /road/profile, /halfcar/state, ...
# ``clock`` too: each stack's plant paces its own road node (a tool that wants the ROS sim
# time of a namespaced stack remaps /clock to it).
# Road and ground truth travel as blocks of consecutive samples (suspension_common/blocks.py): one
# message per block costs every node far less than one per step. Bags of earlier versions hold them
# per step on the *_PER_STEP topics; the bag tools read both forms.
ROAD = 'road/profile_block'
ROAD_PER_STEP = 'road/profile'
STATE = 'halfcar/state'
STATE_RETRY = 'halfcar/state/retry'   # lockstep: the state of step k again, while its command is missing
TRUTH = 'halfcar/truth_block'
TRUTH_PER_STEP = 'halfcar/truth'
COMMAND = 'suspension/command'
ESTIMATES = 'suspension/estimates'
ESTIMATES_LATEST = 'suspension/estimates/latest'   # the monitor keeps the last estimates here
PERFORMANCE = 'suspension/performance'
DIAGNOSTICS = 'diagnostics'
CLOCK = 'clock'
# The recorder says (latched, once) that it hears every node it was told to wait for: a plant
# started together with the others takes its first step only then, so that the bag misses nothing.
RECORDER_READY = 'bag_recorder/ready'


def namespace_of(ns: str | None) -> str:
    """'/car1' for 'car1', '/car1/' or '/car1'; '' for None, '' or '/' (the root)."""
    ns = (ns or '').strip('/')
    return '/' + ns if ns else ''


def full(name: str, ns: str | None = '') -> str:
    """The fully qualified name of a stack topic in namespace ``ns`` ('/car1/halfcar/state');
    an absolute name stays as it is."""
    return name if name.startswith('/') else f'{namespace_of(ns)}/{name}'


# The type of each stack topic, by its relative name (what a recorder records by default).
TYPES = {
    ROAD: 'suspension_msgs/msg/RoadProfileBlock',
    STATE: 'suspension_msgs/msg/HalfCarState',
    TRUTH: 'suspension_msgs/msg/PlantTruthBlock',
    COMMAND: 'suspension_msgs/msg/ActuatorCommand',
    ESTIMATES: 'suspension_msgs/msg/ParameterEstimates',
    PERFORMANCE: 'suspension_msgs/msg/SuspensionPerformance',
    DIAGNOSTICS: 'diagnostic_msgs/msg/DiagnosticArray',
}
# The per-step forms of earlier bags (read only).
PER_STEP_TYPES = {ROAD_PER_STEP: 'suspension_msgs/msg/RoadProfile', TRUTH_PER_STEP: 'suspension_msgs/msg/PlantTruth'}


def stack_topics(ns: str | None = '') -> dict:
    """{fully qualified name: type} of the recorded stack topics in namespace ``ns``."""
    return {full(name, ns): t for name, t in TYPES.items()}


def split_namespace(fq_name: str, name: str) -> str | None:
    """The namespace ('' or '/car1') under which ``fq_name`` is the stack topic ``name``, else None."""
    tail = '/' + name
    if fq_name == tail:
        return ''
    return fq_name[:-len(tail)] if fq_name.endswith(tail) and fq_name.startswith('/') else None


__all__ = ['ROAD', 'ROAD_PER_STEP', 'STATE', 'STATE_RETRY', 'TRUTH', 'TRUTH_PER_STEP', 'PER_STEP_TYPES', 'COMMAND',
           'ESTIMATES', 'ESTIMATES_LATEST', 'PERFORMANCE',
           'DIAGNOSTICS', 'CLOCK', 'RECORDER_READY', 'TYPES', 'namespace_of', 'full', 'stack_topics', 'split_namespace']
