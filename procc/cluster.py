"""Rendering on a Dask cluster: the row bands of a big still, and the frames of an animation.

Every task is a self-contained :class:`Job`: the scene text and the files it reads travel with
it, and a worker writes them into a private temporary folder, so workers need no shared file
system, only POV-Ray and procc (the same versions as the client).

API
---
``Job(pov, assets, size, quality, antialias, rows=None, name="scene.pov", threads=1,
timeout=None)``
    One render task.  ``rows`` = ``(first, last)``, 1-based and inclusive as POV-Ray's
    ``+SR``/``+ER``, renders only those rows; ``None`` renders the whole image (a frame).
``render_job(job) -> bytes``
    Runs on a worker: the PNG of the job.  For a band it holds **only the band's rows**
    (``width × (last - first + 1)``), which :func:`stitch` pastes at their place.
``tiles(height, n, *, workers=None) -> list[(first, last)]``
    Row bands for ``n`` tiles (an int, or ``"auto"``: three per worker thread).  Bands start
    and end on POV-Ray's 32-row render blocks, so there are at most ``ceil(height / 32)``.
``stitch(parts, size) -> bytes``
    The PNG of the whole still from ``[((first, last), png), ...]`` covering every row once.
``cluster(scheduler=None, workers=None)`` (a context manager yielding a ``Client``)
    No ``scheduler``: an embedded ``LocalCluster`` on 127.0.0.1 (one worker process per core,
    or ``workers``; one thread each; no dashboard; quiet logs; its workers ignore Ctrl-C, which
    the client handles).  With ``scheduler="tcp://HOST:8786"``: a client of that cluster
    (``workers``: wait until that many workers are connected).  Closed on exit, also on Ctrl-C.
``render_still(client, job, n_tiles, progress_cb=None, *, pretrace_threads=1) -> bytes``
    The still of ``job`` rendered as ``n_tiles`` bands on the cluster and stitched.
``render_many(client, jobs, progress_cb=None) -> list[bytes]``
    Independent jobs (the frames of an animation), their PNGs in the order given.
``iter_many(client, jobs, progress_cb=None) -> Iterator[(index, png)]``
    The same, yielding each PNG as it completes, so that a long animation's frames are written
    as they arrive instead of all held in memory.
``uses_radiosity(pov, assets=None) -> bool``
    Whether a scene has a ``radiosity`` block (then :func:`render_still` runs a pretrace first).

The three render functions submit every task at once (``pure=False``, ``retries=2``), collect
them as they complete, call ``progress_cb(done, total)`` after each, and on Ctrl-C (a
KeyboardInterrupt, also one raised by ``progress_cb``) or a failed task cancel every future
they submitted before re-raising.  A worker that dies mid-task loses nothing: the scheduler
runs its tasks again elsewhere.  A task error arrives as :class:`procc.errors.RenderError`
naming the worker (its name, address and host).  A cancelled task stops its POV-Ray within a
second or so of POV-Ray's next progress line.

Exactness
---------
POV-Ray 3.7 renders in 32×32-pixel blocks laid from the top-left corner of the render window,
and its adaptive antialiasing (method 1) compares pixels within a block.  A band whose first row
is not a block boundary of the whole image therefore antialiases differently (measured: rows at
block edges differ by up to 18/255 with ``+A0.3``).  Bands made of whole blocks of the full
image (``tiles``; ``+BS32`` is passed) render pixel-identical to the single render, antialiasing,
area lights, focal blur and photons included (photon maps do not depend on the window).

Radiosity is gathered per process in a pretrace over the render window, so bands rendered on
their own disagree at their edges.  :func:`render_still` runs a pretrace job first (the full
frame, no antialiasing, ``Radiosity_To_File``); every band then loads that sample file
(``Radiosity_From_File``) with ``always_sample off`` and a one-pass pretrace, so all bands
start from the same samples (and add only a few hundred of their own in the final pass): no
seams.  The still then differs from a single render about as much as two single renders with
several threads differ from each other.  The pretrace job is a full render without
antialiasing and cannot be parallelised: it bounds the speed-up of radiosity stills.  With
``pretrace_threads=1`` (the default) the samples, hence the still, are the same on every run.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import logging
import math
import os
import re
import signal
import socket
import tempfile
import threading
import time
import uuid
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Iterator, Sequence

from distributed import WorkerPlugin

import procc
from procc import renderers as R
from procc.errors import RenderError

if TYPE_CHECKING:
    from distributed import Client, Future

BLOCK = 32                   # POV-Ray's render block size (+BS32): bands are whole blocks
TILES_PER_THREAD = 3         # "auto": bands per worker thread (load balance vs per-run cost)
RETRIES = 2
RADIOSITY_FILE = "procc-radiosity.rad"
_OUT = "procc-out.png"         # POV-Ray's image in a job's folder
CONNECT_TIMEOUT = 10.0       # seconds to reach a scheduler
WORKER_WAIT = 60.0           # seconds to wait for workers to connect to a scheduler
_CANCEL_POLL = 0.5           # seconds between checks whether a running task was cancelled
_SCHEDULER_HINT = ("start one with 'dask scheduler' and workers with "
                   "'dask worker tcp://HOST:8786 --nworkers 1 --nthreads 1' (see docs/cluster.md)")

# Added at the end of a band's scene when the bands share a pretrace's samples: the last
# setting of an item wins, and a second global_settings block merges into the first.
_LOAD_SAMPLES = (b"\n// procc cluster: radiosity samples come from the pretrace job\n"
                 b"global_settings { radiosity { pretrace_start 1 pretrace_end 1 "
                 b"always_sample off } }\n")
_TOKENS = re.compile(rb'//[^\n]*|/\*.*?\*/|"(?:\\.|[^"\\\n])*"', re.S)
_RADIOSITY = re.compile(rb"\bradiosity\s*\{")


ProgressCallback = Callable[[int, int], None]


# ---------------------------------------------------------------------------------------------
# Jobs.


@dataclass
class Job:
    """A self-contained POV-Ray render task.

    ``pov``: the scene text; ``assets``: the files it reads (image maps, density files), by
    file name, written beside the scene on the worker; ``size``: (width, height) of the whole
    image; ``quality``, ``antialias``: as :func:`procc.renderers.render_pov`; ``rows``:
    ``(first, last)`` rows to render, 1-based inclusive (POV-Ray's ``+SR``/``+ER``), or None
    for the whole image; ``name``: the scene's file name on the worker (error messages show
    it); ``threads``: POV-Ray render threads (0: every core of the worker's machine; the
    default 1 suits one worker thread per core); ``timeout``: seconds before POV-Ray is
    stopped; ``version``: the client's procc version, checked on the worker."""

    pov: bytes
    assets: dict[str, bytes] = field(default_factory=dict)
    size: tuple[int, int] = (640, 480)
    quality: int = 9
    antialias: float = 0.3
    rows: tuple[int, int] | None = None
    name: str = "scene.pov"
    threads: int = 1
    timeout: float | None = None
    version: str = procc.__version__

    def __post_init__(self) -> None:
        if isinstance(self.pov, str):
            self.pov = self.pov.encode("utf-8")
        if not isinstance(self.pov, (bytes, bytearray)):
            raise RenderError(f"a job's scene must be bytes, got {type(self.pov).__name__}")
        self.size = R._check_size(self.size)
        if not (isinstance(self.quality, int) and 0 <= self.quality <= 11):
            raise RenderError(f"the POV-Ray quality must be an integer 0..11, got {self.quality!r}")
        if not (isinstance(self.antialias, (int, float)) and math.isfinite(self.antialias)
                and self.antialias >= 0):
            raise RenderError(f"the antialias threshold must be >= 0, got {self.antialias!r}")
        if not (isinstance(self.threads, int) and self.threads >= 0):
            raise RenderError(f"the number of render threads must be >= 0, got {self.threads!r}")
        if self.rows is not None:
            first, last = self.rows
            if not (isinstance(first, int) and isinstance(last, int)
                    and 1 <= first <= last <= self.size[1]):
                raise RenderError(f"the rows of a tile must be 1 <= first <= last <= "
                                  f"{self.size[1]}, got {self.rows!r}")
            self.rows = (first, last)
        if not _plain_name(self.name) or not self.name.endswith(".pov"):
            raise RenderError(f"a job's scene name must be a plain file name ending in .pov, "
                              f"got {self.name!r}")
        for name in self.assets:
            if not _plain_name(name) or name in (self.name, RADIOSITY_FILE, _OUT):
                raise RenderError(f"a job's asset must have a plain file name other than the "
                                  f"scene's, got {name!r}")


def _plain_name(name: object) -> bool:
    return (isinstance(name, str) and name not in ("", ".", "..") and "/" not in name
            and "\\" not in name and "\0" not in name)


def uses_radiosity(pov: bytes, assets: dict[str, bytes] | None = None) -> bool:
    """Whether the scene (or an include file among its ``assets``) has a ``radiosity { }``
    block outside comments and strings, or includes the standard ``rad_def.inc``."""
    texts = [pov] + [data for name, data in (assets or {}).items()
                     if name.lower().endswith((".inc", ".pov", ".mcr"))]
    for text in texts:
        if b"rad_def.inc" in text:
            return True
        if _RADIOSITY.search(_TOKENS.sub(b" ", text)):
            return True
    return False


# ---------------------------------------------------------------------------------------------
# On a worker.


class _Cancelled(Exception):
    """Raised from POV-Ray's output callback when the task was cancelled: stops POV-Ray."""


def _where() -> str:
    """This worker, for messages: its name, address and host."""
    host = socket.gethostname()
    try:
        from distributed import get_worker
        w = get_worker()
    except (ImportError, ValueError):
        return f"host {host} (outside Dask)"
    return f"worker {w.name!s} at {w.address} (host {host})"


def _cancel_probe() -> Callable[[], bool]:
    """A function telling whether the task running in this thread was cancelled (the scheduler
    released it: Ctrl-C on the client, or the client went away); always False outside Dask."""
    try:
        from distributed import get_worker
        from distributed.worker import thread_state
        worker, key = get_worker(), thread_state.key
    except (ImportError, ValueError, AttributeError):
        return lambda: False

    def cancelled() -> bool:
        try:
            ts = worker.state.tasks.get(key)
        except Exception:          # the worker's internals changed: never cancel on a guess
            return False
        return ts is None or ts.state in ("cancelled", "released", "forgotten")
    return cancelled


def render_job(job: Job) -> bytes:
    """Render ``job`` with POV-Ray in a private temporary folder; the PNG bytes (for a band,
    only its rows).  Runs on a worker; every failure is a RenderError naming the worker."""
    return _execute(job)


def _pretrace_task(job: Job) -> bytes:
    """The radiosity samples of ``job``'s whole frame (no antialiasing): the sample file."""
    return _execute(job, extra=[f"Radiosity_File_Name={RADIOSITY_FILE}", "Radiosity_To_File=on"],
                    want=RADIOSITY_FILE)


def _tile_task(job: Job, samples: bytes | None) -> bytes:
    """A band of ``job``; with ``samples``, its radiosity loaded from the pretrace's file."""
    if samples is None:
        return _execute(job)
    job = dataclasses.replace(job, pov=bytes(job.pov) + _LOAD_SAMPLES)
    return _execute(job, extra=[f"Radiosity_File_Name={RADIOSITY_FILE}",
                                "Radiosity_From_File=on"], files={RADIOSITY_FILE: samples})


def _execute(job: Job, extra: Sequence[str] = (), want: str | None = None,
             files: dict[str, bytes] | None = None) -> bytes:
    """Run POV-Ray for ``job`` (with ``extra`` options and ``files`` beside the scene); the
    PNG, or the file ``want`` POV-Ray wrote.  Errors name this worker."""
    where = _where()
    if job.version != procc.__version__:
        raise RenderError(f"{where} runs procc {procc.__version__}, the client procc "
                          f"{job.version}", hint="install the same procc on every worker")
    exe = R.find_povray()
    if exe is None:
        raise RenderError(f"POV-Ray is not installed on {where}", hint=R.POV_HINT)
    try:
        with tempfile.TemporaryDirectory(prefix="procc-job-") as folder:
            return _render_in(folder, exe, job, extra, want, files or {})
    except RenderError as err:
        raise _on_worker(err, where, job) from None
    except _Cancelled:
        raise RenderError(f"the render was cancelled on {where}") from None
    except OSError as err:
        raise RenderError(f"cannot render on {where}: {err}") from None


def _on_worker(err: RenderError, where: str, job: Job) -> RenderError:
    """``err`` with the worker named, its location in the worker's scratch folder shown as
    the job's scene name."""
    span = err.span
    if span is not None:
        span = dataclasses.replace(span, path=job.name)
    return RenderError(f"{err.message} (on {where})", span=span, hint=err.hint)


def _render_in(folder: str, exe: str, job: Job, extra: Sequence[str], want: str | None,
               files: dict[str, bytes]) -> bytes:
    for name, data in {**job.assets, **files}.items():
        with open(os.path.join(folder, name), "wb") as fh:
            fh.write(data)
    pov = os.path.join(folder, job.name)
    with open(pov, "wb") as fh:
        fh.write(job.pov)
    out = os.path.join(folder, _OUT)
    threads = job.threads or os.cpu_count() or 1
    antialias = 0.0 if want is not None else float(job.antialias)
    cmd = R.povray_command(exe, job.name, out, job.size, job.quality, antialias, threads)
    cmd.append(f"+BS{BLOCK}")
    if job.rows is not None:
        cmd += [f"+SR{job.rows[0]}", f"+ER{job.rows[1]}"]
    cmd += list(extra)
    cancelled, last = _cancel_probe(), [time.monotonic()]

    def watch(_text: str) -> None:
        now = time.monotonic()
        if now - last[0] >= _CANCEL_POLL:
            last[0] = now
            if cancelled():
                raise _Cancelled()

    try:
        rc, output = R._run(cmd, folder, job.timeout, watch)
    except R._Timeout:
        raise RenderError(f"POV-Ray did not finish within {job.timeout:g} s",
                          hint="lower the size or quality, or raise the timeout") from None
    if rc != 0:
        raise R.pov_error(output, pov, rc)
    R._finish(out, "POV-Ray")
    if want is not None:
        path = os.path.join(folder, want)
        if not os.path.isfile(path):
            raise RenderError(f"POV-Ray finished but wrote no {want}")
        with open(path, "rb") as fh:
            return fh.read()
    with open(out, "rb") as fh:
        data = fh.read()
    return data if job.rows is None else _crop(data, job.rows)


def _crop(png: bytes, rows: tuple[int, int]) -> bytes:
    """The rows ``first..last`` (1-based inclusive) of a PNG, as a PNG."""
    from PIL import Image
    with Image.open(io.BytesIO(png)) as im:
        band = im.crop((0, rows[0] - 1, im.width, rows[1]))
        buf = io.BytesIO()
        band.save(buf, "PNG")
    return buf.getvalue()


# ---------------------------------------------------------------------------------------------
# Tiles.


def tiles(height: int, n: int | str, *, workers: int | None = None) -> list[tuple[int, int]]:
    """Row bands ``(first, last)`` (1-based, inclusive) covering ``height`` rows.

    Each band is a run of whole 32-row render blocks (the last one may be shorter), so a band
    renders exactly as those rows of the whole image do; ``n`` is capped at the number of
    blocks.  ``n="auto"``: three bands per worker thread (``workers``, default the cores of
    this machine), so that a slow band does not keep the others waiting."""
    if not (isinstance(height, int) and height >= 1):
        raise RenderError(f"the image height must be a positive integer, got {height!r}")
    if n == "auto":
        count = TILES_PER_THREAD * max(workers or os.cpu_count() or 1, 1)
    elif isinstance(n, int) and not isinstance(n, bool) and n >= 1:
        count = n
    else:
        raise RenderError(f"the number of tiles must be a positive integer or 'auto', got {n!r}")
    blocks = -(-height // BLOCK)
    count = min(count, blocks)
    per, extra = divmod(blocks, count)
    bands, start = [], 0
    for i in range(count):
        size = per + (1 if i < extra else 0)
        bands.append((start * BLOCK + 1, min((start + size) * BLOCK, height)))
        start += size
    return bands


def stitch(parts: Sequence[tuple[tuple[int, int], bytes]], size: tuple[int, int]) -> bytes:
    """The PNG of the whole still from its bands: ``((first, last), png)`` pairs, each PNG
    ``width × (last - first + 1)`` pixels, together covering every row exactly once."""
    from PIL import Image
    width, height = R._check_size(size)
    order = sorted(parts, key=lambda p: p[0][0])
    expect = 1
    for (first, last), _ in order:
        if first != expect or last < first:
            raise RenderError(f"the tiles do not cover the image: rows {expect}.. are "
                              f"{'missing' if first > expect else 'covered twice'}")
        expect = last + 1
    if expect != height + 1:
        raise RenderError(f"the tiles do not cover the image: rows {expect}..{height} are "
                          f"missing" if expect <= height else
                          f"the tiles reach row {expect - 1} of a {height}-row image")
    canvas = None
    for (first, last), png in order:
        with Image.open(io.BytesIO(png)) as im:
            im.load()
            if im.size != (width, last - first + 1):
                raise RenderError(f"the tile of rows {first}..{last} is {im.width}x{im.height} "
                                  f"pixels, not {width}x{last - first + 1}")
            if canvas is None:
                canvas = Image.new(im.mode, (width, height))
            canvas.paste(im if im.mode == canvas.mode else im.convert(canvas.mode),
                         (0, first - 1))
    assert canvas is not None
    buf = io.BytesIO()
    canvas.save(buf, "PNG")
    return buf.getvalue()


# ---------------------------------------------------------------------------------------------
# The cluster.


class _EmbeddedWorker(WorkerPlugin):
    """For the workers of the embedded cluster: a Ctrl-C at the terminal reaches the whole
    process group; only the client handles it (cancels, then closes the cluster)."""

    name = "procc-embedded-worker"

    def setup(self, worker: Any) -> None:
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:
        return os.cpu_count() or 1


@contextlib.contextmanager
def cluster(scheduler: str | None = None, workers: int | None = None) -> Iterator[Client]:
    """A Dask client: of an embedded LocalCluster, or of the scheduler at ``scheduler``.

    Embedded: ``workers`` worker processes (default one per core), one thread each, on
    127.0.0.1, no dashboard, logs below ERROR silenced.  Remote: ``workers``, when given, is
    the number of workers to wait for (up to a minute).  Client and cluster are closed when
    the block ends, also by Ctrl-C or an error."""
    from distributed import Client, LocalCluster
    if workers is not None and not (isinstance(workers, int) and workers >= 1):
        raise RenderError(f"the number of workers must be a positive integer, got {workers!r}")
    local = None
    if scheduler is None:
        # No dashboard; the scheduler's bare HTTP server (health checks) on a free local port.
        local = LocalCluster(n_workers=workers or _cores(), threads_per_worker=1,
                             processes=True, host="127.0.0.1", dashboard_address=None,
                             scheduler_kwargs={"dashboard": False,
                                               "dashboard_address": "127.0.0.1:0"},
                             silence_logs=logging.ERROR, plugins=(_EmbeddedWorker(),))
        try:
            client = Client(local, set_as_default=False)
        except BaseException:
            local.close()
            raise
    else:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as err:
            raise RenderError(f"cannot connect to the Dask scheduler at {scheduler}: {err}",
                              hint=_SCHEDULER_HINT) from None
    try:
        if scheduler is not None and workers:
            _wait_for_workers(client, workers, scheduler)
        yield client
    finally:
        with contextlib.suppress(Exception):
            client.close()
        if local is not None:
            with contextlib.suppress(Exception):
                local.close()


def _wait_for_workers(client: Client, n: int, where: str) -> None:
    try:
        client.wait_for_workers(n, timeout=WORKER_WAIT)
    except TimeoutError:
        have = len(client.nthreads())
        raise RenderError(f"only {have} of {n} Dask workers connected to {where} within "
                          f"{WORKER_WAIT:g} s", hint=_SCHEDULER_HINT) from None


def _threads(client: Client) -> int:
    """The worker threads of the cluster (waiting for a first worker if there is none)."""
    threads = sum(client.nthreads().values())
    if threads == 0:
        _wait_for_workers(client, 1, str(client.scheduler.address))
        threads = sum(client.nthreads().values())
    return max(threads, 1)


def _token() -> str:
    return uuid.uuid4().hex[:12]


def render_still(client: Client, job: Job, n_tiles: int | str,
                 progress_cb: ProgressCallback | None = None, *,
                 pretrace_threads: int = 1) -> bytes:
    """Render the still of ``job`` as ``n_tiles`` row bands on the cluster; the stitched PNG.

    A scene with radiosity first gets a pretrace job (the whole frame, no antialiasing, its
    radiosity samples saved) whose samples every band loads; ``pretrace_threads``: its POV-Ray
    threads (0: all cores of its worker; faster, but the samples, hence the still, then vary
    slightly from run to run).  ``progress_cb(done, total)`` is called after each task."""
    if job.rows is not None:
        raise RenderError("render_still renders a whole still: give a job without rows")
    bands = tiles(job.size[1], n_tiles, workers=_threads(client))
    if len(bands) == 1:
        return render_many(client, [job], progress_cb)[0]
    token = _token()
    pre: Future | None = None
    if uses_radiosity(job.pov, job.assets):
        pre_job = dataclasses.replace(job, antialias=0.0, threads=pretrace_threads)
        pre = client.submit(_pretrace_task, pre_job, key=f"procc-pretrace-{token}",
                            pure=False, retries=RETRIES)
    parts = [client.submit(_tile_task, dataclasses.replace(job, rows=band), pre,
                           key=f"procc-tile-{band[0]}-{band[1]}-{token}", pure=False,
                           retries=RETRIES)
             for band in bands]
    results = _collect(client, ([pre] if pre is not None else []) + parts, progress_cb)
    return stitch([(band, results[f.key]) for band, f in zip(bands, parts)], job.size)


def render_many(client: Client, jobs: Sequence[Job],
                progress_cb: ProgressCallback | None = None) -> list[bytes]:
    """Render independent jobs (the frames of an animation) on the cluster; their PNGs in the
    order of ``jobs``.  ``progress_cb(done, total)`` is called after each.  Every PNG is held
    in memory until the last one is done: for long animations use :func:`iter_many`."""
    out: list[bytes] = [b""] * len(jobs)
    with contextlib.closing(iter_many(client, jobs, progress_cb)) as done:
        for i, png in done:
            out[i] = png
    return out


def iter_many(client: Client, jobs: Sequence[Job], progress_cb: ProgressCallback | None = None
              ) -> Iterator[tuple[int, bytes]]:
    """Render independent jobs on the cluster, yielding ``(index, png)`` as each completes
    (in completion order), so that frames can be written as they arrive.  Closing the
    generator early (``contextlib.closing``), or an exception in it, cancels the rest."""
    if not jobs:
        return
    _threads(client)
    token = _token()
    futures = [client.submit(render_job, job, key=f"procc-job-{i}-{token}", pure=False,
                             retries=RETRIES) for i, job in enumerate(jobs)]
    index = {f.key: i for i, f in enumerate(futures)}
    for fut, png in _completed(client, futures, progress_cb):
        fut.release()                 # the worker may forget it: the client has the PNG
        yield index[fut.key], png


def completed(client: Client, futures: list[Future], progress_cb: ProgressCallback | None = None
              ) -> Iterator[tuple[Future, bytes]]:
    """``(future, png)`` of render futures the caller submitted (``client.submit(render_job,
    job, pure=False, retries=RETRIES)``) as they complete; cancels the rest on any error."""
    return _completed(client, futures, progress_cb)


def _collect(client: Client, futures: list[Future],
             progress_cb: ProgressCallback | None) -> dict[Any, bytes]:
    """The results of ``futures`` by key (see :func:`_completed`)."""
    return {fut.key: png for fut, png in _completed(client, futures, progress_cb)}


def _completed(client: Client, futures: list[Future], progress_cb: ProgressCallback | None
               ) -> Iterator[tuple[Future, bytes]]:
    """``(future, result)`` as the futures complete, ``progress_cb`` called after each; on any
    exception (Ctrl-C, a failed task, an error in ``progress_cb``, the generator closed
    early) every future is cancelled before it is re-raised."""
    from distributed import as_completed
    done = 0
    try:
        for fut in as_completed(futures, loop=client.loop):
            png = _result(fut)
            done += 1
            if progress_cb is not None:
                progress_cb(done, len(futures))
            yield fut, png
    except BaseException:
        with contextlib.suppress(Exception):
            client.cancel(futures, force=True)
        raise


def _result(fut: Future) -> bytes:
    """A finished future's PNG, its failure as a RenderError naming the worker."""
    from distributed import KilledWorker
    from distributed.client import FutureCancelledError
    try:
        return fut.result()
    except RenderError:
        raise
    except KilledWorker as err:
        raise RenderError(f"the workers running {fut.key} died every time ({err})",
                          hint="a worker may run out of memory: give it more, or use "
                               "smaller tiles") from None
    except FutureCancelledError:
        raise RenderError(f"the render task {fut.key} was cancelled on the cluster") from None
    except Exception as err:
        raise RenderError(f"the render task {fut.key} failed: {type(err).__name__}: {err}"
                          ) from None


__all__ = ["Job", "render_job", "tiles", "stitch", "cluster", "render_still", "render_many",
           "iter_many", "uses_radiosity", "BLOCK"]
