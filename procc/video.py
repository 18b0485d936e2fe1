"""Animations: a sequence of rendered frames (PNG images) made into an animated GIF, an MP4
(H.264) or a WebM (VP9) file.

One table, :data:`VIDEO_FORMATS`, says what makes each format: the GIF is written by Pillow
(one adaptive palette shared by every frame, each frame dithered to it), the videos by Debian's
``ffmpeg`` program, run like POV-Ray (no shell; killed with procc; its error, not a traceback,
reported).  Every target is written atomically (:func:`procc.files.atomic_path`): a failed or
interrupted run leaves no half-written file, and an old file untouched.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Iterator, Sequence, Union

from procc.errors import BackendError, RenderError, check_time
from procc.files import atomic_path

if TYPE_CHECKING:
    from PIL import Image as PILImage

Frame = Union[bytes, os.PathLike, str]

FFMPEG_HINT = "install it with: apt-get install -y ffmpeg (or run scripts/setup)"
GIF_MAX_FPS = 50             # GIF delays are in 1/100 s, and browsers slow delays under 2/100 s
MAX_FPS = 1000.0
_PALETTE_SAMPLE = 4_000_000  # pixels of all frames together that choose the GIF palette
_ERROR_LINES = 6             # last lines of ffmpeg's output quoted in an error


@dataclass(frozen=True)
class VideoFormat:
    """One animation format.  ``tool`` makes it: "Pillow", or "ffmpeg" with ``muxer``
    (``-f``), ``codec`` (what ffprobe names the stream's codec) and ``encode`` (the encoder's
    options); ``even``: the encoder needs an even width and height (the frames are then padded
    by one pixel, a copy of their last column or row)."""

    suffix: str
    what: str
    tool: str
    codec: str
    muxer: str | None = None
    encode: tuple[str, ...] = ()
    even: bool = False


# The pixels are converted to Y'CbCr with the BT.709 matrix and the stream is tagged so, which
# players and ffmpeg's decoder honour; BT.601 untagged (ffmpeg's default) shifts the colours
# in most browsers.
_BT709 = ("-colorspace", "bt709", "-color_primaries", "bt709", "-color_trc", "bt709")

VIDEO_FORMATS: dict[str, VideoFormat] = {f.suffix: f for f in (
    VideoFormat(".gif", "animated GIF (256 colours, dithered)", "Pillow", "gif"),
    VideoFormat(".mp4", "MP4 video (H.264, yuv420p)", "ffmpeg", "h264", "mp4",
                ("-c:v", "libx264", "-preset", "medium", "-crf", "18", *_BT709,
                 "-movflags", "+faststart"), even=True),
    VideoFormat(".webm", "WebM video (VP9, yuv420p)", "ffmpeg", "vp9", "webm",
                ("-c:v", "libvpx-vp9", "-crf", "30", "-b:v", "0", "-deadline", "good",
                 "-cpu-used", "2", "-row-mt", "1", *_BT709)),
)}


def video_format(target: str | os.PathLike) -> VideoFormat:
    """The format that ``target``'s suffix names (upper or lower case), or a BackendError."""
    suffix = os.path.splitext(os.fspath(target))[1].lower()
    fmt = VIDEO_FORMATS.get(suffix)
    if fmt is None:
        known = " ".join(VIDEO_FORMATS)
        raise BackendError(f"cannot write {os.fspath(target)} as an animation: "
                           f"the formats are {known}")
    return fmt


def ffmpeg_path() -> str | None:
    """The path of the ``ffmpeg`` executable, or None when it is not installed."""
    return shutil.which("ffmpeg")


def gif_durations(count: int, fps: float) -> list[int]:
    """The delays of ``count`` GIF frames in ms: multiples of 10 ms (the GIF's unit), each
    within 10 ms of 1000/fps and the sum of the first k within 5 ms of k*1000/fps, so that a
    long GIF keeps time (24 fps: 40, 40, 50, 40, 40, 40, 50 …, 1000 ms a second)."""
    ticks = [round(k * 100 / fps) for k in range(count + 1)]   # start of frame k in 1/100 s
    return [10 * (b - a) for a, b in zip(ticks, ticks[1:])]


# ---------------------------------------------------------------------------------------------
# The frames.


def _name(frame: Frame, index: int, count: int) -> str:
    where = "" if isinstance(frame, bytes) else f" ({os.fspath(frame)})"
    return f"frame {index + 1} of {count}{where}"


def _open(frame: Frame, index: int, count: int) -> "PILImage.Image":
    """The frame as a (lazily loaded) Pillow image; a BackendError if it is not an image."""
    import io

    from PIL import Image, UnidentifiedImageError
    try:
        if isinstance(frame, bytes):
            return Image.open(io.BytesIO(frame))
        return Image.open(os.fspath(frame))
    except (UnidentifiedImageError, OSError, ValueError) as err:
        reason = "it is not an image" if isinstance(err, UnidentifiedImageError) else \
            (getattr(err, "strerror", None) or str(err))
        raise BackendError(f"cannot read {_name(frame, index, count)}: {reason}") from None


def _load(im: "PILImage.Image", frame: Frame, index: int, count: int) -> "PILImage.Image":
    """The frame's pixels as RGB (an alpha channel is dropped, as ffmpeg drops it)."""
    try:
        im.load()
        return im if im.mode == "RGB" else im.convert("RGB")
    except (OSError, ValueError, SyntaxError) as err:     # a truncated or corrupt file
        raise BackendError(f"cannot read {_name(frame, index, count)}: {err}") from None


def _check_frames(frames: Sequence[Frame], fps: float) -> tuple[int, int]:
    """Check the arguments; the frames' common size (read from their headers)."""
    if not frames:
        raise BackendError("an animation needs at least one frame")
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not math.isfinite(fps) \
            or not 0 < fps <= MAX_FPS:
        raise BackendError(f"the frame rate must be a number above 0 and at most "
                           f"{MAX_FPS:g} frames per second, got {fps!r}")
    size = None
    for i, frame in enumerate(frames):
        if not isinstance(frame, (bytes, str, os.PathLike)):
            raise BackendError(f"frame {i + 1} of {len(frames)} is not PNG bytes or a path "
                               f"(got {type(frame).__name__})")
        with _open(frame, i, len(frames)) as im:
            if size is None:
                size = im.size
            elif im.size != size:
                raise BackendError(
                    f"{_name(frame, i, len(frames))} is {im.size[0]}x{im.size[1]} pixels but "
                    f"frame 1 is {size[0]}x{size[1]}: every frame of an animation must have "
                    f"the same size")
    assert size is not None
    return size


# ---------------------------------------------------------------------------------------------
# GIF, with Pillow.


def _palette(frames: Sequence[Frame], size: tuple[int, int]) -> "PILImage.Image":
    """One adaptive palette of up to 256 colours for every frame (no flicker between frames' own
    palettes), chosen (Pillow's maximum coverage) from a mosaic of all the frames, each sampled
    (nearest pixels: no colour is blurred away) to at most its share of ``_PALETTE_SAMPLE``
    pixels."""
    from PIL import Image
    n = len(frames)
    w, h = size
    scale = min(1.0, math.sqrt(_PALETTE_SAMPLE / n / (w * h)))
    sw, sh = max(1, round(w * scale)), max(1, round(h * scale))
    columns = max(1, min(n, round(math.sqrt(n * sh / sw))))
    rows = -(-n // columns)
    mosaic = Image.new("RGB", (columns * sw, rows * sh))
    for i, frame in enumerate(frames):
        check_time()
        with _open(frame, i, n) as im:
            rgb = _load(im, frame, i, n)
            if (sw, sh) != size:
                rgb = rgb.resize((sw, sh), Image.Resampling.NEAREST)
            mosaic.paste(rgb, ((i % columns) * sw, (i // columns) * sh))
    # the empty cells of the last row repeat frame 1, so they add no black to the palette
    for cell in range(n, rows * columns):
        mosaic.paste(mosaic.crop((0, 0, sw, sh)), ((cell % columns) * sw, (cell // columns) * sh))
    chosen = mosaic.quantize(colors=256, method=Image.Quantize.MAXCOVERAGE,
                             dither=Image.Dither.NONE)
    # only the distinct colours used: no padding, no duplicates (a palette with duplicates
    # makes Pillow's GIF writer slow), and a free entry for its transparent delta frames
    flat = chosen.getpalette() or []
    used = sorted(index for _, index in chosen.getcolors(256) or [])
    colours = dict.fromkeys(tuple(flat[3 * i:3 * i + 3]) for i in used)
    palette = Image.new("P", (1, 1))
    palette.putpalette([c for colour in colours for c in colour])
    return palette


def _check_gif_fps(fps: float) -> None:
    if fps > GIF_MAX_FPS:
        raise BackendError(f"a GIF plays at most {GIF_MAX_FPS} frames per second, got "
                           f"{fps:g}", hint="lower the frame rate, or write .mp4 or .webm")


def _write_gif(frames: Sequence[Frame], fps: float, size: tuple[int, int], tmp: str,
               loop: bool) -> None:
    from PIL import Image
    palette = _palette(frames, size)
    n = len(frames)

    def dithered() -> Iterator["PILImage.Image"]:
        for i in range(n):
            check_time()
            with _open(frames[i], i, n) as im:
                rgb = _load(im, frames[i], i, n)
            yield rgb.quantize(palette=palette, dither=Image.Dither.FLOYDSTEINBERG)

    frames_p = dithered()
    first = next(frames_p)
    # the shared palette is the global colour table (no local tables), and "optimize" lets
    # Pillow write a frame as the pixels that changed, the rest transparent
    options: dict[str, object] = {"duration": gif_durations(n, fps), "disposal": 1,
                                  "palette": palette.getpalette(), "optimize": True}
    if loop:
        options["loop"] = 0                 # the NETSCAPE extension: repeat forever
    first.save(tmp, format="GIF", save_all=True, append_images=frames_p, **options)


# ---------------------------------------------------------------------------------------------
# MP4 and WebM, with ffmpeg.


def _stage_frames(frames: Sequence[Frame], folder: str) -> None:
    """Put the frames in ``folder`` as ``000000.png`` …: a PNG file is linked, PNG bytes
    written, any other image converted."""
    n = len(frames)
    for i, frame in enumerate(frames):
        check_time()
        dest = os.path.join(folder, f"{i:06d}.png")
        with _open(frame, i, n) as im:
            png = im.format == "PNG"
            if not png:
                _load(im, frame, i, n).save(dest, format="PNG", compress_level=1)
                continue
        if isinstance(frame, bytes):
            with open(dest, "wb") as f:
                f.write(frame)
        else:
            os.symlink(os.path.abspath(os.fspath(frame)), dest)


def ffmpeg_command(exe: str, fmt: VideoFormat, fps: float, size: tuple[int, int],
                   out: str) -> list[str]:
    """The ffmpeg command that encodes ``000000.png`` … (in its working folder) to ``out``."""
    rate = Fraction(fps).limit_denominator(1001)     # 29.97 -> 2997/100, 30000/1001 exact
    w, h = size
    filters = []
    if fmt.even and (w % 2 or h % 2):
        ew, eh = w + w % 2, h + h % 2
        filters += [f"pad={ew}:{eh}:0:0",
                    f"fillborders=left=0:right={ew - w}:top=0:bottom={eh - h}:mode=smear"]
    filters += ["scale=out_color_matrix=bt709:out_range=tv:flags=accurate_rnd+full_chroma_int",
                "format=yuv420p", "setsar=1"]
    return [exe, "-nostdin", "-hide_banner", "-loglevel", "error", "-y",
            "-f", "image2", "-framerate", str(rate), "-start_number", "0", "-i", "%06d.png",
            "-vf", ",".join(filters), "-an", "-map_metadata", "-1", *fmt.encode,
            "-fflags", "+bitexact",             # no random ids: equal frames, equal files
            "-r", str(rate), "-f", fmt.muxer or "", out]


def _ffmpeg_error(fmt: VideoFormat, rc: int, output: str) -> RenderError:
    lines = [ln.strip() for ln in output.splitlines() if ln.strip()]
    tail = "\n  ".join(lines[-_ERROR_LINES:])
    how = f"exit status {rc}" if rc > 0 else f"signal {-rc}"
    text = f"ffmpeg failed writing the {fmt.suffix} ({how})"
    return RenderError(text + (f":\n  {tail}" if tail else ""))


def _write_ffmpeg(frames: Sequence[Frame], fps: float, size: tuple[int, int], tmp: str,
                  fmt: VideoFormat, exe: str, timeout: float | None) -> None:
    from procc.renderers import _run, _Timeout
    # the frames go to a private folder beside the target, named as procc.files names its
    # staging folders, so that a run killed outright leaves one that the next run sweeps
    folder = tempfile.mkdtemp(prefix=f".procc-{os.getpid()}-", dir=os.path.dirname(tmp))
    try:
        _stage_frames(frames, folder)
        cmd = ffmpeg_command(exe, fmt, fps, size, tmp)
        try:
            rc, output = _run(cmd, folder, timeout)
        except _Timeout:
            raise RenderError(f"ffmpeg did not finish writing the {fmt.suffix} within "
                              f"{timeout:g} s") from None
        if rc != 0:
            raise _ffmpeg_error(fmt, rc, output)
        if os.path.getsize(tmp) == 0:
            raise RenderError(f"ffmpeg finished but wrote no {fmt.suffix}")
    finally:
        shutil.rmtree(folder, ignore_errors=True)


# ---------------------------------------------------------------------------------------------


def assemble(frames: Sequence[Frame], fps: float, target: str | os.PathLike, *,
             loop: bool = True, timeout: float | None = None) -> None:
    """Make the frames an animation at ``target``, whose suffix names the format (see
    :data:`VIDEO_FORMATS`).

    Parameters
    ----------
    frames : sequence of bytes or paths
        The frames in order, all of one size: PNG bytes or image files (PNG; another format
        Pillow reads is converted).  An alpha channel is dropped.  A GIF stores a frame
        equal to the one before as a longer delay of that one.
    fps : float
        Frames per second (at most 50 for a GIF).
    target : path
        ``.gif``, ``.mp4`` or ``.webm``; missing folders are created.
    loop : bool
        A GIF repeats forever (True) or plays once.  A video file has no such flag: looping
        is the player's choice.
    timeout : float, optional
        Seconds before ffmpeg is stopped.

    Raises
    ------
    BackendError
        Bad arguments: no frames, frames that are not images or differ in size, a frame rate
        out of range, an unknown suffix; or the target cannot be written.
    RenderError
        ffmpeg is missing, fails (its last lines of output quoted) or times out.  In every
        case the target is replaced only by a complete file; a failure leaves it untouched.
    """
    fmt = video_format(target)
    exe = None
    if fmt.tool == "ffmpeg":
        exe = ffmpeg_path()
        if exe is None:
            raise RenderError(f"writing {fmt.suffix} needs ffmpeg, which is not installed",
                              hint=FFMPEG_HINT)
    frames = list(frames)
    size = _check_frames(frames, fps)
    if fmt.tool == "Pillow":
        _check_gif_fps(fps)
    with atomic_path(os.fspath(target)) as tmp:
        if exe is None:
            _write_gif(frames, fps, size, tmp, loop)
        else:
            _write_ffmpeg(frames, fps, size, tmp, fmt, exe, timeout)


__all__ = ["VIDEO_FORMATS", "VideoFormat", "assemble", "ffmpeg_path", "ffmpeg_command",
           "gif_durations", "video_format"]
