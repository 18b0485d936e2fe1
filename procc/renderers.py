"""Render stage: runs POV-Ray or OpenSCAD on an emitted file and writes the PNG atomically."""

from __future__ import annotations

import contextlib
import ctypes
import math
import os
import re
import selectors
import shutil
import signal
import subprocess
import sys
import time
from collections import deque
from typing import Any, Callable

from procc.compiler import ir
from procc.errors import RenderError, SourceSpan
from procc.files import atomic_path
from procc.progress import Progress

POV_INCLUDE = "/usr/share/povray-3.7/include"
POV_HINT = "install it with: apt-get install -y povray povray-includes (or run scripts/setup)"
SCAD_HINT = "install it with: apt-get install -y openscad (or run scripts/setup)"
XVFB_HINT = "install it with: apt-get install -y xvfb (or run scripts/setup)"
SCAD_FOV = 22.5          # OpenSCAD 2021.01's fixed vertical field of view, degrees
_XVFB_SCREEN = "-screen 0 1280x1024x24"
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_PNG_END = b"\x00\x00\x00\x00IEND\xaeB`\x82"       # the IEND chunk: length, type, CRC
_KEEP_HEAD = 1 << 20     # bytes of tool output kept from the start (errors come first) …
_KEEP_TAIL = 256         # … and chunks kept from the end

_PROGRESS = re.compile(r"Rendered (\d+) of (\d+) pixels")
_POV_LOC = re.compile(r"^File '(?P<file>.+?)' line (?P<line>\d+): "
                      r"(?P<kind>(?:Possible )?Parse Error|Parse Warning|[A-Za-z ]*Error): "
                      r"(?P<msg>.*)$")
_POV_LOC_36 = re.compile(r"^File: (?P<file>.+?)\s+Line: (?P<line>\d+)")
_POV_MSG = re.compile(r"^(?P<kind>(?:Possible )?Parse Error|Fatal error in [a-z]+|"
                      r"[A-Za-z ]*Error): (?P<msg>.*)$")
_SCAD_MSG = re.compile(r"^(?P<kind>ERROR|WARNING): (?P<msg>.*?)"
                       r"(?: in file \"?(?P<file>[^\",]+)\"?, line (?P<line>\d+)"
                       r"(?::\s*(?P<tail>.*))?)?$")


def find_povray() -> str | None:
    """The path of the ``povray`` executable, or None when it is not installed."""
    return shutil.which("povray")


def find_openscad() -> str | None:
    """The path of the ``openscad`` executable, or None when it is not installed."""
    return shutil.which("openscad")


def find_xvfb_run() -> str | None:
    """The path of ``xvfb-run`` (a virtual X display for headless OpenSCAD), or None."""
    return shutil.which("xvfb-run")


# ---------------------------------------------------------------------------------------------
# Running a tool.


class _Capture:
    """Bounded capture of a tool's output: the first MiB and the last few chunks."""

    def __init__(self) -> None:
        self.head = bytearray()
        self.tail: deque[bytes] = deque(maxlen=_KEEP_TAIL)
        self.dropped = False

    def add(self, data: bytes) -> None:
        room = _KEEP_HEAD - len(self.head)
        if room > 0:
            self.head += data[:room]
            data = data[room:]
        if data:
            if len(self.tail) == self.tail.maxlen:
                self.dropped = True
            self.tail.append(data)

    def text(self) -> str:
        gap = b"\n[...]\n" if self.dropped else b""
        return (bytes(self.head) + gap + b"".join(self.tail)).decode("utf-8", "replace")


class _Timeout(Exception):
    pass


_PR_SET_PDEATHSIG = 1       # linux/prctl.h
_libc: Any = None


def _die_with_parent_fn() -> Callable[[], None] | None:
    """A ``preexec_fn`` that makes the child get SIGKILL when procc dies (Linux's
    ``PR_SET_PDEATHSIG``; the C library is loaded here, before the fork), or None elsewhere."""
    global _libc
    if not sys.platform.startswith("linux"):
        return None
    if _libc is None:
        try:
            _libc = ctypes.CDLL(None, use_errno=True)
            _libc.prctl
        except (OSError, AttributeError):
            _libc = False
    if not _libc:
        return None
    parent, prctl = os.getpid(), _libc.prctl

    def preexec() -> None:                 # in the child, between fork and exec
        prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        if os.getppid() != parent:         # procc died before the line above
            os._exit(1)
    return preexec


# Watches a tool's process group from outside it: when procc dies (even by SIGKILL) the pipe
# on its stdin closes without the byte procc writes when it is done with the tool, and the
# group is stopped.  Needed where the tool runs children (xvfb-run: Xvfb and openscad) that
# PR_SET_PDEATHSIG on the direct child does not reach.
_WATCHDOG = """import os, signal, sys, time
if os.read(0, 1):
    sys.exit()
for sig in (signal.SIGTERM, signal.SIGKILL):
    try:
        os.killpg(int(sys.argv[1]), sig)
    except OSError:
        sys.exit()
    time.sleep(2)
"""


def _watchdog(pgid: int) -> tuple[subprocess.Popen[bytes], int] | None:
    """Start the watchdog of process group ``pgid``; it and the write end of its pipe."""
    r, w = os.pipe()
    try:
        dog = subprocess.Popen([sys.executable, "-S", "-c", _WATCHDOG, str(pgid)], stdin=r,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               start_new_session=True)
    except OSError:
        os.close(w)
        return None
    finally:
        os.close(r)
    return dog, w


def _call_off(watch: tuple[subprocess.Popen[bytes], int] | None) -> None:
    if watch is None:
        return
    dog, w = watch
    with contextlib.suppress(OSError):
        os.write(w, b"x")
    os.close(w)
    with contextlib.suppress(subprocess.TimeoutExpired):
        dog.wait(timeout=2.0)


def _run(cmd: list[str], cwd: str, timeout: float | None,
         on_output: Callable[[str], None] | None = None, *, children: bool = False,
         done: Callable[[], bool] | None = None) -> tuple[int, str]:
    """Run ``cmd``, streaming its merged stdout/stderr to ``on_output``; kill it on any
    interruption (timeout, KeyboardInterrupt, SIGTERM and ``--max-seconds``, which procc
    raises as KeyboardInterrupt) before re-raising.  The tool dies with procc even when procc
    is killed outright: by ``PR_SET_PDEATHSIG``, and for a tool that runs ``children`` by a
    watchdog process.  ``done``: asked every few milliseconds; once it says the tool's work
    is complete, the tool is stopped without waiting for it to shut down (status 0)."""
    # A session of its own, so that stopping it also stops its children (xvfb-run's Xvfb), and
    # a Ctrl-C at the terminal reaches procc only, which then stops the tool and cleans up.
    proc = subprocess.Popen(cmd, cwd=cwd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True,
                            preexec_fn=_die_with_parent_fn())
    assert proc.stdout is not None
    watch = None
    try:
        watch = _watchdog(proc.pid) if children else None
        return _collect(proc, timeout, on_output, done)
    except BaseException:
        # a tool of one process (POV-Ray) is killed at once: it has nothing to clean up that
        # the caller does not remove; one with children gets SIGTERM first (xvfb-run's Xvfb)
        _stop(proc, at_once=not children)
        raise
    finally:
        proc.stdout.close()
        _call_off(watch)


def _collect(proc: subprocess.Popen[bytes], timeout: float | None,
             on_output: Callable[[str], None] | None,
             done: Callable[[], bool] | None = None) -> tuple[int, str]:
    """Read a running tool's output until it exits (or ``done()``); its exit status and the
    output."""
    assert proc.stdout is not None
    deadline = None if timeout is None else time.monotonic() + timeout
    capture = _Capture()
    poll = 1.0 if done is None else 0.02
    with selectors.DefaultSelector() as sel:
        sel.register(proc.stdout, selectors.EVENT_READ)
        while True:
            left = None if deadline is None else deadline - time.monotonic()
            if left is not None and left <= 0:
                raise _Timeout()
            if done is not None and done():
                _stop(proc, at_once=True)
                return 0, capture.text()
            if not sel.select(timeout=poll if left is None else min(left, poll)):
                continue
            data = os.read(proc.stdout.fileno(), 65536)
            if not data:
                break
            capture.add(data)
            if on_output is not None:
                on_output(data.decode("utf-8", "replace"))
    left = None if deadline is None else max(deadline - time.monotonic(), 0.01)
    try:
        rc = proc.wait(timeout=left)
    except subprocess.TimeoutExpired:
        raise _Timeout() from None
    return rc, capture.text()


def _stop(proc: subprocess.Popen[bytes], at_once: bool = False) -> None:
    """Stop a tool and its process group: SIGTERM (xvfb-run then removes its X server), and
    SIGKILL after 2 s; ``at_once``: SIGKILL (a tool whose work is complete)."""
    steps = ((signal.SIGKILL, None),) if at_once else ((signal.SIGTERM, 2.0),
                                                        (signal.SIGKILL, None))
    for sig, wait in steps:
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            pass
        try:
            proc.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue


def _remove(path: str) -> None:
    try:
        os.remove(path)
    except FileNotFoundError:
        pass


def strip_png_dates(data: bytes) -> bytes:
    """A PNG without its time stamps (the ``tIME`` chunk and ``tEXt`` chunks naming a date,
    such as POV-Ray's "Render Date" comment), so that equal renders are equal files."""
    if data[:8] != _PNG_SIGNATURE:
        return data
    out, i = [data[:8]], 8
    while i + 12 <= len(data):
        length = int.from_bytes(data[i:i + 4], "big")
        kind, body = data[i + 4:i + 8], data[i + 8:i + 8 + length]
        dated = kind == b"tIME" or (kind in (b"tEXt", b"iTXt", b"zTXt") and b"Date" in body)
        if not dated:
            out.append(data[i:i + 12 + length])
        i += 12 + length
    return b"".join(out) + data[i:]


def _finish(tmp: str, tool: str) -> None:
    """Check the image ``tool`` wrote to ``tmp`` (a truncated or empty PNG is an error, never
    an output) and strip its time stamps, so that equal renders are equal files."""
    if os.path.getsize(tmp) == 0:
        raise RenderError(f"{tool} finished but wrote no image")
    from PIL import Image
    try:
        with Image.open(tmp) as im:
            im.load()
    except Exception as err:   # Pillow raises OSError, SyntaxError, ValueError … for bad files
        raise RenderError(f"{tool} finished but its image is damaged ({err})") from None
    with open(tmp, "rb") as fh:
        data = fh.read()
    clean = strip_png_dates(data)
    if clean != data:
        with open(tmp, "wb") as fh:
            fh.write(clean)


def _check_size(size: tuple[int, int]) -> tuple[int, int]:
    try:
        w, h = (int(size[0]), int(size[1]))
    except (TypeError, ValueError, IndexError):
        raise RenderError(f"the image size must be two integers, got {size!r}") from None
    if not (1 <= w <= 65535 and 1 <= h <= 65535) or (w, h) != tuple(size):
        raise RenderError(f"the image size must be 1..65535 × 1..65535 pixels, got {size!r}")
    return w, h


def _source_line(path: str, line: int) -> str | None:
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            for i, text in enumerate(fh, 1):
                if i == line:
                    return text.rstrip("\n").replace("\t", " ")
    except OSError:
        return None
    return None


def _located(tool: str, what: str, path: str, line: int, message: str) -> RenderError:
    """A RenderError at ``path:line`` whose message shows the offending line."""
    text = _source_line(path, line)
    shown = "" if text is None else f"\n{line:>6} | {text[:200]}"
    width = len(text) if text else 1
    span = SourceSpan.point(path, line, 1, width)
    return RenderError(f"{tool} {what} line {line} of {os.path.basename(path)}: {message}{shown}",
                       span=span)


# ---------------------------------------------------------------------------------------------
# POV-Ray.


def _joined_lines(output: str) -> list[str]:
    """Tool output as lines, POV-Ray's 80-column continuation lines (leading space) joined
    onto the error or warning line they continue."""
    out: list[str] = []
    joinable = False
    for raw in output.replace("\r", "\n").split("\n"):
        if joinable and raw.startswith(" ") and raw.strip():
            out[-1] += " " + raw.strip()
            continue
        out.append(raw.rstrip())
        joinable = bool(_POV_LOC.match(raw) or _POV_MSG.match(raw))
    return out


def pov_error(output: str, pov_path: str, returncode: int) -> RenderError:
    """Translate POV-Ray's output after a failure into a RenderError.

    The first ``Parse Error`` with a location wins (then a ``Possible Parse Error``, then the
    3.6-style ``File: … Line: …`` form, then a ``Fatal error``); the message shows the
    offending line of the .pov file."""
    lines = _joined_lines(output)
    base = os.path.dirname(os.path.abspath(pov_path))
    found = [m for m in map(_POV_LOC.match, lines) if m and "Warning" not in m["kind"]]
    found.sort(key=lambda m: m["kind"] != "Parse Error")
    if found:
        m = found[0]
        what = "cannot parse" if "Parse" in m["kind"] else "failed at"
        return _located("POV-Ray", what, os.path.join(base, m["file"]), int(m["line"]), m["msg"])
    for i, text in enumerate(lines):
        old = _POV_LOC_36.match(text)
        msg = old and next((k for k in map(_POV_MSG.match, lines[i + 1:]) if k), None)
        if old and msg:
            return _located("POV-Ray", "cannot parse", os.path.join(base, old["file"]),
                            int(old["line"]), msg["msg"])
    fatal = [m for m in map(_POV_MSG.match, lines) if m]
    if fatal:
        return RenderError(f"POV-Ray failed: {fatal[0]['msg']}")
    if returncode < 0:
        return RenderError(f"POV-Ray was killed by signal {-returncode}")
    tail = "\n".join(t for t in lines if t.strip())[-600:]
    return RenderError(f"POV-Ray failed (exit status {returncode}):\n{tail}")


def povray_command(exe: str, pov_name: str, out_path: str, size: tuple[int, int], quality: int,
                   antialias: float, threads: int) -> list[str]:
    """The povray command line: no display, PNG, no jitter (renders are reproducible), the
    statistics/render/debug streams off (errors, warnings and progress stay on)."""
    w, h = size
    aa = ["-A"] if antialias <= 0 else [f"+A{antialias:g}", "-J"]
    cmd = [exe, f"+I{pov_name}", f"+O{out_path}", f"+W{w}", f"+H{h}", f"+Q{quality}", *aa,
           "+FN", "-D", f"+WT{threads}", "-GS", "-GR", "-GD"]
    if os.path.isdir(POV_INCLUDE):
        cmd.append(f"+L{POV_INCLUDE}")
    return cmd


def render_pov(pov_path: str, png_path: str, *, size: tuple[int, int] = (640, 480),
               quality: int = 9, antialias: float = 0.3, threads: int | None = None,
               quiet: bool = False, timeout: float | None = None,
               finish_early: bool = False) -> None:
    """Render a .pov file to a PNG with POV-Ray.

    Parameters
    ----------
    pov_path, png_path : str
        Input scene and output image.  POV-Ray runs in the scene's folder, so image maps and
        density files written beside it are found (POV-Ray's default I/O restrictions allow
        reading the current folder).
    size : (int, int)
        Width and height in pixels.
    quality : int
        POV-Ray quality 0..11.
    antialias : float
        Antialiasing threshold (method 1, no jitter); 0 turns antialiasing off.
    threads : int, optional
        Render threads; default ``os.cpu_count()``.
    quiet : bool
        No progress bar.
    timeout : float, optional
        Seconds before POV-Ray is killed.
    finish_early : bool
        Return as soon as POV-Ray has written a complete PNG (its last chunk, IEND, is on
        disk), stopping it instead of waiting the ~0.3 s it takes to print its statistics and
        shut down (procc watch's previews).

    Raises
    ------
    RenderError
        POV-Ray is missing, fails (its error translated, with the offending .pov line) or times
        out.  ``png_path`` is replaced only by a complete image; a failure leaves it untouched.
    """
    exe = find_povray()
    if exe is None:
        raise RenderError("povray is not installed", hint=POV_HINT)
    w, h = _check_size(size)
    if not (isinstance(quality, int) and 0 <= quality <= 11):
        raise RenderError(f"the POV-Ray quality must be an integer 0..11, got {quality!r}")
    if not (math.isfinite(antialias) and antialias >= 0):
        raise RenderError(f"the antialias threshold must be >= 0, got {antialias!r}")
    threads = (os.cpu_count() or 1) if threads is None else threads
    if not (isinstance(threads, int) and threads >= 1):
        raise RenderError(f"the number of render threads must be >= 1, got {threads!r}")
    pov = os.path.abspath(pov_path)
    if not os.path.isfile(pov):
        raise RenderError(f"cannot render {pov_path}: no such file")
    with atomic_path(png_path) as tmp:
        cmd = povray_command(exe, os.path.basename(pov), tmp, (w, h), quality, antialias,
                             threads)
        try:
            done = (lambda: _png_complete(tmp)) if finish_early else None
            rc, output = _run_with_progress(cmd, os.path.dirname(pov), w * h, quiet, timeout,
                                            done)
            if rc != 0:
                raise pov_error(output, pov, rc)
            _finish(tmp, "POV-Ray")
        except _Timeout:
            raise RenderError(f"POV-Ray did not finish within {timeout:g} s",
                              hint="lower the size or quality, or raise the timeout") from None
        finally:
            _remove(os.path.splitext(tmp)[0] + ".pov-state")   # left when povray is killed


def _png_complete(path: str) -> bool:
    """Whether the file at ``path`` ends with a PNG's IEND chunk (a PNG written to the end)."""
    try:
        with open(path, "rb") as fh:
            fh.seek(-12, os.SEEK_END)
            return fh.read() == _PNG_END
    except OSError:                 # not there yet, or shorter than 12 bytes
        return False


def _run_with_progress(cmd: list[str], cwd: str, pixels: int, quiet: bool,
                       timeout: float | None, done: Callable[[], bool] | None = None
                       ) -> tuple[int, str]:
    """Run POV-Ray, feeding its ``Rendered N of M pixels`` lines to a 'render' progress bar."""
    if quiet:
        return _run(cmd, cwd, timeout, done=done)
    with Progress("render", pixels) as bar:
        tail = [""]

        def feed(text: str) -> None:
            tail[0] = (tail[0] + text)[-200:]
            hits = _PROGRESS.findall(tail[0])
            if hits:
                done, total = hits[-1]
                bar.total = max(float(total), 1.0)
                bar.update(float(done))

        return _run(cmd, cwd, timeout, feed, done=done)


# ---------------------------------------------------------------------------------------------
# OpenSCAD.


def scad_camera_args(camera: ir.Camera | None, size: tuple[int, int]) -> list[str]:
    """OpenSCAD ``--camera``/``--projection`` arguments for a procc camera.

    procc's y-up left-handed space maps to OpenSCAD's z-up right-handed space by
    ``(x, y, z) -> (x, z, y)`` (eye and centre).  OpenSCAD 2021.01 has a fixed vertical field of
    view (22.5°), so the eye is moved along the view line until the look_at plane is framed as
    procc's horizontal ``angle`` frames it at the image's aspect ratio.  ``None``: view all."""
    if camera is None:
        return ["--viewall", "--autocenter"]
    w, h = size
    eye = [camera.location[0], camera.location[2], camera.location[1]]
    center = [camera.look_at[0], camera.look_at[2], camera.look_at[1]]
    half = math.tan(math.radians(camera.angle) / 2.0) / (w / h)     # vertical half-extent / dist
    k = half / math.tan(math.radians(SCAD_FOV) / 2.0)
    eye = [c + k * (e - c) for e, c in zip(eye, center)]
    nums = ",".join(f"{v:.10g}" for v in (*eye, *center))
    return [f"--camera={nums}", "--projection=" + ("o" if camera.orthographic else "p")]


def scad_error(output: str, scad_path: str, returncode: int) -> RenderError | None:
    """The first ERROR (else WARNING, fatal with --hardwarnings) in OpenSCAD's output, or
    None when there is neither and the exit status is 0."""
    base = os.path.dirname(os.path.abspath(scad_path))
    hits = [m for m in map(_SCAD_MSG.match, output.replace("\r", "\n").split("\n")) if m]
    hits.sort(key=lambda m: m["kind"] != "ERROR")
    if hits:
        m = hits[0]
        msg = m["msg"] + (f": {m['tail']}" if m["tail"] else "")
        what = "error at" if m["kind"] == "ERROR" else "warning (fatal with --hardwarnings) at"
        if m["file"]:
            return _located("OpenSCAD", what, os.path.join(base, m["file"]), int(m["line"]), msg)
        return RenderError(f"OpenSCAD {m['kind'].lower()}: {msg}")
    if returncode == 0:
        return None
    tail = "\n".join(t for t in output.splitlines() if t.strip())[-600:]
    return RenderError(f"OpenSCAD failed (exit status {returncode}):\n{tail}")


def render_scad(scad_path: str, png_path: str, *, size: tuple[int, int] = (640, 480),
                camera: ir.Camera | None = None, quiet: bool = False,
                timeout: float | None = None) -> None:
    """Render a .scad file to a PNG with OpenSCAD's preview renderer (no ``--render``).

    Runs ``xvfb-run -a openscad --hardwarnings -o <tmp>.png --imgsize=W,H <camera>
    --colorscheme=Tomorrow <file>`` (without xvfb-run when a ``DISPLAY`` is set and xvfb-run is
    missing).  A WARNING is treated as fatal, as ``--hardwarnings`` asks, even where OpenSCAD
    2021.01 itself carries on.  ``quiet`` is accepted for symmetry: OpenSCAD reports no progress.

    Raises
    ------
    RenderError
        OpenSCAD or xvfb-run is missing, an ERROR/WARNING (with the offending line), a failure
        or a timeout; ``png_path`` is replaced only by a complete image.
    """
    exe = find_openscad()
    if exe is None:
        raise RenderError("openscad is not installed", hint=SCAD_HINT)
    xvfb = find_xvfb_run()
    if xvfb is None and not os.environ.get("DISPLAY"):
        raise RenderError("xvfb-run is not installed (OpenSCAD needs a display to render PNGs)",
                          hint=XVFB_HINT)
    w, h = _check_size(size)
    scad = os.path.abspath(scad_path)
    if not os.path.isfile(scad):
        raise RenderError(f"cannot render {scad_path}: no such file")
    with atomic_path(png_path) as tmp:
        cmd = ([xvfb, "-a", "-s", _XVFB_SCREEN] if xvfb else []) + [
            exe, "--hardwarnings", "-o", tmp, f"--imgsize={w},{h}",
            *scad_camera_args(camera, (w, h)), "--colorscheme=Tomorrow", os.path.basename(scad)]
        try:
            rc, output = _run(cmd, os.path.dirname(scad), timeout, children=xvfb is not None)
            err = scad_error(output, scad, rc)
            if err is not None:
                raise err
            _finish(tmp, "OpenSCAD")
        except _Timeout:
            raise RenderError(f"OpenSCAD did not finish within {timeout:g} s",
                              hint="simplify the model or raise the timeout") from None
