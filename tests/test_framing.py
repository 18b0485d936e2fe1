"""camera { fit … }: framing an object's world bounding box; world boxes in `procc stats`."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from conftest import ProcFile, run_procc

SCENE = """\
scene {{
  camera {{ {camera} }}
  size 400 x 300
}}
lsystem stick {{
  axiom F
  step 4
}}
place stick at [10, 0, 0]
place box([2, 2, 2]) at [-10, 1, 0]
"""


def _camera(tmp_path: Path, proc_file: ProcFile, camera: str) -> tuple[list[float], list[float],
                                                                        float]:
    proc_file(SCENE.format(camera=camera))
    done = run_procc("scene.proc", "-o", "s.pov", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    text = (tmp_path / "s.pov").read_text()
    block = text[text.index("camera {"):]
    def vec(word: str) -> list[float]:
        line = next(l for l in block.splitlines() if l.strip().startswith(word + " "))
        return [float(x) for x in line.split("<")[1].split(">")[0].split(",")]
    angle = float(next(l for l in block.splitlines() if l.strip().startswith("angle "))
                  .split()[1])
    return vec("location"), vec("look_at"), angle


def test_fit_an_object_from_the_front(proc_file: ProcFile, tmp_path: Path) -> None:
    loc, at, angle = _camera(tmp_path, proc_file, "fit stick  view front  margin 0.1  angle 40")
    # the stick: a segment of width 0.1 from y 0 to 4 at x 10, with a joint ball of radius
    # 0.05 at its start: the box [9.95, -0.05, -0.05] .. [10.05, 4, 0.05]
    assert at == pytest.approx([10, 1.975, 0], abs=1e-6)
    radius = math.sqrt(0.1 ** 2 + 4.05 ** 2 + 0.1 ** 2) / 2 * 1.1
    half_v = math.atan(math.tan(math.radians(20)) * 300 / 400)
    assert loc == pytest.approx([10, 1.975, -radius / math.sin(half_v)], abs=1e-6)
    assert angle == 40


def test_fit_the_scene_from_a_direction(proc_file: ProcFile, tmp_path: Path) -> None:
    loc, at, _ = _camera(tmp_path, proc_file, "fit scene  from [0, 1, -1]")
    assert at == pytest.approx([-0.475, 1.975, 0], abs=1e-6)  # x -11..10.05, y -0.05..4
    d = [loc[i] - at[i] for i in range(3)]
    assert d[0] == pytest.approx(0, abs=1e-9) and d[1] == pytest.approx(-d[2]) and d[1] > 0


@pytest.mark.parametrize("camera, message", [
    ("fit nothing", "the camera cannot fit 'nothing': no object of that name is placed"),
    ("fit stick  view up", "unknown view 'up'"),
    ("fit stick  look_at [0, 0, 0]", "a fitted camera looks at the centre of what it fits"),
    ("fit stick  view top  from [0, 1, 0]", "give the camera a view or a from direction"),
])
def test_fit_errors(proc_file: ProcFile, tmp_path: Path, camera: str, message: str) -> None:
    proc_file(SCENE.format(camera=camera))
    done = run_procc("scene.proc", "-o", "s.pov", cwd=tmp_path)
    assert done.returncode == 1 and message in done.stderr, done.stderr
    assert "scene.proc:2:" in done.stderr


def test_stats_has_world_boxes(proc_file: ProcFile, tmp_path: Path) -> None:
    proc_file(SCENE.format(camera="at [0, 2, -30]  look_at [0, 2, 0]"))
    done = run_procc("stats", "scene.proc", "--json", cwd=tmp_path)
    report = json.loads(done.stdout)
    boxes = {p["name"]: p["bbox"] for p in report["placements"]}
    flat = {k: sum(v, []) for k, v in boxes.items()}
    assert flat["stick"] == pytest.approx([9.95, -0.05, -0.05, 10.05, 4, 0.05], abs=1e-9)
    assert flat["box#2"] == pytest.approx([-11, 0, -1, -9, 2, 1], abs=1e-9)
    assert sum(report["bbox"], []) == pytest.approx([-11, -0.05, -1, 10.05, 4, 1], abs=1e-9)
    text = run_procc("stats", "scene.proc", "-q", cwd=tmp_path).stdout
    assert "scene: 2 placed, world bbox [[-11, -0.05, -1], [10.05, 4, 1]]" in text
