"""Benchmark: the fountain as an animation at 320x240, simulation and rendering separated.

examples/fountain_anim.proc (48 frames at 24 fps, a 2 s particle simulation) is made three
ways in one process, each timed (process CPU time for the builds, wall time for renders):

* ``still``: the last frame alone (``--frame 47``): one simulation to t = 47/24 s and one
  build of the scene: the baseline;
* ``frames``: every frame built (the .pov of each), the simulation running once, on to each
  frame's time, each frame's .pov written: target at most 5x the still (48 builds and writes of the
  scene's geometry, one run of
  the simulation; re-running the simulation for every frame would be about 24x);
* ``render``: every frame rendered by POV-Ray at 320x240 (``--frames`` of them; the render
  dominates: reported as frames per second, and against the one still's render).

    python benchmarks/bench_animation.py [--render-frames N]
"""

from __future__ import annotations

import argparse
import dataclasses
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import procc  # noqa: E402
from procc import animation, api, progress  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "fountain_anim.proc"
TARGET = 5.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--render-frames", type=int, default=8,
                    help="frames to render with POV-Ray (0: none)")
    args = ap.parse_args()
    progress.set_enabled(False)
    program = api.check(str(EXAMPLE))
    opts = procc.Options()
    first = api.build(program, dataclasses.replace(opts, check_only=True))
    n, fps = first.frames, first.fps

    t = time.process_time()
    last = api.build(program, dataclasses.replace(opts, frame=n - 1, frames=n, fps=fps))
    still = time.process_time() - t

    with tempfile.TemporaryDirectory() as tmp:
        def write(fopts: procc.Options, paths: dict[str, str]) -> None:
            scene = api.build(program, fopts)
            for p in paths.values():
                api.write(scene, p)
        t = time.process_time()
        animation.run([str(Path(tmp) / "f%03d.pov")], opts, animation.Frames(n, fps),
                      program.sources, write)
        frames = time.process_time() - t
        per_build = frames / n
        print(f"fountain_anim: {n} frames at {fps:g} fps, {last.stats[0]['particles']:,} "
              f"particles at the last frame")
        print(f"still (last frame alone): {still:.2f} s CPU")
        ratio = frames / still
        print(f"all {n} frames built: {frames:.2f} s CPU = {ratio:.2f}x the still "
              f"(target <= {TARGET}x) {'ok' if ratio <= TARGET else 'SLOW'}; "
              f"{1 / per_build:.1f} frames/s without rendering")
        if args.render_frames and shutil.which("povray"):
            k = min(args.render_frames, n)
            t = time.perf_counter()
            api.render(last, str(Path(tmp) / "still.png"), size=(320, 240), quiet=True)
            one = time.perf_counter() - t

            def render(fopts: procc.Options, paths: dict[str, str]) -> None:
                scene = api.build(program, fopts)
                for p in paths.values():
                    api.render(scene, p, size=(320, 240), quiet=True)
            t = time.perf_counter()
            animation.run([str(Path(tmp) / "r%03d.png")], opts,
                          animation.Frames(n, fps, n - k, n - 1), program.sources, render)
            spent = time.perf_counter() - t
            print(f"rendered the last {k} frames at 320x240: {spent:.1f} s wall = "
                  f"{k / spent:.2f} frames/s; one still's render {one:.1f} s "
                  f"({spent / k / one:.2f}x per frame)")


if __name__ == "__main__":
    main()
