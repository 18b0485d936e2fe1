"""Keyframed tracks and paths (kernels/keyframes.py), and keys()/path() in expressions."""

from __future__ import annotations

import numpy as np
import pytest

from procc.compiler.kernels import keyframes


def test_linear_keys_hold_outside_and_interpolate_inside() -> None:
    times, vals = np.array([0.0, 2.5, 5.0]), np.array([[0, 1, 0], [4, 2, 0], [0, 1, 0]], float)
    assert keyframes.interpolate(-1.0, times, vals).tolist() == [0, 1, 0]
    assert keyframes.interpolate(1.25, times, vals).tolist() == [2.0, 1.5, 0.0]
    assert keyframes.interpolate(3.75, times, vals).tolist() == [2.0, 1.5, 0.0]
    assert keyframes.interpolate(9.0, times, vals).tolist() == [0, 1, 0]
    many = keyframes.interpolate(np.array([0.0, 2.5, 5.0]), times, vals)
    assert many.shape == (3, 3) and np.array_equal(many, vals)


@pytest.mark.parametrize("ease, quarter", [("linear", 2.5), ("in", 0.625), ("out", 4.375),
                                           ("in_out", 1.5625), ("step", 0.0)])
def test_eases_at_a_quarter_of_a_segment(ease: str, quarter: float) -> None:
    got = keyframes.interpolate(0.25, np.array([0.0, 1.0]), np.array([0.0, 10.0]), ease)
    assert float(got) == pytest.approx(quarter)


def test_in_out_stops_at_each_key_and_smooth_does_not() -> None:
    times, vals = np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 3.0])
    h = 1e-6
    speed = {e: (float(keyframes.interpolate(1.0 + h, times, vals, e)) -
                 float(keyframes.interpolate(1.0 - h, times, vals, e))) / (2 * h)
             for e in ("in_out", "smooth")}
    assert speed["in_out"] == pytest.approx(0.0, abs=1e-5)
    assert speed["smooth"] == pytest.approx(1.5, rel=1e-4)     # (3 - 0) / 2: Catmull-Rom
    assert float(keyframes.interpolate(1.0, times, vals, "smooth")) == pytest.approx(1.0)


def test_a_path_passes_through_its_points() -> None:
    pts = np.array([[0, 0, 0], [1, 1, 0], [2, 0, 0], [3, 1, 0]], float)
    for k, u in enumerate((0.0, 1 / 3, 2 / 3, 1.0)):
        assert np.allclose(keyframes.path(u, pts), pts[k])
    assert np.allclose(keyframes.path(2.0, pts), pts[-1])          # u is clamped


@pytest.mark.parametrize("times, values, message", [
    ([0, 0], [1, 2], "must increase"), ([0, 1], [1], "2 times but 1 values"),
    ([], [], "list of times"),
])
def test_bad_keys(times: list, values: list, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        keyframes.interpolate(0.5, np.array(times, float), np.array(values, float))


def test_keys_and_spline_in_expressions() -> None:
    from conftest import run_procc
    done = run_procc("eval", 'keys(1.25, [0, 2.5, 5], [[0,1,0],[4,2,0],[0,1,0]], "in_out")')
    assert (done.returncode, done.stdout.strip()) == (0, "[2, 1.5, 0]")
    done = run_procc("eval", "spline(0.5, [[0, 0, 0], [1, 1, 0], [2, 0, 0]])")
    assert (done.returncode, done.stdout.strip()) == (0, "[1, 1, 0]")
    done = run_procc("eval", 'keys(1, [0, 2], [0, 10], "bouncy")')
    assert done.returncode == 1
    assert "unknown ease 'bouncy'" in done.stderr and "^" in done.stderr
