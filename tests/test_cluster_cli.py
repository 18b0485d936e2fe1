"""`procc … -o still.png --tiles N`: the still rendered as bands on an embedded Dask cluster
(real scheduler and workers on 127.0.0.1) is the single render, pixel for pixel."""

from __future__ import annotations

from pathlib import Path

from PIL import Image, ImageChops

from conftest import ROOT, needs_povray, run_procc


@needs_povray
def test_a_tiled_still_from_the_command_line(tmp_path: Path) -> None:
    scene = str(ROOT / "examples" / "csg.proc")
    tiled = run_procc(scene, "-o", "tiled.png", "--tiles", "4", "--workers", "2",
                      "--size", "160x128", "-q", cwd=tmp_path, timeout=240)
    assert tiled.returncode == 0, tiled.stderr
    one = run_procc(scene, "-o", "one.png", "--size", "160x128", "-q", cwd=tmp_path,
                    timeout=240)
    assert one.returncode == 0, one.stderr
    a = Image.open(tmp_path / "tiled.png").convert("RGB")
    b = Image.open(tmp_path / "one.png").convert("RGB")
    assert a.size == (160, 128) and ImageChops.difference(a, b).getbbox() is None
    bad = run_procc(scene, "-o", "x.png", "--tiles", "zero", cwd=tmp_path, timeout=120)
    assert bad.returncode == 1 and "--tiles takes a number or auto" in bad.stderr
    assert not (tmp_path / "x.png").exists()


MOVING = """\
scene {
  camera { at [0, 1, -5]  look_at [0, 1, 0] }
  frames 5  fps 5
  size 64 x 48
}
place sphere(0.5) at [keys(time, [0, 0.8], [-1.5, 1.5]), 1, 0]
"""


@needs_povray
def test_an_animations_frames_on_the_cluster(tmp_path: Path) -> None:
    (tmp_path / "move.proc").write_text(MOVING)
    farm = run_procc("move.proc", "-o", "farm/f%d.png", "--workers", "2", "-q", cwd=tmp_path,
                     timeout=240)
    assert farm.returncode == 0, farm.stderr
    here = run_procc("move.proc", "-o", "here/f%d.png", "-q", cwd=tmp_path, timeout=240)
    assert here.returncode == 0, here.stderr
    for k in range(5):
        a = Image.open(tmp_path / "farm" / f"f{k}.png").convert("RGB")
        b = Image.open(tmp_path / "here" / f"f{k}.png").convert("RGB")
        assert ImageChops.difference(a, b).getbbox() is None, k
    stamp = (tmp_path / "farm" / "f0.png").stat().st_mtime_ns
    again = run_procc("move.proc", "-o", "farm/f%d.png", "--workers", "2", "-q", cwd=tmp_path,
                      timeout=240)
    assert again.returncode == 0 and (tmp_path / "farm" / "f0.png").stat().st_mtime_ns == stamp
