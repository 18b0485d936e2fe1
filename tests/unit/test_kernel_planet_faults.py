"""The random-fault planet has continents, not a land and a sea hemisphere.

A sum of steps across random great circles has its spherical-harmonic power on the odd degrees,
falling as 1/l**2, so degree 1 (a linear function c . v) carries about 8/pi**2 of it; the kernel
subtracts that term. Before it did, the land of examples/planet.proc agreed with the best
hemisphere on 82-93 % of the vertices (seeds 0-5, 3000 faults); after, on 57-64 %.
"""

from __future__ import annotations

import numpy as np
import pytest

from procc.compiler.kernels import terrain


def _directions(n: int) -> np.ndarray:
    d = np.random.default_rng(99).normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_no_degree_one_term_and_no_hemisphere_split(seed: int) -> None:
    v, _ = terrain.random_fault_planet(5, 3000, 0.45, np.random.default_rng(seed))
    r = np.linalg.norm(v, axis=1)
    u, d = v / r[:, None], r - 1.0
    # the least-squares linear part of the displacement is gone (to rounding)
    coef, *_ = np.linalg.lstsq(u, d, rcond=None)
    assert np.abs(coef).max() < 1e-12
    assert np.abs(d).max() == pytest.approx(0.45, rel=1e-12)
    # the sum stays odd: the mean radius is 1 and exactly half the vertices are land
    assert r.mean() == pytest.approx(1.0, abs=1e-12)
    assert np.count_nonzero(d > 0) == np.count_nonzero(d < 0)
    # no hemisphere holds the land: the best of 4000 agrees on at most 72 % of the vertices
    agree = ((u @ _directions(4000).T > 0) == (d > 0)[:, None]).mean(axis=0)
    assert agree.max() < 0.72


def test_the_other_degrees_are_kept() -> None:
    # removing degree 1 leaves the rest of the sum: its correlation with the raw fault count
    # sum, minus that sum's own linear fit, is 1
    rng = np.random.default_rng(5)
    v, _ = terrain.random_fault_planet(4, 800, 0.3, rng)
    d = np.linalg.norm(v, axis=1) - 1.0
    u, _ = terrain.icosphere(4)
    normals = np.random.default_rng(5).normal(size=(800, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    raw = np.count_nonzero(u @ normals.T > 0, axis=1) * 2.0 - 800
    coef, *_ = np.linalg.lstsq(u, raw, rcond=None)
    rest = raw - u @ coef
    assert np.corrcoef(d, rest)[0, 1] == pytest.approx(1.0, abs=1e-12)
