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
