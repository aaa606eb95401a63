"""rosbag2 files with the ``rosbags`` library: the type store, writing, reading (pure, no ROS).

The type store knows ROS 2 Jazzy's standard types and the project's messages (read from
the installed ``.msg`` files), so bags carry the RIHS01 hashes a stock ``ros2 bag`` expects.
"""
from __future__ import annotations

from pathlib import Path

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from suspension_common.topic_names import TRUTH, TRUTH_PER_STEP, split_namespace

_STORE = None


def message_class(msgtype: str):
    """The Python message class of a ROS type name such as 'suspension_msgs/msg/HalfCarState'."""
    import importlib
    pkg, _, name = msgtype.replace('/msg/', '/').partition('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), name)


def msg_dir() -> Path:
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory('suspension_msgs')) / 'msg'


def typestore():
    """Jazzy's type store plus suspension_msgs (built once per process)."""
    global _STORE
    if _STORE is None:
        store = get_typestore(Stores.ROS2_JAZZY)
        types = {}
        for f in sorted(msg_dir().glob('*.msg')):
            types.update(get_types_from_msg(f.read_text(), f'suspension_msgs/msg/{f.stem}'))
        store.register(types)
        _STORE = store
    return _STORE


def qos(reliable: bool = True, transient_local: bool = False, depth: int = 1000) -> Qos:
    """A rosbags QoS profile (as written into metadata.yaml's offered_qos_profiles)."""
    zero = QosTime(0, 0)
    return Qos(history=QosHistory.KEEP_LAST, depth=depth,
               reliability=QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
               durability=QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
               deadline=zero, lifespan=zero, liveliness=QosLiveliness.AUTOMATIC,
               liveliness_lease_duration=zero, avoid_ros_namespace_conventions=False)


class BagWriter:
    """A rosbag2 (metadata version 9, MCAP storage) writer that counts what it wrote."""

    def __init__(self, path: str | Path):
        path = Path(path)
        if path.exists():
            raise ValueError(f'{path}: bag directory exists already; choose another output')
        self.path = path
        self.writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.store = typestore()
        self.connections = {}
        self.counts: dict[str, int] = {}
        self.closed = False

    def add_topic(self, topic: str, msgtype: str, profiles=None):
        if topic not in self.connections:
            self.connections[topic] = self.writer.add_connection(
                topic, msgtype, typestore=self.store, serialization_format='cdr',
                offered_qos_profiles=list(profiles or [qos()]))
            self.counts[topic] = 0
        return self.connections[topic]

    def write_raw(self, topic: str, timestamp_ns: int, data: bytes):
        self.writer.write(self.connections[topic], int(timestamp_ns), bytes(data))
        self.counts[topic] += 1

    def write_msg(self, topic: str, timestamp_ns: int, msg):
        conn = self.connections[topic]
        self.write_raw(topic, timestamp_ns, self.store.serialize_cdr(msg, conn.msgtype))

    def close(self):
        if not self.closed:
            self.closed = True
            self.writer.close()


def read_messages(path: str | Path, topics=None):
    """Yield (topic, timestamp_ns, message) of a bag, deserialised with the type store. ``topics``: the names
    to read (None: all), or a function of the bag's connections giving them (the bag is opened once: its
    metadata's YAML costs 0.1-0.2 s an opening)."""
    store = typestore()
    with Reader(path) as reader:
        if callable(topics):
            topics = topics(reader.connections)
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        for conn, ts, raw in reader.messages(connections=conns):
            yield conn.topic, ts, store.deserialize_cdr(raw, conn.msgtype)


def topic_counts(path: str | Path) -> dict[str, int]:
    with Reader(path) as reader:
        return {c.topic: c.msgcount for c in reader.connections}


def bag_namespace(path: str | Path) -> str:
    """The namespace ('' or '/car1') of the stack whose ground truth the bag holds ('' if none)."""
    with Reader(path) as reader:
        return namespace_of(reader.connections)


def namespace_of(connections) -> str:
    """``bag_namespace`` of a bag's connections."""
    for c in connections:
        for name in (TRUTH, TRUTH_PER_STEP):      # blocks, or the per-step form of earlier bags
            ns = split_namespace(c.topic, name)
            if ns is not None:
                return ns
    return ''
