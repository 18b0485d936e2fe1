"""Benchmark of procc's start-up: the wall time of short commands in a fresh process.

Measured, each as the median of ``--runs`` fresh processes:

* baseline: ``python -c "import numpy"`` (the interpreter and numpy, which every run needs);
* ``procc eval 1``: the command line, parsing and evaluating one number;
* ``procc check examples/tree.proc``: the full check of the tree example (parse from the
  cached parser tables, names, evaluation in check mode; no derivation);
* ``procc --version``: asks POV-Ray and OpenSCAD for their versions.

Targets (issue 11): ``eval 1`` at most 0.3 s and ``check`` of tree.proc at most 0.5 s of wall
time on the 2-core reference machine, whose quiet baseline is about 0.10 s; as ratios against
the baseline measured in the same run: ``eval`` <= 3.0x, ``check`` <= 5.0x.  Measured quiet
(2026-12-22): baseline 0.097 s, eval 1 0.222 s (2.3x), check 0.453 s (4.7x).  The first run of a new procc version builds the parser cache (~/.cache/procc) and
Python's byte code; both are warmed before timing.

Before the parser cache and the lazy generators: eval 1 2.4 s, check 2.5 s.  ``eval`` and
``-D`` parse with a parser of expressions only, whose cached tables load in 0.01 s instead of
the whole language's 0.18 s; ``check`` needs the whole language's.

    python benchmarks/bench_startup.py [--runs 7]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TARGETS = {"eval 1": 3.0, "check examples/tree.proc": 5.0}


def wall(cmd: list[str], runs: int) -> float:
    subprocess.run(cmd, cwd=ROOT, capture_output=True, check=True)        # warm the caches
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        subprocess.run(cmd, cwd=ROOT, capture_output=True, check=True)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=7)
    args = ap.parse_args()
    py = sys.executable
    base = wall([py, "-c", "import numpy"], args.runs)
    print(f"baseline (python -c 'import numpy'): {base:.3f} s")
    ok = True
    for label, cmd in (("eval 1", ["eval", "1"]),
                       ("check examples/tree.proc", ["check", "examples/tree.proc"]),
                       ("--version", ["--version"])):
        t = wall([py, "-m", "procc", *cmd], args.runs)
        ratio = t / base
        target = TARGETS.get(label)
        verdict = "" if target is None else (" ok" if ratio <= target else " OVER")
        ok &= target is None or ratio <= target
        goal = f" (target <= {target:.1f}x)" if target else ""
        print(f"procc {label}: {t:.3f} s = {ratio:.2f}x baseline{goal}{verdict}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
