"""Export a run's bag as tables: one CSV per topic (PlotJuggler's CSV loader) and one Parquet file per
topic (pandas, polars, pyarrow). Pure: rosbags and pyarrow, no ROS.

    python -m suspension_bringup.export RUN_DIR [--csv DIR] [--parquet DIR]

Without options both go under RUN_DIR/export/ (csv/, parquet/). One row per message, in the bag's
order (a block of samples, PlantTruthBlock or RoadProfileBlock, gives one row per sample: ``__time``
is the sample's time, ``step`` its index, each array field a column of its own); the columns:
``__time`` (the message's header stamp, else the clock's, [s]: PlotJuggler's default time column),
``receive_time`` (when the recorder got it [s]), then every field flattened with '/' between nested
names and [i] for array elements (``state/y_c``, ``w1_hat[3]``, ``status[0]/values[2]/value``).
File names are the topic with '/' as '.' (``halfcar.truth_block.csv``). Floats are written in CSV
with ``repr``: they read back as the same doubles. ``read_table`` reads a Parquet file back;
``analysis.load_run_tables`` builds a run's data from these Parquet tables, as ``load_run`` does
from the bag.
"""
from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

from .bagio import read_messages, topic_counts


def flatten(msg, prefix: str = '', out: dict | None = None) -> dict:
    """{column: scalar} of a deserialised message (rosbags dataclasses, numpy arrays, lists)."""
    out = {} if out is None else out
    if hasattr(msg, '__dataclass_fields__'):
        for name in msg.__dataclass_fields__:
            if name.startswith('_') or name.isupper():      # constants are not data
                continue
            flatten(getattr(msg, name), f'{prefix}/{name}' if prefix else name, out)
    elif isinstance(msg, (list, tuple, np.ndarray)):
        for i, v in enumerate(msg):
            flatten(v, f'{prefix}[{i}]', out)
    elif isinstance(msg, (np.generic,)):
        out[prefix] = msg.item()
    else:
        out[prefix] = msg
    return out


def stamp_s(msg) -> float | None:
    t = getattr(getattr(msg, 'header', None), 'stamp', None) or getattr(msg, 'clock', None)
    return None if t is None else t.sec + t.nanosec * 1e-9


def is_block(msg) -> bool:
    """A message of consecutive samples (suspension_common/blocks.py): first_step, period_ns, count."""
    return all(hasattr(msg, f) for f in ('first_step', 'period_ns', 'count'))


def block_rows(msg, receive_s: float) -> list[dict]:
    """One row per sample of a block: its time and step, each array's value, the block's other scalars."""
    n = int(msg.count)
    arrays, scalars = {}, {}
    for name in msg.__dataclass_fields__:
        if name.startswith('_') or name.isupper() or name in ('header', 'first_step', 'period_ns', 'count'):
            continue
        v = getattr(msg, name)
        if isinstance(v, (list, np.ndarray)) and len(v) == n:
            arrays[name] = v.tolist() if isinstance(v, np.ndarray) else list(v)
        else:
            scalars.update(flatten(v, name))
    k0, dt = int(msg.first_step), int(msg.period_ns)
    return [{'__time': (k0 + i) * dt * 1e-9, 'receive_time': receive_s, 'step': k0 + i,
             **{c: vals[i] for c, vals in arrays.items()}, **scalars} for i in range(n)]


def topic_rows(bag: Path) -> tuple[dict[str, list[dict]], dict[str, int]]:
    """({topic: [row, ...]}, {topic: messages read}) of the bag (rows as in the module docstring)."""
    rows: dict[str, list[dict]] = {}
    read: dict[str, int] = {}
    for topic, ts, msg in read_messages(bag):
        read[topic] = read.get(topic, 0) + 1
        if is_block(msg):
            rows.setdefault(topic, []).extend(block_rows(msg, ts * 1e-9))
            continue
        t = stamp_s(msg)
        rows.setdefault(topic, []).append({'__time': ts * 1e-9 if t is None else t, 'receive_time': ts * 1e-9,
                                           **flatten(msg)})
    return rows, read


def columns(rows: list[dict]) -> list[str]:
    """Every column that appears, in the order of first appearance (variable-length arrays differ by row)."""
    seen: dict[str, None] = {}
    for r in rows:
        seen.update(dict.fromkeys(r))
    return list(seen)


def file_stem(topic: str) -> str:
    return topic.strip('/').replace('/', '.')


def write_csv(rows: list[dict], path: Path, cols: list[str] | None = None):
    """One line per row; ``cols`` (default: every column, in order of appearance). Floats as repr (exact)."""
    cols = cols or columns(rows)
    with path.open('w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            w.writerow(['' if r.get(c) is None else repr(r[c]) if isinstance(r.get(c), float) else
                        int(r[c]) if isinstance(r.get(c), bool) else r[c] for c in cols])


def write_parquet(rows: list[dict], path: Path, cols: list[str] | None = None):
    import pyarrow as pa
    import pyarrow.parquet as pq
    cols = cols or columns(rows)
    pq.write_table(pa.table({c: [r.get(c) for r in rows] for c in cols}), path)


def read_table(path: Path) -> dict[str, list]:
    import pyarrow.parquet as pq
    return pq.read_table(path).to_pydict()


def export(run_dir: Path, csv_dir: Path | None = None, parquet_dir: Path | None = None) -> dict[str, int]:
    """Write the tables; {topic: rows written} (a block topic: one row per sample). Raises ValueError
    without a bag, RuntimeError when a topic's messages read differ from the bag's count."""
    bag = run_dir / 'bag' if (run_dir / 'bag').is_dir() else run_dir
    if not (bag / 'metadata.yaml').exists():
        raise ValueError(f'{run_dir}: no bag (expected {run_dir}/bag/metadata.yaml)')
    if csv_dir is None and parquet_dir is None:
        csv_dir, parquet_dir = run_dir / 'export' / 'csv', run_dir / 'export' / 'parquet'
    rows, read = topic_rows(bag)
    for d in (csv_dir, parquet_dir):
        if d is not None:
            d.mkdir(parents=True, exist_ok=True)
    for topic, rs in rows.items():
        if csv_dir is not None:
            write_csv(rs, csv_dir / f'{file_stem(topic)}.csv')
        if parquet_dir is not None:
            write_parquet(rs, parquet_dir / f'{file_stem(topic)}.parquet')
    expected = topic_counts(bag)
    missing = {t: n for t, n in expected.items() if read.get(t, 0) != n}
    if missing:
        raise RuntimeError(f'exported messages differ from the bag\'s message counts: {missing}')
    return {t: len(rs) for t, rs in rows.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='export.sh', description=__doc__.splitlines()[0])
    ap.add_argument('run_dir', type=Path, help='a run directory (with bag/) or a bag directory')
    ap.add_argument('--csv', type=Path, help='directory for one CSV per topic')
    ap.add_argument('--parquet', type=Path, help='directory for one Parquet file per topic')
    args = ap.parse_args(argv)
    try:
        counts = export(args.run_dir, args.csv, args.parquet)
    except ValueError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    for t, n in counts.items():
        print(f'{t}: {n} rows')
    dirs = [str(d) for d in (args.csv, args.parquet) if d] or [str(args.run_dir / 'export')]
    print(f'written: {", ".join(dirs)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
