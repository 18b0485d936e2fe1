"""Unit tests for escape.critical_orbit: is the Julia set of z**d + c connected?

Escapes are checked against an independent reference: the orbit of 0 in decimal arithmetic at
two precisions (which must agree), with the bailout max(2, |c|) squared exactly.
"""

from __future__ import annotations

import math
from decimal import Decimal, localcontext
from fractions import Fraction

import numpy as np
import pytest

from procc.compiler.kernels.escape import critical_orbit


def decimal_escape(c: complex, power: int, limit: int, digits: int,
                   bailout: float | None = None) -> int | None:
    """First n <= limit with |z_n| > bailout (default max(2, |c|); z_0 = 0), computed with
    ``digits`` digits."""
    r2 = (max(Fraction(4), Fraction(c.real) ** 2 + Fraction(c.imag) ** 2) if bailout is None
          else Fraction(bailout) ** 2)
    with localcontext() as ctx:
        ctx.prec = digits
        cr, ci = Decimal(c.real), Decimal(c.imag)
        x = y = Decimal(0)
        for n in range(1, limit + 1):
            px, py = Decimal(1), Decimal(0)
            for _ in range(power):
                px, py = px * x - py * y, px * y + py * x
            x, y = px + cr, py + ci
            if x * x + y * y > r2:             # Decimal against Fraction compares exactly
                return n
    return None


def reference_escape(c: complex, power: int, limit: int) -> int | None:
    a, b = decimal_escape(c, power, limit, 200), decimal_escape(c, power, limit, 300)
    assert a == b, f"the reference itself is in doubt for c = {c}"
    return a


def float_escape(c: complex, power: int, limit: int) -> int | None:
    z = 0j
    for n in range(1, limit + 1):
        z = z**power + c
        if abs(z) > max(2.0, abs(c)):
            return n
    return None


def float_period(c: complex, power: int, settle: int = 20000, longest: int = 64) -> int | None:
    """Least p with z_{n+p} = z_n (to 1e-12) after ``settle`` steps of the float orbit."""
    z = 0j
    for _ in range(settle):
        z = z**power + c
    orbit = [z]
    for _ in range(longest):
        orbit.append(orbit[-1] ** power + c)
    return next((p for p in range(1, longest + 1) if abs(orbit[p] - orbit[0]) < 1e-12), None)


# ---- decided exactly ---------------------------------------------------------------------------


@pytest.mark.parametrize("c, power, period", [
    (0j, 2, 1),            # 0 is a fixed point: the unit circle
    (-1 + 0j, 2, 2),       # 0 -> -1 -> 0: the basilica
    (1j, 2, 2),            # 0 -> i -> -1+i -> -i -> -1+i: a dendrite (Misiurewicz)
    (-2 + 0j, 2, 1),       # 0 -> -2 -> 2 -> 2: the segment [-2, 2]
    (0j, 3, 1),
    (1j, 3, 2),            # 0 -> i -> i**3 + i = 0
])
def test_pre_periodic_orbits_are_connected(c: complex, power: int, period: int) -> None:
    got = critical_orbit(c, power)
    assert (got.connected, got.reason, got.period, got.escape) == (True, "pre-periodic", period,
                                                                   None)


def test_cardioid_bulb_and_their_boundary() -> None:
    assert critical_orbit(0.353 + 0.288j).reason == "main cardioid"
    assert critical_orbit(-1 + 0.1j).reason == "period-2 bulb"
    # c = 1/4 (the cauliflower) and c = -3/4 are parabolic: no attracting cycle to find, and
    # the orbit creeps towards the cycle forever.  Both lie in the closed regions, which the
    # exact test includes, so they are decided and connected (the Mandelbrot set is closed).
    for c in (0.25, -0.75):
        got = critical_orbit(c)
        assert got.connected is True and got.reason == "main cardioid" and got.steps == 0


def test_the_real_segment_of_the_multibrot_sets() -> None:
    # Real c: M_d meets the real line in [-2**(1/(d-1)), (d-1) * d**(-d/(d-1))] for even d,
    # and in [-c*, c*] with that c* for odd d (for d = 2: [-2, 1/4]).
    for c, power in ((-1.75, 2), (-1.4012, 2), (-1.999, 2), (0.3849, 3), (-0.3849, 3),
                     (0.4724, 4), (-1.2599, 4)):
        got = critical_orbit(c, power)
        assert got.connected is True and got.reason == "real segment", (c, power)
        assert float_escape(c, power, 100_000) is None
    cstar3 = 2 / (3 * math.sqrt(3))
    assert 0.3849 < cstar3 < 0.38491
    for c, power in ((0.38491, 3), (-0.38491, 3), (0.4725, 4), (-1.26, 4), (-2.001, 2)):
        got = critical_orbit(c, power)
        assert got.connected is False and got.escape == reference_escape(c, power, 2000), c


# ---- escapes ----------------------------------------------------------------------------------


@pytest.mark.parametrize("c, power", [
    (-0.012 + 0.74j, 2),   # the lecture's dust: escapes at step 63
    (0.2501 + 0j, 2),      # just right of the cusp: creeps past it and escapes at step 312
    (0.3 + 0j, 2),
    (-0.75 + 0.01j, 2),    # the seahorse valley: about pi / 0.01 steps
    (0.5 + 0j, 3),
    (0.385 + 0j, 3),
    (0.6 + 0.2j, 3),
    (-1.27 + 0j, 4),
])
def test_escapes_match_a_decimal_reference(c: complex, power: int) -> None:
    got = critical_orbit(c, power)
    assert got.connected is False and got.reason == "escapes"
    assert got.escape == reference_escape(c, power, 5000)


def test_the_issues_two_julia_sets_escape_at_63_and_312() -> None:
    # A fixed count of 50 (or 256) iterations called both connected.
    assert critical_orbit(-0.012 + 0.74j).escape == 63
    assert critical_orbit(0.2501).escape == 312
    assert float_escape(-0.012 + 0.74j, 2, 50) is None and float_escape(0.2501, 2, 256) is None


def test_beyond_the_disc_of_radius_2_it_escapes_at_step_2() -> None:
    # z_1 = c lies on the bailout circle |z| = |c| itself; z_2 is past it.
    for c in (1.5 + 1.4j, 3 + 4j, -2.0000000000000004 + 0j, -2 + 1e-300j, 2.5 + 0j):
        got = critical_orbit(c)
        assert (got.connected, got.escape) == (False, 2), c
    assert critical_orbit(3 + 4j, 3).escape == 2


def test_an_escape_that_floats_get_wrong_is_rerun_in_decimal() -> None:
    # Near the boundary the float orbit's rounding errors grow past the orbit itself: floats
    # say step 3313 here, the exact orbit escapes at 2297.
    c = -0.5220414416897731 + 0.5005239979431925j
    got = critical_orbit(c)
    want = reference_escape(c, 2, 4000)
    assert got.connected is False and got.escape == want
    assert float_escape(c, 2, 4000) != want


def test_random_parameters_against_the_reference() -> None:
    rng = np.random.default_rng(11)
    decided = 0
    for _ in range(150):
        power = int(rng.choice([2, 2, 3, 4]))
        c = complex(rng.uniform(-2.2, 0.6), rng.uniform(-1.3, 1.3))
        got = critical_orbit(c, power)
        assert got.connected is not None, c           # none of these is near the boundary
        if got.connected is False:
            assert got.escape == reference_escape(c, power, got.escape + 5), (c, power)
        else:
            assert decimal_escape(c, power, 2000, 50) is None, (c, power)
        decided += 1
    assert decided == 150


# ---- attracting cycles ------------------------------------------------------------------------


@pytest.mark.parametrize("c, power, period", [
    (-0.12 + 0.75j, 2, 3),     # the rabbit's bulb
    (0.28227 + 0.53006j, 2, 4),  # near the centre of the 1/4 bulb
    (0.4 + 0.2j, 3, 1),
    (0.3849 + 0.01j, 3, 1),    # a weakly attracting fixed point (multiplier near 1)
    (-0.5 + 0.5j, 3, 3),
])
def test_attracting_cycles(c: complex, power: int, period: int) -> None:
    got = critical_orbit(c, power)
    assert (got.connected, got.reason, got.period) == (True, "attracting cycle", period)
    assert float_period(c, power) == period


# ---- undecided --------------------------------------------------------------------------------


def test_undecided_within_the_budget() -> None:
    # -0.75 + 1e-9 i is outside (the neck between cardioid and bulb) but escapes only after
    # about pi / 1e-9 steps; 1/4 + 2**-40 after about pi * 2**20.  Neither is decided within
    # 2**20 steps, and saying so is the honest answer.
    for c in (-0.75 + 1e-9j, 0.25 + 2.0**-40):
        got = critical_orbit(c)
        assert (got.connected, got.escape, got.reason) == (None, None, "undecided"), c
        assert got.steps == 1 << 20


def test_the_budget_bounds_the_float_steps() -> None:
    assert critical_orbit(0.2501, budget=311).connected is None
    assert critical_orbit(0.2501, budget=312).escape == 312
    got = critical_orbit(-0.012 + 0.74j, budget=50)
    assert (got.connected, got.steps) == (None, 50)


def test_arguments() -> None:
    assert critical_orbit([-0.012, 0.74]).escape == 63
    assert critical_orbit(0.3, bailout=10.0).escape == decimal_escape(0.3, 2, 100, 60, 10.0)
    for bad in ({"power": 1}, {"power": 17}, {"budget": 0}, {"bailout": 1.5},
                {"bailout": float("nan")}):
        with pytest.raises(ValueError):
            critical_orbit(0.3, **bad)
    with pytest.raises(ValueError, match="at least"):
        critical_orbit(3 + 0j, bailout=2.5)
    with pytest.raises(ValueError):
        critical_orbit(complex(float("inf"), 0))

