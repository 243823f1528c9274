#!/usr/bin/env python3
"""Reads a Carina recording back with rerun-sdk (the same version as the Rust SDK that wrote it)
and checks it.

    verify_rrd.py FILE.rrd [--expect ENTITY=ROWS ...] [--expect ENTITY>=ROWS ...] [ENTITY<=ROWS]
                  [--max-sim-time S] [--list] [--streamed]

* runs `rerun rrd verify FILE` (the viewer's own loader must accept every chunk) unless
  `--streamed`: a file a viewer saved from a live stream (`rerun --save`) has no footer, which
  `rrd verify` requires, so only its rows are read;
* counts the rows logged on every entity path (one row per log call, static rows included) over
  the chunks of the file's recording store;
* checks that every temporal chunk is on exactly the `sim_time` and `cycle` timelines (the
  recorder's clock; no wall-clock `log_time`), that `sim_time` is never negative and, with
  `--max-sim-time`, never past S seconds;
* checks each `ENTITY=ROWS` (exact), `ENTITY>=ROWS` (at least) or `ENTITY<=ROWS` (at most)
  expectation.

Exit status 0 when everything holds, 1 otherwise (each failure is printed).
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from collections import Counter
from pathlib import Path


TIMELINES = {"sim_time", "cycle"}


def read(path: Path) -> tuple[Counter[str], list[str], float]:
    """Rows per entity, timeline problems, and the latest `sim_time` (s) of the recording."""
    import warnings

    from rerun.experimental import RrdReader

    # A file saved from a live stream has no footer; the reader warns and scans it whole.
    warnings.filterwarnings("ignore", message="RRD file has no footer")

    rows: Counter[str] = Counter()
    problems: list[str] = []
    latest_s = 0.0
    for chunk in RrdReader(path).stream():
        entity = chunk.entity_path
        rows[entity] += chunk.num_rows
        if chunk.is_static or entity == "/__properties":
            continue
        timelines = set(chunk.timeline_names)
        if timelines != TIMELINES:
            problems.append(f"{entity}: timelines {sorted(timelines)}, expected {sorted(TIMELINES)}")
            continue
        ns = chunk.to_record_batch().column("sim_time").cast("int64").to_pylist()
        if any(v is None or v < 0 for v in ns):
            problems.append(f"{entity}: a row without sim_time or before 0")
        latest_s = max([latest_s, *(v / 1e9 for v in ns if v is not None)])
    return rows, problems, latest_s


def rrd_verify(path: Path) -> tuple[bool, str]:
    proc = subprocess.run(
        [sys.executable, "-m", "rerun", "rrd", "verify", str(path)],
        capture_output=True,
        text=True,
        check=False,
    )
    return proc.returncode == 0, (proc.stdout + proc.stderr).strip()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("rrd", type=Path)
    ap.add_argument("--expect", nargs="*", default=[], metavar="ENTITY=ROWS")
    ap.add_argument("--max-sim-time", type=float, metavar="S", help="latest sim_time allowed (s)")
    ap.add_argument("--list", action="store_true", help="print the rows of every entity")
    ap.add_argument("--streamed", action="store_true", help="saved from a live stream: skip `rrd verify`")
    args = ap.parse_args()

    if not args.rrd.is_file():
        print(f"verify_rrd: {args.rrd} does not exist", file=sys.stderr)
        return 1
    failures = []
    if not args.streamed:
        ok, out = rrd_verify(args.rrd)
        if ok:
            print("rrd verify: ok")
        else:
            failures.append(f"`rerun rrd verify {args.rrd}` failed:\n{out}")

    rows, problems, latest_s = read(args.rrd)
    failures += problems
    print(f"sim_time: up to {latest_s:.6f} s")
    if args.max_sim_time is not None and latest_s > args.max_sim_time + 1e-9:
        failures.append(f"sim_time reaches {latest_s:.3f} s, past {args.max_sim_time} s")
    if args.list:
        for entity in sorted(rows):
            print(f"{entity}: {rows[entity]}")
    for spec in args.expect:
        m = re.fullmatch(r"(.+?)(>=|<=|=)(\d+)", spec)
        if not m:
            failures.append(f"bad expectation {spec!r} (want ENTITY=ROWS, ENTITY>=ROWS or ENTITY<=ROWS)")
            continue
        entity, op, want = m.group(1).strip("/"), m.group(2), int(m.group(3))
        got = rows.get(entity, rows.get("/" + entity, 0))
        good = {"=": got == want, ">=": got >= want, "<=": got <= want}[op]
        print(f"{'ok  ' if good else 'FAIL'} {entity}: {got} rows (expected {op} {want})")
        if not good:
            failures.append(f"{entity}: {got} rows, expected {op} {want}")
    for f in failures:
        print(f"verify_rrd: {f}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
