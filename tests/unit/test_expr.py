"""Expressions: precedence, every built-in, spreads, constants, errors; params, lets and -D."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import procc
from conftest import ProcFile
from procc.compiler.expr import Ctx, ExprCompiler, Resolver, evaluate_const
from procc.dsl.transform import parse_expression
from procc.errors import CheckError, EvalError, ProcError


def ev(text: str, seed: int = 0) -> Any:
    """Evaluate one constant expression as `procc eval` does."""
    return evaluate_const(parse_expression(text, "<t>"), Resolver(), np.random.default_rng(seed))


def ev_many(text: str, n: int, seed: int = 0) -> np.ndarray:
    """Evaluate an expression once per instance for ``n`` instances (as kernels do)."""
    fn = ExprCompiler(Resolver()).compile(parse_expression(text, "<t>"))
    return np.asarray(fn(Ctx(n=n, rng=np.random.default_rng(seed))))


def radii(path: Path, **kw: Any) -> list[float]:
    """The radii of the spheres a file places, in order."""
    scene = procc.build(str(path), **kw)
    return [p.shape.radius for p in scene.objects]


# ---- precedence and operators ------------------------------------------------------------------


@pytest.mark.parametrize("text, value", [
    ("1 + 2 * 3 ^ 2", 19.0),
    ("-2^2", -4.0),
    ("(-2)^2", 4.0),
    ("2^3^2", 512.0),
    ("2^-1", 0.5),
    ("1 - 2 - 3", -4.0),
    ("8 / 4 / 2", 1.0),
    ("7 % 3", 1.0),
    ("2 * (3 + 4)", 14.0),
    ("-(1 + 2) * 2", -6.0),
])
def test_arithmetic_precedence(text: str, value: float) -> None:
    assert ev(text) == value


@pytest.mark.parametrize("text, value", [
    ("1 < 2", True), ("2 < 1", False), ("2 <= 2", True), ("3 > 3", False), ("3 >= 3", True),
    ("3 == 3", True), ("3 != 3", False), ("1 + 1 == 2", True),
    ("1 < 2 and 2 < 1", False), ("1 < 2 or 2 < 1", True), ("not 0", True), ("not 1 < 2", False),
    ("0 or 0 and 1", False), ("1 or 0 and 0", True),   # and binds tighter than or
])
def test_comparisons_and_logic(text: str, value: bool) -> None:
    assert bool(ev(text)) is value


def test_conditional() -> None:
    assert ev("1 < 2 ? 10 : 20") == 10.0
    assert ev("1 > 2 ? 10 : 20") == 20.0
    assert ev("0 ? 1 : 0 ? 2 : 3") == 3.0            # right-associative chain
    assert ev("1 < 2 ? 1 / 4 : 1 / 0") == 0.25       # the branch not taken is not evaluated


def test_vector_arithmetic() -> None:
    np.testing.assert_array_equal(ev("[1, 2, 3] * 2 + [1, 1, 1]"), [3.0, 5.0, 7.0])
    np.testing.assert_array_equal(ev("-[1, 2, 3]"), [-1.0, -2.0, -3.0])


def test_constants() -> None:
    assert ev("pi") == math.pi and ev("tau") == 2 * math.pi


def test_rgb_hex_colour() -> None:
    srgb = np.array([0x88, 0xAA, 0x33]) / 255        # decoded to linear (IEC 61966-2-1)
    np.testing.assert_allclose(ev('rgb "#88aa33"'), ((srgb + 0.055) / 1.055) ** 2.4,
                               rtol=0, atol=1e-15)
    np.testing.assert_array_equal(ev('rgb "#fff"'), [1.0, 1.0, 1.0])
    with pytest.raises(EvalError, match="bad colour"):
        ev('rgb "#12345"')


# ---- built-ins -----------------------------------------------------------------------------------


@pytest.mark.parametrize("text, value", [
    ("sin(30)", 0.5), ("cos(60)", 0.5), ("tan(45)", 1.0), ("sin(90)", 1.0), ("cos(180)", -1.0),
    ("asin(0.5)", 30.0), ("acos(0.5)", 60.0), ("atan(1)", 45.0), ("atan2(1, -1)", 135.0),
    ("atan2(-1, 0)", -90.0),
    ("sqrt(16)", 4.0), ("exp(1)", math.e), ("log(exp(2))", 2.0), ("abs(-3)", 3.0),
    ("floor(-1.5)", -2.0), ("ceil(-1.5)", -1.0), ("round(2.5)", 3.0), ("round(-2.5)", -3.0),
    ("round(2.4)", 2.0), ("min(3, 1, 2)", 1.0), ("max(3, 1, 2)", 3.0), ("min([4, 2, 8])", 2.0),
    ("max([4, 2, 8])", 8.0), ("clamp(5, 0, 2)", 2.0), ("clamp(-1, 0, 2)", 0.0),
    ("clamp(1.5, 0, 2)", 1.5), ("mix(0, 10, 0.25)", 2.5), ("smoothstep(0, 1, 0.5)", 0.5),
    ("smoothstep(0, 1, 0.25)", 0.15625), ("smoothstep(0, 1, -1)", 0.0),
    ("smoothstep(0, 1, 2)", 1.0), ("smoothstep(2, 2, 3)", 1.0), ("smoothstep(2, 2, 1)", 0.0),
    ("length([3, 4])", 5.0), ("length([1, 2, 2])", 3.0), ("dot([1, 2, 3], [4, 5, 6])", 32.0),
])
def test_scalar_builtins(text: str, value: float) -> None:
    assert ev(text) == pytest.approx(value, rel=1e-12, abs=1e-12)


def test_vector_builtins() -> None:
    np.testing.assert_allclose(ev("normalize([3, 4, 0])"), [0.6, 0.8, 0.0], rtol=1e-15)
    np.testing.assert_array_equal(ev("cross([1, 0, 0], [0, 1, 0])"), [0.0, 0.0, 1.0])
    np.testing.assert_array_equal(ev("cross([0, 1, 0], [1, 0, 0])"), [0.0, 0.0, -1.0])
    np.testing.assert_allclose(ev("mix([0, 0, 0], [2, 4, 6], 0.5)"), [1.0, 2.0, 3.0])


def test_rand_bounds_and_moments() -> None:
    u = ev_many("rand(2, 5)", 20000, seed=1)
    assert u.shape == (20000,) and u.min() >= 2.0 and u.max() <= 5.0
    assert u.mean() == pytest.approx(3.5, abs=0.03)          # sd of the mean: 0.006
    assert u.var() == pytest.approx(9 / 12, rel=0.03)
    assert 0.0 <= ev("rand()", seed=4) < 1.0
    assert 0.0 <= ev("rand(3)", seed=4) <= 3.0


def test_gauss_moments() -> None:
    g = ev_many("gauss(1, 2)", 20000, seed=2)
    assert g.mean() == pytest.approx(1.0, abs=0.06)          # sd of the mean: 0.014
    assert g.std() == pytest.approx(2.0, rel=0.03)
    assert ev("gauss(10, 0)") == 10.0


def test_random_draws_are_deterministic_per_seed() -> None:
    assert ev("rand(0, 1)", seed=7) == ev("rand(0, 1)", seed=7)
    assert ev("rand(0, 1)", seed=7) != ev("rand(0, 1)", seed=8)
    assert ev("gauss(0, 1)", seed=7) == ev("gauss(0, 1)", seed=7)


def test_rand_with_reversed_bounds_stays_between_them() -> None:
    u = ev_many("rand(5, 1)", 2000, seed=3)
    assert u.min() >= 1.0 and u.max() <= 5.0


def test_spread_is_uniform_in_the_interval() -> None:
    s = ev_many("5 ± 1", 20000, seed=5)
    assert s.min() >= 4.0 and s.max() <= 6.0
    assert s.mean() == pytest.approx(5.0, abs=0.02)
    assert s.var() == pytest.approx(4 / 12, rel=0.03)        # variance of U(4, 6)
    assert s.min() < 4.01 and s.max() > 5.99                  # it reaches both ends


def test_spread_spellings_agree_and_seeds_differ() -> None:
    assert ev("5 ± 1", seed=3) == ev("5 +- 1", seed=3)
    assert ev("5 ± 1", seed=3) != ev("5 ± 1", seed=4)
    assert ev("5 ± 0") == 5.0


# ---- errors --------------------------------------------------------------------------------------


@pytest.mark.parametrize("text, message", [
    ("sin(1, 2)", "'sin' takes 1 argument, got 2"),
    ("atan2(1)", "'atan2' takes 2 arguments, got 1"),
    ("clamp(1, 2)", "'clamp' takes 3 arguments, got 2"),
    ("rand(1, 2, 3)", "'rand' takes 0 to 2 arguments, got 3"),
])
def test_arity_errors(text: str, message: str) -> None:
    with pytest.raises(EvalError) as info:
        ev(text)
    assert info.value.message == message


def test_unknown_function_gets_did_you_mean() -> None:
    with pytest.raises(EvalError) as info:
        ev("sinn(30)")
    assert info.value.hint == "did you mean 'sin'?"


@pytest.mark.parametrize("text", ["1/0", "sqrt(-1)", "log(0)", "acos(2)", "exp(1000)", "0^-1",
                                  "5 % 0", "10^400"])
def test_non_finite_results_are_errors(text: str) -> None:
    with pytest.raises(EvalError, match="not a finite number|non-finite"):
        ev(text)


def test_non_finite_error_points_at_the_failing_part() -> None:
    with pytest.raises(EvalError) as info:
        ev("2 + sqrt(-1)")
    assert (info.value.span.column, info.value.span.end_column) == (5, 13)


@pytest.mark.parametrize("text, message", [
    ("gauss(0, -1)", "standard deviation must be ≥ 0"),
    ("min([])", "empty vector"),
    ("normalize([0, 0, 0])", "zero vector"),
    ("cross([1, 2], [3, 4])", "3-vectors"),
    ("length(5)", "expected a vector"),
    ('"a" + 1', "expected a number, got the string 'a'"),
    ("[1, 2, 3] + [[1, 2], [3, 4]]", "sizes"),
    ("[1, 2] + [1, 2, 3]", "sizes do not match"),
])
def test_bad_arguments_are_eval_errors(text: str, message: str) -> None:
    with pytest.raises(EvalError, match=message.replace("[", r"\[")):
        ev(text)


# ---- params, lets and -D -------------------------------------------------------------------------


def test_names_may_be_used_before_they_are_declared(proc_file: ProcFile) -> None:
    path = proc_file("place sphere(r)\nparam r = 2 * h\nlet h = 0.75\n")
    assert radii(path) == [1.5]


def test_define_overrides_a_param(proc_file: ProcFile) -> None:
    path = proc_file("param r = 1\nlet s = r * 2\nplace sphere(s)\n")
    assert radii(path) == [2.0]
    assert radii(path, defines={"r": 3.0}) == [6.0]


def test_define_of_a_let_is_an_error(proc_file: ProcFile) -> None:
    path = proc_file("let r = 1\nplace sphere(r)\n")
    with pytest.raises(CheckError, match="is a let and cannot be overridden") as info:
        procc.build(str(path), defines={"r": 3.0})
    assert info.value.span is not None and info.value.span.line == 1


def test_define_of_an_unknown_name_gets_did_you_mean(proc_file: ProcFile) -> None:
    path = proc_file("param radius = 1\nplace sphere(radius)\n")
    with pytest.raises(CheckError, match="declares no param 'radus'") as info:
        procc.build(str(path), defines={"radus": 3.0})
    assert info.value.hint == "did you mean 'radius'?"


@pytest.mark.parametrize("text", ["param a = a + 1\nplace sphere(a)\n",
                                  "param a = b + 1\nlet b = a * 2\nplace sphere(a)\n"])
def test_self_reference_is_an_error(proc_file: ProcFile, text: str) -> None:
    with pytest.raises(EvalError, match="defined in terms of itself"):
        procc.build(str(proc_file(text)))


def test_vector_components(proc_file: ProcFile) -> None:
    path = proc_file("param v = [1, 2, 3]\nplace sphere(v.y)\nplace sphere(v.z)\n")
    assert radii(path) == [2.0, 3.0]
    with pytest.raises(EvalError, match="has no .x component"):
        procc.build(str(proc_file("param p = 1\nplace sphere(p.x)\n")))


def test_unknown_name_in_a_file_is_located_with_did_you_mean(proc_file: ProcFile) -> None:
    path = proc_file("param radius = 1\nplace sphere(radus)\n")
    with pytest.raises(ProcError) as info:
        procc.check(str(path))
    err = info.value
    assert err.message == "unknown name 'radus'" and err.hint == "did you mean 'radius'?"
    assert (err.span.line, err.span.column, err.span.end_column) == (2, 14, 19)


def test_spread_differs_per_repeat_instance_and_per_seed(proc_file: ProcFile) -> None:
    path = proc_file("repeat i in 0..4 { place sphere(1 ± 0.5) }\n")
    a = radii(path, seed=1)
    assert len(set(a)) == 5 and all(0.5 <= r <= 1.5 for r in a)
    assert radii(path, seed=1) == a
    assert radii(path, seed=2) != a


def test_param_spread_is_drawn_once_from_the_seed(proc_file: ProcFile) -> None:
    path = proc_file("param r = 1 ± 0.5\nplace sphere(r)\nplace sphere(r)\n")
    by_seed = [radii(path, seed=s) for s in range(4)]
    assert all(a == b and 0.5 <= a <= 1.5 for a, b in by_seed)   # one value, used twice
    assert len({a for a, _ in by_seed}) == 4


def test_a_per_instance_condition_chooses_whole_vectors() -> None:
    t = np.array([0.1, 0.6, 0.3, 0.9])
    fn = ExprCompiler(Resolver(), runtime=frozenset({"t"})).compile(
        parse_expression("t < 0.5 ? [1, 0, 0] : [0, 1, t]", "<t>"))
    got = np.asarray(fn(Ctx(env={"t": t}, n=4, rng=np.random.default_rng(0))))
    np.testing.assert_array_equal(got, [[1, 0, 0], [0, 1, 0.6], [1, 0, 0], [0, 1, 0.9]])
    scalars = ExprCompiler(Resolver(), runtime=frozenset({"t"})).compile(
        parse_expression("t < 0.5 ? 1 : t", "<t>"))
    np.testing.assert_array_equal(scalars(Ctx(env={"t": t}, n=4, rng=np.random.default_rng(0))),
                                  [1, 0.6, 1, 0.9])
