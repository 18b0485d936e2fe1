"""Evaluate-stage kernel: escape-time fractals (Mandelbrot, Multibrot, Julia) and their palettes.

Iteration counting: ``z_0`` is 0 (Mandelbrot) or the pixel (Julia), ``z_{n+1} = z_n**d + c``, and
a point escapes at the first ``n`` with ``|z_n| > bailout``.  A point that has not escaped by
``n = iterations`` is *interior*.  The value of an escaped point is ``n`` (``smooth=False``) or
the normalised iteration count ``n - log_d(log|z_n| / log bailout)``, which is continuous across
the bands and lies in ``(n - 1, n]`` up to a term of order ``|c| / bailout**2``, clamped at 0 (a
Julia pixel escaping at n = 0 would otherwise be negative, the interior convention).  Interior
points get ``interior`` (NaN by default).

Pixel centres (row 0 at the top): ``x_i = cx + (i + 0.5 - w/2) * width / w`` and
``y_j = cy - (j + 0.5 - h/2) * width / w``; the pixel area is ``(width / w) ** 2``.

The iteration runs on a pool of at most ``_POOL`` points in complex128, a block of iterations at a
time without tests (2, then 4, then 16 iterations per block as the orbits get older): after each
block the escaped points are located exactly by re-running the block from its saved start (only
for those points, in large batches), and the pool is compacted and refilled.  Once
``|z| > bailout >= max(2, |c|)`` the orbit never returns, so testing once per block loses nothing.

The Julia set of ``z**d + c`` is connected exactly when the orbit of the critical point 0 stays
bounded (Fatou, Julia).  :func:`critical_orbit` decides that without a fixed iteration count:
exactly while the orbit's binary fractions stay short (an escape, or a repeat: pre-periodic);
by exact region tests (the closed main cardioid and period-2 bulb, the Multibrot set's real
segment); else by following the orbit in floating point, where a return close to an earlier
point is handed to Newton's method to find an attracting cycle (connected), and an escape is
accepted only when a running bound of the rounding errors says it is beyond doubt, or after a
re-run in decimal arithmetic with enough digits.  What none of these settles within the budget
(parabolic and Siegel parameters, points within rounding of the boundary) is "undecided".
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from decimal import Decimal, localcontext
from fractions import Fraction

import numpy as np
from numpy.typing import ArrayLike, NDArray

from procc.compiler.kernels.arrays import ComplexArray, FloatArray

__all__ = [
    "Palette",
    "apply_palette",
    "area_estimate",
    "CriticalOrbit",
    "critical_orbit",
    "escape_count",
    "julia",
    "mandelbrot",
    "pixel_grid",
]


_POOL = 1 << 14  # active points: z, c and saved z (3 x 256 KiB) stay in L2
_BAND = 1 << 17  # pixels per band of rows for the first, short blocks
# (iterations between escape tests, run until n reaches): short blocks while most points escape.
# An overflow to inf/NaN after escape within a block is harmless: escapes are re-located exactly.
_SCHEDULE = ((2, 8), (4, 32), (16, 1 << 62))
_MAX_POWER = 16
_DEFAULT_MAX_PIXELS = 1 << 26


class Palette(Enum):
    """Colour maps understood by :func:`apply_palette`."""

    FIRE = "fire"
    OCEAN = "ocean"
    GREY = "grey"
    RAINBOW = "rainbow"
    CLASSIC = "classic"


# Control points (position, r, g, b) of the piecewise-linear palettes.
_STOPS: dict[Palette, list[tuple[float, float, float, float]]] = {
    Palette.FIRE: [(0.0, 0, 0, 0), (0.3, 128, 0, 0), (0.6, 255, 128, 0), (0.85, 255, 230, 80),
                   (1.0, 255, 255, 255)],
    Palette.OCEAN: [(0.0, 0, 8, 32), (0.35, 0, 64, 128), (0.7, 32, 170, 200), (1.0, 230, 255, 255)],
    Palette.GREY: [(0.0, 0, 0, 0), (1.0, 255, 255, 255)],
    # The well-known Ultra Fractal default gradient used for the Wikipedia Mandelbrot images.
    Palette.CLASSIC: [(0.0, 0, 7, 100), (0.16, 32, 107, 203), (0.42, 237, 255, 255),
                      (0.6425, 255, 170, 0), (0.8575, 0, 2, 0), (1.0, 0, 7, 100)],
}


def _check_view(
    center: ArrayLike, width: float, resolution: tuple[int, int], max_pixels: int
) -> tuple[complex, float, int, int]:
    try:
        cxy = np.asarray(center, dtype=np.float64).reshape(-1)
        res = tuple(resolution)
    except (TypeError, ValueError):
        raise ValueError(f"center must be [x, y] and resolution (w, h), got {center!r}, "
                         f"{resolution!r}") from None
    if cxy.size != 2 or not np.all(np.isfinite(cxy)):
        raise ValueError(f"center must be a finite 2-vector [x, y], got {center!r}")
    if not (np.isfinite(width) and width > 0.0):
        raise ValueError(f"width must be a positive number, got {width}")
    if len(res) != 2 or not all(isinstance(v, (int, np.integer)) and v >= 1 for v in res):
        raise ValueError(f"resolution must be two positive integers (w, h), got {resolution!r}")
    cx, cy = float(cxy[0]), float(cxy[1])
    w, h = int(res[0]), int(res[1])
    if w * h > max_pixels:
        raise ValueError(f"resolution {w} x {h} = {w * h} pixels exceeds the limit of {max_pixels}")
    return complex(cx, cy), float(width), w, h


def _check_iteration(iterations: int, power: int, bailout: float) -> None:
    if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)):
        raise ValueError(f"iterations must be an integer, got {iterations!r}")
    if iterations < 1:
        raise ValueError(f"iterations must be >= 1, got {iterations}")
    if isinstance(power, bool) or not isinstance(power, (int, np.integer)):
        raise ValueError(f"power must be an integer, got {power!r}")
    if not 2 <= power <= _MAX_POWER:
        raise ValueError(f"power must be between 2 and {_MAX_POWER}, got {power}")
    if not (np.isfinite(bailout) and bailout >= 2.0):
        raise ValueError(f"bailout must be a finite number >= 2, got {bailout}")


def pixel_grid(center: complex, width: float, resolution: tuple[int, int]) -> ComplexArray:
    """Complex coordinates of the pixel centres.

    Parameters
    ----------
    center : complex
        Image centre ``cx + i cy``.
    width : float
        Width of the view in the complex plane; pixels are square.
    resolution : (w, h)
        Image size in pixels.

    Returns
    -------
    ndarray, complex128, shape (h, w)
        Row 0 is the top of the image (largest imaginary part).
    """
    w, h = resolution
    step = width / w
    x = center.real + (np.arange(w) + 0.5 - w / 2) * step
    y = center.imag - (np.arange(h) + 0.5 - h / 2) * step
    return x[None, :] + 1j * y[:, None]


def _in_cardioid_or_bulb(x: FloatArray, y: FloatArray) -> NDArray[np.bool_]:
    """Points of the main cardioid or the period-2 bulb (certainly inside the Mandelbrot set)."""
    y2 = y * y
    xq = x - 0.25
    q = xq * xq + y2
    return (q * (q + xq) <= 0.25 * y2) | ((x + 1.0) ** 2 + y2 <= 0.0625)


def _step(z: ComplexArray, c: ComplexArray, power: int) -> None:
    """One in-place iteration ``z <- z**power + c`` (``c`` flat or 0-d)."""
    if power == 2:
        np.square(z, out=z)
    else:
        np.power(z, power, out=z)
    np.add(z, c, out=z)


def _magnitude2(z: ComplexArray, buf: FloatArray) -> FloatArray:
    """``|z|**2`` through the interleaved float view (faster than strided .real/.imag)."""
    flat = buf[: 2 * z.size]
    np.square(z.view(np.float64), out=flat)
    pairs = flat.reshape(-1, 2)
    return pairs[:, 0] + pairs[:, 1]


class _Orbits:
    """Structure of arrays for orbits in flight: pixel ids, current z_n, c (flat or 0-d) and n."""

    __slots__ = ("ids", "z", "c", "n")

    def __init__(self, ids: NDArray[np.int64], z: ComplexArray, c: ComplexArray,
                 n: NDArray[np.int64]) -> None:
        self.ids, self.z, self.c, self.n = ids, z, c, n

    @property
    def size(self) -> int:
        return int(self.ids.size)

    def take(self, sel: NDArray[np.int64] | slice | NDArray[np.bool_]) -> _Orbits:
        """A copy of the selected orbits (slices are copied too: z and n are updated in place)."""
        c = self.c if self.c.ndim == 0 else self.c[sel]
        if isinstance(sel, slice):
            return _Orbits(self.ids[sel], self.z[sel].copy(), c, self.n[sel].copy())
        return _Orbits(self.ids[sel], self.z[sel], c, self.n[sel])

    @staticmethod
    def concat(parts: list[_Orbits]) -> _Orbits:
        c = parts[0].c if parts[0].c.ndim == 0 else np.concatenate([p.c for p in parts])
        return _Orbits(np.concatenate([p.ids for p in parts]),
                       np.concatenate([p.z for p in parts]), c,
                       np.concatenate([p.n for p in parts]))


#: Receives escaped orbits: (pixel ids, escape iteration n, z_n).
Sink = Callable[[NDArray[np.int64], NDArray[np.int64], ComplexArray], None]


def _locate(start: _Orbits, power: int, r2: float, block: int) -> _Orbits:
    """Re-run one block from its saved start for orbits known to escape within it.

    Returns the same orbits with ``n`` and ``z`` at their exact escape iteration.  Orbits are
    dropped from the working set as soon as they are found.
    """
    live = start.take(slice(None))
    pos = np.arange(start.size)
    n_at = start.n + block
    z_at = np.zeros_like(start.z)
    buf = np.empty(2 * start.size)
    for k in range(1, block + 1):
        _step(live.z, live.c, power)
        found = ~(_magnitude2(live.z, buf) <= r2)
        if found.any():
            n_at[pos[found]] = live.n[found] + k
            z_at[pos[found]] = live.z[found]
            keep = ~found
            pos = pos[keep]
            live = live.take(keep)
            if live.size == 0:
                break
    return _Orbits(start.ids, z_at, start.c, n_at)


def _emit(found: _Orbits, block: int, power: int, r2: float, iterations: int, sink: Sink) -> None:
    """Locate exactly the escapes of block-start states ``found`` and pass them to ``sink``."""
    exact = _locate(found, power, r2, block)
    ok = exact.n <= iterations
    sink(exact.ids[ok], exact.n[ok], exact.z[ok])


def _run_pool(
    todo: _Orbits, block: int, stop: int, iterations: int, power: int, r2: float, sink: Sink
) -> _Orbits:
    """Iterate ``todo`` in a refilled pool, ``block`` steps per test, until escape or n >= stop.

    Escapes at ``n <= iterations`` go to ``sink``; orbits still bounded once ``n >= stop`` are
    returned (their n may pass ``stop`` by less than one block).
    """
    pool = todo.take(slice(0, _POOL))
    nxt = pool.size
    saved = np.empty(_POOL, dtype=np.complex128)
    buf = np.empty(2 * _POOL)
    pending: list[_Orbits] = []
    pending_size = 0
    survivors: list[_Orbits] = []
    while pool.size:
        start = saved[: pool.size]
        np.copyto(start, pool.z)
        for _ in range(block):
            _step(pool.z, pool.c, power)
        escaped = ~(_magnitude2(pool.z, buf) <= r2)
        if escaped.any():
            e = np.flatnonzero(escaped)
            pending.append(_Orbits(pool.ids[e], start[e],
                                   pool.c if pool.c.ndim == 0 else pool.c[e], pool.n[e]))
            pending_size += e.size
            if pending_size >= 4 * _POOL:
                _emit(_Orbits.concat(pending), block, power, r2, iterations, sink)
                pending, pending_size = [], 0
        pool.n += block
        done = pool.n >= stop
        if done.any():
            survivors.append(pool.take(done & ~escaped))
        keep = ~(escaped | done)
        if not keep.all():
            pool = pool.take(keep)
        if pool.size < _POOL // 2 and nxt < todo.size:
            fresh = todo.take(slice(nxt, nxt + _POOL - pool.size))
            nxt += fresh.size
            pool = _Orbits.concat([pool, fresh])
    if pending:
        _emit(_Orbits.concat(pending), block, power, r2, iterations, sink)
    return _Orbits.concat(survivors) if survivors else todo.take(slice(0, 0))


def _iterate(
    orbits: _Orbits, iterations: int, power: int, r2: float, sink: Sink,
    phases: tuple[tuple[int, int], ...] = _SCHEDULE,
) -> _Orbits:
    """Run ``orbits`` through the block schedule ``phases``; returns those still bounded."""
    with np.errstate(over="ignore", invalid="ignore"):
        for block, stop in phases:
            if orbits.size == 0:
                break
            orbits = _run_pool(orbits, block, min(stop, iterations), iterations, power, r2, sink)
            if stop >= iterations:
                return orbits.take(slice(0, 0))
    return orbits


def escape_count(
    z0: ArrayLike, c: ArrayLike, iterations: int, *, power: int = 2, bailout: float = 2.0
) -> tuple[NDArray[np.int64], ComplexArray]:
    """Escape iteration and escape value of each orbit ``z_{n+1} = z_n**power + c``.

    Parameters
    ----------
    z0 : array_like, complex, shape (N,)
        Starting points.
    c : array_like, complex, shape (N,) or scalar
        Additive constant per orbit (Mandelbrot) or one constant (Julia).
    iterations : int
        Largest ``n`` examined.
    power : int
        Exponent d, 2..16.
    bailout : float
        Escape radius R; must be >= max(2, |c|) so that escaped orbits stay escaped.

    Returns
    -------
    n : ndarray, int64, shape (N,)
        First n in 0..iterations with ``|z_n| > R``, or -1 when the orbit stays bounded.
    z_n : ndarray, complex128, shape (N,)
        ``z_n`` at escape (0 for bounded orbits).
    """
    _check_iteration(iterations, power, bailout)
    z0 = np.ascontiguousarray(z0, dtype=np.complex128).reshape(-1)
    c_all = np.asarray(c, dtype=np.complex128)
    if c_all.ndim:
        c_all = np.ascontiguousarray(np.broadcast_to(c_all, z0.shape)).reshape(-1)
    if not np.all(np.abs(c_all) <= bailout):
        raise ValueError(f"bailout {bailout} must be at least |c| = {np.max(np.abs(c_all))}")
    n_out = np.full(z0.size, -1, dtype=np.int64)
    z_out = np.zeros(z0.size, dtype=np.complex128)

    def sink(ids: NDArray[np.int64], n: NDArray[np.int64], z: ComplexArray) -> None:
        n_out[ids], z_out[ids] = n, z

    _start_orbits(z0, c_all, np.arange(z0.size), iterations, power, bailout**2, sink)
    return n_out, z_out


def _start_orbits(
    z0: ComplexArray, c: ComplexArray, ids: NDArray[np.int64], iterations: int, power: int,
    r2: float, sink: Sink, phases: tuple[tuple[int, int], ...] = _SCHEDULE,
) -> _Orbits:
    """Test ``z_0`` (escape at n = 0), then iterate the rest; returns those still bounded."""
    first = ~(_magnitude2(z0, np.empty(2 * z0.size)) <= r2)
    if first.any():
        sink(ids[first], np.zeros(int(first.sum()), dtype=np.int64), z0[first])
    rest = ~first
    orbits = _Orbits(ids[rest], z0[rest], c if c.ndim == 0 else c[rest],
                     np.zeros(int(rest.sum()), dtype=np.int64))
    return _iterate(orbits, iterations, power, r2, sink, phases)


def _smooth_values(
    n: NDArray[np.int64], zn: ComplexArray, power: int, bailout: float, smooth: bool
) -> FloatArray:
    """Iteration count of escaped orbits: ``n - log_d(log|z_n| / log R)`` or ``n``."""
    if not smooth:
        return n.astype(np.float64)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        mag2 = zn.real * zn.real + zn.imag * zn.imag
        nu = n - np.log(np.log(mag2) / (2.0 * np.log(bailout))) / np.log(power)
    # An overflowed |z_n| (only for enormous |c|) falls back to the integer count.
    # Clamped at 0: negative values mean "interior" to area_estimate and apply_palette.
    return np.maximum(np.where(np.isfinite(nu), nu, n), 0.0)


def _image_sink(out: FloatArray, power: int, bailout: float, smooth: bool) -> Sink:
    def sink(ids: NDArray[np.int64], n: NDArray[np.int64], z: ComplexArray) -> None:
        out[ids] = _smooth_values(n, z, power, bailout, smooth)

    return sink


def mandelbrot(
    center: ArrayLike, width: float, resolution: tuple[int, int], iterations: int, *,
    power: int = 2, smooth: bool = True, bailout: float = 2.0, interior: float = np.nan,
    max_pixels: int = _DEFAULT_MAX_PIXELS,
) -> FloatArray:
    """Escape-time image of the Mandelbrot set (``power = 2``) or a Multibrot set.

    For ``power = 2`` points of the main cardioid and the period-2 bulb are marked interior
    without iterating.

    Parameters
    ----------
    center : array_like, shape (2,)
        View centre ``[cx, cy]``.
    width : float
        View width in the complex plane (the height follows from the aspect ratio).
    resolution : (w, h)
        Image size in pixels.
    iterations : int
        Maximum iteration count.
    power : int
        Exponent d of ``z**d + c``, 2..16.
    smooth : bool
        Normalised (continuous) iteration count instead of the integer escape iteration.
    bailout : float
        Escape radius R >= 2.
    interior : float
        Value for points that do not escape (NaN by default; -1 is a common alternative).
    max_pixels : int
        Refuse images larger than this.

    Returns
    -------
    ndarray, float64, shape (h, w)
    """
    cpx, width, w, h = _check_view(center, width, resolution, max_pixels)
    _check_iteration(iterations, power, bailout)
    out = np.full(w * h, interior, dtype=np.float64)
    sink = _image_sink(out, power, bailout, smooth)
    r2 = bailout * bailout
    x = cpx.real + (np.arange(w) + 0.5 - w / 2) * (width / w)
    y = cpx.imag - (np.arange(h) + 0.5 - h / 2) * (width / w)
    # Bands of rows keep the early, short-lived orbits in cache; long-lived ones are pooled.
    early, late = _SCHEDULE[:-1], _SCHEDULE[-1:]
    rows = max(1, _BAND // w)
    survivors = []
    for r0 in range(0, h, rows):
        yy = y[r0:r0 + rows, None]
        flat = np.arange(yy.size * w)
        if power == 2:
            flat = np.flatnonzero(~_in_cardioid_or_bulb(x[None, :], yy))
        c = x[flat % w] + 1j * yy[flat // w, 0]
        # z_1 = c: pixels with |c| > R escape at n = 1, which also keeps |c| <= R below.
        ids = flat + r0 * w
        far = ~(_magnitude2(c, np.empty(2 * c.size)) <= r2)
        if far.any():
            sink(ids[far], np.ones(int(far.sum()), dtype=np.int64), c[far])
        near = ~far
        orbits = _Orbits(ids[near], c[near], c[near], np.ones(int(near.sum()), dtype=np.int64))
        survivors.append(_iterate(orbits, iterations, power, r2, sink, early))
    _iterate(_Orbits.concat(survivors), iterations, power, r2, sink, late)
    return out.reshape(h, w)


def julia(
    c: ArrayLike, center: ArrayLike, width: float, resolution: tuple[int, int], iterations: int,
    *, power: int = 2, smooth: bool = True, bailout: float | None = None,
    interior: float = np.nan, max_pixels: int = _DEFAULT_MAX_PIXELS,
) -> FloatArray:
    """Escape-time image of the filled Julia set of ``z**power + c``.

    Parameters
    ----------
    c : complex or array_like, shape (2,)
        The constant, as a complex number or ``[re, im]``.
    center, width, resolution, iterations, power, smooth, interior, max_pixels
        As for :func:`mandelbrot`.
    bailout : float or None
        Escape radius; None means ``max(2, |c|)``.  Must be >= ``max(2, |c|)``.

    Returns
    -------
    ndarray, float64, shape (h, w)
    """
    cc = _as_complex(c)
    cpx, width, w, h = _check_view(center, width, resolution, max_pixels)
    r = max(2.0, abs(cc)) if bailout is None else float(bailout)
    _check_iteration(iterations, power, r)
    if r < abs(cc):
        raise ValueError(f"bailout {r} must be at least |c| = {abs(cc)} for a Julia set")
    out = np.full(w * h, interior, dtype=np.float64)
    z0 = pixel_grid(cpx, width, (w, h)).reshape(-1)
    _start_orbits(z0, np.asarray(cc, dtype=np.complex128), np.arange(w * h), iterations, power,
                  r * r, _image_sink(out, power, r, smooth))
    return out.reshape(h, w)


def _as_complex(c: ArrayLike) -> complex:
    arr = np.asarray(c)
    if np.iscomplexobj(arr) and arr.size == 1:
        value = complex(arr.reshape(-1)[0])
    elif arr.size == 2 and not np.iscomplexobj(arr):
        value = complex(float(arr.reshape(-1)[0]), float(arr.reshape(-1)[1]))
    elif arr.size == 1:
        value = complex(float(arr.reshape(-1)[0]), 0.0)
    else:
        raise ValueError(f"c must be a complex number or [re, im], got {c!r}")
    if not np.isfinite(value):
        raise ValueError(f"c must be finite, got {c!r}")
    return value


# ---- the critical orbit: is the Julia set connected? ------------------------------------------

_ORBIT_BUDGET = 1 << 20    # default number of orbit steps before an answer is "undecided"
_ORBIT_BLOCK = 64          # steps between escape tests on the unchecked stretches of the orbit
_MAX_PERIOD = 1 << 12      # longest cycle looked for (the probe window after step 2**k)
_EXACT_STEPS = 64          # the exact orbit is followed this far at most ...
_EXACT_BITS = 512          # ... and until a numerator or denominator is this long
_CLOSE = 1e-7              # a return this close (relative) to the probe's start is tested ...
_NEWTON = 40               # ... by Newton's method for a cycle through it
_ATTRACTING = 1.0 - 1e-6   # a cycle whose |multiplier| is below this is attracting past rounding
_DOUBT = 1e-6              # an escape is certain when the orbit's rounding error stays below this
_MAX_DIGITS = 2000         # escapes in doubt are re-run in decimal arithmetic up to this precision
_DECIMAL_STEPS = 1 << 20   # ... and for this many decimal orbit steps in all (about 3 s)


@dataclass(frozen=True, slots=True)
class CriticalOrbit:
    """What the orbit of the critical point 0 under ``z**d + c`` says about the Julia set.

    Attributes
    ----------
    connected : True or False, or None when the orbit did not decide within the budget.
    escape : first n with ``|z_n| > bailout`` (then disconnected), else None.
    reason : "escapes", "pre-periodic", "main cardioid", "period-2 bulb", "real segment",
        "attracting cycle" or "undecided".
    period : period of the exact or attracting cycle, else None.
    steps : orbit steps followed in floating point (or, for an undecided escape that rounding
        put in doubt, the longest decimal re-run); 0 when decided exactly.
    """

    connected: bool | None
    escape: int | None
    reason: str
    period: int | None
    steps: int


def critical_orbit(
    c: ArrayLike, power: int = 2, budget: int = _ORBIT_BUDGET, bailout: float | None = None
) -> CriticalOrbit:
    """Decide whether the Julia set of ``z**power + c`` is connected (see the module notes).

    Parameters
    ----------
    c : complex or array_like, shape (2,)
        The constant, as a complex number or ``[re, im]``.
    power : int
        Exponent d, 2..16.
    budget : int
        Largest number of orbit steps followed in floating point (>= 1).
    bailout : float or None
        Escape radius; None means ``max(2, |c|)``.  Must be >= ``max(2, |c|)``.

    Returns
    -------
    CriticalOrbit
    """
    cc = _as_complex(c)
    r = max(2.0, abs(cc)) if bailout is None else float(bailout)
    _check_iteration(budget, power, r)
    if r < abs(cc):
        raise ValueError(f"bailout {r} must be at least |c| = {abs(cc)}")
    exact = _exact_orbit(cc, power, None if bailout is None else r)
    if exact is not None:
        return exact
    region = _closed_cardioid_or_bulb(cc) if power == 2 else None
    if region is None and cc.imag == 0.0 and _real_bounded(Fraction(cc.real), power):
        region = "real segment"
    if region is not None:
        return CriticalOrbit(True, None, region, None, 0)
    return _follow(cc, power, int(budget), r)


def _gauss_power(z: tuple[Fraction, Fraction], power: int) -> tuple[Fraction, Fraction]:
    """``z**power`` for an exact complex number ``(re, im)`` of fractions."""
    out, base, k = (Fraction(1), Fraction(0)), z, power
    while k:
        if k & 1:
            out = (out[0] * base[0] - out[1] * base[1], out[0] * base[1] + out[1] * base[0])
        base = (base[0] * base[0] - base[1] * base[1], 2 * base[0] * base[1])
        k >>= 1
    return out


def _exact_orbit(c: complex, power: int, r: float | None) -> CriticalOrbit | None:
    """The answer of the exact orbit of 0 (``c`` is a binary fraction) while its numbers stay
    short: an escape past the bailout ``r`` (None: exactly ``max(2, |c|)``), or a repeat.
    Exact, because an orbit on the circle itself, as ``z_1 = c`` is when ``|c| > 2``, is a tie
    that no floating-point precision resolves.  Step 2 is always reached, which decides every
    ``|c| > 2`` (``|z_2| >= |c|**d - |c| > |c|``)."""
    cr, ci = Fraction(c.real), Fraction(c.imag)
    r2 = max(Fraction(4), cr * cr + ci * ci) if r is None else Fraction(r) ** 2
    z = (Fraction(0), Fraction(0))
    seen = {z: 0}
    for n in range(1, _EXACT_STEPS + 1):
        zr, zi = _gauss_power(z, power)
        z = (zr + cr, zi + ci)
        if z[0] * z[0] + z[1] * z[1] > r2:
            return CriticalOrbit(False, n, "escapes", None, 0)
        if z in seen:
            return CriticalOrbit(True, None, "pre-periodic", n - seen[z], 0)
        if n >= 2 and _bits(z) > _EXACT_BITS:
            return None
        seen[z] = n
    return None


def _bits(z: tuple[Fraction, Fraction]) -> int:
    return max(max(q.numerator.bit_length(), q.denominator.bit_length()) for q in z)


def _closed_cardioid_or_bulb(c: complex) -> str | None:
    """"main cardioid" / "period-2 bulb" when ``c`` lies in the closed region (exact test)."""
    x, y = Fraction(c.real), Fraction(c.imag)
    xq = x - Fraction(1, 4)
    q = xq * xq + y * y
    if q * (q + xq) <= y * y / 4:
        return "main cardioid"
    if (x + 1) ** 2 + y * y <= Fraction(1, 16):
        return "period-2 bulb"
    return None


def _real_bounded(c: Fraction, power: int) -> bool:
    """Whether real ``c`` lies in the Multibrot set's real segment (exact test).  The orbit of 0
    stays real; for ``0 < c`` it climbs monotonically and is bounded exactly when ``x**d + c = x``
    has a positive root, i.e. ``c**(d-1) <= (d-1)**(d-1) / d**d`` (1/4 for d = 2); for ``c < 0``
    an odd d mirrors that, and an even d keeps the orbit in ``[-b, b]`` (b the largest fixed
    point) exactly when ``c >= -b``, i.e. ``|c|**(d-1) <= 2`` (c >= -2 for d = 2)."""
    d = power
    if c >= 0 or d % 2:
        return abs(c) ** (d - 1) <= Fraction((d - 1) ** (d - 1), d ** d)
    return (-c) ** (d - 1) <= 2


def _map(z: complex, c: complex, power: int) -> complex:
    """``z**power + c`` by multiplications (an overflow gives inf or NaN, never an exception)."""
    if power == 2:
        return z * z + c
    out, base, k = 1 + 0j, z, power
    while k:
        if k & 1:
            out *= base
        base *= base
        k >>= 1
    return out + c


def _run(z: complex, c: complex, power: int, k: int) -> complex:
    if power == 2:
        for _ in range(k):
            z = z * z + c
        return z
    for _ in range(k):
        z = _map(z, c, power)
    return z


def _inside(z: complex, r2: float) -> bool:
    return z.real * z.real + z.imag * z.imag <= r2     # False for NaN


def _first_escape(z: complex, c: complex, power: int, k: int, r2: float) -> int:
    """The step 1..k from ``z`` at which the orbit first leaves the bailout disc."""
    for m in range(1, k + 1):
        z = _map(z, c, power)
        if not _inside(z, r2):
            return m
    return k


def _follow(c: complex, power: int, budget: int, r: float) -> CriticalOrbit:
    """Follow the orbit of 0 in blocks, probing for a cycle after steps 16, 32, 64 …"""
    z, n, probe, r2 = 0j, 0, 16, r * r
    while n < budget:
        if n >= probe:
            z, n, found = _probe(z, n, min(probe, _MAX_PERIOD, budget - n), c, power, r,
                                 budget)
            if found is not None:
                return found
            probe *= 2
            continue
        k = min(_ORBIT_BLOCK, budget - n, probe - n)
        start, z = z, _run(z, c, power, k)
        if not _inside(z, r2):
            return _settle(c, power, n + _first_escape(start, c, power, k, r2), budget, r)
        n += k
    return CriticalOrbit(None, None, "undecided", None, n)


def _probe(z: complex, n: int, k: int, c: complex, power: int, r: float, budget: int
           ) -> tuple[complex, int, CriticalOrbit | None]:
    """Up to ``k`` steps tested one by one: an escape, or a return close to the start that
    Newton's method turns into an attracting cycle, is an answer.  Returns (z, n, answer)."""
    ref = z
    tol2 = (_CLOSE * max(1.0, abs(ref))) ** 2
    for p in range(1, k + 1):
        z = _map(z, c, power)
        if not _inside(z, r * r):
            return z, n + p, _settle(c, power, n + p, budget, r)
        d = z - ref
        if d.real * d.real + d.imag * d.imag <= tol2:
            period = _attracting_period(ref, c, power, p)
            answer = None if period is None else CriticalOrbit(True, None, "attracting cycle",
                                                                period, n + p)
            return z, n + p, answer
    return z, n + k, None


def _settle(c: complex, power: int, m: int, budget: int, r: float) -> CriticalOrbit:
    """The answer for an orbit that escaped at step ``m`` in floating point: certain when the
    rounding errors carried along the orbit stay small; otherwise the orbit is re-run in
    decimal arithmetic, with as many digits as those errors call for, until an escape is
    certain at some precision.  Undecided when the orbit stays bounded at a precision that
    can tell, or past ``_MAX_DIGITS`` digits or ``_DECIMAL_STEPS`` decimal steps: near the
    boundary of the Mandelbrot set rounding alone can make an orbit escape, or keep it in."""
    gain, clear = _float_gain(c, power, m, r)
    if clear and _certain(gain, 16):
        return CriticalOrbit(False, m, "escapes", None, m)
    digits, limit, work = 16, m, 0
    while True:
        digits = max(2 * digits, _digits_for(gain))
        limit = min(budget, 4 * limit + 4096)
        work += limit
        if digits > _MAX_DIGITS or work > _DECIMAL_STEPS:
            return CriticalOrbit(None, None, "undecided", None, max(m, work - limit))
        got, gain, clear = _decimal_escape(c, power, limit, r, digits)
        if clear and (got is None or _certain(gain, digits)):
            return (CriticalOrbit(None, None, "undecided", None, max(m, limit)) if got is None
                    else CriticalOrbit(False, got, "escapes", None, m))
        limit = limit if got is None else got


def _digits_for(gain: float) -> int:
    """Decimal digits that bring an error of ``gain`` roundings below ``_DOUBT``, with room."""
    if not math.isfinite(gain):
        return _MAX_DIGITS + 1
    return int(math.log10(gain) - math.log10(_DOUBT)) + 20 if gain > 1.0 else 0


def _certain(gain: float, digits: int) -> bool:
    """Whether an error of ``gain`` roundings (see :func:`_gain`) is below ``_DOUBT``."""
    u_log = -53 * math.log10(2.0) if digits <= 16 else 1.0 - digits
    return gain == 0.0 or math.isfinite(gain) and math.log10(gain) + u_log <= math.log10(_DOUBT)


def _gain(gain: float, a: float, a_next: float, ac: float, power: int) -> float:
    """One step of the rounding-error bound, in units of one rounding: the step adds
    ``4 (|z|**d + |c| + |z'|)`` and multiplies what came before by ``|f'(z)| = d |z|**(d-1)``."""
    return power * a ** (power - 1) * gain + 4.0 * (a ** power + ac + a_next)


def _float_gain(c: complex, power: int, m: int, r: float) -> tuple[float, bool]:
    """Largest rounding-error bound (:func:`_gain`) of the floating-point orbit up to step
    ``m``, and whether no step lies within that bound of the bailout circle (which side of
    it the step is on is then beyond doubt)."""
    ac, u = abs(c), 2.0 ** -53
    z, gain, worst, clear = 0j, 0.0, 0.0, True
    for _ in range(m):
        a = abs(z)
        z = _map(z, c, power)
        gain = _gain(gain, a, abs(z), ac, power)
        worst = max(worst, gain)
        clear = clear and math.isfinite(gain) and abs(abs(z) - r) > u * gain
    return worst, clear


def _decimal_escape(c: complex, power: int, limit: int, r: float, digits: int
                    ) -> tuple[int | None, float, bool]:
    """First step <= ``limit`` at which the orbit of 0, computed with ``digits`` significant
    digits, leaves the bailout disc (or None), its rounding-error bound (:func:`_gain`), and
    False when a step lay within that bound of the bailout circle (the run stops there)."""
    ac, gain, worst, a = abs(c), 0.0, 0.0, 0.0
    with localcontext() as ctx:
        ctx.prec = 400
        rd = Decimal(r)                        # exact, as are Decimal(float) and this square
        rd2 = rd * rd
        ctx.prec = digits
        cr, ci = Decimal(c.real), Decimal(c.imag)
        u = Decimal(10) ** (1 - digits)
        uf = 10.0 ** max(1 - digits, -300)
        x = y = Decimal(0)
        for n in range(1, limit + 1):
            x, y = _decimal_power(x, y, power)
            x, y = x + cr, y + ci
            mag2 = x * x + y * y
            a_next = math.sqrt(float(mag2))
            gain = _gain(gain, a, a_next, ac, power)
            a = a_next
            worst = max(worst, gain)
            # near the circle (screened in floats) the side is decided in decimal
            if not math.isfinite(gain) or (abs(a - r) <= uf * gain + 4e-16 * r and
                                           abs(mag2.sqrt() - rd) <= u * Decimal(gain)):
                return (n if mag2 > rd2 else None), worst, False
            if mag2 > rd2:
                return n, worst, True
    return None, worst, True


def _decimal_power(x: Decimal, y: Decimal, power: int) -> tuple[Decimal, Decimal]:
    ox, oy, k = Decimal(1), Decimal(0), power
    while k:
        if k & 1:
            ox, oy = ox * x - oy * y, ox * y + oy * x
        x, y = x * x - y * y, 2 * x * y
        k >>= 1
    return ox, oy


def _cycle_map(w: complex, c: complex, power: int, p: int) -> tuple[complex, complex]:
    """``f^p(w)`` and its derivative (the product of ``power * z**(power - 1)`` along)."""
    df = 1 + 0j
    for _ in range(p):
        df *= power * (w if power == 2 else _map(w, 0j, power - 1))
        w = _map(w, c, power)
    return w, df


def _attracting_period(z: complex, c: complex, power: int, p: int) -> int | None:
    """Least period of an attracting cycle found by Newton's method on ``f^p(w) = w`` from
    ``z``, or None (no convergence, or the cycle is not attracting beyond rounding doubt)."""
    w = z
    for _ in range(_NEWTON):
        fw, dfw = _cycle_map(w, c, power, p)
        if dfw == 1:
            return None
        step = (fw - w) / (dfw - 1)
        w -= step
        if not abs(step) > 1e-15 * max(1.0, abs(w)):
            break
    fw, lam = _cycle_map(w, c, power, p)
    scale = max(1.0, abs(w))
    if not (abs(fw - w) <= 1e-12 * scale and abs(lam) < _ATTRACTING):
        return None
    x = w
    for q in range(1, p + 1):
        x = _map(x, c, power)
        if p % q == 0 and abs(x - w) <= 1e-9 * scale:
            return q
    return p


def _interior_mask(values: FloatArray) -> NDArray[np.bool_]:
    """Interior pixels: NaN or negative values (the two conventions for ``interior``)."""
    return ~(values >= 0.0)


def area_estimate(values: ArrayLike, pixel_area: float) -> float:
    """Area of the interior (pixel counting).

    Parameters
    ----------
    values : array_like, shape (h, w)
        Output of :func:`mandelbrot` or :func:`julia`; interior is NaN or negative.
    pixel_area : float
        Area of one pixel, ``(width / w) ** 2``.

    Returns
    -------
    float
        Number of interior pixels times ``pixel_area``.
    """
    if not (np.isfinite(pixel_area) and pixel_area > 0.0):
        raise ValueError(f"pixel_area must be a positive number, got {pixel_area}")
    inside = _interior_mask(np.asarray(values, dtype=np.float64))
    return float(np.count_nonzero(inside)) * pixel_area


def _hsv_rainbow(t: FloatArray) -> FloatArray:
    """Fully saturated hue wheel: t in [0, 1) -> RGB in [0, 255], shape t.shape + (3,)."""
    k = (np.array([5.0, 3.0, 1.0]) + 6.0 * t[..., None]) % 6.0
    return 255.0 * (1.0 - np.clip(np.minimum(k, 4.0 - k), 0.0, 1.0))


def apply_palette(
    values: ArrayLike, name: str | Palette, *, cycles: float = 1.0, log_scale: bool = False
) -> NDArray[np.uint8]:
    """Colour an escape-time image; interior pixels are black.

    The exterior values are mapped linearly (or by ``log1p`` when ``log_scale``) onto [0, 1]
    between their minimum and maximum, multiplied by ``cycles`` and wrapped, so the palette
    repeats ``cycles`` times over the range.

    Parameters
    ----------
    values : array_like, shape (h, w)
        Iteration counts; NaN or negative values are interior.
    name : str or Palette
        One of "fire", "ocean", "grey", "rainbow", "classic".
    cycles : float
        Palette repetitions over the value range (> 0).
    log_scale : bool
        Map ``log1p(value)`` instead of the value (spreads the many low counts).

    Returns
    -------
    ndarray, uint8, shape (h, w, 3)
    """
    try:
        palette = Palette(name)
    except ValueError:
        choices = ", ".join(p.value for p in Palette)
        raise ValueError(f"unknown palette {name!r}; expected one of {choices}") from None
    if not (np.isfinite(cycles) and cycles > 0.0):
        raise ValueError(f"cycles must be a positive number, got {cycles}")
    v = np.asarray(values, dtype=np.float64)
    if v.ndim != 2:
        raise ValueError(f"values must be a 2D image, got shape {v.shape}")
    inside = _interior_mask(v)
    ext = np.where(inside, 0.0, v)
    if log_scale:
        ext = np.log1p(ext)
    lo, hi = (ext[~inside].min(), ext[~inside].max()) if (~inside).any() else (0.0, 1.0)
    t = (ext - lo) / (hi - lo) if hi > lo else np.zeros_like(ext)
    if cycles != 1.0:
        t = np.mod(t * cycles, 1.0)
    if palette is Palette.RAINBOW:
        rgb = _hsv_rainbow(np.minimum(t, 1.0) * (5.0 / 6.0))
    else:
        stops = np.array(_STOPS[palette], dtype=np.float64)
        rgb = np.stack([np.interp(t, stops[:, 0], stops[:, k]) for k in (1, 2, 3)], axis=-1)
    rgb[inside] = 0.0
    return np.clip(np.rint(rgb), 0, 255).astype(np.uint8)
