"""Unit tests for the neighbour-search kernel: pairs equal to brute force on every kind of point set."""

from __future__ import annotations

import math

import numpy as np
import pytest

import procc.compiler.kernels.neighbours as NB
from procc.compiler.kernels.neighbours import neighbour_pairs


def _brute_pairs(pts: np.ndarray, r: float) -> np.ndarray:
    """All pairs ``i < j`` with ``(dx*dx + dy*dy) + dz*dz < r*r``, by rows of the distance matrix."""
    found = [np.zeros((0, 2), dtype=np.int64)]
    for i in range(len(pts) - 1):
        d2 = ((pts[i + 1 :] - pts[i]) ** 2).sum(axis=1)
        j = np.flatnonzero(d2 < r * r) + i + 1
        found.append(np.stack([np.full(j.size, i), j], axis=1))
    return np.concatenate(found)


def _sorted(pairs: np.ndarray) -> np.ndarray:
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def _assert_brute_force(pts: np.ndarray, r: float) -> np.ndarray:
    found = neighbour_pairs(pts, r)
    assert found.dtype == np.int64 and found.ndim == 2 and found.shape[1] == 2
    assert np.all(found[:, 0] < found[:, 1])
    np.testing.assert_array_equal(_sorted(found), _brute_pairs(pts, r))
    return found


def _blobs(rng: np.random.Generator, centres: int, per: int, sigma: float, span: float = 1.0) -> np.ndarray:
    c = rng.uniform(0.0, span, size=(centres, 3))
    return (c[:, None, :] + rng.normal(0.0, sigma, size=(centres, per, 3))).reshape(-1, 3)


# ---------------------------------------------------------------------------------------------
# against brute force
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("radius", [0.01, 0.03, 0.1, 0.5, 2.0])
def test_pairs_equal_brute_force_on_uniform_points_with_a_cluster(radius: float) -> None:
    rng = np.random.default_rng(8)
    pts = np.concatenate([rng.uniform(size=(1000, 3)), rng.normal(0.5, 0.02, size=(200, 3))])
    pts[5] = pts[6]  # a duplicate point
    found = _assert_brute_force(pts, radius)
    assert found[:, 0].flags.c_contiguous  # column-major, as documented


@pytest.mark.parametrize("sigma", [0.02, 0.002])
def test_pairs_equal_brute_force_on_gaussian_blobs(sigma: float) -> None:
    rng = np.random.default_rng(3)
    pts = _blobs(rng, 30, 50, sigma)
    _assert_brute_force(pts, 0.8 * sigma)


def test_sparse_blobs_use_binary_search_and_equal_brute_force() -> None:
    rng = np.random.default_rng(4)
    pts = _blobs(rng, 40, 30, 1.0, span=2000.0)
    grid = NB._Grid(pts, 1.0)
    assert grid.table is None and grid.row_shift is None  # searched, linear rows
    _assert_brute_force(pts, 1.0)


def test_huge_extent_uses_compressed_ranked_rows_and_equals_brute_force() -> None:
    rng = np.random.default_rng(9)
    clusters = rng.uniform(-1e12, 1e12, size=(20, 3))
    pts = (clusters[:, None, :] + rng.uniform(0, 3e-3, size=(20, 15, 3))).reshape(-1, 3)
    assert NB._Grid(pts, 2e-3).row_shift is not None
    _assert_brute_force(pts, 2e-3)


def test_points_far_from_the_origin_equal_brute_force() -> None:
    """Coordinates near 1e9 with a radius of 1e-4: rounding of cell coordinates matters."""
    rng = np.random.default_rng(10)
    pts = 1e9 + rng.uniform(0.0, 3e-3, size=(800, 3))
    _assert_brute_force(pts, 1e-4)


def test_flat_sets_equal_brute_force() -> None:
    rng = np.random.default_rng(11)
    for axis in range(3):
        pts = rng.uniform(size=(900, 3))
        pts[:, axis] = 0.25
        _assert_brute_force(pts, 0.04)


def test_a_long_line_equals_brute_force() -> None:
    """Clumps on a line 1e5 radii long: too long for the single-precision prefilter."""
    rng = np.random.default_rng(12)
    pts = np.zeros((1500, 3))
    pts[:, 0] = np.repeat(rng.uniform(0.0, 1e5, size=100), 15) + rng.uniform(0.0, 2.0, size=1500)
    grid = NB._Grid(pts, 1.0)
    assert not grid.single
    _assert_brute_force(pts, 1.0)


@pytest.mark.parametrize("radius", [0.03, 0.1])
def test_the_double_precision_test_on_a_dense_table_equals_brute_force(
    radius: float, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(NB, "_SINGLE_UP_TO", 1.0)
    rng = np.random.default_rng(16)
    pts = np.concatenate([rng.uniform(size=(1000, 3)), rng.normal(0.5, 0.02, size=(200, 3))])
    grid = NB._Grid(pts, radius)
    assert grid.table is not None and not grid.single
    _assert_brute_force(pts, radius)


def test_sixty_four_points_or_fewer_are_tested_pair_by_pair() -> None:
    rng = np.random.default_rng(17)
    for n in (2, 3, 17, 64, 65):
        _assert_brute_force(rng.uniform(size=(n, 3)), 0.4)


def test_pairs_just_inside_and_outside_the_radius_follow_float64() -> None:
    """Partners at ``r * (1 +- eps)``, eps down to 1e-13: the single-precision test defers to float64."""
    rng = np.random.default_rng(13)
    r = 0.05
    base = rng.uniform(size=(600, 3))
    d = rng.normal(size=(600, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    eps = 10.0 ** rng.uniform(-13, -3, size=(600, 1)) * rng.choice([-1.0, 1.0], size=(600, 1))
    pts = np.concatenate([base, base + d * (r * (1.0 + eps))])
    _assert_brute_force(pts, r)


def test_small_blocks_and_short_tails_equal_brute_force(monkeypatch: pytest.MonkeyPatch) -> None:
    """Tiny blocks and tails exercise every scanning mode on a small input."""
    rng = np.random.default_rng(14)
    pts = np.concatenate([rng.uniform(size=(700, 3)), _blobs(rng, 3, 100, 0.01)])
    for block, flat_below in ((64, 4), (7, 1), (500, 5000)):
        monkeypatch.setattr(NB, "_BLOCK", block)
        monkeypatch.setattr(NB, "_FLAT_BELOW", flat_below)
        _assert_brute_force(pts, 0.06)


def test_relabelled_points_give_relabelled_pairs() -> None:
    rng = np.random.default_rng(15)
    pts = rng.uniform(size=(2000, 3))
    perm = rng.permutation(2000)
    a = _sorted(neighbour_pairs(pts, 0.05))
    b = neighbour_pairs(pts[perm], 0.05)
    mapped = np.sort(perm[b], axis=1)  # indices of the permuted set back to the original ones
    np.testing.assert_array_equal(_sorted(mapped), a)


# ---------------------------------------------------------------------------------------------
# exact counts
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("radius", "expected"),
    [
        (1.0, 0),  # neighbours exactly 1 apart are not closer than 1
        (1.0 + 1e-9, 3 * 5 * 5 * 4),  # axis neighbours: 3 m^2 (m - 1)
        (math.sqrt(2.0) + 1e-9, 3 * 5 * 5 * 4 + 6 * 5 * 4 * 4),  # + face diagonals: 6 m (m - 1)^2
        (math.sqrt(3.0) + 1e-9, 3 * 5 * 5 * 4 + 6 * 5 * 4 * 4 + 4 * 4 * 4 * 4),  # + body diag.: 4 (m - 1)^3
    ],
)
def test_lattice_pair_counts(radius: float, expected: int) -> None:
    m = 5
    pts = np.stack(np.meshgrid(*[np.arange(m, dtype=float)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    assert len(neighbour_pairs(pts, radius)) == expected
    assert len(neighbour_pairs(pts * 0.25, radius * 0.25)) == expected  # exact scaling by a power of two


def test_coincident_points_pair_with_each_other() -> None:
    pts = np.repeat(np.array([[0.5, -2.0, 7.0], [40.0, 0.0, 0.0]]), [30, 12], axis=0)
    found = _assert_brute_force(pts, 1e-6)
    assert len(found) == 30 * 29 // 2 + 12 * 11 // 2


@pytest.mark.parametrize("n", [0, 1])
def test_fewer_than_two_points_give_no_pairs(n: int) -> None:
    pairs = neighbour_pairs(np.zeros((n, 3)), 1.0)
    assert pairs.shape == (0, 2) and pairs.dtype == np.int64


def test_two_points() -> None:
    pts = np.array([[0.0, 0.0, 0.0], [0.3, 0.4, 0.0]])  # 0.5 apart
    np.testing.assert_array_equal(neighbour_pairs(pts, 0.51), [[0, 1]])
    assert neighbour_pairs(pts, 0.5).shape == (0, 2)


def test_no_pair_gives_an_empty_array() -> None:
    pts = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [0.0, 10.0, 0.0]])
    pairs = neighbour_pairs(pts, 0.5)
    assert pairs.shape == (0, 2) and pairs.dtype == np.int64


# ---------------------------------------------------------------------------------------------
# limits and validation
# ---------------------------------------------------------------------------------------------


def test_an_exploding_candidate_count_is_refused() -> None:
    pts = np.random.default_rng(0).uniform(size=(3000, 3))
    with pytest.raises(ValueError, match="max_candidates=100000 candidate pairs"):
        neighbour_pairs(pts, 2.0, max_candidates=100_000)


def test_too_many_pairs_are_refused() -> None:
    pts = np.random.default_rng(1).uniform(size=(500, 3))
    with pytest.raises(ValueError, match="more than max_pairs=1000 neighbour pairs"):
        neighbour_pairs(pts, 0.5, max_pairs=1000)


def test_limits_hold_for_a_few_points_too() -> None:
    pts = np.random.default_rng(3).uniform(size=(20, 3)) * 0.1  # all 190 pairs within 0.2
    with pytest.raises(ValueError, match="candidate pairs"):
        neighbour_pairs(pts, 0.2, max_candidates=189)
    with pytest.raises(ValueError, match="max_pairs=189"):
        neighbour_pairs(pts, 0.2, max_pairs=189)
    assert len(neighbour_pairs(pts, 0.2, max_candidates=190, max_pairs=190)) == 190


def test_limits_that_are_just_enough_pass() -> None:
    pts = np.random.default_rng(2).uniform(size=(500, 3))
    total = len(_brute_pairs(pts, 0.2))
    assert len(neighbour_pairs(pts, 0.2, max_candidates=500 * 499 // 2, max_pairs=total)) == total


@pytest.mark.parametrize("radius", [0.0, -1.0, math.nan, math.inf])
def test_bad_radius_is_refused(radius: float) -> None:
    with pytest.raises(ValueError, match="neighbour radius"):
        neighbour_pairs(np.zeros((3, 3)), radius)


@pytest.mark.parametrize(
    ("positions", "message"),
    [(np.zeros((4, 2)), "shape"), (np.array([[0.0, math.nan, 0.0], [1.0, 1.0, 1.0]]), "NaN")],
)
def test_bad_positions_are_refused(positions: np.ndarray, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        neighbour_pairs(positions, 1.0)
