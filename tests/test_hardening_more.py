"""Hardening, continued: the time budget (--max-seconds, Options.max_seconds) in the API and in
threads, the source place of a union too dense to mesh, mesh headers that any file name keeps
to one ASCII line, and the number rows of large polyhedra."""

from __future__ import annotations

import signal
import threading
import time
import zipfile
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest

import procc
from procc.backends._fmt import array_rows, int_rows
from procc.compiler import ir
from procc.errors import LimitExceeded, OutOfTime, check_time, time_limit
from conftest import ROOT, ProcFile, run_procc

TREE = str(ROOT / "examples" / "tree.proc")

# Two bodies under mutual gravity for 9 million small steps: far longer to simulate than any
# budget below, with a progress update (a check of the budget) every step.
SLOW_BUILD = """\
particles pair {
  emitter point(center: [0, 0, 0]) { count 2  mass 1  velocity [0, 0, 1] }
  force nbody(G: 1)
  integrator rk4  dt 1/100000  duration 90
  render spheres(radius: 0.05)
}
place pair
"""


def _timed(fn: Callable[[], Any]) -> tuple[BaseException | None, float]:
    """The exception ``fn`` raised (None if it returned) and how long it ran."""
    start = time.monotonic()
    try:
        fn()
    except BaseException as err:  # noqa: BLE001  (the test inspects it)
        return err, time.monotonic() - start
    return None, time.monotonic() - start


def _in_thread(fn: Callable[[], Any]) -> tuple[BaseException | None, float]:
    out: list[tuple[BaseException | None, float]] = []
    worker = threading.Thread(target=lambda: out.append(_timed(fn)))
    worker.start()
    worker.join(120)
    assert not worker.is_alive() and out, "the worker thread never finished"
    return out[0]


# ---- the time budget -----------------------------------------------------------------------------


def test_build_keeps_to_max_seconds_in_the_main_thread() -> None:
    handler = signal.getsignal(signal.SIGALRM)
    err, spent = _timed(lambda: procc.build(SLOW_BUILD, max_seconds=1.0))
    assert isinstance(err, LimitExceeded)
    assert err.message == "the run took longer than 1 s (--max-seconds)" and err.span is None
    assert 0.9 < spent < 10
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)       # no alarm left behind
    assert signal.getsignal(signal.SIGALRM) is handler


def test_build_keeps_to_max_seconds_in_a_worker_thread() -> None:
    # No alarm reaches a thread: the simulation's progress updates check the budget.
    err, spent = _in_thread(lambda: procc.build(SLOW_BUILD, procc.Options(max_seconds=0.5)))
    assert isinstance(err, LimitExceeded)
    assert err.message == "the run took longer than 0.5 s (--max-seconds)"
    assert 0.45 < spent < 10


def test_a_budget_large_enough_changes_nothing_and_restores_the_alarm() -> None:
    def before(signum: int, frame: Any) -> None:
        raise AssertionError("the caller's alarm went off early")
    old = signal.signal(signal.SIGALRM, before)
    signal.setitimer(signal.ITIMER_REAL, 50.0)       # someone else's alarm, due later
    try:
        scene = procc.build("place sphere(2)\n", max_seconds=30)
        assert signal.getsignal(signal.SIGALRM) is before
        left = signal.getitimer(signal.ITIMER_REAL)[0]
        assert 45.0 < left <= 50.0                   # given back, less the time spent
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    assert [p.shape for p in scene.objects] == [ir.Sphere(2.0)]


def test_the_tighter_of_two_nested_budgets_counts() -> None:
    def work() -> None:
        with time_limit(0.3):
            with time_limit(100.0):                  # later than the one around it: no effect
                while True:
                    check_time()
    err, spent = _in_thread(work)
    assert isinstance(err, OutOfTime) and err.seconds == 0.3
    assert 0.29 < spent < 5


def test_max_seconds_stops_a_long_boolean_from_the_command_line(tmp_path: Path) -> None:
    # Meshing the tree is about a minute of manifold3d booleans, where no alarm reaches
    # Python: the boolean is cancelled when the budget runs out (it used to run to its end).
    start = time.monotonic()
    done = run_procc(TREE, "-o", "tree.stl", "--max-seconds", "3", "-q", cwd=tmp_path)
    spent = time.monotonic() - start
    assert (done.returncode, done.stderr) == (
        1, "procc: error: the run took longer than 3 s (--max-seconds)\n")
    assert spent < 20
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_write_keeps_to_max_seconds_in_a_worker_thread(tmp_path: Path) -> None:
    scene = procc.build(TREE)
    out = tmp_path / "tree.stl"
    err, spent = _in_thread(lambda: procc.write(scene, str(out), max_seconds=2.0))
    assert isinstance(err, LimitExceeded)
    assert err.message == "the run took longer than 2 s (--max-seconds)"
    assert 1.9 < spent < 15
    assert list(tmp_path.iterdir()) == []            # nothing written, no temporary file


def test_a_sandboxed_run_has_its_time_limit_in_the_api() -> None:
    err, spent = _timed(lambda: procc.build(SLOW_BUILD, sandbox=True, max_seconds=0.5))
    assert isinstance(err, LimitExceeded) and "0.5 s (--max-seconds)" in err.message
    assert spent < 10


# ---- a union too dense to mesh ---------------------------------------------------------------------


def test_a_union_too_dense_to_mesh_names_its_object(proc_file: ProcFile, tmp_path: Path) -> None:
    # 6401 unit boxes in one spot: 20,480,000 overlapping pairs.  A lone box comes first and
    # shares the boxes' template, so the crowded statement must be found among merged parts.
    src = proc_file("place box([1, 1, 1]) at [50, 0, 0]\n"
                    "repeat i in 0..6400 {\n"
                    "  place box([1, 1, 1]) at [i * 0.0001, 0, 0]\n"
                    "}\n")
    done = run_procc(str(src), "-o", "crowd.stl", "-q", cwd=tmp_path)
    assert done.returncode == 1
    assert done.stderr == (
        f"{src}:3:9: error: more than 20,000,000 pairs of overlapping parts in one union: "
        "too dense to mesh\n"
        "     3 |   place box([1, 1, 1]) at [i * 0.0001, 0, 0]\n"
        "       |         " + "^" * 36 + "\n"
        "  hint: fewer or smaller parts where they crowd together\n")
    assert not (tmp_path / "crowd.stl").exists()


# ---- mesh headers ----------------------------------------------------------------------------------


def _headers(folder: Path) -> dict[str, Any]:
    obj = (folder / "x.obj").read_bytes()
    ply = (folder / "x.ply").read_bytes()
    stl = (folder / "x.stl").read_bytes()
    with zipfile.ZipFile(folder / "x.3mf") as z:
        model = z.read("3D/3dmodel.model").decode("utf-8")
    ply_head = ply[:ply.index(b"end_header\n")].decode("ascii").splitlines()
    return {"obj": obj.decode("ascii").splitlines()[:3], "ply": ply_head[:3],
            "stl": stl[:80].decode("ascii").rstrip(" "),
            "title": [ln for ln in model.splitlines() if "Title" in ln]}


@pytest.mark.parametrize("name, shown", [("é.proc", "\\xe9.proc"),
                                         ("two\nlines.proc", "two\\nlines.proc"),
                                         ("tab\there\r.proc", "tab\\there\\r.proc")])
def test_mesh_headers_are_one_ascii_line_whatever_the_file_name(
        proc_file: ProcFile, tmp_path: Path, name: str, shown: str) -> None:
    proc_file("place box([1, 2, 3])\n", name=name)
    done = run_procc(name, "-o", "x.obj", "-o", "x.ply", "-o", "x.stl", "-o", "x.3mf", "-q",
                     cwd=tmp_path)
    assert (done.returncode, done.stderr) == (0, "")
    h = _headers(tmp_path)
    assert h["obj"] == [f"# procc OBJ export from {shown}",
                        "# z up, right-handed; faces counter-clockwise seen from outside",
                        "o procc"]
    assert h["ply"] == ["ply", "format binary_little_endian 1.0",
                        f"comment procc export from {shown} (z up)"]
    assert h["stl"] == f"procc binary STL, z up, from {shown}"
    assert h["title"] == [f'<metadata name="Title">{shown}</metadata>']
    # the geometry is all there: 8 vertices and 12 triangles of a 1 x 2 x 3 box
    obj = (tmp_path / "x.obj").read_text(encoding="ascii").splitlines()
    assert sum(ln.startswith("v ") for ln in obj) == 8
    assert sum(ln.startswith("f ") for ln in obj) == 12


@pytest.mark.parametrize("name, shown", [("a-->b é.proc", "a-\\x2d>b \\xe9.proc"),
                                         ("two\nlines.proc", "two\\nlines.proc")])
def test_text_headers_are_one_line_whatever_the_file_name(
        proc_file: ProcFile, tmp_path: Path, name: str, shown: str) -> None:
    """The .pov, .scad and .svg comments name the scene on one line; in the SVG, a '-->' in the
    name cannot close the XML comment early."""
    proc_file("lsystem k {\n  axiom F\n}\nplace k\n", name=name)
    done = run_procc(name, "-o", "x.pov", "-o", "x.scad", "-o", "x.svg", "-q", cwd=tmp_path)
    assert (done.returncode, done.stderr) == (0, "")
    pov = (tmp_path / "x.pov").read_text().splitlines()[0]
    scad = (tmp_path / "x.scad").read_text().splitlines()
    svg = (tmp_path / "x.svg").read_text().splitlines()
    plain = shown.replace("\\x2d", "-")
    assert pov.startswith("// Generated by procc ") and pov.endswith(f" from {plain}")
    assert f"// Generated by procc from {plain}" in scad
    assert svg[1] == f"<!-- Generated by procc from {shown} -->"
    assert sum("-->" in ln for ln in svg) == 1


# ---- number rows of polyhedra ----------------------------------------------------------------------


def _rows_one_by_one(a: np.ndarray, fmt: str, brackets: str, per_line: int) -> str:
    items = [brackets[0] + ",".join(fmt % (0.0 if x == 0 else x) for x in row) + brackets[1]
             for row in a.tolist()]
    return ",\n".join(",".join(items[i:i + per_line]) for i in range(0, len(items), per_line))


@pytest.mark.parametrize("n", [0, 1, 4, 5, 65536, 65539])
def test_polyhedron_rows_are_every_number_formatted_alone(n: int) -> None:
    """The rows the OpenSCAD and POV-Ray backends write large meshes with, against numbers
    formatted one at a time (any faster formatter must keep these bytes)."""
    rng = np.random.default_rng(n)
    pts = rng.normal(size=(n, 3)) * 10.0 ** rng.integers(-12, 12, size=(n, 1))
    if n:
        pts[0] = [-0.0, 1e-300, -123456.7891234]
    faces = rng.integers(0, 2 ** 31 - 1, size=(n, 3))
    assert array_rows(pts, digits=10, brackets="[]") == _rows_one_by_one(pts, "%.10g", "[]", 4)
    assert array_rows(pts) == _rows_one_by_one(pts, "%.8g", "<>", 4)
    assert int_rows(faces, brackets="[]") == _rows_one_by_one(faces, "%d", "[]", 6)
    if n:
        assert array_rows(pts[:1], digits=10, brackets="[]") == "[0,1e-300,-123456.7891]"
