"""Benchmark: parse + check speed of `procc check`, in MB/s, against Python's own tokenizer.

The input is N lines of ``place sphere(1) at [i, 0, 0]`` (40,000 by default: about 1.3 MB).
The same process times, best of a few runs:

* ``read``: parse and AST (``procc.dsl.transform.parse_module``: the hand-written reader of
  dsl/fastparse.py, which hands L-system statements and text it does not take to lark);
* ``check``: the whole of ``procc.api.check`` (reading, static checks, and the evaluation in
  check mode);
* ``lark`` (with ``--lark``): lark's LALR parser alone on the same text (tree, no AST), the
  parser every file went through before the fast reader;
* ``tokenize``: Python's ``tokenize`` module on the same bytes (a baseline that reads the text
  token by token in Python, as a lexer of this kind must);
* ``json``: ``json.loads`` of a JSON array with the same numbers (a C-speed baseline).

Prints MB/s of each and the ratios check / tokenize and check / json.  The goal is 1 MB/s
for ``check``.  Measured 2026-12-24 on the shared 2-core machine (busy, so ±20 %), 40,000
lines: lark 0.07 MB/s, read 1.3 MB/s, check 0.58 MB/s (before: check 0.06 MB/s); with the
cyclic collector spaced out inside API calls and unrolled node constructors: read 1.17 MB/s,
check 0.69 MB/s, tokenize 0.78 MB/s on the same machine (check / tokenize 1.1x).

    python benchmarks/bench_check_speed.py            # 40,000 lines
    python benchmarks/bench_check_speed.py --quick    # 4,000 lines
    python benchmarks/bench_check_speed.py --lark     # also lark's parser (slow: ~15 s)
"""

from __future__ import annotations

import argparse
import io
import json
import os
import sys
import time
import tokenize
from pathlib import Path
from typing import Callable

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("PROCC_PROGRESS", "off")   # no "parse: done" lines among the figures

from procc import api  # noqa: E402
from procc.dsl import parser, transform  # noqa: E402


def source(lines: int) -> str:
    return "".join(f"place sphere(1) at [{i}, 0, 0]\n" for i in range(lines))


def best(fn: Callable[[], object], runs: int) -> float:
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="4,000 lines")
    ap.add_argument("--lines", type=int, default=None)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--lark", action="store_true", help="also time lark's parser (slow)")
    args = ap.parse_args()
    lines = args.lines or (4_000 if args.quick else 40_000)
    text = source(lines)
    mb = len(text.encode()) / 1e6
    as_json = json.dumps([[i, 0, 0] for i in range(lines)])
    parser.get_parser()                      # built (or loaded) once, outside the timings
    rows = {"read": best(lambda: transform.parse_module(text, "<bench>"), args.runs),
            "check": best(lambda: api.check(text), args.runs)}
    if args.lark:
        rows["lark"] = best(lambda: parser.parse(text, "<bench>"), 1)
    rows["tokenize"] = best(lambda: list(tokenize.generate_tokens(io.StringIO(text).readline)),
                            args.runs)
    rows["json"] = best(lambda: json.loads(as_json), args.runs)
    print(f"{lines:,} place lines, {mb:.2f} MB")
    for name, t in rows.items():
        print(f"  {name:9s} {t:8.3f} s  {mb / t:8.2f} MB/s")
    print(f"check / tokenize time: {rows['check'] / rows['tokenize']:.1f}x; "
          f"check / json: {rows['check'] / rows['json']:.0f}x; "
          f"goal 1 MB/s: {'met' if mb / rows['check'] >= 1.0 else 'not met'}")


if __name__ == "__main__":
    main()
