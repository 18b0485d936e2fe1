"""Evaluate-stage kernel: gradient noise (Perlin 2002, Gustavson simplex) and fractal combinators.

All functions are vectorised over broadcastable float arrays and return float64 arrays of the
broadcast shape.  ``perlin`` reproduces Ken Perlin's Java ``ImprovedNoise`` reference bit for bit
(up to the sign of zero) and ``simplex`` reproduces Stefan Gustavson's ``SimplexNoise.java``.

A ``seed`` other than 0 reorders Perlin's permutation table with
``np.random.default_rng(seed).permutation(256)``: the table used is ``PERM[order]``.  Seed 0 is
Perlin's table exactly.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from procc.compiler.kernels.arrays import FloatArray

__all__ = [
    "PERM",
    "NoiseFn",
    "billow",
    "curl_noise",
    "fbm",
    "perlin",
    "perlin_with_gradient",
    "permutation_table",
    "ridged",
    "simplex",
    "warp",
]

NoiseFn = Callable[..., FloatArray]

#: Ken Perlin's permutation of 0..255 (ImprovedNoise.java, 2002).
PERM: NDArray[np.int64] = np.array(
    [
        151, 160, 137, 91, 90, 15, 131, 13, 201, 95, 96, 53, 194, 233, 7, 225, 140, 36, 103, 30,
        69, 142, 8, 99, 37, 240, 21, 10, 23, 190, 6, 148, 247, 120, 234, 75, 0, 26, 197, 62, 94,
        252, 219, 203, 117, 35, 11, 32, 57, 177, 33, 88, 237, 149, 56, 87, 174, 20, 125, 136, 171,
        168, 68, 175, 74, 165, 71, 134, 139, 48, 27, 166, 77, 146, 158, 231, 83, 111, 229, 122,
        60, 211, 133, 230, 220, 105, 92, 41, 55, 46, 245, 40, 244, 102, 143, 54, 65, 25, 63, 161,
        1, 216, 80, 73, 209, 76, 132, 187, 208, 89, 18, 169, 200, 196, 135, 130, 116, 188, 159,
        86, 164, 100, 109, 198, 173, 186, 3, 64, 52, 217, 226, 250, 124, 123, 5, 202, 38, 147,
        118, 126, 255, 82, 85, 212, 207, 206, 59, 227, 47, 16, 58, 17, 182, 189, 28, 42, 223, 183,
        170, 213, 119, 248, 152, 2, 44, 154, 163, 70, 221, 153, 101, 155, 167, 43, 172, 9, 129,
        22, 39, 253, 19, 98, 108, 110, 79, 113, 224, 232, 178, 185, 112, 104, 218, 246, 97, 228,
        251, 34, 242, 193, 238, 210, 144, 12, 191, 179, 162, 241, 81, 51, 145, 235, 249, 14, 239,
        107, 49, 192, 214, 31, 181, 199, 106, 157, 184, 84, 204, 176, 115, 121, 50, 45, 127, 4,
        150, 254, 138, 236, 205, 93, 222, 114, 67, 29, 24, 72, 243, 141, 128, 195, 78, 66, 215,
        61, 156, 180,
    ],
    dtype=np.int64,
)
PERM.setflags(write=False)

# Gustavson's grad3 table (the 12 cube-edge midpoints); 2D simplex uses its x, y columns.
_GRAD3 = np.array(
    [[1, 1, 0], [-1, 1, 0], [1, -1, 0], [-1, -1, 0],
     [1, 0, 1], [-1, 0, 1], [1, 0, -1], [-1, 0, -1],
     [0, 1, 1], [0, -1, 1], [0, 1, -1], [0, -1, -1]],
    dtype=np.float64,
)
_F2 = 0.5 * (np.sqrt(3.0) - 1.0)
_G2 = (3.0 - np.sqrt(3.0)) / 6.0
_F3 = 1.0 / 3.0
_G3 = 1.0 / 6.0
_COORD_LIMIT = 2.0**31  # Java's (int) cast range; beyond it the reference is undefined
_CHUNK = 1 << 15  # elements per chunk: keeps the ~30 temporaries inside the L2 cache
# Offsets that decorrelate the three potential components of curl noise and the warp fields.
_OFFSETS = np.array([[0.0, 0.0, 0.0], [31.416, 47.853, 12.793], [-73.37, 19.19, 101.71]])


def _perlin_grad_unit(h: int) -> tuple[float, float, float]:
    """Perlin's ``grad(h, x, y, z)`` applied to the unit vectors (it is linear in x, y, z)."""
    h &= 15

    def grad(x: float, y: float, z: float) -> float:
        u = x if h < 8 else y
        v = y if h < 4 else (x if h in (12, 14) else z)
        return (u if h & 1 == 0 else -u) + (v if h & 2 == 0 else -v)

    return grad(1.0, 0.0, 0.0), grad(0.0, 1.0, 0.0), grad(0.0, 0.0, 1.0)


@lru_cache(maxsize=32)
def permutation_table(seed: int = 0) -> NDArray[np.int64]:
    """Return the doubled (512,) permutation table for ``seed`` (seed 0: Perlin's own table).

    Parameters
    ----------
    seed : int
        0 for Perlin's table; otherwise the table is ``PERM[default_rng(seed).permutation(256)]``.

    Returns
    -------
    ndarray, shape (512,), int64
        ``p[i] = p[i + 256]``, read-only.
    """
    if seed == 0:
        base = PERM
    else:
        base = PERM[np.random.default_rng(seed).permutation(256)]
    table = np.concatenate([base, base])
    table.setflags(write=False)
    return table


@lru_cache(maxsize=32)
def _perlin_tables(seed: int) -> tuple[NDArray[np.int64], FloatArray]:
    """Doubled permutation plus the gradient of each hashed corner, shapes (512,) and (3, 512)."""
    p = permutation_table(seed)
    unit = np.array([_perlin_grad_unit(h) for h in range(16)])  # (16, 3)
    # Folding p into the gradient table turns grad(p[AA], ...) into one gather per component.
    grads = np.ascontiguousarray(unit[p & 15].T)
    grads.setflags(write=False)
    return p, grads


def _check_seed(seed: int) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"noise seed must be an integer, got {seed!r}")
    if seed < 0:
        raise ValueError(f"noise seed must be >= 0, got {seed}")
    return int(seed)


def _broadcast_coords(*coords: ArrayLike) -> list[FloatArray]:
    """Broadcast coordinates to one shape as float64 and check they are finite and in range."""
    arrays = np.broadcast_arrays(*[np.asarray(c, dtype=np.float64) for c in coords])
    for name, a in zip("xyz", arrays):
        if a.size and not np.all(np.abs(a) < _COORD_LIMIT):
            bad = a.flat[int(np.argmin(np.abs(a) < _COORD_LIMIT))]
            raise ValueError(
                f"noise coordinate {name} must be finite and below 2**31 in magnitude, got {bad}"
            )
    return [np.ascontiguousarray(a).reshape(-1) for a in arrays]


def _fade(t: FloatArray) -> FloatArray:
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)


def _perlin_chunk(x: FloatArray, y: FloatArray, z: FloatArray, seed: int) -> FloatArray:
    """Improved Noise on flat arrays, in the exact operation order of the Java reference."""
    p, g = _perlin_tables(seed)
    gx, gy, gz = g
    fx, fy, fz = np.floor(x), np.floor(y), np.floor(z)
    xi = fx.astype(np.int64) & 255
    yi = fy.astype(np.int64) & 255
    zi = fz.astype(np.int64) & 255
    x = x - fx
    y = y - fy
    z = z - fz
    x1, y1, z1 = x - 1.0, y - 1.0, z - 1.0
    u, v, w = _fade(x), _fade(y), _fade(z)
    a = p[xi] + yi
    b = p[xi + 1] + yi
    aa, ab = p[a] + zi, p[a + 1] + zi
    ba, bb = p[b] + zi, p[b + 1] + zi

    def grad(h: NDArray[np.int64], dx: FloatArray, dy: FloatArray, dz: FloatArray) -> FloatArray:
        return gx[h] * dx + gy[h] * dy + gz[h] * dz

    def lerp(t: FloatArray, lo: FloatArray, hi: FloatArray) -> FloatArray:
        return lo + t * (hi - lo)

    return lerp(
        w,
        lerp(v, lerp(u, grad(aa, x, y, z), grad(ba, x1, y, z)),
             lerp(u, grad(ab, x, y1, z), grad(bb, x1, y1, z))),
        lerp(v, lerp(u, grad(aa + 1, x, y, z1), grad(ba + 1, x1, y, z1)),
             lerp(u, grad(ab + 1, x, y1, z1), grad(bb + 1, x1, y1, z1))),
    )


def _chunked(fn: Callable[..., FloatArray], flat: list[FloatArray], *extra: object) -> FloatArray:
    """Apply ``fn`` to cache-sized slices of flat coordinate arrays."""
    n = flat[0].size
    if n <= _CHUNK:
        return fn(*flat, *extra)
    out = np.empty(n)
    for start in range(0, n, _CHUNK):
        sl = slice(start, start + _CHUNK)
        out[sl] = fn(*[a[sl] for a in flat], *extra)
    return out


def perlin(x: ArrayLike, y: ArrayLike, z: ArrayLike = 0.0, *, seed: int = 0) -> FloatArray:
    """Ken Perlin's Improved Noise (2002), identical to his Java ``ImprovedNoise.noise``.

    Parameters
    ----------
    x, y, z : array_like
        Broadcastable coordinates, finite and below 2**31 in magnitude (``z`` defaults to 0).
    seed : int
        0 for Perlin's permutation; other values reorder it (see the module docstring).

    Returns
    -------
    ndarray, float64, broadcast shape of (x, y, z)
        Noise values, zero at every integer lattice point, within about ±1.04.
    """
    seed = _check_seed(seed)
    flat = _broadcast_coords(x, y, z)
    shape = np.broadcast_shapes(np.shape(x), np.shape(y), np.shape(z))
    return _chunked(_perlin_chunk, flat, seed).reshape(shape)


def _perlin_grad_chunk(
    x: FloatArray, y: FloatArray, z: FloatArray, seed: int
) -> FloatArray:
    """Improved Noise and its analytic gradient on flat arrays, stacked as (4, n)."""
    p, g = _perlin_tables(seed)
    fx, fy, fz = np.floor(x), np.floor(y), np.floor(z)
    xi = fx.astype(np.int64) & 255
    yi = fy.astype(np.int64) & 255
    zi = fz.astype(np.int64) & 255
    rel = np.stack([x - fx, y - fy, z - fz])  # (3, n)
    fade = _fade(rel)
    dfade = 30.0 * rel * rel * (rel - 1.0) ** 2
    a = p[xi] + yi
    b = p[xi + 1] + yi
    low = {(0, 0): p[a] + zi, (1, 0): p[b] + zi, (0, 1): p[a + 1] + zi, (1, 1): p[b + 1] + zi}
    out = np.zeros((4, x.size))
    # Trilinear form of the lerp tree: sum over corners of weight * (gradient . offset).
    for (i, j), h_low in low.items():
        for k in (0, 1):
            corner = np.array([i, j, k], dtype=np.float64)[:, None]
            gvec = g[:, h_low + k]  # (3, n)
            dot = np.einsum("in,in->n", gvec, rel - corner)
            wts = np.where(corner == 1.0, fade, 1.0 - fade)  # (3, n)
            dwts = np.where(corner == 1.0, dfade, -dfade)
            weight = wts[0] * wts[1] * wts[2]
            out[0] += weight * dot
            out[1:] += weight * gvec
            out[1] += dwts[0] * wts[1] * wts[2] * dot
            out[2] += wts[0] * dwts[1] * wts[2] * dot
            out[3] += wts[0] * wts[1] * dwts[2] * dot
    return out


def perlin_with_gradient(
    x: ArrayLike, y: ArrayLike, z: ArrayLike, *, seed: int = 0
) -> tuple[FloatArray, FloatArray]:
    """Improved Noise and its analytic gradient.

    The value agrees with :func:`perlin` to rounding (it is summed in trilinear rather than
    nested-lerp order, so not bit for bit).

    Parameters
    ----------
    x, y, z : array_like
        Broadcastable coordinates.
    seed : int
        Permutation seed, as for :func:`perlin`.

    Returns
    -------
    value : ndarray, float64, shape S (the broadcast shape)
    gradient : ndarray, float64, shape S + (3,)
        ``(dn/dx, dn/dy, dn/dz)``.
    """
    seed = _check_seed(seed)
    shape = np.broadcast_shapes(np.shape(x), np.shape(y), np.shape(z))
    flat = _broadcast_coords(x, y, z)
    n = flat[0].size
    out = np.empty((4, n))
    for start in range(0, n, _CHUNK):
        sl = slice(start, start + _CHUNK)
        out[:, sl] = _perlin_grad_chunk(*[a[sl] for a in flat], seed)
    return out[0].reshape(shape), np.moveaxis(out[1:], 0, -1).reshape(shape + (3,))


def _simplex2_chunk(xin: FloatArray, yin: FloatArray, seed: int) -> FloatArray:
    """Gustavson's 2D simplex noise on flat arrays, in the reference's operation order."""
    perm = permutation_table(seed)
    mod12 = perm % 12
    s = (xin + yin) * _F2
    i = np.floor(xin + s).astype(np.int64)
    j = np.floor(yin + s).astype(np.int64)
    t = (i + j).astype(np.float64) * _G2
    x0 = xin - (i - t)
    y0 = yin - (j - t)
    i1 = (x0 > y0).astype(np.int64)
    j1 = 1 - i1
    x1 = x0 - i1 + _G2
    y1 = y0 - j1 + _G2
    x2 = x0 - 1.0 + 2.0 * _G2
    y2 = y0 - 1.0 + 2.0 * _G2
    ii, jj = i & 255, j & 255
    corners = (
        (mod12[ii + perm[jj]], x0, y0),
        (mod12[ii + i1 + perm[jj + j1]], x1, y1),
        (mod12[ii + 1 + perm[jj + 1]], x2, y2),
    )
    total = np.zeros_like(xin)
    for gi, dx, dy in corners:
        tt = 0.5 - dx * dx - dy * dy
        tt = np.where(tt < 0.0, 0.0, tt)
        tt = tt * tt
        total = total + tt * tt * (_GRAD3[gi, 0] * dx + _GRAD3[gi, 1] * dy)
    return 70.0 * total


def _simplex3_order(
    x0: FloatArray, y0: FloatArray, z0: FloatArray
) -> tuple[NDArray[np.int64], ...]:
    """Offsets (i1, j1, k1, i2, j2, k2) of the second and third simplex corners."""
    xy, yz, xz = x0 >= y0, y0 >= z0, x0 >= z0
    # Gustavson's six cases written as boolean algebra on the three comparisons.
    i1 = xy & (yz | xz)
    j1 = ~xy & yz
    k1 = ~(i1 | j1)
    i2 = xy | (yz & xz)
    j2 = ~xy | yz
    k2 = ~(yz & xz)
    return tuple(a.astype(np.int64) for a in (i1, j1, k1, i2, j2, k2))


def _simplex3_chunk(xin: FloatArray, yin: FloatArray, zin: FloatArray, seed: int) -> FloatArray:
    """Gustavson's 3D simplex noise on flat arrays, in the reference's operation order."""
    perm = permutation_table(seed)
    mod12 = perm % 12
    s = (xin + yin + zin) * _F3
    i = np.floor(xin + s).astype(np.int64)
    j = np.floor(yin + s).astype(np.int64)
    k = np.floor(zin + s).astype(np.int64)
    t = (i + j + k).astype(np.float64) * _G3
    x0 = xin - (i - t)
    y0 = yin - (j - t)
    z0 = zin - (k - t)
    i1, j1, k1, i2, j2, k2 = _simplex3_order(x0, y0, z0)
    ii, jj, kk = i & 255, j & 255, k & 255
    corners = (
        (mod12[ii + perm[jj + perm[kk]]], x0, y0, z0),
        (mod12[ii + i1 + perm[jj + j1 + perm[kk + k1]]],
         x0 - i1 + _G3, y0 - j1 + _G3, z0 - k1 + _G3),
        (mod12[ii + i2 + perm[jj + j2 + perm[kk + k2]]],
         x0 - i2 + 2.0 * _G3, y0 - j2 + 2.0 * _G3, z0 - k2 + 2.0 * _G3),
        (mod12[ii + 1 + perm[jj + 1 + perm[kk + 1]]],
         x0 - 1.0 + 3.0 * _G3, y0 - 1.0 + 3.0 * _G3, z0 - 1.0 + 3.0 * _G3),
    )
    total = np.zeros_like(xin)
    for gi, dx, dy, dz in corners:
        tt = 0.6 - dx * dx - dy * dy - dz * dz
        tt = np.where(tt < 0.0, 0.0, tt)
        tt = tt * tt
        total = total + tt * tt * (_GRAD3[gi, 0] * dx + _GRAD3[gi, 1] * dy + _GRAD3[gi, 2] * dz)
    return 32.0 * total


def simplex(
    x: ArrayLike, y: ArrayLike, z: ArrayLike | None = None, *, seed: int = 0
) -> FloatArray:
    """Stefan Gustavson's simplex noise (``SimplexNoise.java``), 2D when ``z`` is None, else 3D.

    Parameters
    ----------
    x, y : array_like
        Broadcastable coordinates.
    z : array_like or None
        Third coordinate; None selects the 2D noise (not the same as ``z = 0``).
    seed : int
        Permutation seed, as for :func:`perlin`.

    Returns
    -------
    ndarray, float64, broadcast shape
        Values in [-1, 1] (scaled by 70 in 2D and 32 in 3D as in the reference).
    """
    seed = _check_seed(seed)
    if z is None:
        shape = np.broadcast_shapes(np.shape(x), np.shape(y))
        return _chunked(_simplex2_chunk, _broadcast_coords(x, y), seed).reshape(shape)
    shape = np.broadcast_shapes(np.shape(x), np.shape(y), np.shape(z))
    return _chunked(_simplex3_chunk, _broadcast_coords(x, y, z), seed).reshape(shape)


def _check_octaves(octaves: int, gain: float, lacunarity: float) -> None:
    if isinstance(octaves, bool) or not isinstance(octaves, (int, np.integer)):
        raise ValueError(f"octaves must be an integer, got {octaves!r}")
    if not 1 <= octaves <= 32:
        raise ValueError(f"octaves must be between 1 and 32, got {octaves}")
    if not (np.isfinite(gain) and gain > 0.0):
        raise ValueError(f"gain must be a positive number, got {gain}")
    if not (np.isfinite(lacunarity) and lacunarity > 0.0):
        raise ValueError(f"lacunarity must be a positive number, got {lacunarity}")


def _call(f: NoiseFn, x: FloatArray, y: FloatArray, z: FloatArray | None) -> FloatArray:
    """Call a noise function in 2D (``f(x, y)``) when ``z`` is None, else ``f(x, y, z)``."""
    return np.asarray(f(x, y) if z is None else f(x, y, z), dtype=np.float64)


def _octaves(
    f: NoiseFn, x: ArrayLike, y: ArrayLike, z: ArrayLike | None,
    octaves: int, gain: float, lacunarity: float,
) -> tuple[list[tuple[float, FloatArray]], float]:
    """Evaluate ``f`` at each octave's frequency: list of (amplitude, values) and amplitude sum."""
    _check_octaves(octaves, gain, lacunarity)
    xa = np.asarray(x, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    za = None if z is None else np.asarray(z, dtype=np.float64)
    layers = []
    for o in range(octaves):
        freq, amp = lacunarity**o, gain**o
        layers.append((amp, _call(f, xa * freq, ya * freq, None if za is None else za * freq)))
    return layers, float(sum(a for a, _ in layers))


def fbm(
    f: NoiseFn, x: ArrayLike, y: ArrayLike, z: ArrayLike | None = None,
    octaves: int = 6, gain: float = 0.5, lacunarity: float = 2.0,
) -> FloatArray:
    """Fractional Brownian motion: ``sum_o gain**o f(lacunarity**o p) / sum_o gain**o``.

    Normalised by the sum of amplitudes, so a noise in [-1, 1] gives values in [-1, 1].
    Gain 0.5 gives relief with H = 1; Brownian-looking relief needs gain ≈ 0.707.

    Parameters
    ----------
    f : callable
        Vectorised noise ``f(x, y, z)`` (or ``f(x, y)`` when ``z`` is None).
    x, y, z : array_like
        Broadcastable coordinates; ``z`` None for 2D noise.
    octaves : int
        Number of layers, 1..32.
    gain, lacunarity : float
        Amplitude and frequency factors between successive octaves.

    Returns
    -------
    ndarray, float64, broadcast shape
    """
    layers, total = _octaves(f, x, y, z, octaves, gain, lacunarity)
    return sum((amp * val for amp, val in layers), np.zeros(())) / total


def billow(
    f: NoiseFn, x: ArrayLike, y: ArrayLike, z: ArrayLike | None = None,
    octaves: int = 6, gain: float = 0.5, lacunarity: float = 2.0,
) -> FloatArray:
    """Billow noise: fBm of ``2 |n| - 1`` (puffy, rounded shapes), normalised to about [-1, 1].

    Parameters and returns as for :func:`fbm`.
    """
    layers, total = _octaves(f, x, y, z, octaves, gain, lacunarity)
    return sum((amp * (2.0 * np.abs(val) - 1.0) for amp, val in layers), np.zeros(())) / total


def ridged(
    f: NoiseFn, x: ArrayLike, y: ArrayLike, z: ArrayLike | None = None,
    octaves: int = 6, gain: float = 0.5, lacunarity: float = 2.0, *,
    offset: float = 1.0, sharpness: float = 2.0,
) -> FloatArray:
    """Musgrave's ridged multifractal (Texturing & Modeling, 3rd ed., ch. 16).

    Each octave's signal is ``(offset - |n|)**2``, multiplied by a weight
    ``clip(sharpness * previous signal, 0, 1)`` so that detail appears on the ridges only, and
    scaled by ``gain**o`` (Musgrave's ``lacunarity**(-H o)``).  The sum is divided by the sum of
    the amplitudes, so with ``offset = 1`` the result lies in [0, 1] (ridges near 1).

    Parameters
    ----------
    f, x, y, z, octaves, gain, lacunarity
        As for :func:`fbm`.
    offset : float
        Ridge offset (Musgrave's default 1).
    sharpness : float
        Weighting gain between octaves (Musgrave's ``gain``, default 2).

    Returns
    -------
    ndarray, float64, broadcast shape
    """
    if not np.isfinite(offset) or not np.isfinite(sharpness) or sharpness < 0.0:
        raise ValueError(
            f"ridged needs a finite offset and sharpness >= 0, got {offset}, {sharpness}"
        )
    layers, total = _octaves(f, x, y, z, octaves, gain, lacunarity)
    result = np.zeros(())
    weight = np.ones(())
    for amp, val in layers:
        signal = (offset - np.abs(val)) ** 2 * weight
        result = result + amp * signal
        weight = np.clip(signal * sharpness, 0.0, 1.0)
    return result / total


def warp(
    f: NoiseFn, x: ArrayLike, y: ArrayLike, z: ArrayLike | None = None, amount: float = 1.0, *,
    octaves: int = 1, gain: float = 0.5, lacunarity: float = 2.0,
) -> FloatArray:
    """Domain warping: ``g(p + amount * q(p))``, ``q`` made of 2 (2D) or 3 (3D) offset copies of g.

    ``g`` is ``f`` for ``octaves = 1`` and :func:`fbm` of ``f`` otherwise; each component of ``q``
    samples ``g`` at a fixed non-integer offset so the components are decorrelated.

    Parameters
    ----------
    f, x, y, z, octaves, gain, lacunarity
        As for :func:`fbm`.
    amount : float
        Warp strength in input-space units.

    Returns
    -------
    ndarray, float64, broadcast shape
    """
    if not np.isfinite(amount):
        raise ValueError(f"warp amount must be finite, got {amount}")
    _check_octaves(octaves, gain, lacunarity)

    def g(px: FloatArray, py: FloatArray, pz: FloatArray | None) -> FloatArray:
        return fbm(f, px, py, pz, octaves=octaves, gain=gain, lacunarity=lacunarity)

    p = [np.asarray(c, dtype=np.float64) for c in ((x, y) if z is None else (x, y, z))]
    dims = len(p)
    q = []
    for k in range(dims):
        off = _OFFSETS[(k + 1) % 3]
        shifted = [p[d] + off[d] for d in range(dims)]
        q.append(g(shifted[0], shifted[1], shifted[2] if dims == 3 else None))
    moved = [p[d] + amount * q[d] for d in range(dims)]
    return g(moved[0], moved[1], moved[2] if dims == 3 else None)


def curl_noise(
    x: ArrayLike, y: ArrayLike, z: ArrayLike, *, scale: float = 1.0, seed: int = 0
) -> FloatArray:
    """Divergence-free velocity field: the curl of a 3-component Perlin potential (analytic).

    The potential is ``psi_k(p) = perlin(scale * p + o_k)`` for three fixed offsets ``o_k``;
    the curl is computed from the analytic gradient, so its divergence is zero up to rounding.

    Parameters
    ----------
    x, y, z : array_like
        Broadcastable positions.
    scale : float
        Spatial frequency of the potential (> 0).
    seed : int
        Permutation seed.

    Returns
    -------
    ndarray, float64, shape S + (3,)
        Velocity ``(vx, vy, vz)`` at each position (S the broadcast shape).
    """
    if not (np.isfinite(scale) and scale > 0.0):
        raise ValueError(f"curl noise scale must be a positive number, got {scale}")
    px, py, pz = (np.asarray(c, dtype=np.float64) * scale for c in (x, y, z))
    grads = [
        perlin_with_gradient(px + o[0], py + o[1], pz + o[2], seed=seed)[1] * scale
        for o in _OFFSETS
    ]
    gx, gy, gz = grads  # gradient of psi_x, psi_y, psi_z: each S + (3,)
    return np.stack(
        [gz[..., 1] - gy[..., 2], gx[..., 2] - gz[..., 0], gy[..., 0] - gx[..., 1]], axis=-1
    )
