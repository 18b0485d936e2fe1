"""The command line: --version, help per command, one --max flag per limit, -Werror, progress
lines, and the API's scene-as-text."""

from __future__ import annotations

import io
import re
import shutil
from importlib import metadata
from pathlib import Path

import pytest

import procc
from procc import progress
from procc.limits import LIMITS, markdown_table
from conftest import ROOT, ProcFile, run_procc

RENDER_ONLY = ("--size", "--quality", "--renderer", "--scad-mode")
UNBALANCED = "lsystem p {\n  axiom F\n  iterations 2\n  rules { F -> F[+F }\n}\nplace p\n"


def test_version_names_procc_python_libraries_and_renderers() -> None:
    r = run_procc("--version")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert re.fullmatch(rf"procc {re.escape(procc.__version__)} \(Python 3\.\d+\.\d+\)", lines[0])
    table = dict(re.findall(r"^  (\S+)\s+(.+)$", r.stdout, re.M))
    for lib in ("lark", "numpy", "scipy", "manifold3d", "pillow"):
        assert table[lib] == metadata.version(lib)
    if shutil.which("povray"):
        assert re.match(r"3\.\d+\.\d+", table["POV-Ray"]), table["POV-Ray"]
    else:
        assert table["POV-Ray"] == "not found"
    if shutil.which("openscad"):
        assert re.match(r"20\d\d\.\d\d", table["OpenSCAD"]), table["OpenSCAD"]


def test_help_lists_the_commands_and_each_command_only_its_options() -> None:
    top = run_procc("--help").stdout
    usage = top[:top.index("\n\n")]
    for cmd in ("check", "dump", "stats", "eval"):
        assert f"procc {cmd} " in usage
    for opt in RENDER_ONLY + ("-o OUT", "--version", "--max-work"):
        assert opt in top
    for cmd in ("check", "dump", "stats"):
        text = run_procc(cmd, "--help").stdout
        assert not [o for o in RENDER_ONLY if o in text], cmd
        for lim in LIMITS:
            assert lim.flag in text
        assert "-Werror" in text and "--seed" in text
    ev = run_procc("eval", "--help").stdout
    assert "--seed" in ev and "--max-" not in ev and "--size" not in ev


def test_the_docs_limits_table_is_the_limits_module() -> None:
    doc = (ROOT / "docs" / "language.md").read_text(encoding="utf-8")
    block = re.search(r"<!-- limits: .*? -->\n(.*?)\n<!-- end of limits -->", doc, re.S)
    assert block is not None and block.group(1) == markdown_table()
    assert "20 000 000 000" in block.group(1)          # the escape-time work limit is there


@pytest.mark.parametrize("flag, text, needle", [
    ("--max-repeat", "repeat i in 1..10 { place sphere(0.1) at [i, 0, 0] }\n", "--max-repeat"),
    ("--max-work", "escape m { resolution 64 x 64  iterations 100 }\nplace m\n", "--max-work"),
    ("--max-steps", "particles p { emitter point { count 1 }  dt 0.01  duration 1 }\nplace p\n",
     "--max-steps"),
    ("--max-cells", "cloud c { resolution 32 }\nplace c\n", "--max-cells"),
])
def test_each_limit_can_be_changed_from_the_command_line(proc_file: ProcFile, flag: str,
                                                         text: str, needle: str) -> None:
    src = proc_file(text)
    assert run_procc("check", str(src)).returncode == 0
    low = run_procc("check", str(src), flag, "5")
    assert low.returncode == 1 and "Traceback" not in low.stderr
    assert needle in low.stderr                     # the hint names the flag that raises it


def test_the_word_limit_bites_when_the_word_is_derived(proc_file: ProcFile,
                                                      tmp_path: Path) -> None:
    """`check` runs no kernel, so a limit on what a kernel makes is met when compiling."""
    src = proc_file("lsystem l {\n  axiom F\n  iterations 6\n  rules { F -> FF }\n}\nplace l\n")
    out = tmp_path / "l.pov"
    assert run_procc(str(src), "-o", str(out)).returncode == 0
    low = run_procc(str(src), "-o", str(tmp_path / "low.pov"), "--max-modules", "40")
    assert low.returncode == 1 and "--max-modules" in low.stderr
    assert not (tmp_path / "low.pov").exists()


def test_raising_the_work_limit_lets_a_big_image_through(proc_file: ProcFile) -> None:
    src = proc_file("escape m { resolution 16384 x 16384  iterations 100 }\nplace m\n")
    refused = run_procc("check", str(src))
    assert refused.returncode == 1 and "too much work" in refused.stderr
    assert "--max-work N" in refused.stderr
    assert run_procc("check", str(src), "--max-work", "3e10", "--max-memory", "65536").returncode == 0


def test_image_and_import_limits(proc_file: ProcFile, tmp_path: Path) -> None:
    src = proc_file("place sphere(1)\n")
    big = run_procc(str(src), "-o", str(tmp_path / "x.png"), "--size", "300x200",
                    "--max-image", "256")
    assert big.returncode == 1 and "--max-image" in big.stderr
    proc_file('import "b"\nplace sphere(1)\n', "a.proc")
    proc_file('import "c"\n', "b.proc")
    proc_file('material red { color [1, 0, 0] }\n', "c.proc")
    assert run_procc("check", str(tmp_path / "a.proc")).returncode == 0
    deep = run_procc("check", str(tmp_path / "a.proc"), "--max-imports", "1")
    assert deep.returncode == 1 and "imports nested more than 1 deep" in deep.stderr
    assert "--max-imports" in deep.stderr


def test_the_triangle_limit_reaches_the_mesh_backend(proc_file: ProcFile, tmp_path: Path) -> None:
    src = proc_file("place sphere(1)\nplace box(1) at [3, 0, 0]\n")
    assert run_procc(str(src), "-o", str(tmp_path / "ok.stl")).returncode == 0
    low = run_procc(str(src), "-o", str(tmp_path / "low.stl"), "--max-triangles", "100")
    assert low.returncode == 1 and "more than the limit of 100" in low.stderr
    assert "--max-triangles N" in low.stderr and not (tmp_path / "low.stl").exists()


def test_nesting_and_source_limits(proc_file: ProcFile) -> None:
    deep = proc_file("let x = " + "(" * 20 + "1" + ")" * 20 + "\nplace sphere(x)\n")
    assert run_procc("check", str(deep)).returncode == 0
    low = run_procc("check", str(deep), "--max-nesting", "10")
    assert low.returncode == 1 and "brackets nested more than 10 deep" in low.stderr
    assert "--max-nesting N" in low.stderr
    big = proc_file("place sphere(1)\n" + "// " + "x" * (1 << 20) + "\n", "big.proc")
    assert run_procc("check", str(big)).returncode == 0
    small = run_procc("check", str(big), "--max-source", "1")
    assert small.returncode == 1 and "more than the limit of 1,048,576" in small.stderr
    assert "--max-source N" in small.stderr
    assert run_procc("dump", str(deep), "--stage", "tokens", "--max-nesting", "10").returncode == 1


def test_limits_take_whole_numbers_and_respect_ceilings(proc_file: ProcFile) -> None:
    src = proc_file("place sphere(1)\n")
    for bad in ("0", "-3", "1.5", "lots"):
        r = run_procc("check", str(src), "--max-repeat", bad)
        assert r.returncode == 2 and "--max-repeat" in r.stderr and "Traceback" not in r.stderr
    over = run_procc("check", str(src), "--max-nesting", "100000")
    assert over.returncode == 1 and "at most 2,000" in over.stderr


def test_warnings_print_and_werror_refuses(proc_file: ProcFile, tmp_path: Path) -> None:
    src = proc_file(UNBALANCED)
    out = tmp_path / "p.pov"
    ok = run_procc(str(src), "-o", str(out))
    assert ok.returncode == 0 and out.exists()
    assert f"{src}:4:17: warning: unbalanced brackets" in ok.stderr
    strict = tmp_path / "strict.pov"
    refused = run_procc(str(src), "-o", str(strict), "-Werror")
    assert refused.returncode == 1 and not strict.exists()
    assert "warning: unbalanced brackets" in refused.stderr
    assert "1 warning treated as errors (-Werror)" in refused.stderr
    checked = run_procc("check", str(src))
    assert checked.returncode == 0 and "warning: unbalanced" in checked.stderr
    assert run_procc("check", str(src), "--werror").returncode == 1
    stats = run_procc("stats", str(src), "-Werror")
    assert stats.returncode == 1 and stats.stdout == ""


def test_build_takes_the_text_of_a_scene(proc_file: ProcFile) -> None:
    scene = procc.build("place box(2)")
    assert scene.objects[0].shape.size == (2.0, 2.0, 2.0)
    text = "repeat i in 1..3 { place sphere(1 +- 0.5) at [i * 3, 0, 0] }\n"
    from_text = [o.shape.radius for o in procc.build(text).objects]
    from_file = [o.shape.radius for o in procc.build(str(proc_file(text))).objects]
    assert from_text == from_file and len(set(from_text)) == 3
    with pytest.raises(procc.ProcError) as err:
        procc.build("place sphere(1\n")
    assert str(err.value).startswith("<string>:")
    with pytest.raises(procc.ProcError, match="no such file"):
        procc.build("missing.proc")
    assert procc.build('import "plants"\nplace plants.grass\n').objects


class _Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_progress_in_a_log_is_one_line_per_stage_with_its_time(monkeypatch: pytest.MonkeyPatch
                                                                ) -> None:
    clock = _Clock()
    monkeypatch.setattr(progress.time, "monotonic", clock)
    monkeypatch.setattr(progress, "_enabled", None)      # (an in-process cli.main may set it)
    monkeypatch.setenv("PROCC_PROGRESS", "log")
    out = io.StringIO()
    with progress.Progress("simulate rain", 100, out) as bar:
        for step in range(1, 101):
            clock.now += 0.25                  # 25 s in all: lines at 10 s and 20 s
            bar.update(step)
    with progress.stage("write x.pov", out):
        clock.now += 0.1                       # too short to be logged
    with progress.stage("build x.proc", out):
        clock.now += 2.0
    assert out.getvalue().splitlines() == [
        "procc: simulate rain: 40% after 10.0 s, about 15.0 s left",
        "procc: simulate rain: 80% after 20.0 s, about 5.0 s left",
        "procc: simulate rain: done in 25.0 s",
        "procc: build x.proc: done in 2.0 s",
    ]


def test_progress_on_a_terminal_is_a_bar_with_an_eta(monkeypatch: pytest.MonkeyPatch) -> None:
    clock = _Clock()
    monkeypatch.setattr(progress.time, "monotonic", clock)
    monkeypatch.setattr(progress, "_enabled", None)
    monkeypatch.setenv("PROCC_PROGRESS", "bar")
    out = io.StringIO()
    with progress.Progress("render", 200, out) as bar:
        clock.now += 30.0
        bar.update(50)
        shown = out.getvalue()
    assert "render [#######" in shown and " 25% 30.0 s ETA 1 min 30 s" in shown
    assert out.getvalue().endswith("\r")          # wiped at the end
    monkeypatch.setenv("PROCC_PROGRESS", "off")
    quiet = io.StringIO()
    with progress.Progress("render", 2, quiet) as bar:
        clock.now += 30.0
        bar.update(1)
    assert quiet.getvalue() == ""
