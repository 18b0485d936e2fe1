"""Evaluate stage: how a simulated particle system looks in the IR (spheres, trails, blobs, media).

The state at the end of a run (:class:`procc.compiler.kernels.particles.SimResult`) is drawn as
spheres, trails (cones through the last positions), blobs (an isosurface mesh of Gaussian
splats, by marching tetrahedra) or participating media (fire and smoke, density grids written
as ``.df3`` assets), coloured and sized by each kind's keyframes over life, speed or height.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np

from procc.compiler import ir
from procc.compiler.plugin import GenContext
from procc.compiler.kernels.arrays import LazyModule
from procc.compiler.kernels.particles import SimResult
from procc.errors import EvalError, LimitExceeded, SourceSpan

ndimage = LazyModule("scipy.ndimage")

if TYPE_CHECKING:
    from procc.compiler.generators.particles import KindSpec

MAX_GRID = 256                  # cells along the longest side of a media / blobs grid

# ---- appearance -------------------------------------------------------------------------------


@dataclass
class ColourBy:
    """What a particle's colour and size keyframes are indexed by."""

    mode: str = "age"                        # age (life fraction) | speed | height
    lo: float | None = None
    hi: float | None = None


def _life_param(res: SimResult, by: ColourBy) -> np.ndarray:
    if by.mode == "age":
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(np.isfinite(res.life), res.age / res.life, 0.0)
    q = np.linalg.norm(res.v, axis=1) if by.mode == "speed" else res.x[:, 1]
    return _normalise(q, by)


def _normalise(q: np.ndarray, by: ColourBy) -> np.ndarray:
    if q.size == 0:
        return q
    lo = float(q.min()) if by.lo is None else by.lo
    hi = float(q.max()) if by.hi is None else by.hi
    return np.clip((q - lo) / (hi - lo), 0.0, 1.0) if hi > lo else np.zeros_like(q)


def appearance(kinds: Sequence[KindSpec], res: SimResult, by: ColourBy
               ) -> tuple[np.ndarray, np.ndarray | None]:
    """Sizes ``(N,)`` and colours ``(N, 3)`` (None when no kind has colours) at the end."""
    n = res.x.shape[0]
    sizes = np.ones(n)
    has_colour = any(k.colour is not None for k in kinds)
    colours = np.ones((n, 3)) if has_colour else None
    t_size = _life_param(res, ColourBy("age"))
    t_col = _life_param(res, by)
    for k, ks in enumerate(kinds):
        sel = np.flatnonzero(res.kind == k)
        if sel.size == 0:
            continue
        if ks.size is not None:
            sizes[sel] = ks.size.at(t_size[sel])
        if ks.colour is not None and colours is not None:
            colours[sel] = ks.colour.at(t_col[sel]).reshape(sel.size, 3)
    return sizes, colours


# ---- render styles ----------------------------------------------------------------------------

RENDER: dict[str, tuple[str, ...]] = {
    "spheres": ("radius",), "trails": ("length", "radius", "tail", "segments"),
    "blobs": ("radius", "threshold", "resolution"),
    "fire": ("resolution", "radius", "intensity", "layers"),
    "smoke": ("resolution", "radius", "density", "layers"),
}


@dataclass
class RenderSpec:
    kind: str
    params: dict[str, float]
    span: SourceSpan


RENDER_DEFAULTS: dict[str, dict[str, float]] = {
    "spheres": {"radius": 0.02},
    "trails": {"length": 0.1, "radius": 0.01, "tail": 0.0, "segments": 12},
    "blobs": {"radius": 0.05, "threshold": math.exp(-2.0), "resolution": 48},
    "fire": {"resolution": 40, "radius": 0.05, "intensity": 20.0, "layers": 3},
    "smoke": {"resolution": 40, "radius": 0.08, "density": 4.0, "layers": 1},
}


def check_render(kind: str, params: dict[str, float], span: SourceSpan) -> None:
    """Refuse render parameters out of range (radius, resolution, segments, layers, ...)."""
    positive = {"radius", "length", "resolution", "segments", "layers", "intensity", "density"}
    for k, v in params.items():
        if k in positive and not v > 0:
            raise EvalError(f"{kind}() {k} must be > 0, got {v:g}", span)
        if k == "tail" and v < 0:
            raise EvalError(f"{kind}() tail radius must be ≥ 0, got {v:g}", span)
    for k in ("resolution", "segments", "layers"):
        if k in params and params[k] != round(params[k]):
            raise EvalError(f"{kind}() {k} must be a whole number", span)
    if params.get("resolution", 2) > MAX_GRID or params.get("resolution", 2) < 2:
        raise LimitExceeded(f"{kind}() resolution must be in 2..{MAX_GRID}", span)
    if params.get("segments", 1) > 1000 or params.get("layers", 1) > 16:
        raise EvalError(f"{kind}(): at most 1000 segments and 16 layers", span)


def _material_variants(ctx: GenContext, base: str, colours: np.ndarray
                       ) -> tuple[np.ndarray, tuple[str | None, ...]]:
    """One material per distinct (quantised) colour, each a copy of ``base`` in that colour."""
    if colours.shape[0] == 0:
        return np.zeros(0, dtype=np.int32), (None,)
    for levels in (16, 8, 4):
        q = np.round(colours * levels) / levels
        uniq, inv = np.unique(q, axis=0, return_inverse=True)
        if len(uniq) <= 64:
            break
    mat = ctx.ev.materials[base]
    names = []
    for c in uniq:
        name = f"{base}.rgb{int(round(c[0] * 255)):02x}{int(round(c[1] * 255)):02x}" \
               f"{int(round(c[2] * 255)):02x}"
        ctx.ev.materials.setdefault(name, dataclasses.replace(
            mat, name=name, color=(float(c[0]), float(c[1]), float(c[2]))))
        names.append(name)
    return inv.reshape(-1).astype(np.int32), tuple(names)


def render_spheres(r: RenderSpec, sizes: np.ndarray, colours: np.ndarray | None,
                   res: SimResult) -> list[ir.Placed]:
    radii = r.params["radius"] * sizes
    keep = radii > 0
    if not np.any(keep):
        return []
    cols = None if colours is None else colours[keep]
    return [ir.Placed(ir.SphereBatch(res.x[keep], radii[keep],
                                     np.zeros(int(keep.sum()), dtype=np.int32), (None,), cols))]


def trail_segments(res: SimResult, head: float, tail: float
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                              np.ndarray]:
    """Cones along the trails: starts, ends ``(S, 3)``, radii ``(S,)`` at each end, the
    particle ``(S,)`` and the age ``(S,)`` at each segment's newer end."""
    tr, ages = res.trail, res.trail_age
    assert tr is not None and ages is not None
    valid = np.isfinite(tr[:, :, 0])
    seg = valid[:-1] & valid[1:]
    s, j = np.nonzero(seg)
    rows = tr.shape[0]
    first = np.argmax(valid, axis=0)
    span = np.maximum(rows - 1 - first, 1).astype(float)
    u0 = (s - first[j]) / span[j]            # 0 at the oldest point, 1 at the head
    u1 = (s + 1 - first[j]) / span[j]
    return (tr[s, j], tr[s + 1, j], tail + (head - tail) * u0, tail + (head - tail) * u1, j,
            ages[s + 1, j])


def render_trails(ctx: GenContext, r: RenderSpec, kinds: Sequence[KindSpec], res: SimResult,
                  by: ColourBy, material: str) -> list[ir.Placed]:
    if res.trail is None or res.x.shape[0] == 0:
        return []
    a, b, r0, r1, j, age = trail_segments(res, r.params["radius"], r.params["tail"])
    if a.shape[0] == 0:
        return []
    colours = None
    if any(k.colour is not None for k in kinds):
        colours = np.ones((a.shape[0], 3))
        with np.errstate(invalid="ignore", divide="ignore"):
            life = np.where(np.isfinite(res.life[j]), age / res.life[j], 0.0)
        if by.mode == "height":
            life = _normalise(0.5 * (a[:, 1] + b[:, 1]), by)
        elif by.mode == "speed":
            life = _normalise(np.linalg.norm(res.v, axis=1), by)[j]
        for k, ks in enumerate(kinds):
            sel = np.flatnonzero(res.kind[j] == k)
            if ks.colour is not None and sel.size:
                colours[sel] = ks.colour.at(life[sel]).reshape(sel.size, 3)
    if colours is None:
        idx, mats = np.zeros(a.shape[0], dtype=np.int32), (None,)
    else:
        idx, mats = _material_variants(ctx, material, colours)
    return [ir.Placed(ir.ConeBatch(a, b, r0, r1, idx, mats, joints=True))]


def _grid_frame(points: np.ndarray, pad: float, resolution: int, trim: float = 0.0
                ) -> tuple[np.ndarray, float, tuple[int, int, int]]:
    """Lower corner, cell size and dims of a grid covering ``points`` padded by ``pad``
    (ignoring the outermost ``trim`` fraction of the points on each side of each axis)."""
    if trim > 0 and points.shape[0] > 100:
        lo = np.percentile(points, 100 * trim, axis=0) - pad
        hi = np.percentile(points, 100 * (1 - trim), axis=0) + pad
    else:
        lo = points.min(axis=0) - pad
        hi = points.max(axis=0) + pad
    cell = float((hi - lo).max()) / (resolution - 1)
    dims = tuple(int(d) for d in np.maximum(np.ceil((hi - lo) / cell).astype(int) + 1, 2))
    return lo, cell, dims  # type: ignore[return-value]


def splat(points: np.ndarray, weights: np.ndarray, lo: np.ndarray, cell: float,
          dims: tuple[int, int, int], sigma: float) -> np.ndarray:
    """Gaussian-splatted density ``(nx, ny, nz)`` of weighted points (sum of kernels of
    standard deviation ``sigma``, integrating to each point's weight); points outside the grid
    are left out."""
    idx = np.rint((points - lo) / cell).astype(np.int64)
    inside = np.all((idx >= 0) & (idx < np.array(dims)), axis=1)
    idx, weights = idx[inside], weights[inside]
    flat = np.ravel_multi_index((idx[:, 0], idx[:, 1], idx[:, 2]), dims)
    grid = np.bincount(flat, weights=weights, minlength=int(np.prod(dims))).reshape(dims)
    grid = ndimage.gaussian_filter(grid, sigma=max(sigma / cell, 0.3), mode="constant")
    return grid / cell ** 3


def render_media(ctx: GenContext, r: RenderSpec, kinds: Sequence[KindSpec], res: SimResult,
                 sizes: np.ndarray, by: ColourBy) -> list[ir.Placed]:
    """Fire (emitting media) or smoke (scattering and absorbing media) splatted from the
    particles, one medium per band of life so colours can change along the flame."""
    n = res.x.shape[0]
    if n == 0:
        return []
    layers = int(r.params["layers"])
    t = _life_param(res, by)
    band = np.minimum((t * layers).astype(int), layers - 1)
    base_sigma = r.params["radius"]
    sig_max = base_sigma * max(float(sizes.max()), 1e-3)
    # a medium is ray-marched through its whole box: keep the box tight (outliers dropped)
    lo, cell, dims = _grid_frame(res.x, 2.5 * sig_max, int(r.params["resolution"]), trim=0.005)
    grids, colours = [], []
    for b in range(layers):
        sel = band == b
        if not np.any(sel):
            continue
        sigma = base_sigma * max(float(np.mean(sizes[sel])), 1e-3)
        grids.append(splat(res.x[sel], np.ones(int(sel.sum())), lo, cell, dims, sigma))
        centre = (b + 0.5) / layers
        colours.append(_band_colour(kinds, res, sel, centre))
    total = np.sum(grids, axis=0)
    if float(total.max()) <= 0:
        return []
    # Particle counts pile up where particles are slow (at the emitter): a saturating map,
    # 1 - exp(-g / g95), keeps the thin parts of a flame or plume visible in 8 bits.
    scale = float(np.percentile(total[total > 1e-3 * total.max()], 95))
    size = tuple(float(c) for c in (np.array(dims) - 1) * cell)
    centre_pt = lo + 0.5 * np.array(size)
    out = []
    for k, (g, c) in enumerate(zip(grids, colours)):
        asset = ctx.new_asset(f"_{r.kind}{k}.df3")     # the POV backend encodes the density
        dens = (1.0 - np.exp(-total / scale)) * g / np.maximum(total, 1e-300)
        # drop the faint Gaussian tails: over a long ray they add up to a visible haze that
        # ends at the box
        dens = np.clip((dens - 0.03) / 0.97, 0.0, 1.0)
        # POV-Ray loses the media of containers whose surfaces coincide: nest the layers'
        # boxes by padding layer k with k empty cells on every side
        dens = np.pad(dens, k)
        size_k = tuple(float(c) + 2 * k * cell for c in size)
        if r.kind == "fire":
            medium = ir.Medium(size_k, dens, scattering=(0.0, 0.0, 0.0),
                               emission=tuple(float(x) * r.params["intensity"] for x in c),
                               asset=asset)
        else:
            d = r.params["density"]
            medium = ir.Medium(size_k, dens, scattering=tuple(float(x) * d for x in c),
                               absorption=tuple(float(1.0 - x) * d * 0.5 + 0.1 * d for x in c),
                               asset=asset)
        out.append(ir.Placed(medium, ir.translate(centre_pt)))
    return out


def _band_colour(kinds: Sequence[KindSpec], res: SimResult, sel: np.ndarray, centre: float
                 ) -> np.ndarray:
    ks_ids = np.unique(res.kind[sel])
    cols = [kinds[int(k)].colour.at(np.array([centre])).reshape(3)  # type: ignore[union-attr]
            for k in ks_ids if kinds[int(k)].colour is not None]
    if not cols:
        return np.array([0.8, 0.8, 0.8])
    return np.mean(cols, axis=0)


# Marching tetrahedra: each grid cube is cut into six tetrahedra along its main diagonal; a
# tetrahedron crossed by the isosurface holds one triangle (one corner on the other side) or
# two (two and two).  _TET_CASES[case] lists triangles as three edges, each a corner pair.
_CUBE = np.array([(dx, dy, dz) for dz in (0, 1) for dy in (0, 1) for dx in (0, 1)])
_TETS = np.array([[0, (1 << p[0]), (1 << p[0]) | (1 << p[1]), 7]
                  for p in itertools.permutations(range(3))])


def _tet_cases() -> np.ndarray:
    table = np.full((16, 2, 3, 2), -1, dtype=np.int64)
    for case in range(1, 15):
        inside = [c for c in range(4) if case >> c & 1]
        outside = [c for c in range(4) if not case >> c & 1]
        if len(inside) in (1, 3):
            o, rest = (inside[0], outside) if len(inside) == 1 else (outside[0], inside)
            table[case, 0] = [(o, rest[0]), (o, rest[1]), (o, rest[2])]
        else:
            (a, b), (c, d) = inside, outside
            table[case, 0] = [(a, c), (a, d), (b, d)]
            table[case, 1] = [(a, c), (b, d), (b, c)]
    return table


_TET_CASES = _tet_cases()


def isosurface(f: np.ndarray, level: float, lo: np.ndarray, cell: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Triangles where the grid field ``f`` ``(nx, ny, nz)`` crosses ``level``.

    Returns
    -------
    vertices ``(3T, 3)``, faces ``(T, 3)`` wound so that ``cross(v1 - v0, v2 - v0)`` points to
    lower values of ``f`` (outward for a density), and unit normals ``(3T, 3)`` from the
    field's gradient.
    """
    nx, ny, nz = f.shape
    gx, gy, gz = np.gradient(f, cell)
    grad = np.stack([gx, gy, gz], axis=-1)
    ci = np.stack(np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), np.arange(nz - 1),
                              indexing="ij"), axis=-1).reshape(-1, 3)
    corner = ci[:, None, :] + _CUBE[None]                       # (cubes, 8, 3)
    inside_c = f[corner[..., 0], corner[..., 1], corner[..., 2]] > level
    some = inside_c.any(axis=1) & ~inside_c.all(axis=1)
    corner = corner[some]
    tet = corner[:, _TETS].reshape(-1, 4, 3)                    # (tets, 4, 3)
    val = f[tet[..., 0], tet[..., 1], tet[..., 2]]
    case = ((val > level) * (1 << np.arange(4))).sum(axis=1)
    keep = (case > 0) & (case < 15)
    tet, val, case = tet[keep], val[keep], case[keep]
    tris = _TET_CASES[case]                                     # (tets, 2, 3, 2)
    used = tris[:, :, 0, 0] >= 0
    t_idx, slot = np.nonzero(used)
    edges = tris[t_idx, slot]                                   # (T, 3, 2)
    ta, tb = edges[..., 0], edges[..., 1]
    pa = tet[t_idx[:, None], ta]                                # (T, 3, 3) grid coords
    pb = tet[t_idx[:, None], tb]
    fa, fb = val[t_idx[:, None], ta], val[t_idx[:, None], tb]
    w = np.clip((level - fa) / np.where(fb != fa, fb - fa, 1.0), 0.0, 1.0)[..., None]
    verts = lo + cell * (pa + w * (pb - pa))
    ga = grad[pa[..., 0], pa[..., 1], pa[..., 2]]
    gb = grad[pb[..., 0], pb[..., 1], pb[..., 2]]
    g = ga + w * (gb - ga)
    normal = -g / np.maximum(np.linalg.norm(g, axis=-1, keepdims=True), 1e-300)
    face_n = np.cross(verts[:, 1] - verts[:, 0], verts[:, 2] - verts[:, 0])
    flip = np.einsum("ij,ij->i", face_n, normal.sum(axis=1)) < 0
    verts[flip] = verts[flip][:, ::-1]
    normal[flip] = normal[flip][:, ::-1]
    t = verts.shape[0]
    return (verts.reshape(-1, 3), np.arange(3 * t, dtype=np.int32).reshape(t, 3),
            normal.reshape(-1, 3))


def render_blobs(r: RenderSpec, res: SimResult, sizes: np.ndarray) -> list[ir.Placed]:
    """An isosurface around the particles: each particle is a Gaussian of standard deviation
    ``radius / 2`` peaking at 1; the surface is where the sum is ``threshold`` (the default,
    e⁻², puts a lone particle's surface at distance ``radius``)."""
    if res.x.shape[0] == 0:
        return []
    rad = r.params["radius"]
    sigma = rad / 2.0
    lo, cell, dims = _grid_frame(res.x, 2.0 * rad, int(r.params["resolution"]))
    dens = splat(res.x, sizes, lo, cell, dims, sigma) * (2 * math.pi * sigma ** 2) ** 1.5
    v, fcs, nrm = isosurface(dens, float(r.params["threshold"]), lo, cell)
    if fcs.shape[0] == 0:
        return []
    return [ir.Placed(ir.Mesh(v, fcs, nrm, solid=False))]


# ---- drawing ----------------------------------------------------------------------------------


def draw(ctx: GenContext, renders: Sequence[RenderSpec], kinds: Sequence[KindSpec],
         res: SimResult, by: ColourBy, material: str) -> tuple[list[ir.Placed], dict[str, int]]:
    """The IR of every ``render`` style of a system, and how many spheres, trail segments,
    media and triangles it made."""
    sizes, colours = appearance(kinds, res, by)
    parts: list[ir.Placed] = []
    counts = {"spheres": 0, "trail_segments": 0, "media": 0, "triangles": 0}
    for r in renders:
        if r.kind == "spheres":
            got = render_spheres(r, sizes, colours, res)
            counts["spheres"] += sum(len(g.shape.radii) for g in got)  # type: ignore[union-attr]
        elif r.kind == "trails":
            got = render_trails(ctx, r, kinds, res, by, material)
            counts["trail_segments"] += sum(len(g.shape.starts) for g in got)  # type: ignore
        elif r.kind == "blobs":
            got = render_blobs(r, res, sizes)
            counts["triangles"] += sum(len(g.shape.faces) for g in got)  # type: ignore
        else:
            got = render_media(ctx, r, kinds, res, sizes, by)
            counts["media"] += len(got)
        parts.extend(got)
    return parts, counts
