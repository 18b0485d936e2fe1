"""Results that may be wrong are warnings (``path:line:col: warning: ...``), with the place they
come from: a tropism that bends nothing, a cloth that blew up, a Julia set whose connectedness
the critical orbit cannot decide."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import procc


def _build(tmp_path: Path, text: str) -> Any:
    p = tmp_path / "w.proc"
    p.write_text(text)
    return procc.build(str(p))


def _where(text: str, snippet: str) -> tuple[int, int]:
    """1-based line and column of the first ``snippet`` in ``text``."""
    before = text[:text.index(snippet)]
    return before.count("\n") + 1, len(before) - (before.rfind("\n") + 1) + 1


def _lsystem(body: str) -> str:
    return f"lsystem t {{\n  axiom F\n  iterations 2\n  {body}\n  rules {{ F -> F[+F]F }}\n}}\nplace t\n"


# ---- tropism ----------------------------------------------------------------------------------


@pytest.mark.parametrize("body", ["tropism [0, -1, 0]", "tropism [0, -1, 0] 0",
                                  "tropism [0, -1, 0] (1 - 1)"])
def test_a_tropism_without_elasticity_bends_nothing(tmp_path: Path, body: str) -> None:
    text = _lsystem(body)
    (w,) = _build(tmp_path, text).warnings
    assert w.kind == "warning"
    assert w.message == "tropism bends nothing: its elasticity is 0"
    assert (w.span.line, w.span.column) == _where(text, "tropism")
    assert w.span.end_column == w.span.column + len(body)
    assert "`tropism [0, -1, 0] 0.2`" in w.hint and "`elasticity 0.2`" in w.hint


@pytest.mark.parametrize("body", ["tropism [0, -1, 0] 0.2", "tropism [0, -1, 0] (-0.2)",
                                  "tropism [0, -1, 0]\n  elasticity 0.2"])
def test_a_tropism_with_elasticity_is_quiet_and_bends(tmp_path: Path, body: str) -> None:
    scene = _build(tmp_path, _lsystem(body))
    assert scene.warnings == ()
    straight = _build(tmp_path, _lsystem("angle 90"))
    bent, plain = (np.asarray(s.stats[0]["bbox"]) for s in (scene, straight))
    assert not np.allclose(bent, plain)               # the tropism changed the plant


def test_a_zero_tropism_direction_and_an_elasticity_without_tropism(tmp_path: Path) -> None:
    text = _lsystem("tropism [0, 0, 0] 0.3")
    (w,) = _build(tmp_path, text).warnings
    assert w.message == "tropism bends nothing: its direction is [0, 0, 0]"
    assert (w.span.line, w.span.column) == _where(text, "tropism")
    text = _lsystem("elasticity 0.3")
    (w,) = _build(tmp_path, text).warnings
    assert w.message == "elasticity 0.3 bends nothing: there is no tropism direction"
    assert (w.span.line, w.span.column) == _where(text, "elasticity")


def test_the_stdlib_tree_bends_without_a_warning(tmp_path: Path) -> None:
    assert _build(tmp_path, 'import "plants"\nplace plants.ternary(n: 3)\n').warnings == ()
    (w,) = _build(tmp_path, 'import "plants"\nplace plants.ternary(n: 3, e: 0)\n').warnings
    assert w.message.startswith("tropism bends nothing") and w.span.path.endswith("plants.proc")


# ---- cloth ------------------------------------------------------------------------------------

# the terrain of the quiet case below
SPIKES = """terrain spikes { size [4, 1, 4]  resolution 129  height 3 * abs(sin(2000 * x) * sin(2000 * z)) }
cloth sheet {
  grid 16 x 16  spacing 0.15  at [-1.1, 3.5, -1.1]  axes [1, 0, 0] [0, 0, 1]
  mass 0.005
  springs { structural 300  shear 100  bend 1  damping 0.3 }
  force gravity [0, -9.81, 0]
  collide spikes { friction 0.5 }
  integrator implicit  dt 1/30  duration 1
}
place sheet
"""


# a cloth pinned inside a box: the pin cannot leave it and its neighbours are pushed out
BLOWUP = """cloth sheet {
  grid 16 x 16  spacing 0.05  at [0, 1, 0]
  pin [[0, 0]]
  springs { structural 300  shear 100  bend 1  damping 0.3 }
  force gravity [0, -9.81, 0]
  collide box(0.6) at [0, 1, 0]
  integrator implicit  dt 1/60  duration 0.5
}
place sheet
"""


def test_a_cloth_that_blows_up_is_a_warning(tmp_path: Path) -> None:
    scene = _build(tmp_path, BLOWUP)
    (st,) = [s for s in scene.stats if s["kind"] == "cloth"]
    peak = st["peak_stretch"]
    assert peak > 2.0                                  # the number is still reported
    (w,) = scene.warnings
    assert w.message.startswith(f"cloth 'sheet' blew up: a structural spring reached "
                                f"{peak + 1:.3g} times its rest length (peak_stretch {peak:.3g}")
    assert (w.span.line, w.span.column) == _where(BLOWUP, "sheet")
    assert w.span.end_column == w.span.column + len("sheet")
    assert "smaller dt" in w.hint and "substeps" in w.hint and "stretch_limit 0.1" in w.hint


def test_a_cloth_that_settles_on_gentle_hills_is_quiet(tmp_path: Path) -> None:
    text = (SPIKES.replace("3 * abs(sin(2000 * x) * sin(2000 * z))",
                           "0.5 + 0.5 * sin(360 * x) * sin(360 * z)")
            .replace("resolution 129", "resolution 33").replace("dt 1/30", "dt 1/60"))
    scene = _build(tmp_path, text)
    (st,) = [s for s in scene.stats if s["kind"] == "cloth"]
    assert 0.0 < st["peak_stretch"] < 0.5
    assert scene.warnings == ()


def test_the_blow_up_threshold_follows_the_stretch_limit() -> None:
    from procc.compiler.kernels import cloth as C
    assert C.blown_up_strain(C.ClothSpec(nx=2, ny=2)) == 2.0
    assert C.blown_up_strain(C.ClothSpec(nx=2, ny=2, stretch_limit=1.0)) == 4.0
    assert C.blown_up_strain(C.ClothSpec(nx=2, ny=2, stretch_limit=None)) == 10.0


# ---- Julia sets -------------------------------------------------------------------------------


def test_an_undecided_julia_set_is_a_warning_and_a_decided_one_is_not(tmp_path: Path) -> None:
    text = ("escape near { kind julia  c [-0.75, 0.000000001]  resolution 8 x 8 }\n"
            "escape dust { kind julia  c [-0.012, 0.74]  iterations 50  resolution 8 x 8 }\n"
            "place near\nplace dust at [4, 0, 0]\n")
    scene = _build(tmp_path, text)
    near, dust = scene.stats
    assert near["connected"] == "undecided" and dust["connected"] is False
    (w,) = scene.warnings
    assert w.message.startswith("escape 'near': cannot tell whether this Julia set is connected")
    assert (w.span.line, w.span.column) == _where(text, "c [-0.75")
