"""height(T, x, z) and normal(T, x, z): a terrain's ground in expressions."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from conftest import ProcFile, run_procc

RAMP = """\
terrain ramp {
  size [20, 4, 20]  resolution 33
  height x                      // rescaled to [0, 1]: y = 4 * (X / 20 + 0.5)
}
place ramp
place sphere(0.5) at [5, height(ramp, 5, 2) + 0.5, 2]
repeat i in 0..2 {
  place sphere(0.25) at [i * 4 - 4, height(ramp, i * 4 - 4, -3) + 0.25, -3]
}
place cone(1, 0.2) at normal(ramp, 0, 0) * 10
"""


def _solids(tmp_path: Path) -> list[dict]:
    done = run_procc("stats", "scene.proc", "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)["solids"]


def test_height_and_normal_of_a_ramp(proc_file: ProcFile, tmp_path: Path) -> None:
    proc_file(RAMP)
    solids = _solids(tmp_path)
    bottoms = [s["bbox"][0][1] for s in solids if s["name"].startswith("sphere")]
    assert bottoms == pytest.approx([3.0, 1.2, 2.0, 2.8], abs=1e-9)
    cone = next(s for s in solids if s["name"].startswith("cone"))
    n = [-0.2, 1.0, 0.0]
    n = [c / math.sqrt(1.04) * 10 for c in n]
    lo, hi = cone["bbox"]
    assert (lo[0] + hi[0]) / 2 == pytest.approx(n[0], abs=1e-6)
    assert lo[1] == pytest.approx(n[1], abs=1e-6)


def test_the_target_must_be_a_terrain(proc_file: ProcFile, tmp_path: Path) -> None:
    proc_file("material m { color [1, 0, 0] }\nplace sphere(1) at [0, height(m, 0, 0), 0]\n")
    done = run_procc("scene.proc", "-o", "s.pov", cwd=tmp_path)
    assert done.returncode == 1
    assert "scene.proc:2:31: error: height() takes a terrain declaration, not the material 'm'" in done.stderr
    proc_file("place sphere(1) at [0, height(nowhere, 0, 0), 0]\n")
    done = run_procc("check", "scene.proc", cwd=tmp_path)
    assert done.returncode == 1 and "unknown name 'nowhere'" in done.stderr
