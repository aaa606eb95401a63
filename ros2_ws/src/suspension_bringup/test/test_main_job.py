"""The main job end to end: scripts/run.sh with every node its own process, read back
with an independent MCAP reader; echo during the run; compare online against offline."""
import json
import subprocess
import time
from collections import Counter
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

ROOT = Path(__file__).resolve().parents[4]


def mcap_counts(bag: Path):
    """Messages per topic (and per publisher on /diagnostics), read with the mcap library."""
    counts, last_diag = Counter(), None
    (f,) = bag.glob('*.mcap')
    with f.open('rb') as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _, channel, _, decoded in reader.iter_decoded_messages():
            counts[channel.topic] += 1
            if channel.topic == '/diagnostics':
                node = decoded.status[0].name.split(':')[0]
                counts[f'/diagnostics from {node}'] += 1
                if node == 'suspension_monitor':
                    last_diag = decoded
    return counts, last_diag


def test_run_sh_bag_echo_and_compare(ros_env, tmp_path):
    out = tmp_path / 'online'
    # Echo one estimates message while the run goes on: started first, it waits for the publisher (the
    # run's 10 s take some 2 s of stepping, which a tool joining later could miss).
    echo = subprocess.Popen(['bash', str(ROOT / 'scripts/echo.sh'), '/suspension/estimates', '--once',
                             '--timeout', '120'], env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    t0 = time.monotonic()
    run = subprocess.Popen(['bash', str(ROOT / 'scripts/run.sh'), '--out', str(out)], env=ros_env,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    log, _ = run.communicate(timeout=600)
    elapsed = time.monotonic() - t0
    echo_out, echo_err = echo.communicate(timeout=120)
    assert run.returncode == 0, log
    assert echo.returncode == 0, echo_err
    lines = echo_out.strip().splitlines()
    assert lines[-1] == '---' and lines.count('---') == 1
    assert lines[0] == 'header:' and any(ln.startswith('mass_hat: ') for ln in lines)
    assert 'law: proposed_normalized' in lines
    # The summary table and the bag.
    assert '| M_hat (true M)' in log and '[run] t = ' in log
    counts, diag = mcap_counts(out / 'bag')
    n = 10000
    assert counts['/halfcar/state'] == n and counts['/halfcar/truth_block'] == n // 10
    # One command per state; a state the plant had to send again (its command late under load)
    # may be answered twice, and the recorder keeps what was published.
    summary = json.loads((out / 'summary.json').read_text())
    resends = summary['plant_counters']['state_resends']     # the plant's last status on /diagnostics
    assert summary['plant_counters']['fallback_steps'] == summary['fallback_steps'] == 0
    assert n <= counts['/suspension/command'] <= n + resends
    # Where the wall time went: invocation -> first step -> last step -> bag closed (summary and table).
    up, stepping, down = summary['startup_s'], summary['stepping_wall_s'], summary['shutdown_s']
    # The three parts fit in the invocation as this test timed it (a loaded machine stretches the set-up and
    # imports before the runner's own clock starts, so the runner's wall_time_s is no bound for them).
    assert 0 < up and 0 < stepping and 0 <= down and up + stepping + down < elapsed
    assert summary['realtime_factor'] == pytest.approx(10.0 / stepping, rel=1e-3)
    assert '| start-up / stepping / shut-down' in log
    assert counts['/suspension/estimates'] == n // 10
    assert counts['/suspension/performance'] == n // 10
    assert counts['/road/profile_block'] == (n + 2 + 9) // 10      # samples 0 .. n+1, in blocks of 10
    assert counts['/diagnostics from suspension_monitor'] == 100     # every 0.1 s of simulated time
    assert counts['/diagnostics from bag_recorder'] >= 1              # its own status, every 0.5 s wall
    status = {s.name: s for s in diag.status}
    rh = status['suspension_monitor: road_holding']
    assert rh.level == 2 and 'tyre_load_rear violated' in rh.message   # the bump overloads the rear tyre
    assert status['suspension_monitor: suspension_space'].level == 0
    # Online against offline: the same metrics, by the same tool.
    off = tmp_path / 'offline'
    res = subprocess.run(['bash', str(ROOT / 'scripts/run_scenario.sh'), 'bump', '--offline', '--out', str(off),
                          '--quiet'], env=ros_env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    cmp = subprocess.run(['bash', str(ROOT / 'scripts/compare.sh'), str(out), str(off), '--out',
                          str(tmp_path / 'fig')], env=ros_env, capture_output=True, text=True, timeout=300)
    assert cmp.returncode == 0, cmp.stderr
    rows = [ln for ln in cmp.stdout.splitlines() if ln.startswith('| ') and not ln.startswith('| metric')]
    assert len(rows) >= 18
    for row in rows:
        cells = [c.strip() for c in row.strip('|').split('|')]
        assert cells[1] == cells[2], row
    assert any(r.startswith('| M_hat [kg] | 1590.0 |') for r in rows)
    assert len(list((tmp_path / 'fig').glob('*.png'))) == 5
