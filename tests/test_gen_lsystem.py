"""L-systems through the language: ABOP's published values, reproduced from .proc text."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import procc
from procc.errors import EvalError, LimitExceeded, ProcError


def _stats(tmp_path: Path, text: str, **kw: object) -> dict:
    p = tmp_path / "l.proc"
    p.write_text(text)
    scene = procc.build(str(p), **kw)
    return {s["name"]: s for s in scene.stats}


def _word(tmp_path: Path, text: str, step: int | None = None, seed: int = 0) -> str:
    p = tmp_path / "w.proc"
    p.write_text(text)
    ev = procc.evaluator(str(p), seed=seed)
    (built,) = ev.built.values()
    return built.extra["dump_word"](step).strip()


def _lsys(axiom: str, rules: str, angle: float = 90, n: int = 1, extra: str = "") -> str:
    return (f"lsystem t {{\n  axiom {axiom}\n  iterations {n}\n  angle {angle}\n{extra}\n"
            f"  rules {{\n{rules}\n  }}\n}}\nplace t\n")


# ---- ABOP word lengths, segment counts and end points (shared/reference/VALUES.md) ------------

ABOP = [
    # name, axiom, rules, angle, n, length, segments
    ("1.6 quadratic Koch island", "F-F-F-F", "F -> F-F+F+FF-F-F+F", 90, 3, 3803, 2048),
    ("1.7b quadratic snowflake", "-F", "F -> F+F-F-F+F", 90, 4, 1250, 625),
    ("1.24a", "F", "F -> F[+F]F[-F]F", 25.7, 5, 7811, 3125),
    ("1.24b", "F", "F -> F[+F]F[-F][F]", 20, 5, 9373, 3125),
    ("1.24c", "F", "F -> FF-[-F+F+F]+[+F-F-F]", 22.5, 4, 11116, 4096),
    ("1.24d", "X", "X -> F[+X]F[-X]+X\nF -> FF", 20, 7, 13956, 4118),
    ("1.24e", "X", "X -> F[+X][-X]FX\nF -> FF", 25.7, 7, 12863, 4118),
    ("1.24f", "X", "X -> F-[[X]+X]+F[+FX]-X\nF -> FF", 22.5, 5, 6263, 1488),
]


@pytest.mark.parametrize("name,axiom,rules,angle,n,length,segs", ABOP, ids=[r[0] for r in ABOP])
def test_abop_lengths_and_segments(tmp_path: Path, name: str, axiom: str, rules: str,
                                   angle: float, n: int, length: int, segs: int) -> None:
    st = _stats(tmp_path, _lsys(axiom, rules, angle, n))["t"]
    assert st["modules"] == length
    assert st["segments"] == segs


def test_koch_island_word_lengths_and_closure(tmp_path: Path) -> None:
    lengths = [_stats(tmp_path, _lsys("F-F-F-F", "F -> F-F+F+FF-F-F+F", 90, n))["t"]["modules"]
               for n in range(4)]
    assert lengths == [7, 59, 475, 3803]
    end = _stats(tmp_path, _lsys("F-F-F-F", "F -> F-F+F+FF-F-F+F", 90, 3))["t"]["end"]
    assert np.allclose(end, 0, atol=1e-9)


def test_snowflake_lengths(tmp_path: Path) -> None:
    got = [_stats(tmp_path, _lsys("-F", "F -> F+F-F-F+F", 90, n))["t"]["modules"]
           for n in range(5)]
    assert got == [2, 10, 50, 250, 1250]


def test_fig_1_24a_ends_at_243(tmp_path: Path) -> None:
    got = [_stats(tmp_path, _lsys("F", "F -> F[+F]F[-F]F", 25.7, n))["t"]["modules"]
           for n in range(6)]
    assert got == [1, 11, 61, 311, 1561, 7811]
    st = _stats(tmp_path, _lsys("F", "F -> F[+F]F[-F]F", 25.7, 5))["t"]
    assert np.allclose(st["end"], [0, 243, 0], atol=1e-9)


def test_turtle_left_turn_convention(tmp_path: Path) -> None:
    st = _stats(tmp_path, _lsys("F+F", "", 90, 0))["t"]
    assert np.allclose(st["end"], [-1, 1, 0], atol=1e-12)


# ---- the lecture's notation --------------------------------------------------------------------

LECTURE = """lsystem lecture(n = 2) {
  branches left_right
  axiom B
  iterations n
  rules {
    A -> AA
    B -> A[B]AA(B)
  }
}
place lecture(n: N)
"""


def test_lecture_notation_derivation_and_lengths(tmp_path: Path) -> None:
    assert _word(tmp_path, LECTURE.replace("N", "2")) == "AA[A[B]AA(B)]AAAA(A[B]AA(B))"
    lengths = [_stats(tmp_path, LECTURE.replace("N", str(n)))[f"lecture(n={n})"]["modules"]
               for n in range(7)]
    assert lengths == [1, 9, 28, 72, 172, 396, 892]


# ---- stochastic, context-sensitive, parametric ------------------------------------------------

STOCH = _lsys("F", "F -> F[+F]F[-F]F : 0.33\nF -> F[+F]F : 0.33\nF -> F[-F]F : 0.34", 25.7, 5)


def test_stochastic_fig_1_27_statistics(tmp_path: Path) -> None:
    p = tmp_path / "s.proc"
    p.write_text(STOCH)
    segs = np.array([procc.build(str(p), seed=s).stats[0]["segments"] for s in range(160)])
    assert segs.min() >= 243 and segs.max() <= 3125
    # E[segs] = 3.66^5 = 656.758; the sample mean is within 4 standard errors
    se = segs.std(ddof=1) / np.sqrt(len(segs))
    assert abs(segs.mean() - 3.66 ** 5) < 4 * se
    assert procc.build(str(p), seed=7).stats[0]["segments"] == \
        procc.build(str(p), seed=7).stats[0]["segments"]


def test_stochastic_stream_is_per_lsystem(tmp_path: Path) -> None:
    base = STOCH
    other = base + "lsystem u {\n axiom F\n iterations 3\n rules { F -> F[+F]F : 0.5\n" \
                   " F -> FF : 0.5 }\n}\nplace u at [5, 0, 0]\n"
    a = _stats(tmp_path, base, seed=3)["t"]
    b = _stats(tmp_path, other, seed=3)["t"]
    assert a["segments"] == b["segments"] and a["bbox"] == b["bbox"]


def test_signal_propagation(tmp_path: Path) -> None:
    text = _lsys("baaaaaaaa", "b < a -> b\nb -> a", 90, 1)
    words = [_word(tmp_path, text, step=n) for n in range(1, 4)]
    assert words == ["abaaaaaaa", "aabaaaaaa", "aaabaaaaa"]


def test_bracketed_context_matches_and_does_not_match(tmp_path: Path) -> None:
    word = "ABC[DE][SG[HI[JK]L]MNO]"
    yes = _lsys(word, "BC < S > G[H]M -> X", 90, 1)
    assert _word(tmp_path, yes) == "ABC[DE][XG[HI[JK]L]MNO]"
    no = _lsys(word, "H > I[K]L -> Y", 90, 1)
    assert _word(tmp_path, no) == word


def test_parametric_derivation_abop_1_10_1(tmp_path: Path) -> None:
    rules = ("A(x, y) : y <= 3 -> A(x*2, x+y)\nA(x, y) : y > 3 -> B(x)A(x/y, 0)\n"
             "B(x) : x < 1 -> C\nB(x) : x >= 1 -> B(x-1)")
    text = _lsys("B(2)A(4,4)", rules, 90, 1)
    got = [_word(tmp_path, text, step=n) for n in range(1, 6)]
    assert got == ["B(1)B(4)A(1,0)", "B(0)B(3)A(2,1)", "CB(2)A(4,3)", "CB(1)A(8,7)",
                   "CB(0)B(8)A(1.14286,0)"]


def test_fig_1_39_total_length(tmp_path: Path) -> None:
    text = _lsys("A(1)", "A(s) -> F(s)[+A(s/R)][-A(s/R)]", 85, 10,
                 extra="  define { R = 1.456 }")
    p = tmp_path / "f.proc"
    p.write_text(text)
    ev = procc.evaluator(str(p))
    built = ev.built["t"]
    res = built.extra["turtle"]
    assert len(res.starts) == 1023
    total = np.linalg.norm(res.ends - res.starts, axis=1).sum()
    assert total == pytest.approx(((2 / 1.456) ** 10 - 1) / ((2 / 1.456) - 1), rel=1e-9)
    assert total == pytest.approx(61.3337, abs=1e-4)


def test_query_modules(tmp_path: Path) -> None:
    text = _lsys("A", "A -> F(1) ?P(0, 0, 0) - A\nF(k) -> F(k + 1)", 90, 2)
    assert _word(tmp_path, text) == "F(2)?P(0,2,0)-F(1)?P(1,2,0)-A"


def test_declared_modules_match_longest_first(tmp_path: Path) -> None:
    text = _lsys("Apex", "Apex -> F Apex\nA -> B", 90, 2, extra="  modules Ap, Apex")
    assert _word(tmp_path, text) == "FFApex"


def test_interpret_is_not_fed_back(tmp_path: Path) -> None:
    text = _lsys("A", "A -> AB", 90, 3) .replace(
        "place t", "place t").replace("  rules {", "  interpret { B -> F }\n  rules {")
    st = _stats(tmp_path, text)["t"]
    assert st["modules"] == 4          # ABBB: interpretation does not rewrite the word
    assert st["segments"] == 3          # but each B draws


def test_iterations_from_param_and_define(tmp_path: Path) -> None:
    text = "param k = 3\n" + _lsys("F", "F -> FF", 90, 0).replace("iterations 0", "iterations k")
    p = tmp_path / "p.proc"
    p.write_text(text)
    assert procc.build(str(p)).stats[0]["segments"] == 8
    assert procc.build(str(p), defines={"k": 5}).stats[0]["segments"] == 32


def test_growth_budget_names_step_and_size(tmp_path: Path) -> None:
    text = _lsys("F", "F -> FFFFFFFFFF", 90, 9)
    p = tmp_path / "g.proc"
    p.write_text(text)
    with pytest.raises(LimitExceeded) as err:
        procc.build(str(p), max_modules=1_000_000)
    assert "step 7" in err.value.message and "10,000,000" in err.value.message
    assert err.value.span is not None and err.value.span.line == 1


def test_tropism_bends_toward_vector(tmp_path: Path) -> None:
    plain = _stats(tmp_path, _lsys("+(30)FFFFFFFF", "", 90, 0))["t"]["end"]
    bent = _stats(tmp_path, _lsys("+(30)FFFFFFFF", "", 90, 0,
                                  extra="  tropism [0, -1, 0] 0.3"))["t"]["end"]
    assert bent[1] < plain[1]           # pulled down toward T = -y


def test_arity_mismatch_is_an_error_with_span(tmp_path: Path) -> None:
    text = _lsys("A(1, 2)", "A(x, y) -> A(x, y, 3)", 90, 1)
    p = tmp_path / "a.proc"
    p.write_text(text)
    with pytest.raises(ProcError) as err:
        procc.build(str(p))
    assert "takes 2 parameters, got 3" in err.value.message


def test_unknown_surface_has_hint(tmp_path: Path) -> None:
    p = tmp_path / "s.proc"
    p.write_text(_lsys("F~lef", "", 90, 0))
    with pytest.raises(EvalError) as err:
        procc.build(str(p))
    assert "~lef" in err.value.message


def test_cli_dump_word_segments_and_stats_json(tmp_path: Path) -> None:
    p = tmp_path / "c.proc"
    p.write_text(_lsys("F", "F -> F+F", 90, 2))
    run = lambda *a: subprocess.run([sys.executable, "-m", "procc", *a], capture_output=True,
                                    text=True, timeout=120)
    r = run("dump", str(p), "--stage", "word", "-q")
    assert r.returncode == 0 and r.stdout.strip() == "F+F+F+F"
    r = run("dump", str(p), "--stage", "word", "--step", "1", "-q")
    assert r.stdout.strip() == "F+F"
    r = run("dump", str(p), "--stage", "segments", "-q")
    header, *lines = r.stdout.splitlines()
    assert header == "# x0 y0 z0 x1 y1 z1 width"
    rows = [list(map(float, line.split())) for line in lines]
    assert len(rows) == 4 and rows[0] == [0, 0, 0, 0, 1, 0, 0.1]
    assert np.allclose(rows[1][:6], [0, 1, 0, -1, 1, 0])
    r = run("stats", str(p), "--json", "-q")
    obj = json.loads(r.stdout)["objects"][0]
    assert obj["name"] == "t" and obj["kind"] == "lsystem" and obj["segments"] == 4
    assert obj["modules"] == 7 and np.allclose(obj["end"], [0, 0, 0], atol=1e-12)  # a square
    assert np.allclose(obj["bbox"], [[-1, 0, 0], [0, 1, 0]], atol=1e-12)


def test_dump_segments_reads_back_exactly(tmp_path: Path) -> None:
    # 25.7 degrees and a tropism: coordinates that %g (six digits) would round
    p = tmp_path / "r.proc"
    p.write_text(_lsys("F", "F -> F[+F]F[-F]F", 25.7, 3, "  tropism [0, -1, 0] 0.2\n"
                       "  width 0.1  width_decay 0.7"))
    r = subprocess.run([sys.executable, "-m", "procc", "dump", str(p), "--stage", "segments",
                        "-q"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    header, *lines = r.stdout.splitlines()
    assert header.split() == ["#", "x0", "y0", "z0", "x1", "y1", "z1", "width"]
    got = np.array([[float(v) for v in line.split()] for line in lines])
    res = procc.evaluator(str(p)).built["t"].extra["turtle"]
    want = np.column_stack([res.starts, res.ends, res.widths])
    assert got.shape == want.shape == (125, 7)
    assert np.array_equal(got, want)                               # bit for bit
    assert any(len(f"{v:g}") < len(repr(v)) for v in want.ravel())  # %g would not have been
    assert np.array_equal(np.loadtxt(io.StringIO(r.stdout), ndmin=2), want)


def test_dump_ir_numbers_read_back_exactly(tmp_path: Path) -> None:
    p = tmp_path / "i.proc"
    p.write_text("scene { camera { at [0.1, 2/3, -5]  look_at [0, 1, 0] } }\n"
                 "place sphere(1/7) at [1/3, 0, 0] scale 1.7\n")
    r = subprocess.run([sys.executable, "-m", "procc", "dump", str(p), "--stage", "ir", "-q"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    scene = procc.build(str(p))
    cam = next(line for line in r.stdout.splitlines() if line.startswith("camera"))
    at = [float(v) for v in cam.split("[")[1].split("]")[0].split(",")]
    assert at == list(scene.camera.location) and at[1] == 2 / 3
    (obj,) = scene.objects
    line = next(line for line in r.stdout.splitlines() if line.startswith("Sphere("))
    assert float(line.split("radius=")[1].split(")")[0]) == obj.shape.radius == 1 / 7
    rows = line.split("transform ")[1]
    nums = [float(v) for v in rows.replace("[", " ").replace("]", " ").replace(",", " ").split()]
    assert nums == np.asarray(obj.transform)[:3].ravel().tolist()


def test_svg_drawing(tmp_path: Path) -> None:
    p = tmp_path / "d.proc"
    p.write_text(_lsys("F", "F -> F[+F]F[-F]F", 25.7, 3))
    scene = procc.build(str(p))
    svg = procc.emit(scene, "svg").decode()
    assert svg.startswith("<svg") and svg.count("M") >= 125


def test_plants_stdlib_all_build(tmp_path: Path) -> None:
    names = ["fig1_24a(n: 3)", "fig1_24b(n: 3)", "fig1_24c(n: 2)", "fig1_24d(n: 4)",
             "fig1_24e(n: 4)", "fig1_24f(n: 3)", "bush(n: 4)", "monopodial(n: 6)",
             "ternary(n: 3)", "buds(n: 5)", "fern(n: 6)", "flowering(n: 3)", "grass",
             "tree(age: 4)"]
    text = 'import "plants"\n' + "".join(f"place plants.{n} at [{i * 3}, 0, 0]\n"
                                         for i, n in enumerate(names))
    p = tmp_path / "all.proc"
    p.write_text(text)
    scene = procc.build(str(p))
    assert len(scene.stats) == len(names)
    assert all(s["segments"] > 0 for s in scene.stats)
    pov = procc.emit(scene, "pov").decode()
    assert pov.count("#declare D_plants_") >= len(names)


def _cone_batches(shape: object) -> list:
    from procc.compiler import ir
    if isinstance(shape, ir.ConeBatch):
        return [shape]
    if isinstance(shape, ir.Group):
        return [b for c in shape.children for b in _cone_batches(c.shape)]
    return []


def test_width_is_a_diameter_and_palette_indices_wrap(tmp_path: Path) -> None:
    """What docs/language.md says bites: `width 0.1` draws radius 0.05, and '(5) with four
    colours is colour 1."""
    path = tmp_path / "w.proc"
    path.write_text("lsystem l {\n  axiom '(5)F\n  iterations 0\n  width 0.1\n"
                    "  palette [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0]]\n}\nplace l\n",
                    encoding="utf-8")
    ev = procc.evaluator(str(path))
    (batch,) = [b for d in ev.declarations.values() for b in _cone_batches(d.shape)]
    np.testing.assert_allclose([batch.r_start[0], batch.r_end[0]], [0.05, 0.05])
    (placed,) = ev.scene.objects
    assert ev.materials[placed.material].color == (0.0, 1.0, 0.0)
