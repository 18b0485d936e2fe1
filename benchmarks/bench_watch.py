"""Benchmark: ``procc watch``, from a save to the preview still on disk.

examples/tree.proc is copied to a temporary folder and watched (``procc.watch.watch`` in this
process, writing out.png); a second thread edits one number (``param grass_tufts``) and saves
the file the way editors do (a new file renamed over the old one), then waits for the
watcher's ``preview out.png`` line, which it prints once the preview is installed.  Two cases:

* ``quiet``: each save comes after the full still of the last one was written: save →
  preview is the watcher's reaction (noticing the change, building, the preview render);
* ``busy``: each save comes while the full still is being rendered: the render under way is
  stopped (POV-Ray killed) before the new build starts.

Baselines, in the same process: ``procc.build`` of the file alone, and the build plus the
preview render called directly (what the watcher cannot go below), and POV-Ray's start-up
(an empty scene at 16 x 12 pixels: POV-Ray 3.7 spends most of a small render starting and
stopping).  Target: the preview within 1 s of the save (median of the quiet runs).

Measured 2026-12-24 (2 cores, load average 5): quiet 0.85 s, busy 0.91 s (were 1.14 s and
1.72 s): the preview returns once POV-Ray's PNG is complete instead of waiting for it to shut
down, a superseded render's POV-Ray is killed at once, and an edit rebuilds only the
declarations it changed.

    python benchmarks/bench_watch.py [--runs N]
"""

from __future__ import annotations

import argparse
import dataclasses
import io
import itertools
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from procc import api, progress, watch as W  # noqa: E402
from procc.renderers import find_povray  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "tree.proc"
TARGET = 1.0        # seconds from a save to the preview on disk


class TimedLines(io.TextIOBase):
    """A stream that stamps every line with the time it was written."""

    def __init__(self) -> None:
        self.lines: list[tuple[float, str]] = []
        self.cond = threading.Condition()
        self._part = ""

    def write(self, s: str) -> int:
        now = time.perf_counter()
        with self.cond:
            self._part += s
            while "\n" in self._part:
                line, self._part = self._part.split("\n", 1)
                self.lines.append((now, line))
            self.cond.notify_all()
        return len(s)

    def next_match(self, pattern: str, after: int, timeout: float = 120.0
                   ) -> tuple[int, float, str]:
        """The first line at index >= ``after`` matching ``pattern``: index, time, text."""
        end = time.perf_counter() + timeout
        with self.cond:
            while True:
                for i in range(after, len(self.lines)):
                    if re.search(pattern, self.lines[i][1]):
                        return i, self.lines[i][0], self.lines[i][1]
                left = end - time.perf_counter()
                if left <= 0:
                    raise TimeoutError(f"no {pattern!r}; lines: {self.lines[after:]}")
                self.cond.wait(left)


def save(path: Path, text: str) -> float:
    """Save as an editor does; the time of the save."""
    tmp = path.with_name(path.name + ".new~")
    tmp.write_text(text)
    os.replace(tmp, path)
    return time.perf_counter()


def edits(path: Path, runs: int, stream: TimedLines, stop: threading.Event,
          results: dict[str, list[float]]) -> None:
    try:
        text = path.read_text()
        i, _, _ = stream.next_match(r"^wrote ", 0)          # the first build is done
        k = 0
        for case in ("quiet", "busy"):
            for _ in range(runs):
                k += 1
                n = 140 + 10 * (k % 26 + 1)        # on the param's step grid, 0..400 step 10
                t = save(path, re.sub(r"grass_tufts = \d+", f"grass_tufts = {n}", text))
                i, at, _ = stream.next_match(r"^preview ", i + 1)
                results[case].append(at - t)
                if case == "quiet":
                    i, _, _ = stream.next_match(r"^wrote ", i + 1)
                else:
                    time.sleep(0.3)          # the full render is under way
        stream.next_match(r"^wrote ", i + 1)
    finally:
        stop.set()


def median_time(fn, runs: int) -> float:
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="saves of each case")
    args = ap.parse_args()
    if find_povray() is None:
        sys.exit("bench_watch: povray is not installed")
    progress.set_enabled(False)
    with tempfile.TemporaryDirectory() as tmp:
        scene = Path(tmp) / "tree.proc"
        shutil.copyfile(EXAMPLE, scene)
        png = str(Path(tmp) / "base.png")

        api.build(str(scene))                                      # warm the caches
        build = median_time(lambda: api.build(str(scene)), args.runs)
        kept = None
        if W._content_checked():       # the evaluator keeps unchanged declarations' builds
            session: dict = {}
            text, n = scene.read_text(), itertools.cycle(range(150, 401, 10))
            api.build(str(scene), session=session)

            def edited_build() -> None:
                api.build(re.sub(r"grass_tufts = \d+", f"grass_tufts = {next(n)}", text),
                          session=session)
            kept = median_time(edited_build, args.runs)
        built = api.build(str(scene))
        size = W.preview_size(built.size)
        assert size is not None

        def build_and_preview() -> None:
            fast = dataclasses.replace(api.build(str(scene)), antialias=0)
            api.render(fast, png, size=size, quality=W.PREVIEW_QUALITY, quiet=True)
        direct = median_time(build_and_preview, args.runs)
        empty = Path(tmp) / "empty.pov"
        empty.write_text("camera { location <0, 0, -3> look_at 0 }\n")
        startup = median_time(lambda: subprocess.run(
            [find_povray() or "povray", f"+I{empty.name}", "+Oempty.png", "+W16", "+H12",
             "-D", "-GA", "+FN"], cwd=tmp, capture_output=True), args.runs)

        stream, stop = TimedLines(), threading.Event()
        results: dict[str, list[float]] = {"quiet": [], "busy": []}
        editor = threading.Thread(target=edits, args=(scene, args.runs, stream, stop, results),
                                  daemon=True)
        editor.start()
        rc = W.watch(str(scene), [str(Path(tmp) / "out.png")], stop=stop, stream=stream)
        editor.join()
        assert rc == 0, rc

    quiet, busy = statistics.median(results["quiet"]), statistics.median(results["busy"])
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"tree.proc, preview {size[0]}x{size[1]} at quality {W.PREVIEW_QUALITY}, "
          f"full {built.size[0]}x{built.size[1]}; {args.runs} saves each, medians")
    print(f"  baseline procc.build alone:                 {build:6.3f} s")
    print("  baseline procc.build after an edit, session kept: " +
          (f"{kept:6.3f} s" if kept is not None else "n/a (the evaluator's cache does not "
           "check content: the watcher empties it)"))
    print(f"  baseline build + preview render, direct:    {direct:6.3f} s")
    print(f"  POV-Ray start-up (empty scene, 16x12):      {startup:6.3f} s")
    print(f"  watch: save -> preview on disk (quiet):     {quiet:6.3f} s   "
          f"[{', '.join(f'{v:.2f}' for v in results['quiet'])}]")
    print(f"  watch: save during the full render (busy):  {busy:6.3f} s   "
          f"[{', '.join(f'{v:.2f}' for v in results['busy'])}]")
    print(f"  watch overhead over the direct calls:       {quiet - direct:+6.3f} s")
    print(f"  target: preview within {TARGET:g} s of the save: "
          f"{'met' if quiet <= TARGET else 'NOT met'}")


if __name__ == "__main__":
    main()
