"""`procc check` is the full check: every static error compile would meet, all in one run,
sorted and capped, with warnings; and it says ok exactly when compile succeeds."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import procc
from conftest import ROOT, ProcFile, run_procc

SIX_MISTAKES = """import "materials"
material hot { color [2, 0, 0] }
scene { camera { at [0, 2, -5]  look_at [0, 2] } }
particles p {
  emitter point { count 10 }
  collide blob(1)
}
lsystem l {
  axiom F
  iterations 2
  rules { F -> F[+F] }
  material { 1 nothere }
}
place sphere("big")
place box(1) material materials.barkk
place p
place l
"""

EXPECTED = [
    (2, 16, "colour components must be between 0 and 1"),
    (3, 41, "'look_at' must be a 3-vector like [1, 2, 3], got a vector of 2"),
    (6, 11, "cannot collide with blob"),
    (12, 16, "unknown material 'nothere'"),
    (14, 14, "'sphere radius' must be a number, got the string 'big'"),
    (15, 23, "module 'materials' has no member 'barkk'"),
]


def _errors(stderr: str) -> list[tuple[int, int, str]]:
    return [(int(m[1]), int(m[2]), m[3]) for m in
            re.finditer(r"^\S+?:(\d+):(\d+): error: (.*)$", stderr, re.M)]


def test_one_run_reports_every_independent_error_sorted(proc_file: ProcFile,
                                                        tmp_path: Path) -> None:
    src = proc_file(SIX_MISTAKES)
    checked = run_procc("check", str(src))
    assert checked.returncode == 1 and "Traceback" not in checked.stderr
    assert _errors(checked.stderr) == EXPECTED
    assert "hint: did you mean 'bark'?" in checked.stderr
    assert "     3 | scene { camera { at [0, 2, -5]  look_at [0, 2] } }\n" \
           "       |                                         ^^^^^^\n" in checked.stderr
    # compile stops at the first of them, and writes nothing
    out = tmp_path / "x.pov"
    compiled = run_procc(str(src), "-o", str(out))
    assert compiled.returncode == 1 and not out.exists()
    assert _errors(compiled.stderr) == EXPECTED[:1]


def test_each_mistake_alone_fails_check_as_it_fails_compile(proc_file: ProcFile,
                                                           tmp_path: Path) -> None:
    for i, snippet in enumerate(["place sphere([1, 2])\n",
                                 "scene { camera { look_at [0, 2] } }\n",
                                 'import "materials"\nplace box(1) material materials.barkk\n',
                                 "particles p { emitter point { count 1 }\n collide blob(1) }\n"
                                 "place p\n",
                                 "material m { color [0.5, 0.5] }\nplace sphere(1) material m\n",
                                 "place sphere(1 / 0)\n"]):
        src = proc_file(snippet, f"s{i}.proc")
        checked = run_procc("check", str(src))
        compiled = run_procc(str(src), "-o", str(tmp_path / f"s{i}.pov"))
        assert checked.returncode == compiled.returncode == 1, snippet
        assert _errors(checked.stderr) == _errors(compiled.stderr), snippet


def test_errors_are_capped_at_twenty_with_a_count_of_the_rest(proc_file: ProcFile) -> None:
    src = proc_file("".join(f"place sphere([{i}, 0])\n" for i in range(25)))
    checked = run_procc("check", str(src))
    assert checked.returncode == 1
    assert [e[0] for e in _errors(checked.stderr)] == list(range(1, 21))
    assert checked.stderr.rstrip().endswith("error: 5 errors more, not shown")
    with pytest.raises(procc.ProcErrors) as err:
        procc.check(str(src))
    assert len(err.value.errors) == 21


def test_check_does_not_run_the_kernels(proc_file: ProcFile) -> None:
    """A particle system of five million particles and a cloth of 500 x 500 are checked in
    seconds: their properties are read and checked, the simulations are not run."""
    src = proc_file("particles p { emitter point { count 5000000 }  duration 10 }\n"
                    "cloth c { grid 500 x 500  duration 5 }\nplace p\nplace c\n")
    checked = run_procc("check", str(src), timeout=30)
    assert checked.returncode == 0, checked.stderr
    assert checked.stdout == f"{src}: ok\n"


def test_every_example_passes_check() -> None:
    names = sorted(p.name for p in (ROOT / "examples").glob("*.proc"))
    for name in names:
        done = run_procc("check", "-q", f"examples/{name}", cwd=ROOT)
        assert done.returncode == 0 and done.stderr == "", (name, done.stderr)
