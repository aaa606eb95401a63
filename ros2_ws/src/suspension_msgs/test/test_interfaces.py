"""Every suspension_msgs message crosses DDS between processes intact; type hashes match rosbags."""
import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
import rclpy
import suspension_msgs.msg as m
from ament_index_python.packages import get_package_share_directory
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

sys.path.insert(0, str(Path(__file__).parent))
from msg_fill import as_dict, fill  # noqa: E402

TYPES = ['RoadProfile', 'RoadProfileBlock', 'HalfCarState', 'PlantTruth', 'PlantTruthBlock', 'ActuatorCommand',
         'ParameterEstimates', 'SuspensionPerformance']
MSG_DIR = Path(get_package_share_directory('suspension_msgs')) / 'msg'


def test_every_type_is_tested():
    assert sorted(p.stem for p in MSG_DIR.glob('*.msg')) == sorted(TYPES)


def test_every_field_has_a_unit_and_header():
    for name in TYPES:
        text = (MSG_DIR / f'{name}.msg').read_text()
        fields = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith('#')
                  and '=' not in ln.split('#')[0]]
        assert fields[0].split()[:2] == ['std_msgs/Header', 'header'], name
        for ln in fields[1:]:
            comment = ln.partition('#')[2].strip()
            assert comment.startswith('[') or comment.startswith('noise-free') or \
                comment.startswith(('adaptive law', 'regressor', 'true when', 'one of')), (name, ln)


def test_round_trip_between_processes(ros_env):
    proc = subprocess.Popen([sys.executable, str(Path(__file__).parent / 'roundtrip_publisher.py'),
                             ','.join(TYPES)], env=ros_env)
    got = {}
    rclpy.init()
    try:
        node = rclpy.create_node('roundtrip_subscriber')
        for t in TYPES:
            node.create_subscription(getattr(m, t), f'/roundtrip/{t}',
                                     lambda msg, t=t: got.setdefault(t, msg), 10)
        deadline = time.monotonic() + 30.0
        while len(got) < len(TYPES) and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
        proc.terminate()
        proc.wait(timeout=10)
    assert sorted(got) == sorted(TYPES)
    for t in TYPES:
        expected = as_dict(fill(getattr(m, t)()))
        received = as_dict(got[t])
        assert received == expected, t
        # The fill really populated the fields: nothing left at its default.
        assert received != as_dict(getattr(m, t)()), t


@pytest.mark.parametrize('name', TYPES)
def test_rihs01_hash_matches_rosbags(name):
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for f in MSG_DIR.glob('*.msg'):
        types.update(get_types_from_msg(f.read_text(), f'suspension_msgs/msg/{f.stem}'))
    store.register(types)
    rosidl = json.loads((MSG_DIR / f'{name}.json').read_text())
    hashes = {h['type_name']: h['hash_string'] for h in rosidl['type_hashes']}
    ours = hashes[f'suspension_msgs/msg/{name}']
    assert ours.startswith('RIHS01_') and len(ours) == 7 + 64
    assert store.hash_rihs01(f'suspension_msgs/msg/{name}') == ours


def test_command_sources_of_the_stepper_are_the_message_constants():
    from halfcar_sim import stepper
    from suspension_msgs.msg import PlantTruth
    for name in ('COMMAND_FRESH', 'COMMAND_STALE', 'COMMAND_FALLBACK', 'COMMAND_REFUSED'):
        assert getattr(stepper, name) == getattr(PlantTruth, name), name
