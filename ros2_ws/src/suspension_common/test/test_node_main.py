"""node_main.run: one exit code per cause. A refused parameter at start-up is BAD_PARAMETER (2), a
ValueError raised in a callback while the node runs is CALLBACK_ERROR (4) with its traceback, and the
node is closed in both; the node's own exit code comes through when nothing else failed."""
import os
import re
import subprocess
import sys

import pytest
from suspension_common.status import BAG_STATUS, ExitCode, StatusSchema

NODE = '''
import sys
from rclpy.node import Node
from suspension_common.node_main import run

class N(Node):
    def __init__(self):
        super().__init__('exit_probe')
        if '{case}' == 'parameter':
            raise ValueError('parameter rate: out of range')
        self.ticks = 0
        self.create_timer(0.01, self.tick)

    def tick(self):
        self.ticks += 1
        if self.ticks == 3 and '{case}' == 'callback':
            raise ValueError('a bad block in a callback')
        if self.ticks == 3 and '{case}' == 'own':
            self.exit_code, self.finished = 3, True

    def close(self):
        print('closed after', self.ticks, 'ticks', flush=True)

sys.exit(run(N))
'''


def _run(case: str):
    env = {**os.environ, 'ROS_DOMAIN_ID': '87', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    return subprocess.run([sys.executable, '-c', NODE.format(case=case)], capture_output=True, text=True,
                          timeout=60, env=env)


@pytest.mark.parametrize('case,code', [('parameter', ExitCode.BAD_PARAMETER), ('callback', ExitCode.CALLBACK_ERROR),
                                       ('own', ExitCode.ROAD_SILENT)])
def test_each_cause_has_its_exit_code(case, code):
    res = _run(case)
    assert res.returncode == code == {'parameter': 2, 'callback': 4, 'own': 3}[case], res.stderr
    if case == 'parameter':
        assert res.stderr.strip() == 'error: parameter rate: out of range' and 'closed' not in res.stdout
    else:
        ticks = re.search(r'closed after (\d+) ticks', res.stdout)      # closed (a bag would be) in each case
        assert ticks and int(ticks.group(1)) >= 3, res.stdout
    if case == 'callback':
        assert 'error in a callback of exit_probe' in res.stderr and 'Traceback' in res.stderr
        assert 'ValueError: a bad block in a callback' in res.stderr


def test_status_schema_round_trips_typed_fields_and_refuses_unknown_keys():
    s = StatusSchema(': x', {'step': int, 'lost': bool, 'wall_s': float, 'who': str}, {'refused ': int})
    pairs = s.encode({'step': -1, 'lost': True, 'wall_s': 0.1 + 0.2, 'who': '/a /b', 'refused /t': 7})
    assert dict(pairs) == {'step': '-1', 'lost': 'True', 'wall_s': '0.30000000000000004', 'who': '/a /b',
                           'refused /t': '7'}
    assert s.decode(pairs) == {'step': -1, 'lost': True, 'wall_s': 0.30000000000000004, 'who': '/a /b',
                               'refused /t': 7}
    assert s.decode({'other': '3'}) == {}
    with pytest.raises(KeyError, match="'other' is not a field"):
        s.encode({'other': 3})
    with pytest.raises(TypeError, match='is an int'):
        s.encode({'step': 1.5})
    assert BAG_STATUS.decode({'/halfcar/state': '10000', 'publishers /clock': '1', 'failed': '0'}) == \
        {'/halfcar/state': 10000, 'publishers /clock': 1, 'failed': 0}
