"""procc.video: frames made into an animated GIF (Pillow), MP4 and WebM (ffmpeg), read back
and compared with the frames they were made of."""

from __future__ import annotations

import io
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from procc.errors import BackendError, RenderError
from procc.video import VIDEO_FORMATS, assemble, ffmpeg_command, ffmpeg_path, gif_durations

ROOT = Path(__file__).resolve().parent.parent
needs_ffmpeg = pytest.mark.skipif(shutil.which("ffmpeg") is None or
                                  shutil.which("ffprobe") is None,
                                  reason="ffmpeg not installed (scripts/setup installs it)")

BLUE = (30, 60, 200)
WHITE = (255, 255, 255)
SIDE = 12                      # the square's side in pixels
COUNT = 24


def square_at(k: int) -> tuple[int, int]:
    """The top-left corner of the square in frame k: it moves 2 px right and 1 px down."""
    return 2 + 2 * k, 4 + k


def frame_array(k: int, size: tuple[int, int] = (64, 48)) -> np.ndarray:
    w, h = size
    a = np.empty((h, w, 3), np.uint8)
    a[:] = BLUE
    x, y = square_at(k)
    a[y:y + SIDE, x:x + SIDE] = WHITE
    return a


def png(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(a).save(buf, format="PNG")
    return buf.getvalue()


def frames(count: int = COUNT, size: tuple[int, int] = (64, 48)) -> list[bytes]:
    return [png(frame_array(k, size)) for k in range(count)]


def white_box(a: np.ndarray) -> tuple[int, int, int, int]:
    """(x0, y0, x1, y1) of the whitish pixels (every channel above 180), x1/y1 exclusive."""
    ys, xs = np.nonzero(a.min(axis=2) > 180)
    return int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1


def mae(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a.astype(int) - b.astype(int)).mean())


def probe(path: Path) -> dict:
    out = subprocess.run(["ffprobe", "-v", "error", "-select_streams", "v:0", "-count_frames",
                          "-show_entries", "stream=codec_name,width,height,r_frame_rate,"
                          "nb_read_frames,pix_fmt,color_space:format=format_name",
                          "-of", "json", str(path)], capture_output=True, text=True, check=True)
    data = json.loads(out.stdout)
    return {**data["streams"][0], "format_name": data["format"]["format_name"]}


def decode(path: Path, width: int, height: int) -> np.ndarray:
    """Every frame of a video as RGB: an array (frames, height, width, 3)."""
    out = subprocess.run(["ffmpeg", "-v", "error", "-nostdin", "-i", str(path), "-f", "rawvideo",
                          "-pix_fmt", "rgb24", "-"], capture_output=True, check=True).stdout
    return np.frombuffer(out, np.uint8).reshape(-1, height, width, 3)


def top_level_boxes(path: Path) -> list[str]:
    """The types of an MP4's top-level boxes, in file order."""
    data, i, kinds = path.read_bytes(), 0, []
    while i + 8 <= len(data):
        size = int.from_bytes(data[i:i + 4], "big")
        kinds.append(data[i + 4:i + 8].decode("latin-1"))
        if size == 1:
            size = int.from_bytes(data[i + 8:i + 16], "big")
        assert size >= 8
        i += size
    return kinds


def leftovers(folder: Path, keep: set[str]) -> list[str]:
    return sorted(n for n in os.listdir(folder) if n not in keep)


# ---------------------------------------------------------------------------------------------
# The table and the timing of a GIF.


def test_formats_table() -> None:
    assert sorted(VIDEO_FORMATS) == [".gif", ".mp4", ".webm"]
    assert {s: (f.tool, f.codec) for s, f in VIDEO_FORMATS.items()} == {
        ".gif": ("Pillow", "gif"), ".mp4": ("ffmpeg", "h264"), ".webm": ("ffmpeg", "vp9")}
    assert [s for s, f in VIDEO_FORMATS.items() if f.even] == [".mp4"]


def test_gif_durations_keep_time() -> None:
    d24 = gif_durations(48, 24)
    assert d24[:8] == [40, 40, 40, 50, 40, 40, 40, 40]
    assert sum(d24[:24]) == 1000 and sum(d24) == 2000
    assert all(abs(d - 1000 / 24) <= 10 for d in d24)
    assert gif_durations(5, 10) == [100] * 5
    assert gif_durations(3, 50) == [20, 20, 20]
    assert gif_durations(4, 0.5) == [2000] * 4
    d30 = gif_durations(30, 30)
    assert set(d30) == {30, 40} and sum(d30) == 1000


# ---------------------------------------------------------------------------------------------
# GIF.


def test_gif_frames_timing_loop_and_pixels(tmp_path: Path) -> None:
    target = tmp_path / "anim.gif"
    assemble(frames(), 24, target)
    with Image.open(target) as im:
        assert im.format == "GIF"
        assert im.size == (64, 48)
        assert im.n_frames == COUNT
        assert im.info["loop"] == 0
        durations = []
        for k in range(COUNT):
            im.seek(k)
            durations.append(im.info["duration"])
            got = np.asarray(im.convert("RGB"))
            assert mae(got, frame_array(k)) < 1.0
            x, y = square_at(k)
            assert white_box(got) == (x, y, x + SIDE, y + SIDE)
            assert mae(got[y + 2:y + SIDE - 2, x + 2:x + SIDE - 2], np.array(WHITE)) <= 8
            assert mae(got[40:, :], np.array(BLUE)) <= 8
    assert durations == gif_durations(COUNT, 24)
    assert sum(durations) == 1000
    assert leftovers(tmp_path, {"anim.gif"}) == []


def test_gif_loop_false_plays_once(tmp_path: Path) -> None:
    target = tmp_path / "once.gif"
    assemble(frames(4), 10, target, loop=False)
    with Image.open(target) as im:
        assert im.n_frames == 4
        assert "loop" not in im.info
        assert im.info["duration"] == 100


def test_gif_merges_repeated_frames(tmp_path: Path) -> None:
    """A frame equal to the one before is not stored again: the one before is shown longer
    (Pillow's writer), so a GIF keeps time with fewer frames."""
    a, b = frames(2)
    target = tmp_path / "still.gif"
    assemble([a, a, a, b], 10, target)
    with Image.open(target) as im:
        assert im.n_frames == 2
        assert im.info["duration"] == 300
        im.seek(1)
        assert im.info["duration"] == 100
        assert white_box(np.asarray(im.convert("RGB"))) == (4, 5, 4 + SIDE, 5 + SIDE)


def test_gif_gradient_is_dithered_close(tmp_path: Path) -> None:
    """A smooth gradient (thousands of colours) through 256 colours: dithered, so the mean
    colour of every 8x8 block stays within a few levels of the source."""
    x = np.linspace(0, 255, 128)[None, :]
    y = np.linspace(0, 255, 96)[:, None]
    src = np.stack([x + 0 * y, y + 0 * x, (x + y) / 2], axis=2).astype(np.uint8)
    target = tmp_path / "grad.gif"
    assemble([png(src), png(src[:, ::-1].copy())], 5, target)
    with Image.open(target) as im:
        got = np.asarray(im.convert("RGB"))
    blocks = lambda a: a.reshape(12, 8, 16, 8, 3).astype(float).mean(axis=(1, 3))  # noqa: E731
    assert mae(got, src) < 12
    assert float(np.abs(blocks(got) - blocks(src)).mean()) < 2.5


def test_gif_refuses_more_than_50_fps(tmp_path: Path) -> None:
    target = tmp_path / "fast.gif"
    with pytest.raises(BackendError, match="a GIF plays at most 50 frames per second, got 60"):
        assemble(frames(3), 60, target)
    assert not target.exists() and leftovers(tmp_path, set()) == []


# ---------------------------------------------------------------------------------------------
# MP4 and WebM.


@needs_ffmpeg
@pytest.mark.parametrize("suffix,codec,tolerance", [(".mp4", "h264", 3.0),
                                                      (".webm", "vp9", 4.0)])
def test_video_probe_and_decoded_frames(tmp_path: Path, suffix: str, codec: str,
                                        tolerance: float) -> None:
    target = tmp_path / f"anim{suffix}"
    assemble(frames(), 24, target)
    info = probe(target)
    assert info["codec_name"] == codec
    assert (info["width"], info["height"]) == (64, 48)
    assert info["pix_fmt"] == "yuv420p"
    assert info["color_space"] == "bt709"
    assert info["r_frame_rate"] == "24/1"
    assert int(info["nb_read_frames"]) == COUNT
    assert ("mp4" if suffix == ".mp4" else "webm") in info["format_name"]
    video = decode(target, 64, 48)
    assert video.shape == (COUNT, 48, 64, 3)
    for k in range(COUNT):
        assert mae(video[k], frame_array(k)) < tolerance, k
        x, y = square_at(k)
        bx0, by0, bx1, by1 = white_box(video[k])
        assert abs(bx0 - x) <= 1 and abs(by0 - y) <= 1
        assert abs(bx1 - (x + SIDE)) <= 1 and abs(by1 - (y + SIDE)) <= 1
    assert leftovers(tmp_path, {target.name}) == []


@needs_ffmpeg
def test_mp4_is_faststart(tmp_path: Path) -> None:
    target = tmp_path / "fast.mp4"
    assemble(frames(6), 12, target)
    boxes = top_level_boxes(target)
    assert boxes[0] == "ftyp"
    assert boxes.index("moov") < boxes.index("mdat")


@needs_ffmpeg
def test_mp4_odd_size_is_padded_by_one_pixel(tmp_path: Path) -> None:
    target = tmp_path / "odd.mp4"
    assemble(frames(8, (65, 49)), 24, target)
    info = probe(target)
    assert (info["width"], info["height"]) == (66, 50)
    assert int(info["nb_read_frames"]) == 8
    video = decode(target, 66, 50)
    for k in range(8):
        assert mae(video[k, :49, :65], frame_array(k, (65, 49))) < 3.0
        # the added column and row repeat the last ones (no black edge)
        assert mae(video[k, :, 65], video[k, :, 64]) < 4.0
        assert mae(video[k, 49, :], video[k, 48, :]) < 4.0
        assert mae(video[k, 49:, 60:], np.array(BLUE)) < 6.0


@needs_ffmpeg
def test_webm_odd_size_is_kept(tmp_path: Path) -> None:
    target = tmp_path / "odd.webm"
    assemble(frames(4, (65, 49)), 24, target)
    info = probe(target)
    assert (info["width"], info["height"]) == (65, 49)
    video = decode(target, 65, 49)
    assert mae(video[3], frame_array(3, (65, 49))) < 4.0


@needs_ffmpeg
@pytest.mark.parametrize("fps,rate", [(29.97, "2997/100"), (30000 / 1001, "30000/1001"),
                                      (0.5, "1/2")])
def test_fractional_frame_rates(tmp_path: Path, fps: float, rate: str) -> None:
    target = tmp_path / "rate.mp4"
    assemble(frames(3), fps, target)
    info = probe(target)
    assert info["r_frame_rate"] == rate
    assert int(info["nb_read_frames"]) == 3


@needs_ffmpeg
def test_path_frames_and_other_image_formats(tmp_path: Path) -> None:
    """PNG files (linked), BMP files (converted) and PNG bytes make the same video."""
    data = frames(5)
    pngs, bmps = [], []
    for k, b in enumerate(data):
        p = tmp_path / f"f{k}.png"
        p.write_bytes(b)
        pngs.append(p)
        q = tmp_path / f"f{k}.bmp"
        Image.open(io.BytesIO(b)).save(q, format="BMP")
        bmps.append(str(q))
    out = tmp_path / "out"
    assemble(data, 10, out / "a.mp4")
    assemble(pngs, 10, out / "b.mp4")
    assemble(bmps, 10, out / "c.mp4")
    a = (out / "a.mp4").read_bytes()
    assert a == (out / "b.mp4").read_bytes() == (out / "c.mp4").read_bytes()
    assert all(p.read_bytes() == b for p, b in zip(pngs, data))    # sources untouched
    assert leftovers(out, {"a.mp4", "b.mp4", "c.mp4"}) == []


@needs_ffmpeg
@pytest.mark.parametrize("suffix", list(VIDEO_FORMATS))
def test_equal_frames_give_equal_files(tmp_path: Path, suffix: str) -> None:
    data = frames(6)
    assemble(data, 12, tmp_path / f"a{suffix}")
    assemble(data, 12, tmp_path / f"b{suffix}")
    assert (tmp_path / f"a{suffix}").read_bytes() == (tmp_path / f"b{suffix}").read_bytes()


@needs_ffmpeg
def test_replaces_an_old_file_and_keeps_its_mode(tmp_path: Path) -> None:
    target = tmp_path / "anim.webm"
    target.write_bytes(b"old")
    target.chmod(0o640)
    assemble(frames(3), 12, target)
    assert probe(target)["codec_name"] == "vp9"
    assert target.stat().st_mode & 0o777 == 0o640


def test_ffmpeg_command_pads_only_odd_mp4() -> None:
    even = ffmpeg_command("/usr/bin/ffmpeg", VIDEO_FORMATS[".mp4"], 24, (64, 48), "o.mp4")
    odd = ffmpeg_command("/usr/bin/ffmpeg", VIDEO_FORMATS[".mp4"], 24, (65, 48), "o.mp4")
    webm = ffmpeg_command("/usr/bin/ffmpeg", VIDEO_FORMATS[".webm"], 24, (65, 49), "o.webm")
    vf = lambda cmd: cmd[cmd.index("-vf") + 1]  # noqa: E731
    assert "pad" not in vf(even) and "pad" not in vf(webm)
    assert vf(odd).startswith("pad=66:48:0:0,fillborders=left=0:right=1:top=0:bottom=0:")
    assert even[:2] == ["/usr/bin/ffmpeg", "-nostdin"] and even[-1] == "o.mp4"
    assert ["-movflags", "+faststart"] == even[even.index("-movflags"):][:2]
    assert even[even.index("-framerate") + 1] == "24"
    assert webm[webm.index("-c:v") + 1] == "libvpx-vp9"


# ---------------------------------------------------------------------------------------------
# Errors: nothing written, an old file untouched.


def test_missing_ffmpeg_is_a_clear_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                         ) -> None:
    empty = tmp_path / "bin"
    empty.mkdir()
    monkeypatch.setenv("PATH", str(empty))
    assert ffmpeg_path() is None
    out = tmp_path / "out"
    out.mkdir()
    old = out / "old.mp4"
    old.write_bytes(b"old video")
    for target in (out / "new.mp4", old, out / "new.WEBM"):
        with pytest.raises(RenderError) as got:
            assemble(frames(3), 24, target)
        suffix = target.suffix.lower()
        assert got.value.message == f"writing {suffix} needs ffmpeg, which is not installed"
        assert got.value.hint == ("install it with: apt-get install -y ffmpeg "
                                  "(or run scripts/setup)")
    assert old.read_bytes() == b"old video"
    assert leftovers(out, {"old.mp4"}) == []
    assemble(frames(3), 24, out / "still.gif")          # a GIF needs no ffmpeg
    with Image.open(out / "still.gif") as im:
        assert im.n_frames == 3


@pytest.mark.parametrize("suffix", list(VIDEO_FORMATS))
def test_frames_of_different_sizes_are_refused(tmp_path: Path, suffix: str) -> None:
    target = tmp_path / f"anim{suffix}"
    target.write_bytes(b"old")
    data = frames(2) + [png(frame_array(2, (64, 50)))]
    with pytest.raises(BackendError) as got:
        assemble(data, 24, target)
    assert got.value.message == ("frame 3 of 3 is 64x50 pixels but frame 1 is 64x48: every "
                                 "frame of an animation must have the same size")
    assert target.read_bytes() == b"old"
    assert leftovers(tmp_path, {target.name}) == []


def test_frame_size_error_names_the_file(tmp_path: Path) -> None:
    small = tmp_path / "small.png"
    small.write_bytes(png(frame_array(0, (32, 24))))
    with pytest.raises(BackendError, match=r"frame 2 of 2 \(.*small\.png\) is 32x24 pixels"):
        assemble([frames(1)[0], small], 24, tmp_path / "a.gif")


@pytest.mark.parametrize("args,message", [
    (([], 24, "a.gif"), "an animation needs at least one frame"),
    ((None, 0, "a.gif"), "the frame rate must be a number above 0 and at most 1000 frames "
                         "per second, got 0"),
    ((None, float("nan"), "a.mp4"), "the frame rate must be a number above 0 and at most "
                                    "1000 frames per second, got nan"),
    ((None, 24, "a.avi"), "cannot write {dir}/a.avi as an animation: the formats are "
                          ".gif .mp4 .webm"),
    (([b"not an image"], 24, "a.gif"), "cannot read frame 1 of 1: it is not an image"),
    (([7], 24, "a.gif"), "frame 1 of 1 is not PNG bytes or a path (got int)"),
])
def test_bad_arguments(tmp_path: Path, args: tuple, message: str) -> None:
    data, fps, name = args
    with pytest.raises(BackendError) as got:
        assemble(frames(2) if data is None else data, fps, tmp_path / name)
    assert got.value.message == message.format(dir=tmp_path)
    assert leftovers(tmp_path, set()) == []


def test_missing_frame_file(tmp_path: Path) -> None:
    with pytest.raises(BackendError, match=r"cannot read frame 1 of 1 \(.*gone\.png\): "
                                           r"No such file or directory"):
        assemble([tmp_path / "gone.png"], 24, tmp_path / "a.gif")


def test_truncated_frame_for_gif(tmp_path: Path) -> None:
    data = frames(2)
    data[1] = data[1][:60]
    with pytest.raises(BackendError, match="cannot read frame 2 of 2: "):
        assemble(data, 24, tmp_path / "a.gif")
    assert leftovers(tmp_path, set()) == []


def test_target_in_new_folders_and_target_a_folder(tmp_path: Path) -> None:
    target = tmp_path / "a" / "b" / "anim.gif"
    assemble(frames(2), 24, target)
    assert target.is_file()
    (tmp_path / "dir.gif").mkdir()
    with pytest.raises(BackendError, match="cannot write .*dir.gif: it is a folder"):
        assemble(frames(2), 24, tmp_path / "dir.gif")


# ---------------------------------------------------------------------------------------------
# ffmpeg failing, hanging, and procc dying: a stand-in ffmpeg on PATH.


SLEEP = shutil.which("sleep") or "/bin/sleep"     # PATH holds only the stand-in


def fake_ffmpeg(folder: Path, body: str) -> Path:
    folder.mkdir(exist_ok=True)
    exe = folder / "ffmpeg"
    exe.write_text("#!/bin/sh\n" + body)
    exe.chmod(0o755)
    return folder


def test_ffmpeg_failure_quotes_its_last_lines(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                              ) -> None:
    # writes half a file to its output (the last argument), then fails
    body = ('for a; do out="$a"; done\nprintf partial > "$out"\n'
            'for i in 1 2 3 4 5 6 7 8; do echo "line $i" >&2; done\n'
            'echo "Error while opening encoder for output stream #0:0" >&2\nexit 1\n')
    monkeypatch.setenv("PATH", str(fake_ffmpeg(tmp_path / "bin", body)))
    out = tmp_path / "out"
    out.mkdir()
    target = out / "anim.mp4"
    target.write_bytes(b"old video")
    with pytest.raises(RenderError) as got:
        assemble(frames(3), 24, target)
    assert got.value.message == (
        "ffmpeg failed writing the .mp4 (exit status 1):\n  line 4\n  line 5\n  line 6\n"
        "  line 7\n  line 8\n  Error while opening encoder for output stream #0:0")
    assert "Traceback" not in str(got.value)
    assert target.read_bytes() == b"old video"
    assert leftovers(out, {"anim.mp4"}) == []


@needs_ffmpeg
def test_real_ffmpeg_failure(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """ffmpeg's own error: the real program, given an encoder option it refuses."""
    import procc.video as video
    bad = video.VideoFormat(".mp4", "broken", "ffmpeg", "h264", "mp4",
                            ("-c:v", "libx264", "-crf", "banana"), even=True)
    monkeypatch.setitem(video.VIDEO_FORMATS, ".mp4", bad)
    target = tmp_path / "bad.mp4"
    with pytest.raises(RenderError) as got:
        assemble(frames(2), 24, target)
    assert got.value.message.startswith("ffmpeg failed writing the .mp4 (exit status ")
    assert "banana" in got.value.message
    assert leftovers(tmp_path, set()) == []


def _gone(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] in ("Z", "X")
    except FileNotFoundError:
        return True


def _wait_gone(pid: int, seconds: float = 10.0) -> bool:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if _gone(pid):
            return True
        time.sleep(0.05)
    return False


def test_ffmpeg_timeout_stops_it(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pidfile = tmp_path / "pid"
    monkeypatch.setenv("PATH", str(fake_ffmpeg(tmp_path / "bin",
                                               f'echo $$ > "{pidfile}"\nexec {SLEEP} 60\n')))
    out = tmp_path / "out"
    start = time.monotonic()
    with pytest.raises(RenderError, match=r"ffmpeg did not finish writing the \.webm within "
                                          r"0\.5 s"):
        assemble(frames(2), 24, out / "anim.webm", timeout=0.5)
    assert time.monotonic() - start < 5
    assert _wait_gone(int(pidfile.read_text()))
    assert leftovers(out, set()) == []


def test_interrupted_run_stops_ffmpeg_and_leaves_nothing(tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch
                                                         ) -> None:
    """--max-seconds running out (as Ctrl-C: a KeyboardInterrupt) while ffmpeg works."""
    from procc.errors import OutOfTime, time_limit
    pidfile = tmp_path / "pid"
    monkeypatch.setenv("PATH", str(fake_ffmpeg(tmp_path / "bin",
                                               f'echo $$ > "{pidfile}"\nexec {SLEEP} 60\n')))
    out = tmp_path / "out"
    out.mkdir()
    target = out / "anim.mp4"
    target.write_bytes(b"old video")
    with pytest.raises(OutOfTime):
        with time_limit(0.5):
            assemble(frames(2), 24, target)
    assert _wait_gone(int(pidfile.read_text()))
    assert target.read_bytes() == b"old video"
    assert leftovers(out, {"anim.mp4"}) == []


def test_ffmpeg_dies_with_procc(tmp_path: Path) -> None:
    """procc killed outright (SIGKILL: no clean-up runs) takes ffmpeg with it."""
    pidfile = tmp_path / "pid"
    fake = fake_ffmpeg(tmp_path / "bin", f'echo $$ > "{pidfile}"\nexec {SLEEP} 60\n')
    script = ("import sys; from procc.video import assemble; "
              "assemble([open(sys.argv[1], 'rb').read()] * 2, 24, sys.argv[2])")
    first = tmp_path / "f.png"
    first.write_bytes(frames(1)[0])
    env = {**os.environ, "PATH": str(fake),
           "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.Popen([sys.executable, "-c", script, str(first), str(tmp_path / "a.mp4")],
                            env=env)
    try:
        end = time.monotonic() + 20
        while not (pidfile.exists() and pidfile.read_text().strip()):
            assert time.monotonic() < end and proc.poll() is None
            time.sleep(0.05)
        ffmpeg_pid = int(pidfile.read_text())
        assert not _gone(ffmpeg_pid)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert _wait_gone(ffmpeg_pid)
