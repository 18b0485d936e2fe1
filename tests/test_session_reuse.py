"""Builds kept across edits (what procc watch does between saves): a declaration whose content,
and the content of all it names, did not change is not built again; one that changed, or that
names a param, let or declaration that changed, or built under other options, is."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import procc
from procc.settings import Options

SCENE = """param tilt = 25
terrain hills { size [4, 1, 4]  resolution 33  height 0.3 * sin(180 * x) }
lsystem plant {
  axiom F
  iterations 2  angle tilt
  rules { F -> F[+F]F[-F]F }
}
place hills
place plant at [1, 0, 0]
place sphere(0.2) at [0, 1, 0]
"""


def _build(path: Path, text: str, session: dict[Any, Any], **kw: Any) -> Any:
    path.write_text(text, encoding="utf-8")
    return procc.evaluator(str(path), Options(session=session, **kw))


def test_an_unchanged_declaration_is_kept_and_a_changed_one_built_again(tmp_path: Path) -> None:
    path, session = tmp_path / "s.proc", {}
    first = _build(path, SCENE, session)
    # a placement moves: neither declaration changed, both builds are the same objects
    second = _build(path, SCENE.replace("[1, 0, 0]", "[2, 0, 0]"), session)
    assert second.built["hills"] is first.built["hills"]
    assert second.built["plant"] is first.built["plant"]
    # the plant's body changes: it is built again, the terrain is still kept
    third = _build(path, SCENE.replace("iterations 2", "iterations 3"), session)
    assert third.built["hills"] is first.built["hills"]
    assert third.built["plant"] is not first.built["plant"]
    assert (first.built["plant"].stats["segments"], third.built["plant"].stats["segments"]) \
        == (25, 125)


def test_a_changed_param_rebuilds_what_names_it(tmp_path: Path) -> None:
    path, session = tmp_path / "s.proc", {}
    text = SCENE
    first = _build(path, text, session)
    second = _build(path, text.replace("tilt = 25", "tilt = 40"), session)
    assert second.built["hills"] is first.built["hills"]         # it does not name tilt
    assert second.built["plant"] is not first.built["plant"]
    assert procc.emit(second.scene, "pov") != procc.emit(first.scene, "pov")


def test_other_options_rebuild(tmp_path: Path) -> None:
    path, session = tmp_path / "s.proc", {}
    text = SCENE
    first = _build(path, text, session)
    by_define = _build(path, text, session, defines={"tilt": 30})
    assert by_define.built["plant"] is not first.built["plant"]
    by_seed = _build(path, text, session, seed=3)
    assert by_seed.built["hills"] is not first.built["hills"]


def test_a_kept_build_reports_its_warnings_again(tmp_path: Path) -> None:
    path, session = tmp_path / "s.proc", {}
    text = ("lsystem l {\n  axiom F\n  iterations 1\n  rules { F -> F[+F] }\n"
            "  tropism [0, -1, 0]\n}\nplace l\nplace sphere(1)\n")
    path.write_text(text, encoding="utf-8")
    first = procc.build(str(path), Options(session=session))
    moved = text.replace("place sphere(1)", "place sphere(2)")
    path.write_text(moved, encoding="utf-8")
    second = procc.build(str(path), Options(session=session))
    assert [w.message for w in first.warnings] == [w.message for w in second.warnings]
    assert any("tropism" in w.message for w in second.warnings)
