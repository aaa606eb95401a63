"""Record topics into a rosbag2 bag (MCAP) until Ctrl-C: ``record.sh [--out DIR] TOPIC...``."""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from suspension_common.launching import node_command
from suspension_common.topic_names import TYPES


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='record.sh', description=__doc__)
    ap.add_argument('--out', type=Path, help='bag directory to create (default runs/record-<time>/bag)')
    ap.add_argument('topics', nargs='*', help=f'topics (default: the stack, {" ".join(TYPES)}; relative '
                    'names resolve in --namespace)')
    ap.add_argument('--namespace', default='', help='the stack\'s namespace (e.g. car1)')
    args = ap.parse_args(argv)
    stamp = time.strftime('%Y%m%d-%H%M%S')
    out = args.out or Path(os.environ.get('SUSPENSION_ROOT', '.')) / 'runs' / f'record-{stamp}' / 'bag'
    if out.exists():
        print(f'error: {out} exists already', file=sys.stderr)
        return 2
    out.parent.mkdir(parents=True, exist_ok=True)
    topics = args.topics or list(TYPES)
    cmd = node_command('suspension_bringup.recorder_node', {'output': str(out), 'topics': topics},
                       namespace=args.namespace)
    os.execv(cmd[0], cmd)


if __name__ == '__main__':
    sys.exit(main())
