"""Test-wide fixtures: an isolated ROS 2 graph per test session."""
import os
import random

import pytest

# One domain id per test session, so that parallel runs on this host cannot cross-talk.
# Ids 1..101 keep Fast DDS's default port mapping valid.
_DOMAIN = str(random.SystemRandom().randint(1, 101))
os.environ['ROS_DOMAIN_ID'] = os.environ.get('SUSPENSION_TEST_DOMAIN_ID', _DOMAIN)
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.pop('ROS_STATIC_PEERS', None)


@pytest.fixture
def ros_env():
    """Environment for child processes that join this session's ROS graph."""
    return dict(os.environ)
