"""Evaluate-stage kernels' shared parameter checks: finite vectors and numbers, with messages."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
Vec3 = Sequence[float] | NDArray[np.float64]


def points3(name: str, value: object, *, check_finite: bool = True) -> FloatArray:
    """An ``(N, 3)`` float64 array of points (NaN and infinities refused unless told)."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), got {arr.shape}")
    if check_finite and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return arr


def vec3(name: str, value: Vec3) -> FloatArray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite 3-vector, got {value!r}")
    return arr


def unit3(name: str, value: Vec3) -> FloatArray:
    arr = vec3(name, value)
    norm = float(np.linalg.norm(arr))
    if norm == 0.0:
        raise ValueError(f"{name} must be a non-zero vector, got {value!r}")
    return arr / norm


def finite(name: str, value: float) -> float:
    val = float(value)
    if not math.isfinite(val):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return val


def positive(name: str, value: float) -> float:
    val = finite(name, value)
    if val <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return val


def nonneg(name: str, value: float) -> float:
    val = finite(name, value)
    if val < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return val
