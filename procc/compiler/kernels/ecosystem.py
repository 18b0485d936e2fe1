"""Evaluate-stage kernel: plant ecosystem self-thinning simulation, representatives, LOD and lean.

The model follows Deussen et al. 1998, "Realistic modeling and rendering of plant ecosystems",
and Lane & Prusinkiewicz 2002 (vlab ``ecosystem``): every plant is a circle (its ecological
neighbourhood) on the ground plane ``(x, z)``.  Each simulation step

1. adds seedlings: a Poisson number per species, uniform in the area (or, for a species with a
   ``spacing``, by Poisson-disk dart throwing: at least that far apart and from the species'
   living plants), each kept with probability ``density(x, z) * fit(x, z)`` (global-to-local
   thinning by the species' density map, e.g. a greyscale image, and terrain preferences);
2. grows every plant by its own growth rate (drawn once at birth) times its terrain fit times a
   light factor: a plant shaded by a strictly larger neighbour grows at ``rate * shade_tolerance``;
3. resolves competition: wherever two circles overlap (``d < r_i + r_j``) the weaker dies, weaker
   meaning lower vigor, then smaller radius, then (tie) the higher index (the younger plant);
4. removes plants that have spent more than ``old_age`` steps at their maximum radius.

Competition is resolved *exactly* as the sequential greedy pass "visit plants from strongest to
weakest and keep a plant unless it overlaps an already kept one", but computed in vectorised
rounds over the overlap graph (a plant is decided alive once every stronger neighbour is decided
dead, dead once any stronger neighbour is alive); the number of rounds is the length of the
longest chain of decreasing strength, usually a handful.  Overlap queries use one
``scipy.spatial.cKDTree`` per band of radii (a factor of 4 wide), each pair of bands queried at
the sum of their largest radii, so a few large trees among many small herbs never force a
search of every herb at the largest radius.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from procc.compiler.kernels.arrays import BoolArray, FloatArray, IntArray
from procc.compiler.kernels.arrays import LazyModule

spatial = LazyModule("scipy.spatial")

#: A vectorised field over the ground plane: ``f(x (N,), z (N,)) -> (N,)`` (or a scalar).
FieldFn = Callable[[FloatArray, FloatArray], ArrayLike]
#: A vectorised preference curve: ``f(value (N,)) -> fit (N,)`` in ``[0, 1]``.
FitFn = Callable[[FloatArray], ArrayLike]
#: A terrain preference: a closed range ``(lo, hi)`` (hard: fit 1 inside, 0 outside) or a curve.
Preference = tuple[float, float] | FitFn | None

_BAND = 4.0  # radius ratio spanned by one KD-tree group in the pair search
_MAX_LEVELS = 12  # groups kept apart; the smallest radii beyond that are merged


@dataclass(frozen=True, slots=True)
class SpeciesSpec:
    """One plant species of an ecosystem.

    Attributes
    ----------
    name : str
        Species name (for messages and results).
    seedlings : float
        Mean number of seedling candidates per step (Poisson), before density/terrain thinning.
    radius : float
        Mean initial radius of a seedling's ecological neighbourhood.
    growth : float
        Mean radius increment per step.
    max_radius : float
        Radius at which growth stops.
    radius_spread : float
        Initial radius is uniform in ``radius ± radius_spread``.
    growth_spread : float
        Each plant's growth rate is drawn once, uniform in ``growth ± growth_spread``.
    vigor : float
        Competitive strength; the first criterion when two neighbourhoods overlap.
    shade_tolerance : float
        In ``[0, 1]``: growth-rate factor while shaded by a larger neighbour.
    old_age : int or None
        Steps a plant may spend at ``max_radius`` before dying; ``None`` = never dies of age.
    prefer_height : (lo, hi), callable or None
        Terrain-height preference: a hard range, or ``f(height (N,)) -> fit (N,)`` in ``[0, 1]``.
    prefer_slope_max : float, callable or None
        Steepest slope tolerated (hard), or ``f(slope (N,)) -> fit (N,)``; slope in the units the
        terrain's slope sampler returns.
    prefer_moisture : (lo, hi), callable or None
        Moisture preference, like ``prefer_height``, against the terrain's moisture sampler.
    density : callable or None
        ``density(x (N,), z (N,)) -> (N,)`` in ``[0, 1]``: probability of keeping a seedling
        candidate there; ``None`` = 1 everywhere.
    seed_from : int
        First step (0-based) at which seedlings appear.
    seed_until : int or None
        Seedlings appear at steps ``seed_from <= s < seed_until``; ``None`` = until the end.
        ``seed_until=1`` gives a single cohort (a pure self-thinning run).
    spacing : float or None
        Poisson-disk seeding: a step's seedling candidates fall by dart throwing
        (``poisson_disk``) at least ``spacing`` apart and at least ``spacing`` from the living
        plants of the species, fewer than drawn when the area is full; ``None`` = uniform.
    """

    name: str
    seedlings: float
    radius: float
    growth: float
    max_radius: float
    radius_spread: float = 0.0
    growth_spread: float = 0.0
    vigor: float = 1.0
    shade_tolerance: float = 0.5
    old_age: int | None = None
    prefer_height: Preference = None
    prefer_slope_max: float | FitFn | None = None
    prefer_moisture: Preference = None
    density: FieldFn | None = None
    seed_from: int = 0
    seed_until: int | None = None
    spacing: float | None = None

    def __post_init__(self) -> None:
        _validate_species(self)


@dataclass(frozen=True, slots=True)
class Terrain:
    """Terrain samplers for an ecosystem; each is vectorised ``f(x (N,), z (N,)) -> (N,)``.

    Attributes
    ----------
    height : callable or None
        Ground height ``y``; also gives the survivors' ``y``.
    slope : callable or None
        Ground slope (any unit, matched by ``SpeciesSpec.prefer_slope_max``).
    moisture : callable or None
        Soil moisture (any unit, matched by ``SpeciesSpec.prefer_moisture``).
    """

    height: FieldFn | None = None
    slope: FieldFn | None = None
    moisture: FieldFn | None = None


@dataclass(frozen=True, slots=True)
class EcosystemSpec:
    """A whole ecosystem simulation, with every number resolved.

    Attributes
    ----------
    area : (xmin, zmin, xmax, zmax)
        Rectangle of the ground plane where seedlings fall.
    species : tuple of SpeciesSpec
        The species; a plant's species index is its position here.
    steps : int
        Number of simulation steps.
    terrain : Terrain or None
        Height/slope/moisture samplers; ``None`` = flat ground at ``y = 0``.
    light : bool
        Whether shading by larger neighbours slows growth.
    shade_reach : float
        ``>= 1``: a plant ``j`` shades a smaller plant ``i`` when their distance is below
        ``r_i + shade_reach * r_j`` (the crown's shadow reaches past its neighbourhood circle);
        ``1`` shades only plants whose circles overlap.
    """

    area: tuple[float, float, float, float]
    species: tuple[SpeciesSpec, ...]
    steps: int
    terrain: Terrain | None = None
    light: bool = True
    shade_reach: float = 1.5

    def __post_init__(self) -> None:
        _validate_ecosystem(self)


@dataclass(frozen=True, slots=True)
class Snapshot:
    """Survivors after one step (for time-series stills); every array has shape ``(N,)``."""

    x: FloatArray
    z: FloatArray
    y: FloatArray
    radius: FloatArray
    species: IntArray
    age: IntArray


@dataclass(frozen=True, slots=True)
class EcosystemResult:
    """Survivors of a simulation; every per-plant array has shape ``(N,)``.

    Attributes
    ----------
    x, z : (N,) float
        Ground-plane position.
    y : (N,) float
        Terrain height at the plant (0 without a height sampler).
    radius : (N,) float
        Ecological-neighbourhood radius.
    species : (N,) int
        Index into ``EcosystemSpec.species``.
    age : (N,) int
        Steps lived (a plant born and grown in step ``s`` has age 1 after it).
    vigor : (N,) float
        Competitive vigor.
    birth_step : (N,) int
        Step at which the plant appeared.
    species_names : tuple of str
        Names, by species index.
    count_per_step : (steps, S) int or None
        Survivors per species after each step (``record_steps=True``).
    mean_radius_per_step : (steps, S) float or None
        Mean survivor radius per species after each step, NaN where none survive.
    snapshots : tuple of Snapshot or None
        Survivors after every step (``record_snapshots=True``).
    """

    x: FloatArray
    z: FloatArray
    y: FloatArray
    radius: FloatArray
    species: IntArray
    age: IntArray
    vigor: FloatArray
    birth_step: IntArray
    species_names: tuple[str, ...]
    count_per_step: IntArray | None = None
    mean_radius_per_step: FloatArray | None = None
    snapshots: tuple[Snapshot, ...] | None = None


@dataclass(slots=True)
class _Plants:
    """Mutable structure of arrays for the live plants during a simulation."""

    x: FloatArray
    z: FloatArray
    y: FloatArray
    radius: FloatArray
    rate: FloatArray  # growth per step, already multiplied by the terrain fit
    species: IntArray
    vigor: FloatArray
    age: IntArray
    at_max: IntArray
    birth: IntArray

    @staticmethod
    def empty() -> _Plants:
        f, i = np.empty(0), np.empty(0, dtype=np.int64)
        return _Plants(f, f, f, f, f, i, f, i, i, i)

    def __len__(self) -> int:
        return int(self.x.shape[0])

    def take(self, keep: NDArray[np.bool_] | IntArray) -> _Plants:
        return _Plants(*(getattr(self, n)[keep] for n in _Plants.__slots__))

    def extend(self, other: _Plants) -> _Plants:
        return _Plants(
            *(np.concatenate([getattr(self, n), getattr(other, n)]) for n in _Plants.__slots__)
        )


# --------------------------------------------------------------------------- validation


def _finite(value: float, what: str) -> float:
    v = float(value)
    if not np.isfinite(v):
        raise ValueError(f"{what} must be a finite number, got {value!r}")
    return v


def _validate_range(pref: Preference | float, what: str) -> None:
    if pref is None or callable(pref):
        return
    if isinstance(pref, (int, float)):
        raise ValueError(f"{what} must be a (lo, hi) range or a function, got the number {pref!r}")
    lo, hi = (_finite(v, what) for v in pref)
    if lo > hi:
        raise ValueError(f"{what} range ({lo}, {hi}) is empty: lo must be <= hi")


def _validate_species(sp: SpeciesSpec) -> None:
    """Raise ValueError for any out-of-range field of one species."""
    who = f"species '{sp.name}'"
    seed = _finite(sp.seedlings, f"{who}: seedlings")
    r, dr = _finite(sp.radius, f"{who}: radius"), _finite(sp.radius_spread, f"{who}: radius spread")
    g, dg = _finite(sp.growth, f"{who}: growth"), _finite(sp.growth_spread, f"{who}: growth spread")
    rmax = _finite(sp.max_radius, f"{who}: max_radius")
    if seed < 0:
        raise ValueError(f"{who}: seedlings per step must be >= 0, got {seed}")
    if dr < 0 or dg < 0:
        raise ValueError(f"{who}: spreads must be >= 0, got radius ± {dr}, growth ± {dg}")
    if r - dr <= 0:
        raise ValueError(f"{who}: initial radius {r} ± {dr} must stay > 0")
    if r + dr > rmax:
        raise ValueError(f"{who}: initial radius {r} ± {dr} exceeds max_radius {rmax}")
    if g - dg < 0:
        raise ValueError(f"{who}: growth {g} ± {dg} must stay >= 0")
    if _finite(sp.vigor, f"{who}: vigor") < 0:
        raise ValueError(f"{who}: vigor must be >= 0, got {sp.vigor}")
    if not 0.0 <= _finite(sp.shade_tolerance, f"{who}: shade_tolerance") <= 1.0:
        raise ValueError(f"{who}: shade_tolerance must be in [0, 1], got {sp.shade_tolerance}")
    if sp.old_age is not None and int(sp.old_age) < 0:
        raise ValueError(f"{who}: old_age must be >= 0 steps or none, got {sp.old_age}")
    _validate_range(sp.prefer_height, f"{who}: prefer_height")
    _validate_range(sp.prefer_moisture, f"{who}: prefer_moisture")
    if sp.prefer_slope_max is not None and not callable(sp.prefer_slope_max):
        _finite(sp.prefer_slope_max, f"{who}: prefer_slope_max")
    if sp.density is not None and not callable(sp.density):
        raise ValueError(f"{who}: density must be a function density(x, z) -> [0, 1]")
    if sp.spacing is not None and not _finite(sp.spacing, f"{who}: spacing") > 0:
        raise ValueError(f"{who}: spacing must be > 0, got {sp.spacing}")
    if sp.seed_from < 0 or (sp.seed_until is not None and sp.seed_until < sp.seed_from):
        raise ValueError(
            f"{who}: seedling steps [{sp.seed_from}, {sp.seed_until}) must satisfy "
            "0 <= seed_from <= seed_until"
        )


def _validate_ecosystem(spec: EcosystemSpec) -> None:
    """Raise ValueError for an inconsistent ecosystem (area, steps, terrain needs)."""
    if len(spec.area) != 4:
        raise ValueError(f"area must be (xmin, zmin, xmax, zmax), got {spec.area!r}")
    xmin, zmin, xmax, zmax = (_finite(v, "area corner") for v in spec.area)
    if not (xmax > xmin and zmax > zmin):
        raise ValueError(f"area [{xmin}, {zmin}] to [{xmax}, {zmax}] is empty")
    if len(spec.species) == 0:
        raise ValueError("an ecosystem needs at least one species")
    if int(spec.steps) < 0:
        raise ValueError(f"steps must be >= 0, got {spec.steps}")
    if _finite(spec.shade_reach, "shade_reach") < 1.0:
        raise ValueError(f"shade_reach must be >= 1, got {spec.shade_reach}")
    terrain = spec.terrain or Terrain()
    for sp in spec.species:
        for pref, sampler, what in (
            (sp.prefer_height, terrain.height, "height"),
            (sp.prefer_slope_max, terrain.slope, "slope"),
            (sp.prefer_moisture, terrain.moisture, "moisture"),
        ):
            if pref is not None and sampler is None:
                raise ValueError(
                    f"species '{sp.name}' has a {what} preference but the terrain has no "
                    f"{what} sampler"
                )


# --------------------------------------------------------------------------- fields


def _sample(fn: Callable[..., ArrayLike], what: str, *args: FloatArray) -> FloatArray:
    """Call a user field and check it returns finite values broadcastable to ``args[0]``."""
    out = np.asarray(fn(*args), dtype=np.float64)
    try:
        out = np.broadcast_to(out, args[0].shape)
    except ValueError:
        raise ValueError(
            f"{what} returned shape {out.shape}, expected {args[0].shape}"
        ) from None
    if not np.all(np.isfinite(out)):
        raise ValueError(f"{what} returned a non-finite value")
    return out


def _unit_interval(values: FloatArray, what: str) -> FloatArray:
    if values.size and (values.min() < 0.0 or values.max() > 1.0):
        raise ValueError(
            f"{what} must return values in [0, 1], got [{values.min():.6g}, {values.max():.6g}]"
        )
    return values


def _preference_fit(pref: Preference | float, values: FloatArray, what: str) -> FloatArray:
    """Fit in ``[0, 1]`` of terrain ``values`` (N,) to one preference."""
    if callable(pref):
        return _unit_interval(_sample(pref, what, values), what)
    if isinstance(pref, (int, float)):
        return (values <= float(pref)).astype(np.float64)
    lo, hi = pref  # type: ignore[misc]
    return ((values >= lo) & (values <= hi)).astype(np.float64)


def _terrain_fit(
    sp: SpeciesSpec, terrain: Terrain, x: FloatArray, z: FloatArray
) -> FloatArray:
    """Product of a species' height/slope/moisture fits at ``(x, z)`` (N,) -> (N,)."""
    fit = np.ones_like(x)
    for pref, sampler, what in (
        (sp.prefer_height, terrain.height, "height"),
        (sp.prefer_slope_max, terrain.slope, "slope"),
        (sp.prefer_moisture, terrain.moisture, "moisture"),
    ):
        if pref is not None and sampler is not None:
            values = _sample(sampler, f"terrain {what} sampler", x, z)
            fit = fit * _preference_fit(pref, values, f"species '{sp.name}' {what} preference")
    return fit


# --------------------------------------------------------------------------- pair search


def _group_pairs(
    trees: list["spatial.cKDTree"],
    groups: list[IntArray],
    a: int,
    b: int,
    cutoff: float,
    reach: FloatArray,
) -> tuple[IntArray, IntArray, FloatArray]:
    """Pairs ``i < j`` between groups ``a`` and ``b`` (``a == b``: within one) with
    ``dist < reach_i + reach_j``, and their distances."""
    if a == b:
        q = trees[a].query_pairs(cutoff, output_type="ndarray")
        i, j = groups[a][q[:, 0]], groups[a][q[:, 1]]
        pa = trees[a].data
        d = np.hypot(*(pa[q[:, 0]] - pa[q[:, 1]]).T)
    else:
        res = trees[a].sparse_distance_matrix(trees[b], cutoff, output_type="ndarray")
        i, j, d = groups[a][res["i"]], groups[b][res["j"]], res["v"]
    keep = d < reach[i] + reach[j]
    i, j, d = i[keep], j[keep], d[keep]
    return np.minimum(i, j).astype(np.int64), np.maximum(i, j).astype(np.int64), d


def _grid_bound(pa: FloatArray, pb: FloatArray, cutoff: float, same: bool) -> int:
    """Upper bound on pairs closer than ``cutoff`` between point sets (Na, 2) and (Nb, 2).

    Counts points of ``pb`` in the 3x3 block of grid cells (side >= cutoff) around each point
    of ``pa``; ``same`` means ``pa is pb`` and unordered pairs without self-pairs are bounded.
    """
    lo = np.minimum(pa.min(axis=0), pb.min(axis=0))
    extent = np.maximum(pa.max(axis=0), pb.max(axis=0)) - lo
    cell = max(cutoff, float(extent.max()) / 128.0, 1e-300)
    shape = (int(extent[0] // cell) + 3, int(extent[1] // cell) + 3)

    def histogram(p: FloatArray) -> IntArray:
        ij = (p - lo) // cell + 1
        flat = ij[:, 0].astype(np.int64) * shape[1] + ij[:, 1].astype(np.int64)
        return np.bincount(flat, minlength=shape[0] * shape[1]).reshape(shape)

    ha, hb = histogram(pa), histogram(pb)
    box = np.zeros_like(hb)
    inner = box[1:-1, 1:-1]
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            inner += hb[1 + di: shape[0] - 1 + di, 1 + dj: shape[1] - 1 + dj]
    bound = int((ha[1:-1, 1:-1] * inner).sum())
    return (bound - pa.shape[0]) // 2 if same else bound


def _pairs_within(
    x: FloatArray, z: FloatArray, reach: FloatArray, max_pairs: int
) -> tuple[IntArray, IntArray, FloatArray]:
    """All unordered pairs with ``dist < reach_i + reach_j``.

    Points are split by radius octave (``floor(log2 reach)``) into at most ``_MAX_LEVELS``
    groups with one KD-tree each; group pairs are queried at the sum of their largest reaches,
    so candidates stay within a small factor of the true pairs whatever the size mix.

    Parameters
    ----------
    x, z : (N,) float
        Positions.
    reach : (N,) float
        Positive per-point reach.
    max_pairs : int
        Limit on candidate pairs; exceeding it raises ValueError before they are stored.

    Returns
    -------
    i, j : (P,) int
        Pair indices with ``i < j``.
    d : (P,) float
        Their distances.
    """
    n = x.shape[0]
    if n < 2:
        return np.empty(0, np.int64), np.empty(0, np.int64), np.empty(0)
    level = np.floor(np.log(reach) / np.log(_BAND)).astype(np.int64)
    level = np.maximum(level, level.max() - (_MAX_LEVELS - 1))
    order = np.argsort(level, kind="stable")
    _, starts = np.unique(level[order], return_index=True)
    groups = np.split(order, starts[1:])
    pts = np.column_stack([x, z])
    trees = [spatial.cKDTree(pts[g]) for g in groups]
    top = [float(reach[g].max()) for g in groups]
    found: list[tuple[IntArray, IntArray, FloatArray]] = []
    total = 0
    # one bound at the largest cutoff covers every group pair; refine only when it is too big
    safe = _grid_bound(pts, pts, 2.0 * max(top), True) <= max_pairs
    for a in range(len(groups)):
        for b in range(a, len(groups)):
            cutoff = top[a] + top[b]
            bound = 0 if safe else _grid_bound(pts[groups[a]], pts[groups[b]], cutoff, a == b)
            if total + bound > max_pairs:
                # the cheap grid bound may overestimate about threefold: count exactly
                bound = int(trees[a].count_neighbors(trees[b], cutoff))
                bound = (bound - len(groups[a])) // 2 if a == b else bound
                if total + bound > max_pairs:
                    raise ValueError(
                        f"the overlap search would examine at least {total + bound} candidate "
                        f"plant pairs, more than the limit of {max_pairs}; plants are too large "
                        "or too dense for the area"
                    )
            found.append(_group_pairs(trees, groups, a, b, cutoff, reach))
            total += found[-1][0].shape[0]
    if not found:
        return np.empty(0, np.int64), np.empty(0, np.int64), np.empty(0)
    return (
        np.concatenate([f[0] for f in found]).astype(np.int64),
        np.concatenate([f[1] for f in found]).astype(np.int64),
        np.concatenate([f[2] for f in found]),
    )


def _check_points(x: ArrayLike, z: ArrayLike, radius: ArrayLike) -> tuple[FloatArray, ...]:
    xa, za, ra = (np.asarray(v, dtype=np.float64) for v in (x, z, radius))
    if not (xa.ndim == za.ndim == ra.ndim == 1 and xa.shape == za.shape == ra.shape):
        raise ValueError(
            f"x, z and radius must be 1-D arrays of one length, got shapes "
            f"{xa.shape}, {za.shape}, {ra.shape}"
        )
    if not (np.all(np.isfinite(xa)) and np.all(np.isfinite(za)) and np.all(np.isfinite(ra))):
        raise ValueError("plant positions and radii must be finite")
    if ra.size and ra.min() <= 0:
        raise ValueError(f"plant radii must be > 0, got a minimum of {ra.min()}")
    return xa, za, ra


def overlap_pairs(
    x: ArrayLike, z: ArrayLike, radius: ArrayLike, *, max_pairs: int = 10_000_000
) -> tuple[IntArray, IntArray]:
    """Every pair of overlapping circles, ``dist < r_i + r_j``.

    Parameters
    ----------
    x, z, radius : (N,) float
        Circle centres and radii (> 0).
    max_pairs : int
        Limit on candidate pairs examined; ValueError names the predicted count.

    Returns
    -------
    i, j : (P,) int
        Overlapping pairs with ``i < j``, in no particular order.
    """
    xa, za, ra = _check_points(x, z, radius)
    i, j, _ = _pairs_within(xa, za, ra, int(max_pairs))
    return i, j


def _strength_rank(radius: FloatArray, vigor: FloatArray) -> IntArray:
    """Rank 0 = strongest: higher vigor, then larger radius, then lower index."""
    n = radius.shape[0]
    order = np.lexsort((np.arange(n), -radius, -vigor))
    rank = np.empty(n, dtype=np.int64)
    rank[order] = np.arange(n)
    return rank


def _greedy_alive(n: int, i: IntArray, j: IntArray, rank: IntArray) -> BoolArray:
    """Sequential greedy independent set in rank order, computed in parallel rounds.

    Each round kills every undecided plant with an alive stronger neighbour, then declares alive
    every undecided plant whose stronger neighbours are all dead; the strongest undecided plant
    is always decided, so at most ``n`` rounds run (in practice the longest decreasing chain).
    """
    strong = np.where(rank[i] < rank[j], i, j)
    weak = np.where(rank[i] < rank[j], j, i)
    state = np.zeros(n, dtype=np.int8)  # 0 undecided, 1 alive, 2 dead
    while True:
        pending = state[weak] == 0
        strong, weak = strong[pending], weak[pending]
        state[weak[state[strong] == 1]] = 2
        blocked = np.zeros(n, dtype=bool)
        blocked[weak[state[strong] == 0]] = True
        free = (state == 0) & ~blocked
        if not free.any():
            break
        state[free] = 1
    alive: BoolArray = state == 1
    return alive


def resolve_competition(
    x: ArrayLike,
    z: ArrayLike,
    radius: ArrayLike,
    vigor: ArrayLike,
    *,
    max_pairs: int = 10_000_000,
) -> BoolArray:
    """Which plants survive competition; survivors never overlap.

    Exactly the sequential greedy pass: visit plants from strongest to weakest (higher vigor,
    then larger radius, then lower index) and keep each one that does not overlap
    (``dist < r_i + r_j``) a plant already kept; computed in vectorised rounds.

    Parameters
    ----------
    x, z, radius : (N,) float
        Circle centres and radii (> 0).
    vigor : (N,) float
        Competitive vigor.
    max_pairs : int
        Limit on candidate pairs examined by the overlap search.

    Returns
    -------
    (N,) bool
        True for survivors.
    """
    xa, za, ra = _check_points(x, z, radius)
    va = np.asarray(vigor, dtype=np.float64)
    if va.shape != xa.shape or not np.all(np.isfinite(va)):
        raise ValueError(f"vigor must be a finite array of shape {xa.shape}, got {va.shape}")
    i, j, _ = _pairs_within(xa, za, ra, int(max_pairs))
    return _greedy_alive(xa.shape[0], i, j, _strength_rank(ra, va))


# --------------------------------------------------------------------------- simulation steps


def _spaced(
    spec: EcosystemSpec, live: _Plants, species: IntArray, x: FloatArray, z: FloatArray,
    rng: np.random.Generator,
) -> tuple[IntArray, FloatArray, FloatArray]:
    """Replace the uniform candidates of every species with a spacing by Poisson-disk ones."""
    keep = np.ones(species.shape[0], dtype=bool)
    x, z = x.copy(), z.copy()
    for s, sp in enumerate(spec.species):  # per species: a small fixed count
        sel = np.flatnonzero(species == s)
        if sp.spacing is None or not sel.size:
            continue
        mine = live.species == s
        pts = poisson_disk(spec.area, sp.spacing, sel.size, rng,
                           np.column_stack([live.x[mine], live.z[mine]]))
        k = pts.shape[0]
        x[sel[:k]], z[sel[:k]] = pts[:, 0], pts[:, 1]
        keep[sel[k:]] = False
    return species[keep], x[keep], z[keep]


def _seedlings(
    spec: EcosystemSpec, step: int, live: _Plants, rng: np.random.Generator, max_plants: int
) -> _Plants:
    """Seedling candidates of every active species (Poisson counts; uniform or Poisson-disk
    places), thinned by density and terrain."""
    n_live = len(live)
    active = np.array(
        [sp.seed_from <= step and (sp.seed_until is None or step < sp.seed_until)
         for sp in spec.species]
    )
    lam = np.array([sp.seedlings for sp in spec.species]) * active
    counts = rng.poisson(lam)
    if n_live + int(counts.sum()) > max_plants:
        raise ValueError(
            f"step {step} would hold {n_live + int(counts.sum())} plants "
            f"({n_live} alive + {int(counts.sum())} seedling candidates), more than the limit "
            f"of {max_plants}"
        )
    species = np.repeat(np.arange(len(spec.species), dtype=np.int64), counts)
    n = species.shape[0]
    xmin, zmin, xmax, zmax = spec.area
    x = xmin + (xmax - xmin) * rng.random(n)
    z = zmin + (zmax - zmin) * rng.random(n)
    if any(sp.spacing is not None for sp in spec.species):
        species, x, z = _spaced(spec, live, species, x, z, rng)
        n = species.shape[0]
    terrain = spec.terrain or Terrain()
    fit, keep_p = np.ones(n), np.ones(n)
    for s, sp in enumerate(spec.species):  # per species: a small fixed count of callables
        sel = species == s
        if not sel.any():
            continue
        fit[sel] = _terrain_fit(sp, terrain, x[sel], z[sel])
        dens = np.ones(int(sel.sum()))
        if sp.density is not None:
            what = f"species '{sp.name}' density map"
            dens = _unit_interval(_sample(sp.density, what, x[sel], z[sel]), what)
        keep_p[sel] = dens * fit[sel]
    keep = rng.random(n) < keep_p
    return _newborn(spec, step, species[keep], x[keep], z[keep], fit[keep], rng)


def _newborn(
    spec: EcosystemSpec,
    step: int,
    species: IntArray,
    x: FloatArray,
    z: FloatArray,
    fit: FloatArray,
    rng: np.random.Generator,
) -> _Plants:
    """Initial state of accepted seedlings: radius and growth rate drawn per plant."""
    table = np.array(
        [[sp.radius, sp.radius_spread, sp.growth, sp.growth_spread, sp.vigor]
         for sp in spec.species]
    )[species]
    n = species.shape[0]
    radius = table[:, 0] + table[:, 1] * rng.uniform(-1.0, 1.0, n)
    rate = np.maximum(table[:, 2] + table[:, 3] * rng.uniform(-1.0, 1.0, n), 0.0) * fit
    height = (spec.terrain or Terrain()).height
    y = (
        _sample(height, "terrain height sampler", x, z).copy()
        if height is not None
        else np.zeros(n)
    )
    zeros = np.zeros(n, dtype=np.int64)
    return _Plants(x, z, y, radius, rate, species, table[:, 4].copy(), zeros, zeros.copy(),
                   np.full(n, step, dtype=np.int64))


def _shaded(p: _Plants, reach: float, max_pairs: int) -> BoolArray:
    """True where a strictly larger plant ``j`` lies within ``r_i + reach * r_j``."""
    i, j, d = _pairs_within(p.x, p.z, reach * p.radius, max_pairs)
    big = np.where(p.radius[i] >= p.radius[j], i, j)
    small = np.where(p.radius[i] >= p.radius[j], j, i)
    hit = (p.radius[big] > p.radius[small]) & (d < p.radius[small] + reach * p.radius[big])
    shaded = np.zeros(len(p), dtype=bool)
    shaded[small[hit]] = True
    return shaded


def _grow(p: _Plants, spec: EcosystemSpec, max_pairs: int) -> None:
    """Grow every plant in place by ``rate * light`` and count steps spent at max radius."""
    factor = np.ones(len(p))
    if spec.light and len(p) > 1:
        tolerance = np.array([sp.shade_tolerance for sp in spec.species])[p.species]
        factor = np.where(_shaded(p, spec.shade_reach, max_pairs), tolerance, 1.0)
    rmax = np.array([sp.max_radius for sp in spec.species])[p.species]
    p.radius = np.minimum(p.radius + p.rate * factor, rmax)
    p.age = p.age + 1
    p.at_max = p.at_max + (p.radius >= rmax)


def _old_age_mask(p: _Plants, spec: EcosystemSpec) -> BoolArray:
    """True for plants still within their species' old age."""
    limit = np.array(
        [np.inf if sp.old_age is None else sp.old_age for sp in spec.species], dtype=np.float64
    )[p.species]
    return p.at_max <= limit


def _per_species(p: _Plants, n_species: int) -> tuple[IntArray, FloatArray]:
    """Survivor count (S,) and mean radius (S,) (NaN where none) per species."""
    count = np.bincount(p.species, minlength=n_species).astype(np.int64)
    total = np.bincount(p.species, weights=p.radius, minlength=n_species)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    return count, mean


def _snapshot(p: _Plants) -> Snapshot:
    return Snapshot(p.x, p.z, p.y, p.radius, p.species, p.age)


def _check_limits(
    spec: EcosystemSpec, rng: np.random.Generator, max_plants: int, max_pairs: int,
    max_steps: int,
) -> None:
    """Reject a bad generator or a run whose size is predictably over its limits."""
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    if max_plants < 0 or max_pairs < 0:
        raise ValueError("max_plants and max_pairs must be >= 0")
    if int(spec.steps) > max_steps:
        raise ValueError(f"steps {spec.steps} exceeds the limit of {max_steps}")
    expected = sum(sp.seedlings for sp in spec.species)
    if spec.steps > 0 and expected > max_plants:
        raise ValueError(
            f"the species together expect {expected:.6g} seedling candidates per step, more "
            f"than the limit of {max_plants} plants"
        )


def simulate(
    spec: EcosystemSpec,
    rng: np.random.Generator,
    *,
    max_plants: int,
    max_pairs: int = 10_000_000,
    max_steps: int = 100_000,
    on_step: Callable[[int, int], None] | None = None,
    record_steps: bool = False,
    record_snapshots: bool = False,
) -> EcosystemResult:
    """Run the local-to-global ecosystem simulation and return the survivors.

    Parameters
    ----------
    spec : EcosystemSpec
        The ecosystem, all numbers resolved.
    rng : numpy.random.Generator
        The only source of randomness.
    max_plants : int
        Limit on plants held in one step (alive plus that step's seedling candidates); checked
        before the candidates are allocated, ValueError names the predicted count.
    max_pairs : int
        Limit on candidate pairs examined by one overlap search.
    max_steps : int
        Limit on ``spec.steps``.
    on_step : callable or None
        Called as ``on_step(step, survivors)`` after every step (progress reporting).
    record_steps : bool
        Fill ``count_per_step`` and ``mean_radius_per_step`` (shape ``(steps, S)``).
    record_snapshots : bool
        Keep the survivors after every step in ``snapshots``.

    Returns
    -------
    EcosystemResult
        Survivor arrays of shape ``(N,)`` and the optional records.
    """
    _check_limits(spec, rng, int(max_plants), int(max_pairs), int(max_steps))
    n_species = len(spec.species)
    counts = np.zeros((spec.steps, n_species), dtype=np.int64)
    means = np.full((spec.steps, n_species), np.nan)
    snaps: list[Snapshot] = []
    plants = _Plants.empty()
    for step in range(int(spec.steps)):
        plants = plants.extend(_seedlings(spec, step, plants, rng, int(max_plants)))
        _grow(plants, spec, int(max_pairs))
        alive = resolve_competition(
            plants.x, plants.z, plants.radius, plants.vigor, max_pairs=int(max_pairs)
        )
        plants = plants.take(alive)
        plants = plants.take(_old_age_mask(plants, spec))
        if record_steps:
            counts[step], means[step] = _per_species(plants, n_species)
        if record_snapshots:
            snaps.append(_snapshot(plants))
        if on_step is not None:
            on_step(step, len(plants))
    return EcosystemResult(
        x=plants.x,
        z=plants.z,
        y=plants.y,
        radius=plants.radius,
        species=plants.species,
        age=plants.age,
        vigor=plants.vigor,
        birth_step=plants.birth,
        species_names=tuple(sp.name for sp in spec.species),
        count_per_step=counts if record_steps else None,
        mean_radius_per_step=means if record_steps else None,
        snapshots=tuple(snaps) if record_snapshots else None,
    )


# --------------------------------------------------------------------------- Poisson-disk seeding


def _check_area(area: ArrayLike) -> tuple[float, float, float, float]:
    a = np.asarray(area, dtype=np.float64)
    if a.shape != (4,) or not np.all(np.isfinite(a)):
        raise ValueError(f"area must be four finite numbers (xmin, zmin, xmax, zmax), got {area!r}")
    xmin, zmin, xmax, zmax = (float(v) for v in a)
    if not (xmax > xmin and zmax > zmin):
        raise ValueError(f"area [{xmin}, {zmin}] to [{xmax}, {zmax}] is empty")
    return xmin, zmin, xmax, zmax


def packing_bound(area: ArrayLike, spacing: float) -> int:
    """Upper bound on how many points at least ``spacing`` apart fit in ``area``.

    Disks of diameter ``spacing`` centred on the points do not overlap and lie in the area
    grown by ``spacing / 2`` on every side; no packing of equal disks is denser than the
    hexagonal one (density ``pi / sqrt(12)``), so at most
    ``(w + s) (h + s) / (sqrt(3) / 2 * s**2)`` points fit.

    Parameters
    ----------
    area : (4,) float
        ``(xmin, zmin, xmax, zmax)``.
    spacing : float
        Minimum distance (> 0).

    Returns
    -------
    int
        The bound (>= 1).
    """
    xmin, zmin, xmax, zmax = _check_area(area)
    s = _finite(spacing, "spacing")
    if s <= 0:
        raise ValueError(f"spacing must be > 0, got {s}")
    cells = (xmax - xmin + s) * (zmax - zmin + s) / (np.sqrt(3.0) / 2.0 * s * s)
    return int(min(np.ceil(cells), 2**62))


def poisson_disk(
    area: ArrayLike,
    spacing: float,
    n: int,
    rng: np.random.Generator,
    existing: ArrayLike | None = None,
    *,
    max_darts: int | None = None,
    max_rounds: int = 64,
    max_points: int = 10_000_000,
) -> FloatArray:
    """Up to ``n`` points in ``area``, no two closer than ``spacing`` (Poisson-disk sampling).

    Exactly sequential dart throwing (random sequential adsorption): darts fall uniformly in the
    area one after another, and a dart is kept when it lies at least ``spacing`` from every
    ``existing`` point and every dart kept before it; throwing stops after ``n`` are kept or
    ``max_darts`` are thrown.  The darts are thrown in vectorised rounds: each round's darts
    are tested against the kept points with a KD-tree, the survivors against each other (the
    sequential greedy pass in throw order, as in ``resolve_competition``), and the round is cut
    at the ``n``-th kept dart.  A round throws about ``needed / acceptance rate`` darts (at
    most a few times what the area holds), so the rounds stay few while the area fills.  Once
    full, disks of diameter ``spacing`` centred on the points cover about 0.547 of the area
    (the jamming limit of random sequential adsorption of disks).

    Parameters
    ----------
    area : (4,) float
        ``(xmin, zmin, xmax, zmax)``: the rectangle the points fall in.
    spacing : float
        Minimum distance between any two returned points, and between a returned point and an
        existing one (> 0).
    n : int
        Number of points wanted (>= 0).
    rng : numpy.random.Generator
        The only source of randomness.
    existing : (E, 2) float or None
        Points ``(x, z)`` already there (e.g. living plants), kept ``spacing`` away from.
    max_darts : int or None
        Darts thrown at most; ``None`` means ``64 * n + 4096``.
    max_rounds : int
        Throwing rounds at most.
    max_points : int
        Limit on ``n`` and on the existing points; ValueError names the size.

    Returns
    -------
    (K, 2) float
        The kept points ``(x, z)`` in throw order, ``K <= n`` (``K < n`` only when the darts
        ran out, i.e. the area is full or nearly so).
    """
    bounds = _check_area(area)
    s = _finite(spacing, "spacing")
    if s <= 0:
        raise ValueError(f"spacing must be > 0, got {s}")
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    if int(n) != n or n < 0:
        raise ValueError(f"the number of points must be a whole number >= 0, got {n!r}")
    n = int(n)
    if n > max_points:
        raise ValueError(f"{n} Poisson-disk points requested, more than the limit of {max_points}")
    if int(max_rounds) < 1:
        raise ValueError(f"max_rounds must be >= 1, got {max_rounds}")
    old = np.zeros((0, 2)) if existing is None else np.asarray(existing, dtype=np.float64)
    if old.ndim != 2 or old.shape[1] != 2 or not np.all(np.isfinite(old)):
        raise ValueError(f"existing points must be a finite (E, 2) array, got shape {old.shape}")
    if old.shape[0] > max_points:
        raise ValueError(f"{old.shape[0]} existing points, more than the limit of {max_points}")
    darts_left = 64 * n + 4096 if max_darts is None else int(max_darts)
    if darts_left < 0:
        raise ValueError(f"max_darts must be >= 0, got {max_darts}")
    xmin, zmin, xmax, zmax = bounds
    # a round never throws more than a few times what the area can hold, so the pair search
    # among one round's survivors stays about linear in the packing bound
    per_round = 4 * packing_bound(bounds, s) + 64
    max_pairs = min(per_round * (per_round - 1) // 2, 32 * per_round + 8192)
    kept: list[FloatArray] = []
    n_kept, rate, rounds = 0, 1.0, 0
    tree = spatial.cKDTree(old) if old.shape[0] else None
    while n_kept < n and darts_left > 0 and rounds < int(max_rounds):
        rounds += 1
        need = n - n_kept
        m = int(min(darts_left, per_round, 4 * need + 65_536,
                    max(np.ceil(1.25 * need / max(rate, 1e-3)), 32)))
        darts_left -= m
        u = rng.random((m, 2))
        cand = np.column_stack([xmin + (xmax - xmin) * u[:, 0], zmin + (zmax - zmin) * u[:, 1]])
        free = np.ones(m, dtype=bool)
        if tree is not None:
            d, _ = tree.query(cand, k=1, distance_upper_bound=s)
            free = ~(d < s)
        idx = np.flatnonzero(free)
        half = np.full(idx.shape[0], 0.5 * s)
        i, j, _ = _pairs_within(cand[idx, 0], cand[idx, 1], half, max_pairs)
        ok = _greedy_alive(idx.shape[0], i, j, np.arange(idx.shape[0], dtype=np.int64))
        new = cand[idx[ok]][:need]          # throw order: the first `need` kept darts
        rate = max(new.shape[0], 1e-3 * m) / m if new.shape[0] < need else 1.0
        if new.shape[0]:
            kept.append(new)
            n_kept += new.shape[0]
            pts = np.concatenate([old] + kept)
            tree = spatial.cKDTree(pts)
    if not kept:
        return np.zeros((0, 2))
    return np.concatenate(kept)


# --------------------------------------------------------------------------- density images


def image_density(
    image: ArrayLike, area: ArrayLike, x: ArrayLike, z: ArrayLike
) -> FloatArray:
    """Bilinear samples of a greyscale image laid over the ground area.

    The image is a grid of samples spanning the area corner to corner, as a terrain heightfield
    and its exported PNG are: row 0 (the top row) lies at ``z = zmin`` and the last row at
    ``z = zmax``, column 0 at ``x = xmin`` and the last column at ``x = xmax``.  Points outside
    the area take the value of the nearest edge.

    Parameters
    ----------
    image : (H, W) float
        Values in ``[0, 1]``; ``H, W >= 1``.
    area : (4,) float
        ``(xmin, zmin, xmax, zmax)``.
    x, z : (N,) float
        Ground points.

    Returns
    -------
    (N,) float
        The interpolated values, in ``[0, 1]``.
    """
    img = np.asarray(image, dtype=np.float64)
    if img.ndim != 2 or img.shape[0] < 1 or img.shape[1] < 1:
        raise ValueError(f"a density image must be a 2-D array of pixels, got shape {img.shape}")
    if not np.all(np.isfinite(img)) or img.min() < 0.0 or img.max() > 1.0:
        raise ValueError("density image values must be finite and in [0, 1]")
    xmin, zmin, xmax, zmax = _check_area(area)
    xa, za = np.asarray(x, dtype=np.float64), np.asarray(z, dtype=np.float64)
    if xa.shape != za.shape or xa.ndim != 1:
        raise ValueError(f"x and z must be 1-D arrays of one length, got {xa.shape}, {za.shape}")
    if not (np.all(np.isfinite(xa)) and np.all(np.isfinite(za))):
        raise ValueError("density image sample points must be finite")
    h, w = img.shape
    u = np.clip((xa - xmin) / (xmax - xmin), 0.0, 1.0) * (w - 1)
    v = np.clip((za - zmin) / (zmax - zmin), 0.0, 1.0) * (h - 1)
    c0 = np.minimum(np.floor(u).astype(np.int64), max(w - 2, 0))
    r0 = np.minimum(np.floor(v).astype(np.int64), max(h - 2, 0))
    c1, r1 = np.minimum(c0 + 1, w - 1), np.minimum(r0 + 1, h - 1)
    fu, fv = u - c0, v - r0
    top = img[r0, c0] * (1.0 - fu) + img[r0, c1] * fu
    bottom = img[r1, c0] * (1.0 - fu) + img[r1, c1] * fu
    out: FloatArray = np.clip(top * (1.0 - fv) + bottom * fv, 0.0, 1.0)
    return out


# --------------------------------------------------------------------------- representatives


def _kmeans_pp(feats: FloatArray, k: int, rng: np.random.Generator) -> FloatArray:
    """k-means++ seeding (Arthur & Vassilvitskii 2007): (N, F) -> (k, F) centres."""
    n = feats.shape[0]
    centers = np.empty((k, feats.shape[1]))
    centers[0] = feats[rng.integers(n)]
    d2 = np.sum((feats - centers[0]) ** 2, axis=1)
    for c in range(1, k):  # one pass per centre: k is the small variant count
        total = d2.sum()
        pick = rng.choice(n, p=d2 / total) if total > 0 else int(rng.integers(n))
        centers[c] = feats[pick]
        d2 = np.minimum(d2, np.sum((feats - centers[c]) ** 2, axis=1))
    return centers


def _sq_dist(pts: FloatArray, cen: FloatArray) -> FloatArray:
    """Squared distances (N, k) between rows of pts (N, F) and cen (k, F)."""
    d = (pts * pts).sum(1)[:, None] - 2.0 * pts @ cen.T + (cen * cen).sum(1)[None, :]
    out: FloatArray = np.maximum(d, 0.0)
    return out


def _cluster_means(feats: FloatArray, labels: IntArray, k: int) -> tuple[FloatArray, IntArray]:
    """Per-cluster means (k, F) and sizes (k,)."""
    size = np.bincount(labels, minlength=k)
    cols = range(feats.shape[1])  # per feature: F is a handful of parameters
    sums = np.stack([np.bincount(labels, weights=feats[:, f], minlength=k) for f in cols], axis=1)
    return sums / np.maximum(size, 1)[:, None], size


def _lloyd(
    feats: FloatArray, centers: FloatArray, max_iter: int
) -> tuple[IntArray, FloatArray]:
    """Lloyd iterations; an emptied cluster takes the point farthest from its centre."""
    k = centers.shape[0]
    labels = np.full(feats.shape[0], -1, dtype=np.int64)
    for _ in range(max_iter):
        d2 = _sq_dist(feats, centers)
        new = np.argmin(d2, axis=1)
        means, size = _cluster_means(feats, new, k)
        empty = np.flatnonzero(size == 0)
        if empty.size:
            far = np.argsort(-d2[np.arange(feats.shape[0]), new])[: empty.size]
            new[far] = empty
            means, size = _cluster_means(feats, new, k)
        centers = np.where(size[:, None] > 0, means, centers)
        if np.array_equal(new, labels):
            break
        labels = new
    return labels, centers


def representatives(
    features: ArrayLike,
    k: int,
    rng: np.random.Generator,
    *,
    max_iter: int = 100,
    standardize: bool = True,
    max_cells: int = 50_000_000,
) -> tuple[IntArray, FloatArray]:
    """Cluster plants by their parameters into ``k`` representative variants (k-means).

    k-means++ seeding, then vectorised Lloyd iterations (Deussen et al. 1998 approximate
    instancing).  Columns are standardised to unit variance first when ``standardize`` is set,
    so radius and age weigh alike; centres are returned in the original units.

    Parameters
    ----------
    features : (N, F) float
        One row of parameters per plant, e.g. ``(radius, age)``.
    k : int
        Number of variants wanted (>= 1).
    rng : numpy.random.Generator
        Seeding randomness.
    max_iter : int
        Limit on Lloyd iterations.
    standardize : bool
        Scale each column to unit standard deviation before clustering.
    max_cells : int
        Limit on the ``N * k`` distance matrix.

    Returns
    -------
    labels : (N,) int
        Variant of each plant, in ``[0, K)``.
    centers : (K, F) float
        Mean parameters of each variant; ``K = min(k, number of distinct rows)``, so ``K = k``
        whenever there are at least ``k`` distinct plants, and each plant is its own variant
        when ``N <= k``.
    """
    feats = np.asarray(features, dtype=np.float64)
    if feats.ndim != 2:
        raise ValueError(f"features must be an (N, F) array, got shape {feats.shape}")
    if not np.all(np.isfinite(feats)):
        raise ValueError("features must be finite")
    if int(k) < 1:
        raise ValueError(f"the number of representatives must be >= 1, got {k}")
    if int(max_iter) < 1:
        raise ValueError(f"max_iter must be >= 1, got {max_iter}")
    n = feats.shape[0]
    if n <= k:
        return np.arange(n, dtype=np.int64), feats.copy()
    if n * int(k) > max_cells:
        raise ValueError(
            f"clustering {n} plants into {k} variants needs a {n}x{k} distance matrix "
            f"({n * int(k)} cells), more than the limit of {max_cells}"
        )
    k_eff = min(int(k), int(np.unique(feats, axis=0).shape[0]))
    scale = feats.std(axis=0) if standardize else np.ones(feats.shape[1])
    feats_s = feats / np.where(scale > 0, scale, 1.0)
    labels, _ = _lloyd(feats_s, _kmeans_pp(feats_s, k_eff, rng), int(max_iter))
    centers, _ = _cluster_means(feats, labels, k_eff)
    return labels, centers


# --------------------------------------------------------------------------- LOD and lean


def lod_levels(distances: ArrayLike, thresholds: ArrayLike) -> IntArray:
    """Level of detail of each plant by camera distance.

    Parameters
    ----------
    distances : (N,) float
        Camera distances (>= 0).
    thresholds : (L,) float
        Strictly increasing distances at which detail drops one level.

    Returns
    -------
    (N,) int
        0 (full detail) for ``d < thresholds[0]``, ``l`` for
        ``thresholds[l-1] <= d < thresholds[l]``, ``L`` beyond the last threshold.
    """
    d = np.asarray(distances, dtype=np.float64)
    t = np.asarray(thresholds, dtype=np.float64)
    if t.ndim != 1 or d.ndim != 1:
        raise ValueError(
            f"distances and thresholds must be 1-D, got shapes {d.shape} and {t.shape}"
        )
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(d))):
        raise ValueError("distances and LOD thresholds must be finite")
    if t.size and (t[0] < 0 or np.any(np.diff(t) <= 0)):
        raise ValueError(f"LOD thresholds must be >= 0 and strictly increasing, got {t.tolist()}")
    if d.size and d.min() < 0:
        raise ValueError(f"camera distances must be >= 0, got {d.min()}")
    return np.searchsorted(t, d, side="right").astype(np.int64)


def lean_directions(
    x: ArrayLike,
    z: ArrayLike,
    radius: ArrayLike,
    species: ArrayLike | None = None,
    *,
    height_per_radius: ArrayLike | None = None,
    reach: float = 2.0,
    lean: float = 1.0,
    up: float = 1.0,
    max_pairs: int = 10_000_000,
) -> FloatArray:
    """A unit tropism vector per plant, leaning away from taller neighbours toward light.

    A neighbour ``j`` is taller than ``i`` when ``h_j > h_i`` with ``h = radius *
    height_per_radius[species]`` (``h = radius`` without species heights); it influences ``i``
    when their distance is below ``reach * r_j``, with weight ``r_j**2 * (1 - d / (reach *
    r_j))`` (crown area, fading with distance).  The horizontal part points from the weighted
    centroid of those neighbours to the plant; the result is
    ``normalize(lean * horizontal_unit + up * (0, 1, 0))``; a plant with no taller neighbour,
    or one at the centroid, gets straight up.

    Parameters
    ----------
    x, z, radius : (N,) float
        Ground positions and neighbourhood radii (> 0).
    species : (N,) int or None
        Species index per plant, used with ``height_per_radius``.
    height_per_radius : (S,) float or None
        Plant height per unit radius for each species.
    reach : float
        Influence distance in units of the neighbour's radius (> 0).
    lean, up : float
        Weights of the horizontal (>= 0) and vertical (> 0) parts.
    max_pairs : int
        Limit on candidate pairs examined by the neighbour search.

    Returns
    -------
    (N, 3) float
        Unit vectors ``(x, y, z)``, ``y`` up.
    """
    xa, za, ra = _check_points(x, z, radius)
    if not (_finite(reach, "reach") > 0 and _finite(lean, "lean") >= 0 and _finite(up, "up") > 0):
        raise ValueError(f"need reach > 0, lean >= 0, up > 0; got {reach}, {lean}, {up}")
    height = ra * _height_factor(species, height_per_radius, xa.shape[0])
    n = xa.shape[0]
    i, j, d = _pairs_within(xa, za, reach * ra, int(max_pairs))
    # each unordered pair acts in at most one direction: the taller shades the shorter
    tall = np.where(height[i] >= height[j], i, j)
    short = np.where(height[i] >= height[j], j, i)
    act = (height[tall] > height[short]) & (d < reach * ra[tall])
    tall, short, d = tall[act], short[act], d[act]
    w = ra[tall] ** 2 * (1.0 - d / (reach * ra[tall]))
    wsum = np.bincount(short, weights=w, minlength=n)
    cx = np.bincount(short, weights=w * xa[tall], minlength=n)
    cz = np.bincount(short, weights=w * za[tall], minlength=n)
    has = wsum > 0
    hx = np.where(has, xa - cx / np.where(has, wsum, 1.0), 0.0)
    hz = np.where(has, za - cz / np.where(has, wsum, 1.0), 0.0)
    norm = np.hypot(hx, hz)
    ok = norm > 1e-12 * np.maximum(ra, 1.0)
    hx = np.where(ok, hx / np.where(ok, norm, 1.0), 0.0)
    hz = np.where(ok, hz / np.where(ok, norm, 1.0), 0.0)
    v = np.column_stack([lean * hx, np.full(n, float(up)), lean * hz])
    unit: FloatArray = v / np.linalg.norm(v, axis=1, keepdims=True)
    return unit


def _height_factor(
    species: ArrayLike | None, height_per_radius: ArrayLike | None, n: int
) -> FloatArray:
    """Per-plant height per unit radius (N,) from species heights, 1 when not given."""
    if height_per_radius is None:
        return np.ones(n)
    if species is None:
        raise ValueError("height_per_radius needs the species index of every plant")
    s = np.asarray(species)
    h = np.asarray(height_per_radius, dtype=np.float64)
    if s.shape != (n,) or not np.issubdtype(s.dtype, np.integer):
        raise ValueError(f"species must be an integer array of shape ({n},), got {s.shape}")
    if h.ndim != 1 or not np.all(np.isfinite(h)) or (h.size and h.min() <= 0):
        raise ValueError("height_per_radius must be a 1-D array of positive numbers")
    if n and (s.min() < 0 or s.max() >= h.shape[0]):
        raise ValueError(f"species index out of range [0, {h.shape[0]}) for height_per_radius")
    factor: FloatArray = h[s]
    return factor
