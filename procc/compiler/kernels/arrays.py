"""Evaluate-stage kernels' shared array types and parameter checks (finite vectors and numbers).

Every kernel takes and returns numpy arrays; the aliases below name them once, and the checks
turn a bad parameter into a ``ValueError`` with a message the compiler shows at the source.
"""

from __future__ import annotations

import importlib
import math
from enum import Enum
from types import ModuleType
from typing import Any, Sequence, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]
ComplexArray = NDArray[np.complex128]
Vec3 = Union[Sequence[float], FloatArray]


class LazyModule(ModuleType):
    """A module imported on its first attribute access: ``sp = LazyModule("scipy.sparse")``.

    SciPy takes about a quarter of a second to import; the kernels that need it name it this
    way so that importing a kernel (as `procc check` does for every generator) costs nothing
    until a simulation or a mesh actually calls into SciPy."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self._module: ModuleType | None = None

    def __getattr__(self, attr: str) -> Any:
        if attr.startswith("__"):
            raise AttributeError(attr)
        if self._module is None:
            self._module = importlib.import_module(self.__name__)
        return getattr(self._module, attr)


def points3(name: str, value: object, *, check_finite: bool = True) -> FloatArray:
    """An ``(N, 3)`` float64 array of points (NaN and infinities refused unless told)."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), got {arr.shape}")
    if check_finite and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return arr


def particle_state(
    x: ArrayLike, v: ArrayLike, *, check_finite: bool = False
) -> tuple[FloatArray, FloatArray]:
    """Validated ``(N, 3)`` float64 positions and velocities; the per-step callers skip the
    O(N) finiteness scan."""
    xa = points3("positions", x, check_finite=check_finite)
    va = points3("velocities", v, check_finite=check_finite)
    if xa.shape != va.shape:
        raise ValueError(f"positions {xa.shape} and velocities {va.shape} differ in shape")
    return xa, va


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


def count(n: int) -> int:
    """A particle (or step) count: a whole number ``>= 0``."""
    if int(n) != n or n < 0:
        raise ValueError(f"particle count must be a non-negative integer, got {n!r}")
    return int(n)


def choice(kind: type[Enum], name: str, value: object) -> Any:
    """The member of ``kind`` called ``value`` (or ``value`` itself)."""
    try:
        return kind(value)
    except ValueError:
        names = ", ".join(m.value for m in kind)  # type: ignore[attr-defined]
        raise ValueError(f"unknown {name} {value!r}; expected one of {names}") from None
