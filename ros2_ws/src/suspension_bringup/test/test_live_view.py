"""The live view with a real Foxglove client (Node.js: @foxglove/ws-protocol, @foxglove/rosmsg,
@foxglove/rosmsg2-serialization): every advertised schema parses, the estimates it decodes equal the
bag's value for value, and a client that stops reading does not stall the run."""
import json
import shutil
import socket
import subprocess
import threading
from pathlib import Path

import pytest
from suspension_bringup.bagio import read_messages
from suspension_bringup.stack import Stack
from suspension_common import topics
from suspension_common.launching import free_port

ROOT = Path(__file__).resolve().parents[4]
CLIENT = ROOT / 'scripts' / 'tools' / 'foxglove_client'
pytestmark = pytest.mark.skipif(shutil.which('node') is None or not (CLIENT / 'node_modules').is_dir(),
                                reason='no Node.js or its packages (scripts/setup.sh installs them where npm is)')


class Client:
    """The Node.js client as a process; its JSON lines collected by a thread."""

    def __init__(self, port, *args):
        self.proc = subprocess.Popen(['node', str(CLIENT / 'client.js'), f'ws://127.0.0.1:{port}', *args,
                                      '--seconds', '300'], stdout=subprocess.PIPE, text=True)
        self.lines = []
        self.thread = threading.Thread(target=lambda: self.lines.extend(map(json.loads, self.proc.stdout)), daemon=True)
        self.thread.start()

    def kinds(self, kind):
        return [m for m in list(self.lines) if m['kind'] == kind]

    def finish(self):
        try:
            self.proc.wait(timeout=30)        # it ends when the server closes
        except subprocess.TimeoutExpired:
            self.proc.kill()
        self.thread.join(timeout=10)


def run_with_client(ros_env, tmp_path, duration, view, client_args):
    port = free_port()
    stack = Stack(tmp_path, ros_env)
    client = None
    try:
        params = {'road': {'duration': duration}, 'plant': {'duration': duration},
                  'live_view': {'port': port, **view}}
        # The plant starts once the client has subscribed (the live view must be up first).
        holder = {}

        def ready():
            if 'c' not in holder and stack.procs['live_view'].poll() is None:
                try:
                    socket.create_connection(('127.0.0.1', port), timeout=0.2).close()
                    holder['c'] = Client(port, *client_args)
                except OSError:
                    return False
            return 'c' in holder and bool(holder['c'].kinds('subscribed'))
        plant = stack.start(params, ready=ready, timeout=120)
        client = holder['c']
        assert plant.wait(timeout=300) == 0, (stack.logs / 'plant.log').read_text()
        n = round(duration * 1000)
        assert stack.wait_recorded(n, (topics.STATE, topics.TRUTH, topics.COMMAND), 60)
        assert stack.wait_recorded(n // 10, (topics.ESTIMATES,), 60)
        # The plant's last status may still be on its way to the watcher when the recorder is done: wait for it.
        stack.spin_until(lambda: stack.counter(': plant', 'step') >= n, 30)
        status = stack.values(': plant')
    finally:
        stack.close()
        if client is not None:
            client.finish()
    return client, status, stack


def test_client_lists_parsable_schemas_and_decodes_the_bags_estimates(ros_env, tmp_path):
    client, status, stack = run_with_client(ros_env, tmp_path, 3.0, {},
                                            ['--topics', '/suspension/estimates,/halfcar/truth_block'])
    channels = {c['topic']: c for c in client.kinds('channel')}
    # The default set: no 1 kHz topic (state, command, each costs the loop); the ground truth in blocks.
    assert set(channels) == {'/halfcar/truth_block', '/suspension/estimates', '/suspension/performance',
                             '/diagnostics', '/clock'}
    assert all(c['parsed'] and c['encoding'] == 'cdr' and c['schemaEncoding'] == 'ros2msg' for c in channels.values())
    assert channels['/halfcar/truth_block']['schemaName'] == 'suspension_msgs/msg/PlantTruthBlock'
    got = [m for m in client.kinds('message') if m['topic'] == '/suspension/estimates']
    bag = [m for _, _, m in read_messages(tmp_path / 'bag', ['/suspension/estimates'])]
    assert len(got) == len(bag) == 300
    for g, b in zip(got, bag):
        m = g['msg']
        stamp = b.header.stamp.sec * 10**9 + b.header.stamp.nanosec
        assert int(g['logTime']) == stamp
        assert (m['header']['stamp']['sec'], m['header']['stamp']['nanosec']) == (b.header.stamp.sec,
                                                                                b.header.stamp.nanosec)
        assert (m['law'], m['regressor']) == (b.law, b.regressor)
        for f in ('theta1_hat', 'theta2_hat', 'mass_hat', 'inertia_hat', 'p1_min_eigenvalue', 'heave_excitation'):
            assert m[f] == getattr(b, f), f          # the same double, to the last bit
        assert m['w1_hat'] == list(b.w1_hat) and m['w2_hat'] == list(b.w2_hat)
        assert m['heave_excited'] == bool(b.heave_excited)
    # The ground-truth blocks (best effort, not thinned: 100 Hz): those received equal the bag's, array
    # for array; on a quiet machine all 300 arrive.
    truth = {int(m.first_step): m for _, _, m in read_messages(tmp_path / 'bag', ['/halfcar/truth_block'])}
    got = [m['msg'] for m in client.kinds('message') if m['topic'] == '/halfcar/truth_block']
    assert len(truth) == 300 and len(got) > 150
    for g in got:
        b = truth[int(g['first_step'])]
        assert int(g['count']) == int(b.count) == 10
        for f in ('y_c', 'front_tyre_load', 'u1_applied', 'body_mass'):
            assert g[f] == b.__getattribute__(f).tolist(), f
        assert g['command_source'] == b.command_source.tolist()
    assert int(status['step']) == 3000


def test_a_client_that_stops_reading_does_not_stall_the_run(ros_env, tmp_path):
    # Every message of every topic (thin 1), and the client reads none of it after subscribing.
    client, status, stack = run_with_client(ros_env, tmp_path, 5.0, {'thin': 1, 'backlog': 64, 'topics': [
        'halfcar/state', 'halfcar/truth_block', 'suspension/command', 'road/profile_block', 'suspension/estimates']},
        ['--all', '--slow'])
    assert int(status['step']) == 5000 and int(status['fallback_steps']) == 0
    assert len(client.kinds('message')) < 5000      # it took few of the 5000 state messages per topic
    log = (stack.logs / 'live_view.log').read_text()
    assert 'live view stopped; forwarded' in log


def test_a_client_reads_the_nodes_parameters_and_sets_them_through_the_nodes_checks(ros_env, tmp_path):
    """Foxglove's parameters capability: every parameter of plant, controller and monitor listed with the
    node's value; a change the node accepts takes effect (the node says so when asked again); a read-only
    parameter, a value out of the declared range and a value of the wrong type are refused, with the
    reason on the client's status, and keep their values."""
    sets = ['/halfcar_sim.command_timeout=2.5', '/halfcar_sim.rate=500.0', '/adaptive_suspension_controller.'
            'estimates_every=0', '/suspension_monitor.warn_fraction="high"', '/suspension_monitor.warn_fraction=0.75']
    # 20 s of lockstep: the plant's services are up while the client asks (it asks again until they are).
    args = ['--topics', '/suspension/estimates', '--params', *sum([['--set', s] for s in sets], [])]
    client, status, stack = run_with_client(ros_env, tmp_path, 20.0, {}, args)
    replies = {m['id']: {p['name']: p['value'] for p in m['parameters']} for m in client.kinds('parameters')}
    assert {'all', 'after'} <= set(replies) and all(f'set:{s.partition("=")[0]}' in replies for s in sets), replies
    first, after = replies['all'], replies['after']
    assert first['/halfcar_sim.rate'] == 1000.0 and first['/halfcar_sim.command_timeout'] == 0.5
    assert first['/adaptive_suspension_controller.estimates_every'] == 10
    assert first['/adaptive_suspension_controller.law'] == 'proposed_normalized'
    assert first['/suspension_monitor.warn_fraction'] == 0.8
    assert first['/halfcar_sim.initial_state'] == [0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0]
    assert sum(n.startswith('/halfcar_sim.') for n in first) > 40
    assert after['/halfcar_sim.command_timeout'] == 2.5 and after['/suspension_monitor.warn_fraction'] == 0.75
    assert after['/halfcar_sim.rate'] == 1000.0 and after['/adaptive_suspension_controller.estimates_every'] == 10
    why = [m['message'] for m in client.kinds('status')]
    assert any('/halfcar_sim.rate: refused by the node' in w and 'read-only' in w for w in why), why
    assert any('/adaptive_suspension_controller.estimates_every: refused by the node' in w for w in why), why
    assert any('/suspension_monitor.warn_fraction' in w and 'not a value of this parameter' in w for w in why), why
    assert int(status['step']) == 20000
