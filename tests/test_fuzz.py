"""Fuzzing the front end and the evaluator: whatever the text, compiling it either succeeds or
raises a ProcError; anything else (a TypeError, an IndexError, a hang) is a bug."""

from __future__ import annotations

import signal
from typing import Iterator

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import procc
from procc.settings import Options
from procc.dsl import parser as P
from procc.errors import ProcError

SECONDS_PER_CASE = 20

# Every fixed word and symbol of the grammar, plus samples of its open terminals.
_FIXED = sorted({t.pattern.value for t in P.get_parser().terminals if t.pattern.type == "str"})
_SAMPLES = ["0", "1", "-1", "2.5", ".5", "1e-3", "1e9", "360", "x", "i", "F", "A", "B", "foo",
            "sphere", "box", "cone", "materials", "materials.bark", '"s"', '"materials"',
            '"#88aa33"', "±", "+-", "//", "/*", "*/", "\n", "\t", "==", "->", "..", "F[+F]F",
            "sin", "rand", "gauss", "pi"]
TOKENS = _FIXED + _SAMPLES

SEEDS = [
    "place sphere(1) at [0, 1, 0] rotate [0, 30, 0] scale 2\n",
    "material m { color [1, 0, 0]  specular 0.3  transmit 0.5  ior 1.5 }\n"
    "place box([1, 2, 3]) material m\n",
    "param n = 3\nrepeat i in 0..n, j in 0..2 where i != j {\n"
    "  place sphere(0.5 ± 0.1) at [i, j, 0]\n}\n",
    "scene {\n  camera { at [0, 2, -5]  look_at [0, 0, 0]  angle 40 }\n"
    "  light { at [1, 5, -3]  color [1, 1, 1]  shadows off }\n"
    "  sky [0.5, 0.6, 0.7]  size 40 x 30  quality 5\n}\nplace torus(2, 0.5)\n",
    "place difference { box(2)  sphere(1.3)  cylinder(2, 0.5) } at [0, 1, 0]\n",
    "let a = 1 + 2 * 3 ^ 2 - sin(30) > 2 ? 1 : 2\nplace cone(2, a, 0) at [a, 0, 0]\n",
    'import "materials"\nplace sphere(1) material materials.bark\n'
    'place plane([0, 1, 0], 0) material materials.grass\n',
    "place union { repeat k in 0..3 { sphere(1) at [k, 0, 0] } }\n",
    "lsystem t {\n  axiom F\n  angle 25\n  iterations 2\n  rules {\n    F -> F[+F]F[-F]F\n"
    "  }\n}\nplace t at [0, 0, 1]\n",
    "lsystem p(n = 2) {\n  axiom A(1)\n  define { r = 1.5 }\n  iterations n\n  rules {\n"
    "    A(s) : s < 4 -> F(s)[+A(s * r)][-A(s * r)]\n  }\n}\nplace p(n: 3)\n",
    'import "plants" { fig1_24a }\nplace fig1_24a(n: 2) scale 0.1\n',
]

OPTIONS = dict(max_repeat=2000, max_modules=20000, max_particles=10000, max_triangles=200000)


class _Hang(Exception):
    """A case ran longer than SECONDS_PER_CASE."""


def _alarm(signum: int, frame: object) -> None:
    raise _Hang(f"compiling took longer than {SECONDS_PER_CASE} s")


@pytest.fixture(autouse=True)
def _time_limit() -> Iterator[None]:
    old = signal.signal(signal.SIGALRM, _alarm)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


def compile_text(text: str) -> None:
    """Parse, check, evaluate and emit; a ProcError is a correct answer to bad input."""
    signal.alarm(SECONDS_PER_CASE)
    try:
        scene = procc.build(procc.load("<fuzz>", text=text), Options(**OPTIONS))
        procc.emit(scene, "pov")
    except ProcError:
        pass
    finally:
        signal.alarm(0)


def test_the_seed_scenes_compile() -> None:
    for text in SEEDS:
        scene = procc.build(procc.load("<fuzz>", text=text), Options(**OPTIONS))
        assert scene.objects, text


@st.composite
def mutated(draw: st.DrawFn) -> str:
    """A seed scene with one to three slices deleted, duplicated, moved or replaced."""
    text = draw(st.sampled_from(SEEDS))
    for _ in range(draw(st.integers(1, 3))):
        n = len(text)
        i = draw(st.integers(0, n))
        j = draw(st.integers(i, min(n, i + 12)))
        op = draw(st.sampled_from(["delete", "duplicate", "move", "insert", "token"]))
        if op == "delete":
            text = text[:i] + text[j:]
        elif op == "duplicate":
            text = text[:j] + text[i:j] + text[j:]
        elif op == "move":
            piece, rest = text[i:j], text[:i] + text[j:]
            k = draw(st.integers(0, len(rest)))
            text = rest[:k] + piece + rest[k:]
        elif op == "insert":
            text = text[:i] + draw(st.text(min_size=1, max_size=4)) + text[i:]
        else:
            text = text[:i] + " " + draw(st.sampled_from(TOKENS)) + " " + text[i:]
    return text


_SETTINGS = dict(deadline=None, derandomize=True, database=None,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


@settings(max_examples=250, **_SETTINGS)
@given(st.lists(st.sampled_from(TOKENS), min_size=1, max_size=30).map(" ".join))
def test_random_token_streams(text: str) -> None:
    compile_text(text)


@settings(max_examples=250, **_SETTINGS)
@given(st.lists(st.sampled_from(TOKENS), min_size=1, max_size=12).map(
    lambda ts: "place " + " ".join(ts) + "\n"))
def test_random_tokens_after_place(text: str) -> None:
    compile_text(text)


@settings(max_examples=400, **_SETTINGS)
@given(mutated())
def test_mutated_scenes(text: str) -> None:
    compile_text(text)


@pytest.mark.parametrize("text", [
    # crashes the fuzzing found, kept as regressions (each was an internal error)
    "place sphere(gauss(0, -1))\n",
    "place sphere(rand(5, 1))\n",
    "let a = min([])\n",
    "let a = smoothstep(1, 1, 1)\n",
    "repeat i in 0..2 where [1, 2] { place sphere(1) }\n",
    "param p = 1\nplace sphere(p.x)\n",
    "let v = [] ? -1 : 1\n",
    "let v = (rgb \"#fff\" ^ 360) +- []\n",
    "scene { size ([1, 2, 3] and [1, 2]) }\n",
    "place sphere(rand([0, 0], [1, 1, 1]))\n",
    "place cylinder(2, radius: 1, radius: 2)\n",
])
def test_regressions(text: str) -> None:
    compile_text(text)
