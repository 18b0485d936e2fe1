"""Keyframes and paths: values interpolated over time, for animations.

``interpolate(t, times, values, ease)`` is the value of a keyframed track at time(s) ``t``:
held at the first key before it and at the last after it, and between two keys ``linear``,
eased (``in``, ``out``, ``in_out``: quadratic / smoothstep on each segment, so the motion stops
at every key), ``step`` (the earlier key's value) or ``smooth`` (a Catmull-Rom curve through
every key, so the motion does not stop at the keys).  ``path(u, points)`` (the language's ``spline``) walks a closed-form
Catmull-Rom curve through ``points`` as ``u`` goes from 0 to 1 (clamped), one segment per
equal share of ``u``: a camera path.  Pure numpy; errors are ``ValueError``.
"""

from __future__ import annotations

import numpy as np

from procc.compiler.kernels.arrays import FloatArray

EASES = ("linear", "in", "out", "in_out", "step", "smooth")


def _catmull_rom(p0: FloatArray, p1: FloatArray, p2: FloatArray, p3: FloatArray,
                 s: FloatArray) -> FloatArray:
    """The uniform Catmull-Rom segment from p1 to p2 at s in [0, 1] (rows of s, shape (m, 1))."""
    s2, s3 = s * s, s * s * s
    return 0.5 * ((2.0 * p1) + (p2 - p0) * s + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * s2
                  + (3.0 * p1 - p0 - 3.0 * p2 + p3) * s3)


def _track(values: FloatArray) -> FloatArray:
    """Values as rows (k, d): a scalar track becomes (k, 1)."""
    return values.reshape(values.shape[0], -1)


def interpolate(t: FloatArray | float, times: FloatArray, values: FloatArray,
                ease: str = "linear") -> FloatArray:
    """The track's value at ``t``: shape ``t.shape + values.shape[1:]``."""
    times = np.asarray(times, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    if ease not in EASES:
        raise ValueError(f"unknown ease {ease!r}: choose one of {', '.join(EASES)}")
    if times.ndim != 1 or times.size == 0:
        raise ValueError("keys need a list of times, like [0, 1, 2]")
    if values.shape[0] != times.size:
        raise ValueError(f"keys have {times.size} times but {values.shape[0]} values")
    if not (np.all(np.isfinite(times)) and np.all(np.isfinite(values))):
        raise ValueError("keys must be finite numbers")
    if np.any(np.diff(times) <= 0):
        raise ValueError("key times must increase: each later than the one before")
    tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
    rows = _track(values)
    if times.size == 1:
        out = np.repeat(rows[:1], tt.size, axis=0)
    else:
        seg = np.clip(np.searchsorted(times, tt, side="right") - 1, 0, times.size - 2)
        t0, t1 = times[seg], times[seg + 1]
        s = np.clip((tt - t0) / (t1 - t0), 0.0, 1.0)[:, None]
        if ease == "step":
            s = np.where(s >= 1.0, 1.0, 0.0)
        elif ease == "in":
            s = s * s
        elif ease == "out":
            s = 1.0 - (1.0 - s) ** 2
        elif ease == "in_out":
            s = s * s * (3.0 - 2.0 * s)
        if ease == "smooth":
            last = times.size - 1
            out = _catmull_rom(rows[np.maximum(seg - 1, 0)], rows[seg], rows[seg + 1],
                               rows[np.minimum(seg + 2, last)], s)
        else:
            out = rows[seg] + (rows[seg + 1] - rows[seg]) * s
    shape = np.shape(t) + values.shape[1:]
    return out.reshape(shape)


def path(u: FloatArray | float, points: FloatArray) -> FloatArray:
    """The point at ``u`` in [0, 1] on a Catmull-Rom curve through ``points`` (k, d), k >= 2."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[0] < 2:
        raise ValueError("a path needs at least two points, like [[0, 1, 0], [4, 2, 0]]")
    if not np.all(np.isfinite(pts)):
        raise ValueError("path points must be finite numbers")
    k = pts.shape[0]
    return interpolate(np.clip(u, 0.0, 1.0) * (k - 1), np.arange(k, dtype=np.float64), pts,
                       "smooth")
