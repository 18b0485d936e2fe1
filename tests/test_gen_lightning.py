"""Lightning through the language: the segment counts and branch geometry that follow from the
construction, the statistics of 1D midpoint displacement across a bolt, materials, determinism
and error messages."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import procc
from procc.compiler import ir
from procc.compiler.generators.lightning import displaced_polylines
from procc.errors import EvalError, LimitExceeded, ProcErrors

BOLT = """lightning bolt {
  path [0, 10, 0] to [2, 5, 0] to [1, 0, 1]
  levels 6  roughness 0.5  branches 3  width 0.1  EXTRA
}
place bolt
"""


def _write(tmp_path: Path, text: str, name: str = "l.proc") -> str:
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def _built(tmp_path: Path, extra: str = "", **kw: object) -> procc.compiler.evaluate.Built:
    ev = procc.evaluator(_write(tmp_path, BOLT.replace("EXTRA", extra)), **kw)
    return ev.built["bolt"]


def test_segment_and_branch_counts(tmp_path: Path) -> None:
    b = _built(tmp_path)
    st = b.stats
    # main: 2 legs of 2^6 segments; 3 branches of 2^5; each carries 3 // 2 = 1 twig of 2^4
    assert st["segments"] == 2 * 64 + 3 * 32 + 3 * 1 * 16 == 272
    assert st["branches"] == 6 and st["generations"] == 3 and st["main_points"] == 129
    shape = b.placed.shape
    assert isinstance(shape, ir.ConeBatch) and len(shape.starts) == 272
    # branches 4: 4 branches, 2 twigs each, 1 on each twig (4 // 4), then none
    four = _built(tmp_path, "branches 4")
    assert four.stats["branches"] == 4 + 8 + 8
    assert four.stats["segments"] == 128 + 4 * 32 + 8 * 16 + 8 * 8


def test_main_channel_runs_through_the_waypoints(tmp_path: Path) -> None:
    b = _built(tmp_path)
    main = b.extra["main"]
    assert np.allclose(main[0], [0, 10, 0]) and np.allclose(main[64], [2, 5, 0])
    assert np.allclose(main[-1], [1, 0, 1])
    cones = b.placed.shape
    # the main channel is the first 128 cones, a continuous chain
    assert np.allclose(cones.starts[1:128], cones.ends[:127])
    assert np.allclose(cones.starts[:128], main[:-1]) and np.allclose(cones.ends[:128], main[1:])
    # width 0.1 at the start, tapering to 70 % at the end, continuous from cone to cone
    assert cones.r_start[0] == pytest.approx(0.05) and cones.r_end[127] == pytest.approx(0.035)
    assert np.allclose(cones.r_start[1:128], cones.r_end[:127])
    # displacement is across each leg: a point's distance along the leg is its parameter
    leg = main[:65] - main[0]
    u = (main[64] - main[0]) / np.linalg.norm(main[64] - main[0])
    assert np.allclose(leg @ u, np.linspace(0, 1, 65) * np.linalg.norm(main[64] - main[0]))


def test_branches_leave_their_parent_at_the_drawn_angle(tmp_path: Path) -> None:
    b = _built(tmp_path, "branches 8")
    main, first = b.extra["generations"][0][0], b.extra["generations"][1]
    assert first.shape == (8, 33, 3)
    chord = main[-1] - main[0]
    for poly in first:
        # a branch starts on a vertex of the first 85 % of the main channel
        k = int(np.argmin(np.linalg.norm(main - poly[0], axis=1)))
        assert np.allclose(main[k], poly[0]) and 1 <= k < 0.85 * (len(main) - 1)
        v = poly[-1] - poly[0]                        # end points are never displaced
        cos = v @ chord / (np.linalg.norm(v) * np.linalg.norm(chord))
        assert 20 - 1e-9 <= math.degrees(math.acos(cos)) <= 45 + 1e-9
        assert 0.25 <= np.linalg.norm(v) / np.linalg.norm(chord) <= 0.5
    r_main = b.placed.shape.r_start[0]
    assert b.placed.shape.r_start[256] == pytest.approx(0.55 * r_main)   # first branch cone


def test_midpoint_displacement_statistics() -> None:
    # 4000 bolts of length 8: the first midpoint moves by N(0, (a L)^2) in each perpendicular
    # direction; the quarter point by the mean of its ends (0 and the midpoint) plus N(0, (a L r)^2)
    # so its variance is (a L)^2 / 4 + (a L r)^2
    rng = np.random.default_rng(1)
    a, r, length = 0.1, 0.6, 8.0
    starts = np.zeros((4000, 3))
    ends = np.tile([[0.0, 0.0, length]], (4000, 1))
    poly = displaced_polylines(starts, ends, 3, r, a, rng)
    assert poly.shape == (4000, 9, 3)
    assert np.allclose(poly[:, :, 2], np.linspace(0, length, 9))          # across only
    mid, quarter = poly[:, 4, :2], poly[:, 2, :2]
    assert np.std(mid, axis=0) == pytest.approx([a * length] * 2, rel=0.05)
    expected = math.sqrt((a * length) ** 2 / 4 + (a * length * r) ** 2)
    assert np.std(quarter, axis=0) == pytest.approx([expected] * 2, rel=0.05)
    assert np.abs(np.mean(mid, axis=0)).max() < 4 * a * length / math.sqrt(4000)


def test_glowing_default_material_and_override(tmp_path: Path) -> None:
    scene = procc.build(_write(tmp_path, BOLT.replace("EXTRA", "color [1, 0.9, 0.6]")))
    mat = scene.materials["bolt.glow"]
    assert mat.emission == 1.0 and mat.color == (1.0, 0.9, 0.6)
    assert scene.objects[0].material == "bolt.glow"
    pov = procc.emit(scene, "pov").decode()
    assert "emission 1" in pov
    text = "material m { color [1, 0, 0] }\n" + BOLT.replace("EXTRA", "material m")
    other = procc.build(_write(tmp_path, text, "m.proc"))
    assert other.objects[0].material == "m" and "bolt.glow" not in other.materials


def test_deterministic_and_seeded(tmp_path: Path) -> None:
    a = _built(tmp_path).placed.shape.starts
    b = _built(tmp_path).placed.shape.starts
    c = _built(tmp_path, "seed 2").placed.shape.starts
    d = _built(tmp_path, seed=9).placed.shape.starts
    assert np.array_equal(a, b) and not np.allclose(a, c) and not np.allclose(a, d)


def test_bbox_and_dump(tmp_path: Path) -> None:
    b = _built(tmp_path)
    cones = b.placed.shape
    pts = np.concatenate([cones.starts, cones.ends])
    lo, hi = b.stats["bbox"]
    assert np.allclose(lo, pts.min(axis=0) - 0.05) and np.allclose(hi, pts.max(axis=0) + 0.05)
    columns, rows = b.extra["dump_segments"](None)
    assert columns == ("x0", "y0", "z0", "x1", "y1", "z1", "r0", "r1")
    assert rows.shape == (272, 8)
    assert np.array_equal(rows[:, :3], cones.starts) and np.array_equal(rows[:, 3:6], cones.ends)


@pytest.mark.parametrize(("body", "message"), [
    ("path [0, 10, 0]", "at least two points"),
    ("path [0, 10, 0] to [0, 10, 0]", "consecutive path points are the same"),
    ("path [0, 10, 0] to 3", "must be a 3-vector"),
    ("path [0, 1, 0] x [0, 0, 0]", "separated by 'to'"),
    ("roughness 1.2", "roughness must be below 1"),
    ("levels 40", "'levels' must be ≤ 16"),
])
def test_errors(tmp_path: Path, body: str, message: str) -> None:
    with pytest.raises(EvalError, match=message):
        procc.build(_write(tmp_path, f"lightning bolt {{ {body} }}\nplace bolt\n"))


def test_error_span_and_limit(tmp_path: Path) -> None:
    with pytest.raises(EvalError) as err:
        procc.build(_write(tmp_path, "lightning bolt {\n  path [0, 1, 0] to [0, 1, 0]\n}\n"
                                     "place bolt\n"))
    assert (err.value.span.line, err.value.span.column) == (2, 21)
    with pytest.raises(LimitExceeded) as lim:
        procc.build(_write(tmp_path, "lightning bolt { levels 16  branches 20 }\nplace bolt\n"))
    assert "segments" in lim.value.message and "--max-repeat" in (lim.value.hint or "")


def test_unknown_property_is_a_check_error(tmp_path: Path) -> None:
    with pytest.raises(ProcErrors) as err:
        procc.check(_write(tmp_path, "lightning bolt { brances 3 }\nplace bolt\n"))
    (e,) = err.value.errors
    assert e.message == "unknown property 'brances' in lightning"
    assert e.hint == "did you mean 'branches'?" and (e.span.line, e.span.column) == (1, 18)
