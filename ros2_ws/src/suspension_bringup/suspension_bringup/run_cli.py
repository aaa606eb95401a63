"""The entry of ``scripts/run_scenario.sh``: the nodes' fork server starts first, then the runner is imported.

The runner imports the scenario schema, which imports the controller and with it numba (about 1 s); the
fork server (suspension_common/forkserver.py) imports the nodes' modules meanwhile in a process of its own,
on the other CPU, so that the two cold starts overlap instead of following each other. Offline runs start
no server (no node is started).
"""
from __future__ import annotations

import sys


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not {'--offline', '-h', '--help'} & set(argv):
        from suspension_common.forkserver import start_early
        from suspension_common.launching import NODES
        start_early([m for k, m in NODES.items() if k != 'live_view'])
    from .runner import main as run
    return run(argv)


def exit_now(code: int):
    """Leave without the interpreter's teardown once everything is written and closed (the nodes stopped, the bag
    and the summary written, rclpy shut down): freeing scipy's, numba's and rclpy's modules took 0.55 s of a
    run.sh's wall time here, after its last line. Output is flushed first."""
    import os
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == '__main__':
    exit_now(main())
