"""Animations: a scene with ``frames N`` built and written frame by frame.

A scene is an animation when its scene block says ``frames N`` (N > 1) or the command line
gives ``--frames N``.  Each frame is a build of the same program with ``Options.frame`` set
(the names ``frame`` and ``time`` in every expression); the simulations keep their state from
one frame to the next in the run's ``Options.session``, so a particle system runs once for
the whole animation.  Outputs:

* a file name with a printf pattern, ``frames/f%04d.png`` (or ``.pov``, ``.stl`` …): one file
  per frame, with a manifest beside them (``.procc-frames.json``) that records, per frame,
  the key of everything its output depends on (sources, options, frame).  A frame whose file
  is there with the same key is not built again: an interrupted render resumes, a changed
  scene re-renders.
* ``anim.gif``, ``anim.mp4``, ``anim.webm``: the frames are rendered to PNGs in a folder beside
  the video (``anim.mp4.frames/``, with its own manifest, so a video resumes too) and put
  together by :mod:`procc.video` when all are there.

Frames are installed one by one (each frame's outputs all or nothing); a video only when all
its frames are done.  Memory: one frame's scene at a time.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import re
from dataclasses import dataclass
from typing import Any, Callable, Iterator, Sequence

from procc import files, formats, progress
from procc.errors import ProcError
from procc.settings import Options

VIDEO_EXTENSIONS = ("gif", "mp4", "webm")
MANIFEST = ".procc-frames.json"
_PATTERN = re.compile(r"%(0?[1-9]?)d")
_ANY_PERCENT = re.compile(r"%(?!%)")


def is_video(path: str) -> bool:
    return formats.extension(path) in VIDEO_EXTENSIONS


def is_pattern(path: str) -> bool:
    """``f%04d.png``: exactly one ``%d`` (``%%`` is a literal percent sign)."""
    return len(_PATTERN.findall(path.replace("%%", ""))) >= 1


def check_pattern(path: str) -> None:
    text = path.replace("%%", "")
    found = _PATTERN.findall(text)
    others = len(_ANY_PERCENT.findall(text)) - len(found)
    if len(found) != 1 or others:
        raise ProcError(f"bad frame pattern {path!r}: use one %d, like frames/f%04d.png",
                        hint="write a literal percent sign as %%")


def frame_path(pattern: str, k: int) -> str:
    return pattern % k


@dataclass(frozen=True)
class Frames:
    """Which frames to make: ``first`` to ``last`` inclusive, of an animation of ``count``."""

    count: int
    fps: float
    first: int = 0
    last: int | None = None

    @property
    def numbers(self) -> range:
        last = self.count - 1 if self.last is None else min(self.last, self.count - 1)
        return range(self.first, last + 1)


def parse_range(text: str) -> tuple[int | None, int, int | None]:
    """``--frames`` as ``N`` (count, None, None) or ``A..B`` (None, A, B)."""
    m = re.fullmatch(r"\s*(\d+)\s*", text)
    if m:
        n = int(m.group(1))
        if n < 1:
            raise ValueError("--frames needs at least 1 frame")
        return n, 0, None
    m = re.fullmatch(r"\s*(\d+)\s*\.\.\s*(\d+)\s*", text)
    if not m:
        raise ValueError(f"--frames takes a count (48) or a range of frames (10..20), "
                         f"not {text!r}")
    a, b = int(m.group(1)), int(m.group(2))
    if b < a:
        raise ValueError(f"--frames {a}..{b}: the last frame is before the first")
    return None, a, b


# ---- keys and the manifest --------------------------------------------------------------------

def scene_key(sources: dict[str, str], options: Options, extra: Sequence[Any] = ()) -> str:
    """A digest of everything a frame's output depends on but the frame number: the program's
    sources, the options that change the output and ``extra`` (renderer, output format)."""
    from procc import __version__
    h = hashlib.sha256(f"procc {__version__}\n".encode())
    for path in sorted(sources):
        h.update(f"{path}\n{len(sources[path])}\n".encode())
        h.update(sources[path].encode("utf-8", "surrogatepass"))
    fields = {f.name: getattr(options, f.name) for f in dataclasses.fields(options)
              if f.name not in ("frame", "session", "progress", "check_only", "max_seconds")}
    h.update(repr(sorted((k, repr(v)) for k, v in fields.items())).encode())
    h.update(repr(list(extra)).encode())
    return h.hexdigest()


class Manifest:
    """``.procc-frames.json`` in a folder of frames: for each frame file of the folder, the key
    of what it was made from."""

    def __init__(self, folder: str) -> None:
        self.folder = folder or "."
        self.path = os.path.join(self.folder, MANIFEST)
        self.entries: dict[str, str] = {}
        try:
            with open(self.path, encoding="utf-8") as f:
                data = json.load(f)
            if isinstance(data, dict) and isinstance(data.get("files"), dict):
                self.entries = {str(k): str(v) for k, v in data["files"].items()}
        except (OSError, ValueError):
            self.entries = {}

    def done(self, path: str, key: str) -> bool:
        return self.entries.get(os.path.basename(path)) == key and os.path.isfile(path)

    def record(self, path: str, key: str) -> None:
        self.entries[os.path.basename(path)] = key
        data = json.dumps({"procc": "frames", "files": self.entries}, indent=1, sort_keys=True)
        files.write_bytes(self.path, data.encode())


# ---- the frame loop ---------------------------------------------------------------------------

#: write_frame(options of the frame, {output pattern: path of this frame}) -> the paths it
#: has not written yet (handed to a render farm), or None when it wrote them all
FrameWriter = Callable[[Options, dict[str, str]], "set[str] | None"]
#: finish() -> the deferred paths, each as soon as it is written
Finisher = Callable[[], Iterator[str]]


def _manifest(manifests: dict[str, Manifest], path: str) -> Manifest:
    return manifests[os.path.dirname(os.path.abspath(path))]


def run(outputs: Sequence[str], options: Options, frames: Frames,
        sources: dict[str, str], write_frame: FrameWriter, extra: Sequence[Any] = (),
        finish: Finisher | None = None) -> list[str]:
    """Make ``frames`` for ``outputs`` (patterns and videos), skipping the frames the manifests
    say are done; then assemble the videos.  Returns the files written or kept.  Paths that
    ``write_frame`` defers (renders sent to a cluster) are recorded in the manifests as
    ``finish()`` yields them, after every frame has been built."""
    from procc import video
    for out in outputs:
        if is_video(out):
            continue
        check_pattern(out)
    per_frame: dict[str, str] = {}       # output -> pattern of its frames
    videos = [out for out in outputs if is_video(out)]
    for out in outputs:                  # the videos of a run share one folder of frames
        per_frame[out] = (os.path.join(videos[0] + ".frames", "frame%05d.png") if is_video(out)
                          else out)
    folders = {os.path.dirname(os.path.abspath(p)) for p in per_frame.values()}
    for folder in folders:
        os.makedirs(folder, exist_ok=True)
    manifests = {folder: Manifest(folder) for folder in folders}
    key = scene_key(sources, options, extra)
    session: dict[str, Any] = {}
    pending: dict[str, str] = {}         # deferred path -> its key
    written: list[str] = []
    numbers = frames.numbers
    with progress.Progress(f"frames 0/{len(numbers)}", max(len(numbers), 1)) as bar:
        for i, k in enumerate(numbers):
            paths = {pat: frame_path(pat, k) for pat in dict.fromkeys(per_frame.values())}
            todo = {out: p for out, p in paths.items()
                    if not _manifest(manifests, p).done(p, f"{key}:{k}")}
            if todo:
                opts = dataclasses.replace(options, frame=k, frames=frames.count,
                                           fps=frames.fps, session=session)
                with progress.pieces():
                    later = write_frame(opts, todo) or set()
                for p in todo.values():
                    if p in later:
                        pending[p] = f"{key}:{k}"
                    else:
                        _manifest(manifests, p).record(p, f"{key}:{k}")
            written.extend(paths.values())
            bar.label = f"frames {i + 1}/{len(numbers)}"
            bar.update(i + 1)
    if pending and finish is not None:
        for p in finish():
            _manifest(manifests, p).record(p, pending.pop(p))
    if pending:
        raise ProcError(f"{len(pending)} frames were not written")
    for out, pat in per_frame.items():
        if is_video(out):
            video.assemble([frame_path(pat, k) for k in numbers], frames.fps, out)
            written.append(out)
    return written
