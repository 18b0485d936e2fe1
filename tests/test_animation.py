"""Animations through the command line: `frames`/`fps`, the names `frame` and `time`, frame
patterns with a manifest that resumes, one simulation run for all frames, and the errors."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from conftest import ProcFile, needs_povray, run_procc

GROW = """\
scene { frames 4  fps 2 }
lsystem plant {
  axiom F
  iterations frame
  rules { F -> F[+F]F[-F]F }
}
place plant
place sphere(0.25) at keys(time, [0, 1.5], [[-3, 0, 0], [3, 0, 0]], "in_out")
"""

BALL = """\
scene { frames 25  fps 10 }
particles ball {
  emitter point([0, 5, 0]) { count 1  velocity [1, 0, 0]  lifetime 100 }
  force gravity [0, -9.81, 0]
  collide plane([0, 1, 0], 0) { restitution 1 }
  integrator rk4  dt 1/100
  render spheres(radius: 0.1)
}
place ball
"""


def _stats(tmp_path: Path, name: str, *extra: str) -> dict:
    done = run_procc("stats", name, "--json", *extra, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    return {o["name"]: o for o in data["objects"] + data["solids"]}


def test_iterations_frame_gives_derivation_step_k_at_frame_k(proc_file: ProcFile,
                                                            tmp_path: Path) -> None:
    proc_file(GROW, name="grow.proc")
    for k in range(4):
        s = _stats(tmp_path, "grow.proc", "--frame", str(k))
        assert s["plant"]["iterations"] == k
        assert s["plant"]["segments"] == 5 ** k


def test_keys_move_an_object_with_time(proc_file: ProcFile, tmp_path: Path) -> None:
    proc_file(GROW, name="grow.proc")
    xs = []
    for k in range(4):
        s = _stats(tmp_path, "grow.proc", "--frame", str(k))
        box = next(v["bbox"] for n, v in s.items() if n.startswith("sphere"))
        xs.append(round((box[0][0] + box[1][0]) / 2, 6))
    ease = [u * u * (3 - 2 * u) for u in (0.0, 0.5 / 1.5, 1.0 / 1.5, 1.0)]
    assert xs == [round(-3 + 6 * e, 6) for e in ease]


def _ball(tmp_path: Path, k: int) -> tuple[float, float]:
    done = run_procc("dump", "ball.proc", "--stage", "state", "--object", "ball", "--frame",
                     str(k), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    state = json.loads(done.stdout.splitlines()[0])
    return state["position"][0], state["position"][1]


def test_a_dropped_ball_at_frame_k_is_at_the_exact_bounce(proc_file: ProcFile,
                                                          tmp_path: Path) -> None:
    proc_file(BALL, name="ball.proc")
    g, t0 = 9.81, math.sqrt(10 / 9.81)           # it meets the ground at t0
    for k in (3, 10, 15, 20):
        t = k / 10
        tau = t - t0
        y = 5 - g * t * t / 2 if t < t0 else g * t0 * tau - g * tau * tau / 2
        x, got = _ball(tmp_path, k)
        assert x == pytest.approx(t, abs=1e-12)
        assert got == pytest.approx(y, abs=1e-9)


def test_a_simulation_runs_once_for_all_frames(proc_file: ProcFile, tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    from procc import cli
    from procc.compiler.kernels import particles
    steps = [0]
    real = particles.Simulation._advance

    def counted(self: particles.Simulation, t: float) -> None:
        steps[0] += 1
        real(self, t)
    monkeypatch.setattr(particles.Simulation, "_advance", counted)
    proc_file(BALL, name="ball.proc")
    monkeypatch.chdir(tmp_path)
    assert cli.main(["ball.proc", "-o", "out/b%02d.pov", "-q"]) == 0
    assert sorted(os.listdir(tmp_path / "out")) == sorted(
        [f"b{k:02d}.pov" for k in range(25)] + [".procc-frames.json"])
    assert steps[0] == 240                # to t = 2.4 s at dt 1/100, not 10 + 20 + … + 240


def test_frames_resume_and_a_changed_scene_renders_again(proc_file: ProcFile,
                                                         tmp_path: Path) -> None:
    proc_file(GROW, name="grow.proc")
    done = run_procc("grow.proc", "-o", "f/g%03d.pov", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "wrote 4 frames f/g000.pov .. f/g003.pov" in done.stderr
    files = [tmp_path / "f" / f"g{k:03d}.pov" for k in range(4)]
    first = [os.stat(f).st_mtime_ns for f in files]
    for f in files:                      # mark them: a frame built again loses the mark
        f.write_text(f.read_text() + "// kept\n")
    manifest = json.loads((tmp_path / "f" / ".procc-frames.json").read_text())
    assert sorted(manifest["files"]) == [f"g{k:03d}.pov" for k in range(4)]
    assert run_procc("grow.proc", "-o", "f/g%03d.pov", cwd=tmp_path).returncode == 0
    assert all(f.read_text().endswith("// kept\n") for f in files)
    assert first[0] > 0
    proc_file(GROW.replace("F -> F[+F]F[-F]F", "F -> F[+F]F"), name="grow.proc")
    done = run_procc("grow.proc", "-o", "f/g%03d.pov", "--frames", "1..2", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    kept = [f.read_text().endswith("// kept\n") for f in files]
    assert kept == [True, False, False, True]


def test_a_still_of_one_frame(proc_file: ProcFile, tmp_path: Path) -> None:
    proc_file(GROW, name="grow.proc")
    done = run_procc("grow.proc", "-o", "two.pov", "--frame", "2", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "two.pov").is_file()


@pytest.mark.parametrize("args, message", [
    (["-o", "a.pov"], "is an animation of 4 frames: write it to a frame pattern"),
    (["-o", "a.pov", "--frame", "4"], "grow.proc:1:9: error: frame 4 is past the animation's "
                                      "last frame, 3"),
    (["-o", "f%d%d.pov"], "bad frame pattern 'f%d%d.pov'"),
    (["-o", "f%04d.pov", "--frame", "1"], "--frame 1 makes one still"),
    (["-o", "f%04d.pov", "-o", "plain.pov"], "'plain.pov' is neither"),
    (["-o", "f%04d.pov", "--frames", "9..12"], "the animation has frames 0 to 3"),
    (["-o", "f%04d.pov", "--frames", "3..1"], "the last frame is before the first"),
])
def test_animation_errors(proc_file: ProcFile, tmp_path: Path, args: list[str],
                          message: str) -> None:
    proc_file(GROW, name="grow.proc")
    done = run_procc("grow.proc", *args, cwd=tmp_path)
    assert done.returncode == 1, done.stderr
    assert message in done.stderr and "Traceback" not in done.stderr
    assert not [p for p in tmp_path.rglob("*.pov")]


def test_frames_and_fps_from_the_command_line(proc_file: ProcFile, tmp_path: Path) -> None:
    proc_file(GROW, name="grow.proc")
    done = run_procc("grow.proc", "-o", "f/g%d.pov", "--frames", "2", "--fps", "4",
                     cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in (tmp_path / "f").glob("*.pov")) == ["g0.pov", "g1.pov"]
    s = _stats(tmp_path, "grow.proc", "--frame", "1", "--fps", "4")
    box = next(v["bbox"] for n, v in s.items() if n.startswith("sphere"))
    u = 0.25 / 1.5
    assert (box[0][0] + box[1][0]) / 2 == pytest.approx(-3 + 6 * u * u * (3 - 2 * u))


def test_a_bad_frames_value_is_located(proc_file: ProcFile, tmp_path: Path) -> None:
    proc_file("scene { frames 0 }\nplace sphere(1)\n", name="bad.proc")
    done = run_procc("check", "bad.proc", cwd=tmp_path)
    assert done.returncode == 1
    assert "bad.proc:1:16: error: 'frames' must be ≥ 1, got 0" in done.stderr


SMALL = """\
scene {
  camera { at [0, 1, -5]  look_at [0, 1, 0] }
  frames 6  fps 12
  size 64 x 48
}
place sphere(0.5) at [keys(time, [0, 5 / 12], [-1.5, 1.5]), 1, 0]
"""


@needs_povray
@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="ffmpeg not installed")
def test_a_gif_and_an_mp4_of_the_frames(proc_file: ProcFile, tmp_path: Path) -> None:
    from PIL import Image
    proc_file(SMALL, name="move.proc")
    done = run_procc("move.proc", "-o", "m.gif", "-o", "m.mp4", "-q", cwd=tmp_path,
                     timeout=300)
    assert done.returncode == 0, done.stderr
    frames = sorted((tmp_path / "m.gif.frames").glob("frame*.png"))
    assert [f.name for f in frames] == [f"frame{k:05d}.png" for k in range(6)]
    assert not (tmp_path / "m.mp4.frames").exists()     # the videos share one set of frames
    with Image.open(tmp_path / "m.gif") as gif:
        assert gif.n_frames == 6 and gif.size == (64, 48)
        xs = []
        for k in range(6):
            gif.seek(k)
            px = gif.convert("L").load()
            ball = [x for x in range(64) if px[x, 24] < 190]      # darker than the sky
            xs.append(sum(ball) / len(ball))
    assert xs == sorted(xs) and xs[-1] - xs[0] > 25           # the ball moves to the right
    probe = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0",
                            "-show_entries", "stream=nb_read_frames,avg_frame_rate,width,height",
                            "-of", "json", str(tmp_path / "m.mp4")],
                           capture_output=True, text=True, timeout=60)
    stream = json.loads(probe.stdout)["streams"][0]
    assert (stream["nb_read_frames"], stream["avg_frame_rate"]) == ("6", "12/1")
    assert (stream["width"], stream["height"]) == (64, 48)
    stamp = os.stat(frames[0]).st_mtime_ns
    again = run_procc("move.proc", "-o", "m.gif", "-q", cwd=tmp_path, timeout=300)
    assert again.returncode == 0 and os.stat(frames[0]).st_mtime_ns == stamp  # not rendered again


def test_the_video_formats_are_one_list() -> None:
    from procc import animation, video
    assert tuple(k.lstrip(".") for k in video.VIDEO_FORMATS) == animation.VIDEO_EXTENSIONS


def test_a_declaration_without_the_clock_is_built_once(proc_file: ProcFile, tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """Over 5 frames: `still` (no frame or time anywhere it reaches) is built once; `swaying`
    (through the let `sway`) and `grown` (an argument) every frame."""
    from procc import cli
    from procc.compiler.plugin import GENERATORS
    built: list[str] = []
    real = GENERATORS["lsystem"]

    def counted(ctx):  # type: ignore[no-untyped-def]
        if not ctx.checking:                    # (procc check runs every builder once too)
            built.append(ctx.decl.name)
        return real(ctx)
    monkeypatch.setitem(GENERATORS, "lsystem", counted)
    proc_file("""\
scene { frames 5  fps 5 }
let sway = 10 * sin(time * 90)
let plain = 30
lsystem still {
  axiom F
  iterations 2
  angle plain
  rules { F -> F[+F]F }
}
lsystem swaying {
  axiom F
  iterations 2
  angle 20 + sway
  rules { F -> F[+F]F }
}
lsystem grown(n = 1) {
  axiom F
  iterations n
  rules { F -> F[+F]F }
}
place still
place swaying at [2, 0, 0]
place grown(n: frame) at [4, 0, 0]
""", name="mix.proc")
    monkeypatch.chdir(tmp_path)
    assert cli.main(["mix.proc", "-o", "o/m%d.pov", "-q"]) == 0
    assert built.count("still") == 1
    assert built.count("swaying") == 5 and built.count("grown") == 5
    texts = [(tmp_path / "o" / f"m{k}.pov").read_text() for k in range(5)]
    stills = {t.split("#declare D_still", 1)[1].split("#declare", 1)[0] for t in texts}
    assert len(stills) == 1 and "cylinder" in stills.pop()      # the same still each frame


def test_continuous_growth_with_aging_modules(proc_file: ProcFile, tmp_path: Path) -> None:
    """ABOP's timed DOL-systems: one step per frame of dt = 1 / fps; an internode's length
    follows its age (F(0.6 * a)) between the productions, so it grows frame by frame, and a
    leaf of size 0 (not grown yet) is left out rather than refused."""
    proc_file("""\
scene { frames 30  fps 10 }
lsystem shoot {
  modules A, I
  axiom A(0)
  iterations frame
  define { dt = 1 / 10 }
  rules {
    A(a) : a + dt < 0.9999  -> A(a + dt)
    A(a) : a + dt >= 0.9999 -> I(0)[+~leaf(0)]A(a + dt - 1)
    I(a) -> I(a + dt)
  }
  interpret { I(a) -> F(0.6 * min(1, a)) }
}
place shoot
""", name="grow.proc")
    tops = [_stats(tmp_path, "grow.proc", "--frame", str(k))["shoot"]["bbox"][1][1]
            for k in (10, 12, 15, 20, 25)]
    # the first internode appears at t = 1 s and grows 0.06 per frame to 0.6 at t = 2 s
    assert tops[:3] == pytest.approx([0.0, 0.12, 0.3], abs=1e-9)
    assert tops[3] == pytest.approx(0.6, abs=1e-9) and tops[4] == pytest.approx(0.9, abs=1e-9)
    done = run_procc("grow.proc", "-o", "g.pov", "--frame", "10", cwd=tmp_path)
    assert done.returncode == 0, done.stderr


def test_a_kept_build_brings_what_it_declared(proc_file: ProcFile, tmp_path: Path) -> None:
    """A declaration reused from an earlier frame brings the declarations its builder made on
    the way (the leaf surface of a plant): each frame is the frame built alone."""
    proc_file("""\
scene { frames 3  fps 1 }
lsystem sprig {
  axiom F
  iterations 2
  rules { F -> F[+F~leaf(0.4)]F }
}
place sprig
place sphere(0.2) at [time, 0, 0]
""", name="sprig.proc")
    assert run_procc("sprig.proc", "-o", "f/s%d.pov", cwd=tmp_path).returncode == 0
    for k in range(3):
        alone = run_procc("sprig.proc", "-o", f"a{k}.pov", "--frame", str(k), cwd=tmp_path)
        assert alone.returncode == 0, alone.stderr
        framed = (tmp_path / "f" / f"s{k}.pov").read_text().splitlines()
        single = (tmp_path / f"a{k}.pov").read_text().splitlines()
        assert sorted(framed) == sorted(single)
        assert any("leaf" in line for line in framed)
