"""Outputs are all or nothing: several outputs and their assets are installed together or not at
all, on errors, Ctrl-C, SIGTERM, SIGKILL and ``--max-seconds``; renderers die with procc."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from procc.errors import BackendError
from procc.files import Staging, put
from conftest import PYTHON, ROOT, ProcFile, needs_povray, run_procc

#: The tests that look processes up in /proc or rely on prctl(PR_SET_PDEATHSIG).
linux_only = pytest.mark.skipif(sys.platform != "linux", reason="uses /proc and prctl")

CAMPFIRE = str(ROOT / "examples" / "campfire.proc")

# An IFS of many points: quick to build, seconds to emit as a .pov (tens of MB).
SLOW_WRITE = """\
ifs fern {
  maps2d {
    [0, 0, 0, 0.16, 0, 0]               p 0.01
    [0.85, 0.04, -0.04, 0.85, 0, 1.6]   p 0.85
    [0.2, -0.26, 0.23, 0.22, 0, 1.6]    p 0.07
    [-0.15, 0.28, 0.26, 0.24, 0, 0.44]  p 0.07
  }
  method chaos  points 2000000  point_radius 0.012
}
place fern
"""

# A still that takes POV-Ray many seconds at this size.
# Glass spheres at 3000 x 2000: a render of well over a minute, on an idle machine too, so the
# --max-seconds deadline always falls while POV-Ray runs.
SLOW_RENDER = """\
material glass { color [1, 1, 1]  transmit 0.9  ior 1.5  reflection 0.3 }
scene { camera { at [0, 2, -8] look_at [0, 1, 0] } size 3000 x 2000 quality 9 }
repeat i in 0..40 { place sphere(0.5) at [i * 0.1 - 2, 1 + i * 0.01, i * 0.05] material glass }
"""


def _names(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def _procc(*args: str, cwd: Path) -> subprocess.Popen[str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT), PROCC_PROGRESS="off")
    return subprocess.Popen([PYTHON, "-m", "procc", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _pids_with(marker: str, but: int) -> list[int]:
    """The processes whose command line names ``marker`` (procc itself excepted)."""
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit() or int(entry) == but:
            continue
        try:
            with open(f"/proc/{entry}/cmdline", "rb") as fh:
                cmdline = fh.read().replace(b"\0", b" ")
            with open(f"/proc/{entry}/stat", "rb") as fh:
                zombie = fh.read().rsplit(b")", 1)[1].split()[0] == b"Z"
        except OSError:
            continue
        if marker.encode() in cmdline and not zombie:
            found.append(int(entry))
    return found


def _wait_for(test: object, seconds: float) -> bool:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if test():  # type: ignore[operator]
            return True
        time.sleep(0.05)
    return False


# ---- errors: nothing installed -------------------------------------------------------------------


def test_an_output_that_fails_keeps_the_other_outputs_and_their_assets_out(tmp_path: Path
                                                                          ) -> None:
    (tmp_path / "keep.pov").write_text("OLD\n")
    done = run_procc(CAMPFIRE, "-o", "keep.pov", "-o", "keep.stl", "-q", cwd=tmp_path)
    assert done.returncode == 1
    assert "a participating medium exists only in POV-Ray output" in done.stderr
    assert (tmp_path / "keep.pov").read_text() == "OLD\n"
    assert _names(tmp_path) == ["keep.pov"]            # no .df3, no .stl, no temporary files


def test_a_missing_renderer_keeps_the_pov_out(tmp_path: Path) -> None:
    (tmp_path / "a.pov").write_text("OLD\n")
    empty = tmp_path / "bin"
    empty.mkdir()
    done = run_procc(CAMPFIRE, "-o", "a.pov", "-o", "a.png", "-q", cwd=tmp_path,
                     env={"PATH": str(empty)})
    assert done.returncode == 1 and "povray is not installed" in done.stderr
    assert (tmp_path / "a.pov").read_text() == "OLD\n"
    assert _names(tmp_path) == ["a.pov", "bin"]


def test_folders_made_for_outputs_are_removed_again_on_failure(tmp_path: Path) -> None:
    done = run_procc(CAMPFIRE, "-o", "new/deeper/x.pov", "-o", "new/x.stl", "-q", cwd=tmp_path)
    assert done.returncode == 1 and _names(tmp_path) == []


@needs_povray
def test_a_still_renders_from_the_staged_pov_with_its_assets(tmp_path: Path) -> None:
    done = run_procc(CAMPFIRE, "-o", "x.png", "-o", "x.pov", "--size", "40x30", "-q",
                     cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert _names(tmp_path) == ["flames_fire0.df3", "flames_fire1.df3", "flames_fire2.df3",
                                "plume_smoke0.df3", "x.png", "x.pov"]
    from PIL import Image
    with Image.open(tmp_path / "x.png") as im:
        rgb = im.convert("RGB")
        # The fire (an emitting medium read from the .df3 files) lights the middle of the still.
        core, side = rgb.getpixel((20, 21)), rgb.getpixel((3, 21))
    assert core[0] > 240 and core[0] - side[0] > 80


# ---- signals -------------------------------------------------------------------------------------


@pytest.mark.parametrize("sig, status, said", [(signal.SIGINT, 130, "procc: interrupted"),
                                               (signal.SIGTERM, 143, "procc: terminated")])
def test_a_signal_during_a_long_write_keeps_every_old_output(
        proc_file: ProcFile, tmp_path: Path, sig: int, status: int, said: str) -> None:
    src = proc_file(SLOW_WRITE)
    for name in ("a.pov", "b.pov"):
        (tmp_path / name).write_text("OLD\n")
    proc = _procc(str(src), "-o", "a.pov", "-o", "b.pov", cwd=tmp_path)
    # a.pov is staged (its private folder appears), b.pov is being emitted: stop it now.
    assert _wait_for(lambda: any(n.startswith(".procc-") for n in os.listdir(tmp_path)), 60)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == status and err.strip().endswith(said)
    assert [(tmp_path / n).read_text() for n in ("a.pov", "b.pov")] == ["OLD\n", "OLD\n"]
    assert _names(tmp_path) == ["a.pov", "b.pov", "scene.proc"]


def test_max_seconds_stops_a_long_run_cleanly(proc_file: ProcFile, tmp_path: Path) -> None:
    src = proc_file(SLOW_WRITE)
    start = time.monotonic()
    done = run_procc(str(src), "-o", "out.pov", "--max-seconds", "1", "-q", cwd=tmp_path)
    assert time.monotonic() - start < 30
    assert done.returncode == 1
    assert done.stderr == "procc: error: the run took longer than 1 s (--max-seconds)\n"
    assert _names(tmp_path) == ["scene.proc"]


def test_max_seconds_large_enough_changes_nothing(proc_file: ProcFile, tmp_path: Path) -> None:
    src = proc_file("place sphere(1)\n")
    done = run_procc(str(src), "-o", "out.pov", "--max-seconds", "120", "-q", cwd=tmp_path)
    assert done.returncode == 0 and (tmp_path / "out.pov").read_text().startswith("// Gen")


@linux_only
@needs_povray
@pytest.mark.parametrize("how", ["SIGKILL", "SIGTERM", "max-seconds"])
def test_the_renderer_dies_with_procc(proc_file: ProcFile, tmp_path: Path, how: str) -> None:
    src = proc_file(SLOW_RENDER)
    (tmp_path / "r.png").write_bytes(b"old still")
    budget = ["--max-seconds", "4"] if how == "max-seconds" else []
    proc = _procc(str(src), "-o", "r.png", "-q", *budget, cwd=tmp_path)
    marker = str(tmp_path) + os.sep             # POV-Ray's output path is in this folder
    assert _wait_for(lambda: _pids_with(marker, proc.pid), 60), "POV-Ray never started"
    if how != "max-seconds":
        proc.send_signal(getattr(signal, how))
    _, err = proc.communicate(timeout=60)
    assert _wait_for(lambda: not _pids_with(marker, proc.pid), 5), "POV-Ray outlived procc"
    assert (tmp_path / "r.png").read_bytes() == b"old still"
    if how == "SIGKILL":
        assert proc.returncode == -signal.SIGKILL      # nothing runs after SIGKILL: only the
        return                                         # renderer's death is checked
    expected = (143, "procc: terminated\n") if how == "SIGTERM" else \
        (1, "procc: error: the run took longer than 4 s (--max-seconds)\n")
    assert (proc.returncode, err) == expected
    assert _names(tmp_path) == ["r.png", "scene.proc"]


@linux_only
@pytest.mark.parametrize("children", [False, True])
def test_a_silent_tool_is_stopped_when_procc_is_killed(tmp_path: Path, children: bool) -> None:
    """A tool that writes nothing never gets SIGPIPE: POV-Ray (one process) dies by
    PR_SET_PDEATHSIG, and xvfb-run's Xvfb and openscad (children) by the watchdog."""
    marker = f"sleep {300 + os.getpid() % 1000}.25"
    cmd = ["sh", "-c", f"{marker} & {marker}; wait"] if children else marker.split()
    code = f"from procc import renderers\nrenderers._run({cmd!r}, '.', None, children={children})"
    proc = subprocess.Popen([PYTHON, "-c", code], cwd=tmp_path,
                            env=dict(os.environ, PYTHONPATH=str(ROOT)))
    try:
        assert _wait_for(lambda: len(_pids_with(marker, proc.pid)) == (3 if children else 1), 30)
        proc.kill()
        proc.wait(timeout=10)
        assert _wait_for(lambda: not _pids_with(marker, proc.pid), 5)
    finally:
        for pid in _pids_with(marker, proc.pid):
            os.kill(pid, signal.SIGKILL)


# ---- the staging ---------------------------------------------------------------------------------


def test_staging_installs_all_in_order_and_keeps_modes(tmp_path: Path) -> None:
    old = tmp_path / "b.txt"
    old.write_text("old")
    old.chmod(0o600)
    with Staging() as st:
        a, b = st.path(str(tmp_path / "sub" / "a.txt")), st.path(str(old))
        assert st.path(str(old)) == b and st.temporary(str(old)) == b
        scratch = st.path(str(tmp_path / "scratch.txt"), scratch=True)
        for p in (a, b, scratch):
            put(p, b"new")
        assert old.read_text() == "old" and not (tmp_path / "sub" / "a.txt").exists()
        st.commit()
    assert (tmp_path / "sub" / "a.txt").read_text() == "new" and old.read_text() == "new"
    assert old.stat().st_mode & 0o777 == 0o600
    assert _names(tmp_path) == ["b.txt", "sub"] and _names(tmp_path / "sub") == ["a.txt"]


def test_staging_without_commit_leaves_nothing(tmp_path: Path) -> None:
    with pytest.raises(KeyboardInterrupt):
        with Staging() as st:
            put(st.path(str(tmp_path / "new" / "a.txt")), b"x")
            raise KeyboardInterrupt
    assert _names(tmp_path) == []


def test_staging_a_folder_is_refused(tmp_path: Path) -> None:
    (tmp_path / "d.pov").mkdir()
    with Staging() as st, pytest.raises(BackendError, match="it is a folder"):
        st.path(str(tmp_path / "d.pov"))


def test_staging_a_file_never_written_is_an_internal_error(tmp_path: Path) -> None:
    with Staging() as st:
        st.path(str(tmp_path / "a.txt"))
        with pytest.raises(BackendError, match="never written"):
            st.commit()
    assert _names(tmp_path) == []


def test_a_killed_runs_staging_folder_is_swept_by_the_next_run(proc_file: ProcFile,
                                                               tmp_path: Path) -> None:
    """SIGKILL leaves no chance to clean up: the next run into that folder removes private
    folders named by a process that is gone, and leaves those of live processes alone."""
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    stale = tmp_path / f".procc-{gone.pid}-abc123"
    stale.mkdir()
    (stale / "x.pov-state").write_bytes(b"\0" * 1000)
    live = tmp_path / f".procc-{os.getpid()}-def456"
    live.mkdir()
    src = proc_file("place sphere(1)\n")
    done = run_procc(str(src), "-o", str(tmp_path / "out.pov"), "-q")
    assert done.returncode == 0, done.stderr
    assert not stale.exists() and live.is_dir()
