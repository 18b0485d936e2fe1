"""Golden frames of two animations (tests/cases/animation/*.proc: particles and cloth): the
frames named in each file's `// golden frames:` line render to their goldens NAME.fK.png by
the image-diff rule; and a frame made in a run of all frames (the simulation going on from
frame to frame) is the same scene as that frame built alone (the simulation run from t = 0).
`pytest --update-golden` rewrites the goldens."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

import procc
from procc import animation, api
from imagediff import assert_matches_golden

CASES = sorted((Path(__file__).parent / "cases" / "animation").glob("*.proc"))


def _golden_frames(case: Path) -> list[int]:
    m = re.search(r"^// golden frames: ([\d ]+)$", case.read_text(), re.M)
    assert m is not None, f"{case.name} names no golden frames"
    return [int(k) for k in m.group(1).split()]


FRAMES = [(c, k) for c in CASES for k in _golden_frames(c)]


@pytest.mark.skipif(shutil.which("povray") is None, reason="povray is not installed")
@pytest.mark.parametrize("case, k", FRAMES, ids=[f"{c.stem}-f{k}" for c, k in FRAMES])
def test_golden_frame(case: Path, k: int, tmp_path: Path, update_golden: bool) -> None:
    scene = procc.build(str(case), frame=k)
    assert scene.frame == k and scene.frames > k
    actual = tmp_path / f"{case.stem}.f{k}.png"
    procc.render(scene, str(actual), quiet=True)
    assert_matches_golden(str(actual), str(case.with_name(f"{case.stem}.f{k}.png")),
                          update_golden)


@pytest.mark.parametrize("case", CASES, ids=[c.stem for c in CASES])
def test_a_frame_of_the_run_is_the_frame_built_alone(case: Path, tmp_path: Path) -> None:
    program = api.check(str(case))
    wanted = set(_golden_frames(case))
    made: dict[int, bytes] = {}

    def write(fopts: procc.Options, paths: dict[str, str]) -> None:
        if fopts.frame in wanted:
            made[fopts.frame] = procc.emit(api.build(program, fopts), "pov")
        else:
            api.build(program, fopts)
        for p in paths.values():
            Path(p).write_text("frame\n")
    first = api.build(program, procc.Options(check_only=True))
    last = max(wanted)
    animation.run([str(tmp_path / "f%03d.txt")], procc.Options(),
                  animation.Frames(first.frames, first.fps, 0, last), program.sources, write)
    for k in sorted(wanted):
        alone = procc.emit(procc.build(str(case), frame=k), "pov")
        assert made[k] == alone, f"frame {k} of the run differs from frame {k} built alone"
