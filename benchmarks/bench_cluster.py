"""Benchmark: a still rendered in bands on a Dask LocalCluster against one POV-Ray process.

examples/csg.proc (a light scene: about 4 s) and examples/fountain.proc (about 25 s) at
1280x960 (``--examples``, ``--size``) are each rendered

* by one POV-Ray process with one thread (the work of one core) and with every core (what
  ``procc scene.proc -o still.png`` does);
* in 8 bands (``--tiles``) on an embedded LocalCluster of 2 workers (``--workers``), one
  thread each: the speed-up against one thread is the figure (its ceiling is the number of
  workers), and the stitched still is checked to be pixel-identical;

then the cost of a task is measured with 50 jobs (``--tasks``): Dask's own overhead per task
(a no-op function), and a POV-Ray job of 16x16 pixels (about 0.7 s of POV-Ray's start and
shut-down waits, whatever the image).  ``--radiosity`` adds the box room of the tests at
640x480: its pretrace job first, then the bands.

    python benchmarks/bench_cluster.py [--examples csg,fountain] [--size 1280x960] [--tiles 8]
                                       [--workers 2] [--tasks 50] [--radiosity]

The load average is printed first: on a shared machine other processes take cores from the
workers, and the speed-up with them.
"""

from __future__ import annotations

import argparse
import io
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

import procc  # noqa: E402
from procc import cluster as C  # noqa: E402
from procc import progress  # noqa: E402
from procc import renderers as R  # noqa: E402
from imagediff import compare_images  # noqa: E402


def _pixels(png: bytes | str) -> np.ndarray:
    with Image.open(io.BytesIO(png) if isinstance(png, bytes) else png) as im:
        return np.asarray(im.convert("RGB"))


def _single(job: C.Job, folder: str, threads: int | None) -> tuple[float, str]:
    for name, data in job.assets.items():
        Path(folder, name).write_bytes(data)
    pov = Path(folder, job.name)
    pov.write_bytes(job.pov)
    out = str(Path(folder, f"single{threads}.png"))
    t = time.perf_counter()
    R.render_pov(str(pov), out, size=job.size, quality=job.quality, antialias=job.antialias,
                 threads=threads, quiet=True)
    return time.perf_counter() - t, out


def _still(client, job: C.Job, tiles: int, folder: str, label: str) -> None:
    w, h = job.size
    t1, ref1 = _single(job, folder, 1)
    tn, refn = _single(job, folder, None)
    t = time.perf_counter()
    png = C.render_still(client, job, tiles)
    tt = time.perf_counter() - t
    Path(folder, "tiled.png").write_bytes(png)
    if np.array_equal(_pixels(png), _pixels(ref1)):
        verdict = "pixel-identical"
    else:                      # radiosity: the bands share a pretrace, not the single render's
        ok, message = compare_images(str(Path(folder, "tiled.png")), ref1)
        own, own_message = compare_images(refn, ref1)     # POV-Ray's own run-to-run variation
        verdict = (f"against the 1-thread render by the golden rule: "
                   f"{'match' if ok else 'NO match'} ({message}); the all-cores render against "
                   f"it: {'match' if own else 'NO match'} ({own_message})")
    print(f"{label} {w}x{h}: one process, 1 thread {t1:.2f} s "
          f"({t1 / (w * h) * 1e6:.2f} us/pixel); all cores {tn:.2f} s")
    print(f"  {tiles} bands on the cluster: {tt:.2f} s, speed-up {t1 / tt:.2f}x against one "
          f"thread, {tn / tt:.2f}x against all cores; "
          f"{verdict}; "
          f"PNG {len(png) / 1e6:.2f} MB")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--examples", default="csg,fountain")
    ap.add_argument("--size", default="1280x960")
    ap.add_argument("--tiles", type=int, default=8)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--tasks", type=int, default=50)
    ap.add_argument("--radiosity", action="store_true", help="also the radiosity room")
    args = ap.parse_args()
    progress.set_enabled(False)
    w, h = (int(v) for v in args.size.lower().split("x"))
    jobs = {}
    for name in args.examples.split(","):
        scene = procc.build(str(ROOT / "examples" / f"{name}.proc"))
        jobs[name] = C.Job(procc.emit(scene, "pov"), procc.api.pov_assets(scene), (w, h),
                           scene.quality, scene.antialias)
    print("load average %.2f %.2f %.2f on %d cores" % (*os.getloadavg(), os.cpu_count() or 1))
    t = time.perf_counter()
    with C.cluster(workers=args.workers) as client, \
            tempfile.TemporaryDirectory() as folder:
        print(f"LocalCluster of {args.workers} workers up in {time.perf_counter() - t:.2f} s")
        tiny = C.Job(b"camera{location -3*z look_at 0} sphere{0,1 pigment{rgb 1}}",
                     size=(16, 16))
        C.render_many(client, [tiny] * args.workers)          # warm-up: imports on workers
        for name, job in jobs.items():
            _still(client, job, args.tiles, folder, f"{name}.proc")

        t = time.perf_counter()
        futures = [client.submit(int, i, pure=False) for i in range(args.tasks)]
        client.gather(futures)
        noop = (time.perf_counter() - t) / args.tasks
        t = time.perf_counter()
        C.render_many(client, [tiny] * args.tasks)
        povray = (time.perf_counter() - t) / args.tasks
        print(f"{args.tasks} tasks: Dask overhead {noop * 1e3:.1f} ms per task (no-op); a "
              f"16x16 POV-Ray job {povray:.2f} s per task with {args.workers} workers "
              f"({povray * args.workers:.2f} s of a worker each)")

        if args.radiosity:
            from test_cluster import RADIOSITY_SCENE
            _still(client, C.Job(RADIOSITY_SCENE, size=(640, 480)), args.tiles, folder,
                   "radiosity room")


if __name__ == "__main__":
    main()
