"""Evaluate stage: `lightning` declarations, bolts drawn by 1D midpoint displacement with
recursive side branches.

A bolt follows ``path A to B [to C …]``.  Every leg between two waypoints is split ``levels``
times: each new midpoint is the mean of its two neighbours moved across the leg (in the plane
perpendicular to it) by a gaussian of standard deviation ``amplitude * length * roughness**(k-1)``
at level k = 1, 2, … (the lecture's 1D midpoint displacement, in two perpendicular directions).
``branches N`` side branches leave the main channel at random points of its first 85 %, each
turned 20°–45° away from its parent and 25 %–50 % of its length; a branch of generation g
carries ``N // 2**g`` branches of its own (so ``branches 3`` gives 3 branches with one twig
each), at ``levels - g`` levels (at least 2).  The channel is one ir.ConeBatch: the main
channel is ``width`` across at its start and 70 % of that at its end, every branch starts at
55 % of its parent's width and tapers to half of its own start.  The default material glows
(``emission 1``) in ``color`` (default a pale blue-white); ``material M`` replaces it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from procc.compiler.generators import declare
from procc.compiler import ir
from procc.compiler.plugin import Built, GenContext, generator
from procc.compiler.expr import describe
from procc.compiler.props import Props, as_vec
from procc.errors import EvalError, LimitExceeded


LIGHTNING = declare("lightning", {
    "path": None, "levels": 7, "roughness": 0.5, "amplitude": 0.12, "branches": 3,
    "width": None, "color": (0.78, 0.86, 1.0), "material": None, "seed": None,
}, symbolic={"branches", "material"})

_DEFAULT_PATH = ((0.0, 10.0, 0.0), (0.0, 0.0, 0.0))
_BRANCH_REACH = 0.85           # branches leave the first 85 % of a channel
_TURN = (20.0, 45.0)           # degrees between a branch and its parent
_LENGTH = (0.25, 0.5)          # branch length as a fraction of its parent's
_WIDTH_STEP = 0.55             # a branch's start width relative to its parent's
_MAX_GENERATIONS = 8


# ---- vectorised geometry ------------------------------------------------------------------------


def perpendicular_basis(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors perpendicular to each unit vector of ``u`` and to each other.

    Parameters
    ----------
    u : ndarray, shape (B, 3), unit rows

    Returns
    -------
    e1, e2 : ndarray, shape (B, 3)
    """
    helper = np.where(np.abs(u[:, 1:2]) < 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    e1 = np.cross(u, helper)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    return e1, np.cross(u, e1)


def displaced_polylines(starts: np.ndarray, ends: np.ndarray, levels: int, roughness: float,
                        amplitude: float, rng: np.random.Generator) -> np.ndarray:
    """Midpoint displacement of B straight segments at once, across each segment.

    The end points stay; level k (k = 1 first) sets every new midpoint to the mean of its two
    neighbours plus ``g1 e1 + g2 e2`` with ``e1``, ``e2`` perpendicular to the segment and
    ``g1``, ``g2`` gaussians of standard deviation ``amplitude * length * roughness**(k-1)``.

    Parameters
    ----------
    starts, ends : ndarray, shape (B, 3)
        Distinct end points of each segment.
    levels : int
        Subdivision levels (>= 0): ``2**levels + 1`` points per polyline.
    roughness : float
        Amplitude factor per level, in (0, 1).
    amplitude : float
        Standard deviation of the first offset relative to the segment's length (>= 0).
    rng : numpy.random.Generator

    Returns
    -------
    ndarray, shape (B, 2**levels + 1, 3)
    """
    if not 0.0 < roughness < 1.0 or not amplitude >= 0.0 or not 0 <= levels <= 24:
        raise ValueError(f"roughness must be in (0, 1), amplitude >= 0 and levels in 0..24, got "
                         f"{roughness}, {amplitude}, {levels}")
    d = ends - starts
    length = np.linalg.norm(d, axis=1)
    if np.any(~(length > 0.0)):
        raise ValueError("a bolt's two end points coincide")
    u = d / length[:, None]
    e1, e2 = perpendicular_basis(u)
    n = 2**levels
    off = np.zeros((len(starts), 2, n + 1))
    for k in range(1, levels + 1):
        s = n >> (k - 1)
        mids = 0.5 * (off[..., 0:n:s] + off[..., s::s])
        sd = amplitude * roughness ** (k - 1) * length
        off[..., s // 2::s] = mids + rng.normal(0.0, 1.0, mids.shape) * sd[:, None, None]
    t = np.linspace(0.0, 1.0, n + 1)
    return (starts[:, None, :] + t[None, :, None] * d[:, None, :]
            + off[:, 0, :, None] * e1[:, None, :] + off[:, 1, :, None] * e2[:, None, :])


def branch_segments(parents: np.ndarray, count: int, rng: np.random.Generator
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Start and end points of ``count`` branches off every parent polyline.

    A branch leaves a random interior point of the first ``_BRANCH_REACH`` of its parent, turned
    by an angle drawn from ``_TURN`` about a random axis away from the parent's chord, with a
    length drawn from ``_LENGTH`` times the parent's chord.

    Parameters
    ----------
    parents : ndarray, shape (B, P, 3)
    count : int
        Branches per parent (>= 1).
    rng : numpy.random.Generator

    Returns
    -------
    starts, ends : ndarray, shape (B * count, 3)
    parent : ndarray, int64, shape (B * count,)
        Index of each branch's parent.
    """
    b, npts, _ = parents.shape
    parent = np.repeat(np.arange(b), count)
    top = max(2, int(_BRANCH_REACH * (npts - 1)))
    vertex = rng.integers(1, top, parent.size)
    starts = parents[parent, vertex]
    chord = parents[:, -1] - parents[:, 0]
    chord_len = np.linalg.norm(chord, axis=1)
    closed = ~(chord_len > 0.0)               # a path back to its start: use its first step
    chord[closed] = parents[closed, 1] - parents[closed, 0]
    chord_len[closed] = np.linalg.norm(chord[closed], axis=1)
    u = (chord / chord_len[:, None])[parent]
    e1, e2 = perpendicular_basis(u)
    theta = np.radians(rng.uniform(*_TURN, parent.size))
    phi = rng.uniform(0.0, 2.0 * np.pi, parent.size)
    side = np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2
    direction = np.cos(theta)[:, None] * u + np.sin(theta)[:, None] * side
    length = rng.uniform(*_LENGTH, parent.size) * chord_len[parent]
    return starts, starts + direction * length[:, None], parent


def generation_counts(legs: int, levels: int, branches: int) -> list[tuple[int, int]]:
    """(polylines, points per polyline) of each generation: the main channel (its legs joined
    into one polyline) first, then the branches of each generation."""
    out = [(1, legs * 2**levels + 1)]
    count, g = branches, 1
    while count > 0 and g <= _MAX_GENERATIONS:
        out.append((out[-1][0] * count, 2 ** max(2, levels - g) + 1))
        count //= 2
        g += 1
    return out


# ---- reading the declaration ---------------------------------------------------------------------


def _path(ctx: GenContext, p: Props) -> np.ndarray:
    it = p.item("path")
    if it is None:
        return np.array(_DEFAULT_PATH)
    if len(it.args) < 2:
        raise EvalError("a path needs at least two points: path [0, 10, 0] to [0, 0, 0]",
                        it.span)
    pts = []
    for a in it.args:
        if a.sep not in (None, "to"):
            raise EvalError(f"path points are separated by 'to', not '{a.sep}'", a.value.span)
        v = p.value(a.value)
        if not (isinstance(v, np.ndarray) and v.shape == (3,)):
            raise EvalError(f"a path point must be a 3-vector like [0, 10, 0], got {describe(v)}",
                            a.value.span)
        pt = as_vec(v, a.value.span, "path point", 3)
        if pts and np.allclose(pt, pts[-1], rtol=0.0, atol=1e-12):
            raise EvalError("two consecutive path points are the same", a.value.span)
        pts.append(pt)
    return np.array(pts)


def _material(ctx: GenContext, p: Props) -> str:
    got = p.first("material", symbolic=True)
    if got is not None:
        return ctx.material(got[0], got[1].args[0].value.span)
    color = p.color("color")
    if min(color) < 0.0 or max(color) > 1.0:
        it = p.item("color")
        raise EvalError("colour components must be between 0 and 1",
                        it.args[0].value.span if it else ctx.decl.name_span)
    name = f"{ctx.name}.glow"
    ctx.ev.materials.setdefault(name, ir.Material(name, color=color, emission=1.0, diffuse=0.0,
                                                  ambient=0.0, origin=ctx.decl.span))
    return name


@generator("lightning")
def build_lightning(ctx: GenContext) -> Built:
    """A lightning bolt: a displaced polyline with recursive side branches, as cones."""
    p = ctx.props
    path = _path(ctx, p)
    levels = p.int("levels", lo=1, hi=16)
    rough = p.num("roughness", lo=0.0, lo_open=True)
    if rough >= 1.0:
        raise EvalError(f"roughness must be below 1, got {rough:g}",
                        p.item("roughness").args[0].value.span)
    amp = p.num("amplitude", lo=0.0, hi=1.0)
    branches = p.int("branches", lo=0, hi=64)
    chord = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    width = p.num("width", 0.004 * chord, lo=0.0, lo_open=True)
    plan = generation_counts(len(path) - 1, levels, branches)
    segments = sum(b * (n - 1) for b, n in plan)
    limit = ctx.options.max_repeat
    if segments > limit:
        it = p.item("branches") or p.item("levels")
        raise LimitExceeded(f"lightning '{ctx.decl.name}' would have {segments:,} segments, more "
                            f"than the limit of {limit:,}", it.span if it else ctx.decl.name_span,
                            hint="lower levels or branches, or raise the limit with "
                                 "--max-repeat N")
    if ctx.checking:                   # check mode: the bolt is not drawn
        return ctx.stand_in(_material(ctx, p))
    legs = displaced_polylines(path[:-1], path[1:], levels, rough, amp, ctx.rng)
    main = np.concatenate([legs[0]] + [leg[1:] for leg in legs[1:]])[None]
    gens: list[tuple[np.ndarray, np.ndarray]] = [(main, np.array([width / 2]))]
    count = branches
    for g in range(1, len(plan)):
        parents, radii = gens[-1]
        s, e, parent = branch_segments(parents, count, ctx.rng)
        lv = max(2, levels - g)
        gens.append((displaced_polylines(s, e, lv, rough, amp, ctx.rng),
                     radii[parent] * _WIDTH_STEP))
        count //= 2
    starts, ends, r0, r1 = [], [], [], []
    for g, (poly, radii) in enumerate(gens):
        npts = poly.shape[1]
        taper = 1.0 - (0.3 if g == 0 else 0.5) * np.linspace(0.0, 1.0, npts)
        r = radii[:, None] * taper[None, :]
        starts.append(poly[:, :-1].reshape(-1, 3))
        ends.append(poly[:, 1:].reshape(-1, 3))
        r0.append(r[:, :-1].reshape(-1))
        r1.append(r[:, 1:].reshape(-1))
    a, b = np.concatenate(starts), np.concatenate(ends)
    ra, rb = np.concatenate(r0), np.concatenate(r1)
    shape = ir.ConeBatch(a, b, ra, rb, np.zeros(len(a), dtype=np.int32))
    pts = np.concatenate([a, b])
    rmax = float(ra.max())
    main_len = float(np.linalg.norm(np.diff(main[0], axis=0), axis=1).sum())
    stats: dict[str, Any] = {
        "name": ctx.name, "kind": "lightning", "levels": levels, "segments": int(len(a)),
        "branches": int(sum(len(g[0]) for g in gens[1:])), "generations": len(gens),
        "main_points": int(main.shape[1]), "path_length": chord, "length": main_len,
        "bbox": [(pts.min(axis=0) - rmax).tolist(), (pts.max(axis=0) + rmax).tolist()],
    }

    def dump_segments(step: int | None) -> tuple[tuple[str, ...], np.ndarray]:
        """The segments as a table: start, end and the radii at both ends."""
        return ("x0", "y0", "z0", "x1", "y1", "z1", "r0", "r1"), np.column_stack([a, b, ra, rb])

    mat = _material(ctx, p)
    placed = ir.Placed(shape, material=mat, name=ctx.name, origin=ctx.decl.span)
    return Built(placed, stats, {"dump_segments": dump_segments, "main": main[0],
                                 "generations": [g[0] for g in gens]})


__all__ = ["build_lightning", "displaced_polylines", "branch_segments", "perpendicular_basis",
           "generation_counts"]
