"""Rendering on a Dask cluster (procc.cluster): real LocalClusters on 127.0.0.1, real POV-Ray.

A still in bands must equal the single-process render (pixel for pixel without radiosity; by
the golden-image rule with radiosity, whose samples the bands share), a killed worker must
lose nothing, a worker without POV-Ray must be named, and Ctrl-C must cancel the rest.
"""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest
from PIL import Image

import procc
from procc import cluster as C
from procc import renderers as R
from procc.errors import RenderError

sys.path.insert(0, str(Path(__file__).resolve().parent))   # tests/ (imagediff lives there)
from conftest import needs_povray  # noqa: E402
from imagediff import compare_images  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
pytestmark = needs_povray

# Area light, reflections and antialiasing: adaptive antialiasing decides per 32x32 block.
AA_SCENE = b"""#version 3.7;
global_settings { assumed_gamma 1.0 }
camera { location <0,2,-6> look_at <0,0.8,0> angle 50 FOCAL }
light_source { <5,8,-5> color rgb 1 area_light <2,0,0>,<0,0,2>,4,4 adaptive 1 circular orient }
sky_sphere { pigment { gradient y color_map { [0 rgb <0.6,0.7,1>] [1 rgb <0.1,0.2,0.6>] } } }
plane { y, 0 pigment { checker rgb 1 rgb 0.1 scale 0.5 } finish { reflection 0.2 } }
sphere { <0,1,0>, 1 pigment { rgb <1,0.3,0.2> } finish { specular 0.6 reflection 0.3 } }
sphere { <-1.8,0.6,1>, 0.6 pigment { rgb <0.2,1,0.3> } }
box { <1.2,0,-0.5>, <2.2,1.5,0.5> pigment { rgb <0.3,0.4,1> } rotate y*20 }
"""

# A box room lit through radiosity: a red and a blue wall, a white sphere.
RADIOSITY_SCENE = b"""#version 3.7;
global_settings { assumed_gamma 1.0
  radiosity { pretrace_start 0.08 pretrace_end 0.01 count 120 nearest_count 8
              error_bound 0.5 recursion_limit 2 }
}
camera { location <0,1.5,-3.6> look_at <0,1.2,0> angle 60 }
light_source { <0.5,2.7,-0.5> color rgb 0.9 }
box { <-2,0,-4>, <2,3,2> inverse pigment { rgb 0.8 } finish { diffuse 0.8 ambient 0 } }
box { <-2.01,-0.01,-4>, <-1.99,3.01,2> pigment { rgb <1,0.2,0.1> }
      finish { ambient 0 diffuse 0.8 } }
box { <1.99,-0.01,-4>, <2.01,3.01,2> pigment { rgb <0.1,0.3,1> }
      finish { ambient 0 diffuse 0.8 } }
sphere { <0,0.6,0.3>, 0.6 pigment { rgb 0.9 } finish { ambient 0 diffuse 0.7 specular 0.3 } }
"""

# A frame of a small animation: the sphere at x = X; SLOW turns up the cost.
FRAME_SCENE = b"""#version 3.7;
camera { location <0,1,-5> look_at <0,0.5,0> }
light_source { <4,6,-4> color rgb 1 SLOW }
plane { y, 0 pigment { checker rgb 1 rgb 0.2 } }
sphere { <X,0.7,0>, 0.7 pigment { rgb <0.9,0.6,0.1> } finish { specular 0.5 } }
"""

SLOW_LIGHT = b"area_light <3,0,0>,<0,0,3>,17,17"   # 289 shadow rays per lit point


def frame_scene(x: float, slow: bool = False) -> bytes:
    return (FRAME_SCENE.replace(b"X", str(x).encode())
            .replace(b"SLOW", SLOW_LIGHT if slow else b""))


def pixels(png: bytes | str | Path) -> np.ndarray:
    src = io.BytesIO(png) if isinstance(png, bytes) else png
    with Image.open(src) as im:
        return np.asarray(im.convert("RGB"), dtype=np.int16)


def single(job: C.Job, folder: Path, threads: int | None = None) -> Path:
    """The job rendered by POV-Ray in one process, as procc renders a still."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in job.assets.items():
        (folder / name).write_bytes(data)
    (folder / job.name).write_bytes(job.pov)
    out = folder / "single.png"
    R.render_pov(str(folder / job.name), str(out), size=job.size, quality=job.quality,
                 antialias=job.antialias, threads=threads, quiet=True)
    return out


def worker_pids(client) -> dict[str, int]:
    return client.run(os.getpid)


@pytest.fixture(scope="module")
def client():
    with C.cluster(workers=2) as c:
        yield c


# ---------------------------------------------------------------------------------------------
# Geometry and stitching (no cluster).


def test_tiles_are_whole_render_blocks_covering_every_row():
    assert C.tiles(240, 8) == [(1, 32), (33, 64), (65, 96), (97, 128), (129, 160), (161, 192),
                               (193, 224), (225, 240)]
    assert C.tiles(300, 4) == [(1, 96), (97, 192), (193, 256), (257, 300)]   # 3+3+2+2 blocks
    assert C.tiles(100, 8) == [(1, 32), (33, 64), (65, 96), (97, 100)]   # capped at 4 blocks
    assert C.tiles(20, 3) == [(1, 20)]
    assert C.tiles(960, "auto", workers=2) == [(1 + 160 * i, 160 * (i + 1)) for i in range(6)]
    for height in (1, 31, 32, 33, 959, 2160):
        for n in (1, 2, 7, 100):
            bands = C.tiles(height, n)
            assert bands[0][0] == 1 and bands[-1][1] == height
            assert all(b[0] == a[1] + 1 for a, b in zip(bands, bands[1:]))
            assert all((first - 1) % C.BLOCK == 0 for first, _ in bands)


@pytest.mark.parametrize("n", [0, -2, "many", 2.5, True])
def test_tiles_rejects_bad_counts(n):
    with pytest.raises(RenderError, match="number of tiles"):
        C.tiles(240, n)


def _png(rows: int, value: int, width: int = 8) -> bytes:
    buf = io.BytesIO()
    Image.new("RGB", (width, rows), (value, value, value)).save(buf, "PNG")
    return buf.getvalue()


def test_stitch_places_each_band_at_its_rows_and_rejects_gaps_and_overlaps():
    png = C.stitch([((4, 5), _png(2, 200)), ((1, 3), _png(3, 100))], (8, 5))
    a = pixels(png)
    assert a.shape == (5, 8, 3)
    assert a[:3].max() == 100 and a[:3].min() == 100 and a[3:].min() == 200
    with pytest.raises(RenderError, match=r"rows 4\.\.5 are missing"):
        C.stitch([((1, 3), _png(3, 1))], (8, 5))
    with pytest.raises(RenderError, match="covered twice"):
        C.stitch([((1, 3), _png(3, 1)), ((3, 5), _png(3, 1))], (8, 5))
    with pytest.raises(RenderError, match=r"is 8x2 pixels, not 8x3"):
        C.stitch([((1, 3), _png(2, 1)), ((4, 5), _png(2, 1))], (8, 5))


def test_job_checks_its_fields():
    with pytest.raises(RenderError, match="rows of a tile"):
        C.Job(b"", size=(64, 64), rows=(10, 65))
    with pytest.raises(RenderError, match="plain file name"):
        C.Job(b"", assets={"../x.png": b""})
    with pytest.raises(RenderError, match="quality"):
        C.Job(b"", quality=12)


def test_radiosity_is_found_outside_comments_and_strings():
    assert C.uses_radiosity(RADIOSITY_SCENE)
    assert not C.uses_radiosity(AA_SCENE)
    assert not C.uses_radiosity(b'// radiosity { }\n/* radiosity {\n} */ #debug "radiosity {"')
    assert C.uses_radiosity(b'#include "room.inc"', {"room.inc": b"global_settings{radiosity{}}"})
    assert C.uses_radiosity(b'#include "rad_def.inc"\nglobal_settings { Rad_Settings(1, 0, 0) }')


# ---------------------------------------------------------------------------------------------
# POV-Ray's bands, which the geometry above rests on.


def test_bands_of_whole_blocks_are_exact_and_others_are_not(tmp_path):
    """Antialiasing, an area light and focal blur: a band starting on a 32-row block of the
    image renders exactly as the whole image's rows; a band starting elsewhere does not."""
    pov = AA_SCENE.replace(b"FOCAL", b"aperture 0.3 blur_samples 6 focal_point <0,1,0>")
    job = C.Job(pov, size=(160, 128), antialias=0.3)
    whole = pixels(single(job, tmp_path))
    aligned = pixels(C.render_job(C.Job(pov, size=(160, 128), antialias=0.3, rows=(33, 96))))
    assert aligned.shape == (64, 160, 3)
    assert np.array_equal(aligned, whole[32:96])
    shifted = pixels(C.render_job(C.Job(pov, size=(160, 128), antialias=0.3, rows=(20, 96))))
    assert shifted.shape == (77, 160, 3)
    assert not np.array_equal(shifted, whole[19:96])


# ---------------------------------------------------------------------------------------------
# On the cluster.


def test_still_in_8_tiles_equals_the_single_render(client, tmp_path):
    scene = procc.build(str(ROOT / "examples" / "csg.proc"))
    job = C.Job(procc.emit(scene, "pov"), procc.api.pov_assets(scene), scene.size,
                scene.quality, scene.antialias)
    seen = []
    png = C.render_still(client, job, 8, progress_cb=lambda done, total: seen.append((done,
                                                                                       total)))
    assert seen == [(i, 8) for i in range(1, 9)]
    (tmp_path / "tiled.png").write_bytes(png)
    ref = single(job, tmp_path / "single")
    assert compare_images(str(tmp_path / "tiled.png"), str(ref)) == (True, "identical")
    assert pixels(png).shape == (300, 480, 3)


def test_tiles_carry_their_assets(client, tmp_path):
    """The mandelbrot example reads four image maps, written beside the scene on each worker."""
    scene = procc.build(str(ROOT / "examples" / "mandelbrot.proc"))
    assets = procc.api.pov_assets(scene)
    assert len(assets) == 4
    job = C.Job(procc.emit(scene, "pov"), assets, scene.size, scene.quality, scene.antialias)
    png = C.render_still(client, job, 4)
    assert np.array_equal(pixels(png), pixels(single(job, tmp_path)))


def test_radiosity_bands_share_the_pretrace_samples(client, tmp_path):
    size = (320, 240)
    job = C.Job(RADIOSITY_SCENE, size=size, antialias=0.3)
    bands = C.tiles(size[1], 4)
    # For comparison, submitted first so that they run while the still is rendered: bands
    # gathering radiosity each on their own, and one full frame loading a pretrace's samples.
    alone = [client.submit(C.render_job, C.Job(RADIOSITY_SCENE, size=size, rows=b),
                           pure=False) for b in bands]
    samples = client.submit(C._pretrace_task, C.Job(RADIOSITY_SCENE, size=size, antialias=0.0),
                            pure=False)
    whole = client.submit(C._tile_task, job, samples, pure=False)
    seen = []
    png = C.render_still(client, job, 4, progress_cb=lambda d, t: seen.append((d, t)))
    assert seen[-1] == (5, 5)                       # the pretrace job and four bands
    (tmp_path / "tiled.png").write_bytes(png)
    ref = single(job, tmp_path / "single", threads=1)   # one thread: reproducible radiosity
    ok, message = compare_images(str(tmp_path / "tiled.png"), str(ref))
    assert ok, message
    shared = np.abs(pixels(png) - pixels(ref)).mean()
    # Bands that gather radiosity each on their own disagree with the whole render (and each
    # other) far more: the pretrace is what keeps their edges seamless.
    naive = pixels(C.stitch(list(zip(bands, client.gather(alone))), size))
    separate = np.abs(naive - pixels(ref)).mean()
    assert shared < 0.05 and separate > 4 * shared, (shared, separate)
    # No seams: the bands equal, but for a few final-pass samples of their own, one full frame
    # that loads the same pretrace samples.
    assert samples.result().count(b"\n") > 1000
    assert np.abs(pixels(png) - pixels(whole.result())).mean() < 0.01


def test_a_killed_worker_loses_nothing(client, tmp_path):
    size = (192, 256)
    job = C.Job(frame_scene(0.3, slow=True), size=size, antialias=0.0)
    before = worker_pids(client)
    killed, suspicious = [], []

    def kill_one(done: int, total: int) -> None:
        if killed:   # a task running on the killed worker counts as suspicious, and runs again
            suspicious.append(client.run_on_scheduler(lambda dask_scheduler: max(
                (ts.suspicious for ts in dask_scheduler.tasks.values()), default=0)))
            return
        busy = [w for w, keys in client.processing().items() if keys]
        if not busy:
            return
        victim = before[busy[0]]
        os.kill(victim, signal.SIGKILL)
        killed.append(victim)

    png = C.render_still(client, job, 8, progress_cb=kill_one)
    assert killed and max(suspicious) == 1
    ref = single(job, tmp_path)
    assert np.array_equal(pixels(png), pixels(ref))
    client.wait_for_workers(2, timeout=30)           # the nanny started a new one
    assert killed[0] not in worker_pids(client).values()


def test_frames_render_as_independent_jobs(client, tmp_path):
    jobs = [C.Job(frame_scene(x), size=(160, 120)) for x in (-1.0, 0.0, 1.0, 2.0)]
    seen = []
    frames = C.render_many(client, jobs, progress_cb=lambda d, t: seen.append(d))
    assert seen == [1, 2, 3, 4] and len(frames) == 4
    arrived = dict(C.iter_many(client, jobs))              # as they complete
    assert sorted(arrived) == [0, 1, 2, 3]
    assert all(np.array_equal(pixels(arrived[i]), pixels(frames[i])) for i in range(4))
    for i, (job, png) in enumerate(zip(jobs, frames)):
        assert np.array_equal(pixels(png), pixels(single(job, tmp_path / str(i))))
    assert not np.array_equal(pixels(frames[0]), pixels(frames[1]))


def test_a_povray_error_names_the_worker(client):
    job = C.Job(b"sphere { 0, 1 pigment { rgb 1 }\ncamera { location -5*z }\n", size=(32, 32))
    with pytest.raises(RenderError) as info:
        C.render_many(client, [job])
    err = info.value
    assert "on worker" in err.message and "127.0.0.1" in err.message, err.message
    assert err.span is not None and err.span.path == "scene.pov"


def povrays(client) -> list[psutil.Process]:
    """The POV-Ray processes the workers of ``client`` (on this machine) are running."""
    return [p for pid in worker_pids(client).values()
            for p in psutil.Process(pid).children(recursive=True) if p.name() == "povray"]


def test_ctrl_c_cancels_the_remaining_tasks(client):
    # The first frame is quick, so that the callback runs while the others are rendering;
    # each of the others takes about 7 s here.
    jobs = [C.Job(frame_scene(0.0), size=(16, 16))] + [
        C.Job(frame_scene(x / 4, slow=True), size=(480, 360), antialias=0.0) for x in range(5)]
    running: list[psutil.Process] = []

    def interrupt(done: int, total: int) -> None:
        deadline = time.monotonic() + 5
        while len(running) < 2 and time.monotonic() < deadline:   # both workers busy
            running[:] = povrays(client)
            time.sleep(0.05)
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        C.render_many(client, jobs, progress_cb=interrupt)
    stopped = time.monotonic()
    assert len(running) == 2
    gone, alive = psutil.wait_procs(running, timeout=5)
    assert not alive and time.monotonic() - stopped < 4.0      # stopped, not run to the end
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:
        tasks = client.run_on_scheduler(lambda dask_scheduler: len(dask_scheduler.tasks))
        if tasks == 0 and not povrays(client):
            break
        time.sleep(0.1)
    assert tasks == 0 and not povrays(client)     # nothing left, nothing started afterwards


def test_embedded_workers_leave_ctrl_c_to_the_client(client):
    before = worker_pids(client)
    for pid in before.values():
        os.kill(pid, signal.SIGINT)
    time.sleep(0.5)
    assert worker_pids(client) == before


def test_a_worker_without_povray_is_named(tmp_path):
    from distributed import LocalCluster
    with LocalCluster(n_workers=0, processes=True, host="127.0.0.1",
                      dashboard_address=None) as sched:
        env = {k: v for k, v in os.environ.items() if not k.startswith("DASK_")}
        env["PATH"] = "/nonexistent"
        worker = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", sched.scheduler_address,
             "--nthreads", "1", "--no-nanny", "--name", "no-povray", "--no-dashboard",
             "--local-directory", str(tmp_path)],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            with C.cluster(sched.scheduler_address, workers=1) as remote:
                with pytest.raises(RenderError) as info:
                    C.render_many(remote, [C.Job(frame_scene(0.0), size=(32, 32))])
        finally:
            worker.terminate()
            worker.wait(timeout=20)
    message = info.value.message
    assert "POV-Ray is not installed on worker no-povray at tcp://127.0.0.1:" in message
    assert f"(host {os.uname().nodename})" in message


def test_an_unreachable_scheduler_is_a_clear_error(monkeypatch):
    monkeypatch.setattr(C, "CONNECT_TIMEOUT", 2.0)
    with pytest.raises(RenderError, match="cannot connect to the Dask scheduler at "
                                          "tcp://127.0.0.1:1"):
        with C.cluster("tcp://127.0.0.1:1"):
            pass
