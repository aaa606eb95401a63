"""Recover a bag whose recorder was killed (SIGKILL, power loss): ``recover_bag.sh BAG [--out DIR]``.

A recorder stopped by SIGINT/SIGTERM closes its bag completely. One that was killed leaves
an MCAP file without its summary section (and no metadata.yaml): the chunks written so far
are intact, the last chunk in memory (at most 1 MiB) is lost. This tool reads the file
record by record, keeps every complete message, and writes a new, complete bag.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader

from .bagio import BagWriter


def recover(src: Path, dst: Path) -> dict[str, int]:
    if not src.exists():
        raise ValueError(f'{src}: no such bag directory or file')
    files = sorted(src.glob('*.mcap')) if src.is_dir() else [src]
    if not files:
        raise ValueError(f'{src}: no .mcap file')
    out = BagWriter(dst)
    schemas: dict[int, str] = {}
    channels: dict[int, str] = {}
    truncated = False
    try:
        for f in files:
            with f.open('rb') as fh:
                try:
                    for rec in StreamReader(fh, skip_magic=False, emit_chunks=False).records:
                        if isinstance(rec, Schema):
                            schemas[rec.id] = rec.name
                        elif isinstance(rec, Channel):
                            channels[rec.id] = rec.topic
                            out.add_topic(rec.topic, schemas[rec.schema_id])
                        elif isinstance(rec, Message) and rec.channel_id in channels:
                            out.write_raw(channels[rec.channel_id], rec.log_time, rec.data)
                except Exception as exc:   # whatever the cut record raises ends the file
                    truncated = True
                    print(f'recover: {f.name}: stopped at a cut record ({type(exc).__name__}); '
                          'everything before it is kept', file=sys.stderr)
    finally:
        out.close()
    return {'truncated': truncated, **out.counts}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='recover_bag.sh', description=__doc__.splitlines()[0])
    ap.add_argument('bag', type=Path, help='the bag directory (or .mcap file) of the killed recorder')
    ap.add_argument('--out', type=Path, help='the new bag directory (default: BAG-recovered)')
    args = ap.parse_args(argv)
    dst = args.out or args.bag.with_name(args.bag.name + '-recovered')
    try:
        counts = recover(args.bag, dst)
    except ValueError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    truncated = counts.pop('truncated')
    print(f'recovered {sum(counts.values())} messages into {dst}' + (' (the source was cut)' if truncated else ''))
    for topic, n in counts.items():
        print(f'  {topic}: {n}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
