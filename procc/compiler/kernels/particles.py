"""Evaluate-stage kernel for particle systems: integrators, forces, emitters, collisions and the driver.

Particles are a structure of arrays: positions ``(N, 3)``, velocities ``(N, 3)``, masses ``(N,)``,
ages and lifetimes ``(N,)``, ids ``(N,)`` int64.  Every function here is pure (apart from
documented in-place updates of caller-owned buffers) and vectorised over particles; the only
Python loops run over time steps, Runge–Kutta stages, colliders, neighbour-cell offsets and
other small fixed counts.  All randomness comes from an explicit ``numpy.random.Generator``.

Coordinates follow the language: y is up, gravity is usually ``[0, -9.81, 0]``; angles given to
this module are in degrees, as everywhere in ``.proc`` files.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, Protocol, Union, runtime_checkable

import numpy as np
import numpy.typing as npt
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from procc.compiler.kernels._checks import finite, nonneg, points3, positive, unit3, vec3
from procc.compiler.kernels.neighbours import neighbour_pairs

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]
Vec3 = Union[Sequence[float], FloatArray]

Accel = Callable[[float, FloatArray, FloatArray], FloatArray]
"""``accel(t, x, v) -> a`` with x, v, a all ``(N, 3)``."""
Deriv = Callable[[float, FloatArray], FloatArray]
"""``f(t, y) -> dy/dt`` for a first-order system, y of any shape."""
StepCallback = Callable[[float, FloatArray, FloatArray], None]

_TINY = 1e-300


# --------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------




def _state(
    x: npt.ArrayLike, v: npt.ArrayLike, *, check_finite: bool = False
) -> tuple[FloatArray, FloatArray]:
    """Validated ``(N, 3)`` float64 views; the per-step callers skip the O(N) finiteness scan."""
    xa = points3("positions", x, check_finite=check_finite)
    va = points3("velocities", v, check_finite=check_finite)
    if xa.shape != va.shape:
        raise ValueError(f"positions {xa.shape} and velocities {va.shape} differ in shape")
    return xa, va


def _step_size(dt: float) -> float:
    return positive("dt", dt)


def _orthonormal_basis(axis: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Two unit vectors perpendicular to the unit vector ``axis`` and to each other."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(axis, e1)


_AXPY_BLOCK = 1 << 16


def _axpy(a: float, x: FloatArray, y: FloatArray) -> None:
    """``y += a * x`` in place, in cache-sized blocks through one small scratch buffer.

    ``y += a * x`` on big arrays allocates (and page-faults) a full temporary; blocking keeps
    the temporary in cache.  BLAS ``daxpy`` would be a little faster alone but is threaded,
    and stalls badly when the machine's other cores are busy.
    """
    if x.size <= _AXPY_BLOCK or not (x.flags.c_contiguous and y.flags.c_contiguous):
        y += a * x
        return
    xf, yf = x.reshape(-1), y.reshape(-1)
    buf = np.empty(_AXPY_BLOCK)
    for start in range(0, xf.size, _AXPY_BLOCK):
        stop = min(start + _AXPY_BLOCK, xf.size)
        tmp = np.multiply(xf[start:stop], a, out=buf[: stop - start])
        yf[start:stop] += tmp


# --------------------------------------------------------------------------------------------
# first-order ODEs: Butcher tableaux, solve_ode
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Tableau:
    """Explicit Runge–Kutta Butcher tableau.

    Attributes
    ----------
    a : rows of the strictly lower-triangular matrix; row ``i`` has ``i`` entries.
    b : weights of the solution.
    c : stage times as fractions of the step.
    e : ``b - b_hat`` of an embedded lower-order pair (error estimate), or ``None``.
    order : order of the ``b`` solution.
    """

    a: tuple[tuple[float, ...], ...]
    b: tuple[float, ...]
    c: tuple[float, ...]
    order: int
    e: tuple[float, ...] | None = None


EULER = Tableau(a=((),), b=(1.0,), c=(0.0,), order=1)
MIDPOINT = Tableau(a=((), (0.5,)), b=(0.0, 1.0), c=(0.0, 0.5), order=2)
RK4 = Tableau(
    a=((), (0.5,), (0.0, 0.5), (0.0, 0.0, 1.0)),
    b=(1 / 6, 1 / 3, 1 / 3, 1 / 6),
    c=(0.0, 0.5, 0.5, 1.0),
    order=4,
)
_DP_B = (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0)
_DP_BHAT = (5179 / 57600, 0.0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40)
DOPRI5 = Tableau(
    a=(
        (),
        (1 / 5,),
        (3 / 40, 9 / 40),
        (44 / 45, -56 / 15, 32 / 9),
        (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
        (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656),
        (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84),
    ),
    b=_DP_B,
    c=(0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0),
    order=5,
    e=tuple(b - bh for b, bh in zip(_DP_B, _DP_BHAT)),
)
"""Dormand–Prince 5(4) pair (Dormand & Prince 1980)."""


def rk_step(
    f: Deriv, t: float, y: FloatArray, h: float, tableau: Tableau
) -> tuple[FloatArray, FloatArray | None]:
    """One explicit Runge–Kutta step of ``y' = f(t, y)``.

    Parameters
    ----------
    f : derivative, ``f(t, y)`` returns an array shaped like ``y``.
    t, h : time and step.
    y : state, any shape.
    tableau : the method.

    Returns
    -------
    y_new : state after the step, shaped like ``y``.
    err : embedded error estimate shaped like ``y`` (``None`` without an embedded pair).
    """
    ks: list[FloatArray] = []
    for i, row in enumerate(tableau.a):
        yi = y.copy()
        for j, aij in enumerate(row):
            if aij != 0.0:
                yi += (h * aij) * ks[j]
        ks.append(np.asarray(f(t + tableau.c[i] * h, yi), dtype=np.float64))
    y_new = y.copy()
    for bi, k in zip(tableau.b, ks):
        if bi != 0.0:
            y_new += (h * bi) * k
    if tableau.e is None:
        return y_new, None
    err = np.zeros_like(y)
    for ei, k in zip(tableau.e, ks):
        if ei != 0.0:
            err += (h * ei) * k
    return y_new, err


def _error_norm(err: FloatArray, y0: FloatArray, y1: FloatArray, rtol: float, atol: float) -> float:
    """RMS of the error scaled by ``atol + rtol * max(|y0|, |y1|)`` (Hairer's norm)."""
    scale = atol + rtol * np.maximum(np.abs(y0), np.abs(y1))
    if err.size == 0:
        return 0.0
    return float(np.sqrt(np.mean((err / scale) ** 2)))


def _adaptive_factor(norm: float, order: int) -> float:
    if norm == 0.0:
        return 5.0
    return float(min(5.0, max(0.2, 0.9 * norm ** (-1.0 / (order + 1)))))


def rk45_step(
    f: Deriv,
    t: float,
    y: FloatArray,
    dt: float,
    *,
    rtol: float = 1e-6,
    atol: float = 1e-9,
    max_rejects: int = 60,
) -> tuple[FloatArray, float, float]:
    """One accepted adaptive Dormand–Prince step of ``y' = f(t, y)``.

    Parameters
    ----------
    f : derivative ``f(t, y)``.
    t, dt : time and trial step.
    y : state, any shape.
    rtol, atol : relative and absolute tolerances of the local error.
    max_rejects : rejected trials allowed before giving up.

    Returns
    -------
    y_new : state after the accepted step.
    dt_taken : the step actually taken (``<= dt``).
    dt_next : suggested next step.
    """
    rtol, atol = nonneg("rtol", rtol), nonneg("atol", atol)
    if rtol == 0.0 and atol == 0.0:
        raise ValueError("rk45 needs rtol > 0 or atol > 0")
    h = _step_size(dt)
    for _ in range(max_rejects):
        y_new, err = rk_step(f, t, y, h, DOPRI5)
        assert err is not None
        norm = _error_norm(err, y, y_new, rtol, atol)
        if norm <= 1.0 and np.all(np.isfinite(y_new)):
            return y_new, h, h * _adaptive_factor(norm, 4)
        h *= _adaptive_factor(norm, 4) if math.isfinite(norm) else 0.2
        if h <= 1e-14 * max(1.0, abs(t)):
            break
    raise ValueError(f"rk45 could not meet rtol={rtol:g}, atol={atol:g} at t={t:g}: step size underflow")


class OdeMethod(str, Enum):
    """First-order ODE methods understood by :func:`solve_ode`."""

    EULER = "euler"
    MIDPOINT = "midpoint"
    RK4 = "rk4"
    RK45 = "rk45"
    IMPLICIT = "implicit"


_FIXED_TABLEAUX = {OdeMethod.EULER: EULER, OdeMethod.MIDPOINT: MIDPOINT, OdeMethod.RK4: RK4}


def _enum(kind: type[Enum], name: str, value: object) -> Any:
    try:
        return kind(value)
    except ValueError:
        names = ", ".join(m.value for m in kind)  # type: ignore[attr-defined]
        raise ValueError(f"unknown {name} {value!r}; expected one of {names}") from None


def _fixed_steps(span: float, dt: float, max_steps: int) -> tuple[int, float]:
    """Number of equal steps covering ``span`` with steps of at most ``dt``."""
    n = max(1, math.ceil(span / dt - 1e-9))
    if n > max_steps:
        raise ValueError(f"{n} steps of dt={dt:g} over {span:g} exceed max_steps={max_steps}")
    return n, span / n


def _backward_euler_step(
    f: Deriv, jac: Callable[[float, FloatArray], Any], t: float, y: FloatArray, h: float
) -> FloatArray:
    """Linearised backward Euler: ``(I - h J) dy = h f(t + h, y)``."""
    flat = y.reshape(-1)
    jmat = jac(t, y)
    lhs = sp.identity(flat.size, format="csc") - h * sp.csc_matrix(jmat)
    rhs = h * np.asarray(f(t + h, y), dtype=np.float64).reshape(-1)
    dy = spla.spsolve(lhs, rhs)
    return (flat + np.atleast_1d(dy)).reshape(y.shape)


def solve_ode(
    f: Deriv,
    y0: npt.ArrayLike,
    t1: float,
    dt: float,
    method: str | OdeMethod = "rk4",
    *,
    t0: float = 0.0,
    jac: Callable[[float, FloatArray], Any] | None = None,
    rtol: float = 1e-6,
    atol: float = 1e-9,
    max_steps: int = 10_000_000,
    on_step: Callable[[float, FloatArray], None] | None = None,
) -> FloatArray:
    """Integrate the first-order system ``y' = f(t, y)`` from ``t0`` to ``t1``.

    Parameters
    ----------
    f : derivative; ``f(t, y)`` returns an array shaped like ``y``.
    y0 : initial state, any shape.
    t1 : end time (``> t0``).
    dt : fixed step (``euler``, ``midpoint``, ``rk4``, ``implicit``: the span is split into
        ``ceil((t1 - t0) / dt)`` equal steps) or the initial trial step (``rk45``).
    method : ``euler`` | ``midpoint`` | ``rk4`` | ``rk45`` (adaptive Dormand–Prince) |
        ``implicit`` (linearised backward Euler, needs ``jac``).
    jac : ``jac(t, y)`` -> ``(y.size, y.size)`` dense or sparse Jacobian ``df/dy``.
    rtol, atol : tolerances for ``rk45``.
    max_steps : limit on the number of steps; exceeding it raises ``ValueError``.
    on_step : called as ``on_step(t, y)`` after each step.

    Returns
    -------
    y : state at ``t1``, shaped like ``y0``.
    """
    kind = _enum(OdeMethod, "ODE method", method)
    y = np.array(y0, dtype=np.float64)
    if not np.all(np.isfinite(y)):
        raise ValueError("initial state contains NaN or infinite values")
    t0, t1 = finite("t0", t0), finite("t1", t1)
    if t1 <= t0:
        raise ValueError(f"t1 must be greater than t0, got t0={t0:g}, t1={t1:g}")
    h = _step_size(dt)
    if kind is OdeMethod.RK45:
        return _solve_adaptive(f, y, t0, t1, h, rtol, atol, max_steps, on_step)
    if kind is OdeMethod.IMPLICIT and jac is None:
        raise ValueError("the implicit method needs the Jacobian jac(t, y)")
    n, h = _fixed_steps(t1 - t0, h, max_steps)
    for k in range(n):
        t = t0 + k * h
        if kind is OdeMethod.IMPLICIT:
            assert jac is not None
            y = _backward_euler_step(f, jac, t, y, h)
        else:
            y = rk_step(f, t, y, h, _FIXED_TABLEAUX[kind])[0]
        if on_step is not None:
            on_step(t0 + (k + 1) * h, y)
    return y


def _solve_adaptive(
    f: Deriv,
    y: FloatArray,
    t0: float,
    t1: float,
    h: float,
    rtol: float,
    atol: float,
    max_steps: int,
    on_step: Callable[[float, FloatArray], None] | None,
) -> FloatArray:
    t = t0
    for _ in range(max_steps):
        last = t + h >= t1
        y, taken, h = rk45_step(f, t, y, min(h, t1 - t), rtol=rtol, atol=atol)
        t = t1 if last and taken >= t1 - t else t + taken
        if on_step is not None:
            on_step(t, y)
        if t >= t1:
            return y
    raise ValueError(f"rk45 needed more than max_steps={max_steps} steps to reach t={t1:g}")


# --------------------------------------------------------------------------------------------
# second-order particle integrators
# --------------------------------------------------------------------------------------------


@runtime_checkable
class AccelInto(Protocol):
    """An acceleration field that can write into a caller-owned ``(N, 3)`` buffer."""

    def into(self, t: float, x: FloatArray, v: FloatArray, out: FloatArray) -> FloatArray: ...

    def __call__(self, t: float, x: FloatArray, v: FloatArray) -> FloatArray: ...


class Workspace:
    """Reusable scratch buffers for the particle steppers.

    Passing the same workspace to every step removes all per-step allocation.  The arrays a
    stepper returns then live in the workspace and are overwritten two steps later, so a
    caller that keeps a state longer must copy it.
    """

    def __init__(self) -> None:
        self._buffers: dict[str, FloatArray] = {}

    def get(self, name: str, like: FloatArray) -> FloatArray:
        """Buffer called ``name`` with the shape of ``like`` (contents undefined)."""
        buf = self._buffers.get(name)
        if buf is None or buf.shape != like.shape:
            buf = np.empty(like.shape, dtype=np.float64)
            self._buffers[name] = buf
        return buf

    def output(self, name: str, like: FloatArray, avoid: FloatArray) -> FloatArray:
        """One of two ping-pong buffers for ``name``, never the array ``avoid``."""
        first = self.get(name + ".0", like)
        return self.get(name + ".1", like) if first is avoid else first


def _eval_accel(accel: Accel, t: float, x: FloatArray, v: FloatArray, out: FloatArray) -> FloatArray:
    if isinstance(accel, AccelInto):
        return accel.into(t, x, v, out)
    result = np.asarray(accel(t, x, v), dtype=np.float64)
    if result.shape != x.shape:
        raise ValueError(f"acceleration has shape {result.shape}, expected {x.shape}")
    np.copyto(out, result)
    return out


def _rk_second_order(
    tableau: Tableau, accel: Accel, t: float, x: FloatArray, v: FloatArray, h: float, work: Workspace
) -> tuple[FloatArray, FloatArray]:
    """Explicit RK for ``x' = v, v' = a(t, x, v)``: the first-order method on the packed state.

    The position stage derivatives are the stage velocities, so they are not evaluated.
    """
    vels: list[FloatArray] = [v]
    accs: list[FloatArray] = []
    for i, row in enumerate(tableau.a):
        xi, vi = x, v
        if i > 0:
            xi, vi = work.get("stage.x", x), work.get(f"stage.v{i}", v)
            np.copyto(xi, x)
            np.copyto(vi, v)
            for j, aij in enumerate(row):
                if aij != 0.0:
                    _axpy(h * aij, vels[j], xi)
                    _axpy(h * aij, accs[j], vi)
            vels.append(vi)
        accs.append(_eval_accel(accel, t + tableau.c[i] * h, xi, vi, work.get(f"stage.a{i}", x)))
    x1, v1 = work.output("x", x, x), work.output("v", v, v)
    np.copyto(x1, x)
    np.copyto(v1, v)
    for bi, vel, acc in zip(tableau.b, vels, accs):
        if bi != 0.0:
            _axpy(h * bi, vel, x1)
            _axpy(h * bi, acc, v1)
    return x1, v1


def _explicit(
    tableau: Tableau, accel: Accel, t: float, x: FloatArray, v: FloatArray, dt: float, work: Workspace | None
) -> tuple[FloatArray, FloatArray]:
    x, v = _state(x, v)
    return _rk_second_order(tableau, accel, float(t), x, v, _step_size(dt), work or Workspace())


def step_euler(
    accel: Accel, t: float, x: FloatArray, v: FloatArray, dt: float, *, work: Workspace | None = None
) -> tuple[FloatArray, FloatArray]:
    """Explicit (forward) Euler step: ``x += dt v``, ``v += dt a(t, x, v)``.

    Parameters
    ----------
    accel : ``accel(t, x, v) -> a``, all ``(N, 3)``; a :class:`ForceField` avoids copies.
    t, dt : time and step.
    x, v : positions and velocities ``(N, 3)``; not modified.
    work : optional :class:`Workspace` for allocation-free stepping.

    Returns
    -------
    x1, v1 : ``(N, 3)`` state at ``t + dt``.
    """
    return _explicit(EULER, accel, t, x, v, dt, work)


def step_midpoint(
    accel: Accel, t: float, x: FloatArray, v: FloatArray, dt: float, *, work: Workspace | None = None
) -> tuple[FloatArray, FloatArray]:
    """Explicit midpoint (RK2) step; arguments and results as :func:`step_euler`."""
    return _explicit(MIDPOINT, accel, t, x, v, dt, work)


def step_rk4(
    accel: Accel, t: float, x: FloatArray, v: FloatArray, dt: float, *, work: Workspace | None = None
) -> tuple[FloatArray, FloatArray]:
    """Classical fourth-order Runge–Kutta step; arguments and results as :func:`step_euler`."""
    return _explicit(RK4, accel, t, x, v, dt, work)


def step_verlet(
    accel: Accel, t: float, x: FloatArray, v: FloatArray, dt: float, *, work: Workspace | None = None
) -> tuple[FloatArray, FloatArray]:
    """Velocity Verlet (kick–drift–kick) step; arguments and results as :func:`step_euler`.

    For velocity-dependent forces the closing kick evaluates ``a(x1, v_half)``; the opening
    kick re-evaluates ``a(x, v)`` so a collision that changed the state between steps is seen.
    """
    x, v = _state(x, v)
    h = _step_size(dt)
    work = work or Workspace()
    acc = _eval_accel(accel, t, x, v, work.get("verlet.a", x))
    vh = work.get("verlet.vh", v)
    np.copyto(vh, v)
    _axpy(0.5 * h, acc, vh)
    x1, v1 = work.output("x", x, x), work.output("v", v, v)
    np.copyto(x1, x)
    _axpy(h, vh, x1)
    acc = _eval_accel(accel, t + h, x1, vh, acc)
    np.copyto(v1, vh)
    _axpy(0.5 * h, acc, v1)
    return x1, v1


def _pack(accel: Accel) -> Deriv:
    def f(t: float, y: FloatArray) -> FloatArray:
        out = np.empty_like(y)
        out[0] = y[1]
        _eval_accel(accel, t, y[0], y[1], out[1])
        return out

    return f


def step_rk45(
    accel: Accel,
    t: float,
    x: FloatArray,
    v: FloatArray,
    dt: float,
    *,
    rtol: float = 1e-6,
    atol: float = 1e-9,
) -> tuple[FloatArray, FloatArray, float, float]:
    """Adaptive Dormand–Prince 5(4) step of the particle system.

    Parameters
    ----------
    accel : ``accel(t, x, v) -> a``.
    t, dt : time and trial step.
    x, v : ``(N, 3)`` state; not modified.
    rtol, atol : local error tolerances (Hairer's scaled RMS norm over all components).

    Returns
    -------
    x1, v1 : ``(N, 3)`` state at ``t + dt_taken``.
    dt_taken : the accepted step (``<= dt``).
    dt_next : suggested next step.
    """
    x, v = _state(x, v, check_finite=True)
    y1, taken, nxt = rk45_step(_pack(accel), float(t), np.stack([x, v]), dt, rtol=rtol, atol=atol)
    return y1[0], y1[1], taken, nxt


@dataclass(frozen=True, slots=True, eq=False)
class BlockJacobian:
    """3×3 blocks of the force Jacobians: ``dF_rows/dx_cols`` and ``dF_rows/dv_cols``.

    Attributes
    ----------
    rows, cols : ``(B,)`` int64 particle indices of each block.
    dfdx, dfdv : ``(B, 3, 3)`` blocks (force units), or ``None`` when zero.
    """

    rows: IntArray
    cols: IntArray
    dfdx: FloatArray | None
    dfdv: FloatArray | None


def assemble_implicit(blocks: Sequence[BlockJacobian], masses: FloatArray, h: float) -> sp.bsr_matrix:
    """Baraff–Witkin system matrix ``M - h dF/dv - h² dF/dx`` as ``(3N, 3N)`` BSR (3×3 blocks).

    Blocks at the same (row, col) are summed: they are sorted by one key and reduced, so the
    matrix is built without a COO round trip over nine scalar entries per block.

    Parameters
    ----------
    blocks : Jacobian blocks of all forces.
    masses : ``(N,)`` particle masses.
    h : time step.
    """
    n = masses.size
    diag = np.arange(n, dtype=np.int64)
    rows = [diag] + [blk.rows for blk in blocks]
    cols = [diag] + [blk.cols for blk in blocks]
    vals = [masses[:, None, None] * np.eye(3)[None]]
    for blk in blocks:
        val = np.zeros((blk.rows.size, 3, 3))
        if blk.dfdv is not None:
            val -= h * blk.dfdv
        if blk.dfdx is not None:
            val -= h * h * blk.dfdx
        vals.append(val)
    r, c = np.concatenate(rows), np.concatenate(cols)
    key = r * n + c
    order = np.argsort(key, kind="stable")
    key = key[order]
    first = np.flatnonzero(np.concatenate([[True], key[1:] != key[:-1]]))
    data = np.add.reduceat(np.concatenate(vals)[order], first, axis=0)
    ukey = key[first]
    indptr = np.searchsorted(ukey // n, np.arange(n + 1), side="left")
    return sp.bsr_matrix((data, ukey % n, indptr), shape=(3 * n, 3 * n))


def block_matvec(blocks: Sequence[BlockJacobian], which: str, vec: FloatArray) -> FloatArray:
    """``(dF/dx) vec`` (``which='dfdx'``) or ``(dF/dv) vec`` from blocks; vec and result ``(N, 3)``."""
    out = np.zeros_like(vec)
    n = vec.shape[0]
    for blk in blocks:
        mat = blk.dfdx if which == "dfdx" else blk.dfdv
        if mat is None or blk.rows.size == 0:
            continue
        contrib = np.einsum("bij,bj->bi", mat, vec[blk.cols])
        for c in range(3):
            out[:, c] += np.bincount(blk.rows, weights=contrib[:, c], minlength=n)
    return out


@dataclass(frozen=True, slots=True)
class SolveInfo:
    """How a linear solve went: CG iterations, whether it fell back to a direct solve."""

    iterations: int
    fallback: bool


def solve_spd(
    a: sp.spmatrix,
    b: FloatArray,
    *,
    x0: FloatArray | None = None,
    rtol: float = 1e-8,
    maxiter: int | None = None,
    preconditioner: spla.LinearOperator | sp.spmatrix | None = None,
) -> tuple[FloatArray, SolveInfo]:
    """Solve ``a x = b`` by preconditioned CG, falling back to ``spsolve`` if CG fails.

    Parameters
    ----------
    a : ``(n, n)`` sparse, symmetric and (normally) positive definite.
    b : ``(n,)`` right-hand side.
    x0 : ``(n,)`` warm start.
    rtol : relative residual tolerance.
    maxiter : CG iteration cap (default ``200 + 10 sqrt(n)``, at most ``max(200, n)``).
    preconditioner : approximation of ``a⁻¹``; Jacobi (inverse diagonal) by default.

    Returns
    -------
    x : ``(n,)`` solution.
    info : iterations and whether the direct fallback was used.
    """
    if preconditioner is None:
        diag = a.diagonal()
        safe = np.where(np.abs(diag) > _TINY, diag, 1.0)
        preconditioner = sp.diags(1.0 / safe)
    count = [0]

    def tick(_: FloatArray) -> None:
        count[0] += 1

    cap = maxiter if maxiter is not None else max(200, min(b.size, 10 * int(math.sqrt(b.size)) + 200))
    sol, status = spla.cg(a, b, x0=x0, rtol=rtol, atol=0.0, maxiter=cap, M=preconditioner, callback=tick)
    if status == 0 and np.all(np.isfinite(sol)):
        return sol, SolveInfo(count[0], False)
    direct = np.atleast_1d(spla.spsolve(sp.csc_matrix(a), b))
    if not np.all(np.isfinite(direct)):
        raise ValueError("implicit step: the linear system is singular (check masses and stiffness)")
    return direct, SolveInfo(count[0], True)


def step_implicit(
    field: ForceField,
    t: float,
    x: FloatArray,
    v: FloatArray,
    dt: float,
    *,
    rtol: float = 1e-10,
    dv_guess: FloatArray | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Linearised backward Euler (Baraff & Witkin 1998).

    Solves ``(M - h dF/dv - h² dF/dx) dv = h (F + h dF/dx v)`` with CG, then
    ``v1 = v + dv`` and ``x1 = x + h v1``.  Forces without a Jacobian (turbulence, vortex,
    n-body) enter only through ``F``, i.e. explicitly.

    Parameters
    ----------
    field : the forces and masses (a :class:`ForceField`, which knows the Jacobians).
    t, dt : time and step.
    x, v : ``(N, 3)`` state; not modified.
    rtol : CG relative tolerance.
    dv_guess : ``(N, 3)`` warm start for ``dv``.

    Returns
    -------
    x1, v1 : ``(N, 3)`` state at ``t + dt``.
    """
    if not isinstance(field, ForceField):
        raise ValueError(
            "the implicit integrator needs a ForceField (forces with Jacobians), not a bare function"
        )
    x, v = _state(x, v, check_finite=True)
    h = _step_size(dt)
    blocks = field.jacobian_blocks(t, x, v)
    a = assemble_implicit(blocks, field.masses, h)
    rhs = h * (field.force(t, x, v) + h * block_matvec(blocks, "dfdx", v))
    guess = None if dv_guess is None else np.asarray(dv_guess, dtype=np.float64).reshape(-1)
    dv, _ = solve_spd(a, rhs.reshape(-1), x0=guess, rtol=rtol)
    v1 = v + dv.reshape(v.shape)
    return x + h * v1, v1


class Integrator(str, Enum):
    """Particle integrators of the language."""

    EULER = "euler"
    MIDPOINT = "midpoint"
    RK4 = "rk4"
    RK45 = "rk45"
    VERLET = "verlet"
    IMPLICIT = "implicit"


_STEPPERS = {
    Integrator.EULER: step_euler,
    Integrator.MIDPOINT: step_midpoint,
    Integrator.RK4: step_rk4,
    Integrator.VERLET: step_verlet,
}


def advance(
    integrator: Integrator,
    accel: Accel,
    t: float,
    x: FloatArray,
    v: FloatArray,
    dt: float,
    *,
    work: Workspace | None = None,
    rtol: float = 1e-6,
    atol: float = 1e-9,
    max_substeps: int = 100_000,
) -> tuple[FloatArray, FloatArray]:
    """Advance ``(x, v)`` by exactly ``dt`` with any integrator (rk45 takes adaptive sub-steps)."""
    if integrator is Integrator.IMPLICIT:
        if not isinstance(accel, ForceField):
            raise ValueError("the implicit integrator needs a ForceField (forces with Jacobians)")
        return step_implicit(accel, t, x, v, dt)
    if integrator is not Integrator.RK45:
        return _STEPPERS[integrator](accel, t, x, v, dt, work=work)
    done, h = 0.0, dt
    for _ in range(max_substeps):
        x, v, taken, h = step_rk45(accel, t + done, x, v, min(h, dt - done), rtol=rtol, atol=atol)
        done += taken
        if done >= dt * (1.0 - 1e-12):
            return x, v
    raise ValueError(f"rk45 needed more than {max_substeps} sub-steps for one step of dt={dt:g}")


def integrate(
    state: tuple[npt.ArrayLike, npt.ArrayLike],
    accel: Accel,
    integrator: str | Integrator,
    dt: float,
    duration: float,
    on_step: StepCallback | None = None,
    *,
    t0: float = 0.0,
    rtol: float = 1e-6,
    atol: float = 1e-9,
    max_steps: int = 10_000_000,
) -> tuple[FloatArray, FloatArray]:
    """Integrate particles from ``t0`` to ``t0 + duration`` in equal steps of at most ``dt``.

    Parameters
    ----------
    state : ``(x, v)``, each ``(N, 3)``.
    accel : ``accel(t, x, v) -> a``; must be a :class:`ForceField` for ``implicit``.
    integrator : ``euler`` | ``midpoint`` | ``rk4`` | ``rk45`` | ``verlet`` | ``implicit``.
    dt : step (for ``rk45``: the frame step, subdivided adaptively to meet rtol/atol).
    duration : total time (``> 0``).
    on_step : ``on_step(t, x, v)`` after every step (buffers are reused: copy to keep).
    max_steps : limit on the number of steps.

    Returns
    -------
    x, v : ``(N, 3)`` state at ``t0 + duration`` (fresh arrays).
    """
    kind = _enum(Integrator, "integrator", integrator)
    if kind is Integrator.IMPLICIT and not isinstance(accel, ForceField):
        raise ValueError(
            "the implicit integrator needs a ForceField (forces with Jacobians), not a bare function"
        )
    x, v = _state(*state, check_finite=True)
    n, h = _fixed_steps(positive("duration", duration), _step_size(dt), max_steps)
    work = Workspace()
    for k in range(n):
        t = t0 + k * h
        x, v = advance(kind, accel, t, x, v, h, work=work, rtol=rtol, atol=atol)
        if on_step is not None:
            on_step(t + h, x, v)
    return x.copy(), v.copy()


# --------------------------------------------------------------------------------------------
# forces
# --------------------------------------------------------------------------------------------


class Force(Protocol):
    """A force on particles.

    ``accumulate`` adds the acceleration ``F / m`` to ``out``; ``jacobian`` returns the
    force Jacobian blocks for the implicit integrator (empty when the force is explicit-only).
    """

    def accumulate(
        self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray, inv_mass: FloatArray, out: FloatArray
    ) -> None: ...

    def jacobian(self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray) -> list[BlockJacobian]: ...


def _diag_blocks(n: int, value: FloatArray) -> BlockJacobian:
    """Blocks ``value[i] * I`` on the diagonal; value ``(N,)``."""
    idx = np.arange(n, dtype=np.int64)
    return BlockJacobian(idx, idx, None, value[:, None, None] * np.eye(3)[None])


@dataclass(frozen=True, slots=True)
class Gravity:
    """Uniform gravitational acceleration ``g`` (``F = m g``)."""

    g: tuple[float, float, float] = (0.0, -9.81, 0.0)

    def __post_init__(self) -> None:
        vec3("gravity", self.g)

    def affine(self, inv_mass: FloatArray | float) -> tuple[FloatArray, FloatArray | float]:
        """Acceleration ``c0 + c1 v``: here ``(g, 0)``."""
        return np.asarray(self.g, dtype=np.float64), 0.0

    def accumulate(
        self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray, inv_mass: FloatArray, out: FloatArray
    ) -> None:
        out += np.asarray(self.g)

    def jacobian(self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray) -> list[BlockJacobian]:
        return []


@dataclass(frozen=True, slots=True)
class Drag:
    """Linear drag ``F = -k v``."""

    k: float

    def __post_init__(self) -> None:
        nonneg("drag coefficient", self.k)

    def affine(self, inv_mass: FloatArray | float) -> tuple[FloatArray, FloatArray | float]:
        return np.zeros(3), -self.k * inv_mass

    def accumulate(
        self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray, inv_mass: FloatArray, out: FloatArray
    ) -> None:
        out -= (self.k * inv_mass)[:, None] * v

    def jacobian(self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray) -> list[BlockJacobian]:
        return [_diag_blocks(x.shape[0], np.full(x.shape[0], -self.k))]


@dataclass(frozen=True, slots=True)
class Wind:
    """Drag toward a wind velocity: ``F = k (w - v)``."""

    velocity: tuple[float, float, float]
    k: float

    def __post_init__(self) -> None:
        vec3("wind velocity", self.velocity)
        nonneg("wind coefficient", self.k)

    def affine(self, inv_mass: FloatArray | float) -> tuple[FloatArray, FloatArray | float]:
        w = np.asarray(self.velocity, dtype=np.float64)
        if np.ndim(inv_mass) == 0:
            return self.k * float(inv_mass) * w, -self.k * float(inv_mass)
        inv = np.asarray(inv_mass)
        return self.k * inv * w, -self.k * inv

    def accumulate(
        self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray, inv_mass: FloatArray, out: FloatArray
    ) -> None:
        out += (self.k * inv_mass)[:, None] * (np.asarray(self.velocity) - v)

    def jacobian(self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray) -> list[BlockJacobian]:
        return [_diag_blocks(x.shape[0], np.full(x.shape[0], -self.k))]


@dataclass(frozen=True, slots=True, eq=False)
class Turbulence:
    """Divergence-free random acceleration field (curl noise), built by :func:`turbulence`.

    The vector potential is ``psi(x) = sum_m A_m sin(k_m . x / scale + phi_m + omega_m t)``;
    its analytic curl is ``u(x) = sum_m cos(theta_m) B_m`` with ``B_m = k_m × A_m / scale``,
    which is exactly divergence-free because ``B_m ⊥ k_m``.  ``strength`` is the RMS
    acceleration over space.

    Attributes
    ----------
    strength : RMS acceleration.
    scale : length scale of the eddies.
    wavevectors : ``(M, 3)`` dimensionless wave vectors ``k_m``.
    amplitudes : ``(M, 3)`` curl amplitudes ``B_m`` (already normalised).
    phases, frequencies : ``(M,)`` phase offsets and angular frequencies (time evolution).
    """

    strength: float
    scale: float
    wavevectors: FloatArray
    amplitudes: FloatArray
    phases: FloatArray
    frequencies: FloatArray

    def field(self, t: float, x: FloatArray) -> FloatArray:
        """Acceleration ``(N, 3)`` at positions ``x`` ``(N, 3)``."""
        theta = x @ (self.wavevectors.T / self.scale) + (self.phases + self.frequencies * t)
        return np.cos(theta) @ self.amplitudes

    def accumulate(
        self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray, inv_mass: FloatArray, out: FloatArray
    ) -> None:
        out += self.field(t, x)

    def jacobian(self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray) -> list[BlockJacobian]:
        return []


def turbulence(
    strength: float, scale: float, rng: np.random.Generator, *, modes: int = 16, speed: float = 0.0
) -> Turbulence:
    """Random curl-noise field with ``modes`` Fourier modes.

    Parameters
    ----------
    strength : RMS acceleration of the field.
    scale : eddy length scale (wave numbers ``2π/scale`` × U(0.5, 1.5)).
    rng : source of the random directions, amplitudes and phases.
    modes : number of Fourier modes (1..256).
    speed : how fast the field evolves (angular frequencies ~ ``speed · 2π/scale``).
    """
    strength, scale = nonneg("turbulence strength", strength), positive("turbulence scale", scale)
    speed = nonneg("turbulence speed", speed)
    if not 1 <= int(modes) <= 256:
        raise ValueError(f"turbulence modes must be in 1..256, got {modes}")
    m = int(modes)
    dirs = rng.normal(size=(m, 3))
    dirs /= np.maximum(np.linalg.norm(dirs, axis=1, keepdims=True), _TINY)
    kvec = dirs * (2.0 * math.pi * rng.uniform(0.5, 1.5, size=(m, 1)))
    amps = np.cross(kvec, rng.normal(size=(m, 3)))
    rms = math.sqrt(0.5 * float(np.sum(amps * amps)))
    amps *= strength / rms if rms > 0.0 else 0.0
    phases = rng.uniform(0.0, 2.0 * math.pi, size=m)
    freqs = speed * np.linalg.norm(kvec, axis=1) * rng.uniform(-1.0, 1.0, size=m)
    return Turbulence(strength, scale, kvec, amps, phases, freqs)


@dataclass(frozen=True, slots=True)
class Vortex:
    """Swirl around an axis through ``center``: tangential acceleration with a smooth core.

    ``a = strength · 2 R (axis × rho) / (|rho|² + R²)`` where ``rho`` is the offset from the
    axis: linear inside the core, peak ``strength`` at ``|rho| = R``, falling as ``1/|rho|``
    outside (a Rankine-like vortex).  Explicit only (its Jacobian is not symmetric).
    """

    center: tuple[float, float, float]
    axis: tuple[float, float, float]
    strength: float
    radius: float = 1.0

    def __post_init__(self) -> None:
        vec3("vortex center", self.center)
        unit3("vortex axis", self.axis)
        finite("vortex strength", self.strength)
        positive("vortex radius", self.radius)

    def accumulate(
        self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray, inv_mass: FloatArray, out: FloatArray
    ) -> None:
        axis = unit3("vortex axis", self.axis)
        rel = x - np.asarray(self.center)
        rho = rel - np.outer(rel @ axis, axis)
        r2 = np.einsum("ij,ij->i", rho, rho)
        gain = 2.0 * self.strength * self.radius / (r2 + self.radius**2)
        out += gain[:, None] * np.cross(axis, rho)

    def jacobian(self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray) -> list[BlockJacobian]:
        return []


@dataclass(frozen=True, slots=True)
class Attractor:
    """Point attractor (``strength < 0`` repels): ``a = s (p - x) / (|p - x|² + eps²)^{3/2}``."""

    point: tuple[float, float, float]
    strength: float
    softening: float = 0.0

    def __post_init__(self) -> None:
        vec3("attractor point", self.point)
        finite("attractor strength", self.strength)
        nonneg("attractor softening", self.softening)

    def _geometry(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        d = np.asarray(self.point) - x
        q = np.einsum("ij,ij->i", d, d) + self.softening**2
        return d, np.maximum(q, _TINY)

    def accumulate(
        self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray, inv_mass: FloatArray, out: FloatArray
    ) -> None:
        d, q = self._geometry(x)
        out += (self.strength * q**-1.5)[:, None] * d

    def jacobian(self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray) -> list[BlockJacobian]:
        d, q = self._geometry(x)
        outer = np.einsum("bi,bj->bij", d, d)
        da = self.strength * (
            3.0 * outer * (q**-2.5)[:, None, None] - np.eye(3)[None] * (q**-1.5)[:, None, None]
        )
        idx = np.arange(x.shape[0], dtype=np.int64)
        return [BlockJacobian(idx, idx, mass[:, None, None] * da, None)]


@dataclass(frozen=True, slots=True, eq=False)
class Springs:
    """Hooke springs between particle pairs, with damping along the spring.

    ``F_i = (k (l - L) + c (v_j - v_i) · d̂) d̂`` with ``d = x_j - x_i``, ``F_j = -F_i``.

    Attributes
    ----------
    pairs : ``(S, 2)`` int64 particle indices (or ids inside :func:`simulate`).
    stiffness, rest, damping : ``(S,)`` arrays (scalars are broadcast by :func:`springs`).
    """

    pairs: IntArray
    stiffness: FloatArray
    rest: FloatArray
    damping: FloatArray

    def _geometry(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        d = x[self.pairs[:, 1]] - x[self.pairs[:, 0]]
        length = np.sqrt(np.einsum("ij,ij->i", d, d))
        unit = d / np.where(length > _TINY, length, 1.0)[:, None]
        return unit, length

    def forces(self, x: FloatArray, v: FloatArray) -> FloatArray:
        """Force on the first particle of each pair, ``(S, 3)``."""
        unit, length = self._geometry(x)
        rel = v[self.pairs[:, 1]] - v[self.pairs[:, 0]]
        mag = self.stiffness * (length - self.rest) + self.damping * np.einsum("ij,ij->i", rel, unit)
        return mag[:, None] * unit

    def accumulate(
        self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray, inv_mass: FloatArray, out: FloatArray
    ) -> None:
        if self.pairs.shape[0] == 0:
            return
        f = self.forces(x, v)
        n = x.shape[0]
        for c in range(3):
            net = np.bincount(self.pairs[:, 0], f[:, c], n) - np.bincount(self.pairs[:, 1], f[:, c], n)
            out[:, c] += net * inv_mass

    def jacobian(self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray) -> list[BlockJacobian]:
        if self.pairs.shape[0] == 0:
            return []
        kx, kv = spring_blocks(*self._geometry(x), self.stiffness, self.rest, self.damping)
        i, j = self.pairs[:, 0], self.pairs[:, 1]
        rows, cols = np.concatenate([i, i, j, j]), np.concatenate([i, j, i, j])
        sign = np.array([-1.0, 1.0, 1.0, -1.0])[:, None, None, None]
        dfdx = (sign * kx[None]).reshape(-1, 3, 3)
        dfdv = (sign * kv[None]).reshape(-1, 3, 3)
        return [BlockJacobian(rows, cols, dfdx, dfdv)]

    def for_ids(self, ids: IntArray) -> Springs:
        """Springs between alive particles with the given sorted ids, re-indexed to rows."""
        if ids.size == 0:
            keep = np.zeros(self.pairs.shape[0], dtype=bool)
            return Springs(self.pairs[keep], self.stiffness[keep], self.rest[keep], self.damping[keep])
        pos = np.searchsorted(ids, self.pairs).clip(0, ids.size - 1)
        keep = np.all(ids[pos] == self.pairs, axis=1)
        return Springs(pos[keep], self.stiffness[keep], self.rest[keep], self.damping[keep])


def spring_blocks(
    unit: FloatArray, length: FloatArray, stiffness: FloatArray, rest: FloatArray, damping: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Per-spring stiffness and damping blocks ``K`` and ``D``, each ``(S, 3, 3)``.

    ``dF_i/dx_j = K`` with ``K = k [d̂d̂ᵀ + max(0, 1 - L/l) (I - d̂d̂ᵀ)]`` (the transverse term
    is clamped at zero for compressed springs, as Choi & Ko 2002, so the implicit matrix stays
    positive definite) and ``dF_i/dv_j = D = c d̂d̂ᵀ``; the ``i, i`` blocks are ``-K`` and ``-D``.
    """
    outer = np.einsum("si,sj->sij", unit, unit)
    transverse = np.maximum(0.0, 1.0 - rest / np.where(length > _TINY, length, np.inf))
    kx = stiffness[:, None, None] * (outer + transverse[:, None, None] * (np.eye(3)[None] - outer))
    kv = damping[:, None, None] * outer
    return kx, kv


def springs(
    pairs: npt.ArrayLike, stiffness: npt.ArrayLike, rest: npt.ArrayLike, damping: npt.ArrayLike = 0.0
) -> Springs:
    """Validated :class:`Springs`; scalars are broadcast to one value per spring.

    Parameters
    ----------
    pairs : ``(S, 2)`` particle indices, no self-pairs.
    stiffness, rest, damping : ``(S,)`` or scalars; stiffness and damping ``>= 0``, rest ``>= 0``.
    """
    p = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    if np.any(p < 0) or np.any(p[:, 0] == p[:, 1]):
        raise ValueError("spring pairs must be non-negative indices of two different particles")
    n = p.shape[0]
    arrays = []
    for name, value in (("stiffness", stiffness), ("rest length", rest), ("damping", damping)):
        arr = np.broadcast_to(np.asarray(value, dtype=np.float64), (n,)).copy()
        if not np.all(np.isfinite(arr)) or np.any(arr < 0):
            raise ValueError(f"spring {name} must be finite and >= 0")
        arrays.append(arr)
    return Springs(p, arrays[0], arrays[1], arrays[2])


@dataclass(frozen=True, slots=True)
class PairRepulsion:
    """A spatially local pair force: particles closer than ``radius`` push apart.

    Each close pair acts as a compressed spring of rest length ``radius``:
    ``F_i = -(k (R - l) - c (v_j - v_i) · d̂) d̂`` for ``l < R``, zero beyond, with the pairs found
    on a uniform grid (:func:`neighbour_pairs`) at every evaluation.  The force is continuous at
    ``l = R`` and conserves momentum.
    """

    radius: float
    strength: float
    damping: float = 0.0
    max_pairs: int = 50_000_000

    def __post_init__(self) -> None:
        positive("repel radius", self.radius)
        nonneg("repel strength", self.strength)
        nonneg("repel damping", self.damping)

    def _springs(self, x: FloatArray) -> Springs:
        if not np.all(np.isfinite(x)):
            raise ValueError("the simulation diverged (use a smaller dt or the implicit "
                             "integrator)")
        pairs = neighbour_pairs(x, self.radius, max_pairs=self.max_pairs)
        n = pairs.shape[0]
        return Springs(pairs, np.full(n, self.strength), np.full(n, self.radius),
                       np.full(n, self.damping))

    def accumulate(
        self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray, inv_mass: FloatArray, out: FloatArray
    ) -> None:
        self._springs(x).accumulate(t, x, v, mass, inv_mass, out)

    def jacobian(self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray) -> list[BlockJacobian]:
        return self._springs(x).jacobian(t, x, v, mass)


@dataclass(frozen=True, slots=True)
class NBodyGravity:
    """Mutual gravity of all pairs: ``F_i = sum_j G m_i m_j (x_j - x_i) / (r² + eps²)^{3/2}``.

    O(N²) work, evaluated in row blocks of bounded memory; refuses more than ``max_bodies``.
    Explicit only.
    """

    G: float = 1.0
    softening: float = 0.0
    max_bodies: int = 5000

    def __post_init__(self) -> None:
        finite("G", self.G)
        nonneg("n-body softening", self.softening)

    def accumulate(
        self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray, inv_mass: FloatArray, out: FloatArray
    ) -> None:
        n = x.shape[0]
        if n > self.max_bodies:
            raise ValueError(
                f"n-body gravity on {n} particles exceeds max_bodies={self.max_bodies} (O(N²) cost)"
            )
        block = max(1, 2_000_000 // max(n, 1))
        eps2 = self.softening**2
        for start in range(0, n, block):
            d = x[None, :, :] - x[start : start + block, None, :]
            r2 = np.einsum("bjk,bjk->bj", d, d) + eps2
            inv_r3 = np.zeros_like(r2)
            np.power(r2, -1.5, out=inv_r3, where=r2 > 0.0)
            out[start : start + block] += self.G * np.einsum("bj,bjk->bk", inv_r3 * mass[None, :], d)

    def potential_energy(self, x: FloatArray, mass: FloatArray) -> float:
        """Total potential energy ``-sum_{i<j} G m_i m_j / sqrt(r² + eps²)``."""
        i, j = np.triu_indices(x.shape[0], 1)
        r = np.sqrt(np.sum((x[i] - x[j]) ** 2, axis=1) + self.softening**2)
        return float(-self.G * np.sum(mass[i] * mass[j] / r))

    def jacobian(self, t: float, x: FloatArray, v: FloatArray, mass: FloatArray) -> list[BlockJacobian]:
        return []


_ROW_TILE = 1024


def _add_rows(out: FloatArray, row: FloatArray) -> None:
    """``out += row`` for ``(N, 3)`` out and a ``(3,)`` row, with long inner loops.

    Broadcasting a 3-vector makes numpy run an inner loop of length 3; adding a tiled row to
    the flat array in blocks of ``3 · _ROW_TILE`` is several times faster for large N.
    """
    flat = out.reshape(-1) if out.flags.c_contiguous else None
    if flat is None or out.shape[0] < 4 * _ROW_TILE:
        out += row
        return
    width = 3 * _ROW_TILE
    bulk = (flat.size // width) * width
    tile = np.tile(row, _ROW_TILE)
    flat[:bulk].reshape(-1, width).__iadd__(tile)
    flat[bulk:] += tile[: flat.size - bulk]


class ForceField:
    """The total acceleration of a set of forces on particles of given masses.

    Affine forces (gravity, drag, wind) are folded into one ``c0 + c1 v`` evaluation, so the
    common case costs two array passes.  Callable as ``accel(t, x, v)``; :meth:`into` writes
    into a buffer.

    Parameters
    ----------
    forces : the forces.
    masses : ``(N,)`` positive masses.
    fixed : ``(N,)`` bool, pinned particles: their acceleration is zero and the Jacobian blocks
        that touch them are dropped, so an implicit step leaves them exactly at rest.
    """

    def __init__(
        self, forces: Sequence[Force], masses: npt.ArrayLike, fixed: BoolArray | None = None
    ) -> None:
        m = np.asarray(masses, dtype=np.float64).reshape(-1)
        if not np.all(np.isfinite(m)) or np.any(m <= 0.0):
            raise ValueError("particle masses must be finite and > 0")
        if fixed is not None and fixed.shape != m.shape:
            raise ValueError(f"{fixed.size} pin flags for {m.size} particles")
        if fixed is not None and not np.any(fixed):
            fixed = None
        self.fixed: BoolArray | None = fixed
        self.masses: FloatArray = m
        self.inv_mass: FloatArray = 1.0 / m
        self.forces: tuple[Force, ...] = tuple(forces)
        uniform = m.size > 0 and bool(np.all(m == m[0]))
        inv: FloatArray | float = float(self.inv_mass[0]) if uniform else self.inv_mass[:, None]
        c0: FloatArray = np.zeros(3)
        c1: FloatArray | float = 0.0
        self._others: list[Force] = []
        for f in self.forces:
            affine = getattr(f, "affine", None)
            if affine is None:
                self._others.append(f)
                continue
            a0, a1 = affine(inv)
            c0, c1 = c0 + a0, c1 + a1
        self._c0, self._c1 = c0, c1

    def into(self, t: float, x: FloatArray, v: FloatArray, out: FloatArray) -> FloatArray:
        """Write the accelerations ``(N, 3)`` for state ``x, v`` into ``out`` and return it."""
        if x.shape[0] != self.masses.size:
            raise ValueError(f"{x.shape[0]} particles but {self.masses.size} masses")
        if np.ndim(self._c1) == 0 and float(self._c1) == 0.0:
            out[...] = self._c0
        else:
            np.multiply(v, self._c1, out=out)
            if self._c0.ndim == 2:
                out += self._c0
            elif np.any(self._c0 != 0.0):
                _add_rows(out, self._c0)
        for f in self._others:
            f.accumulate(t, x, v, self.masses, self.inv_mass, out)
        if self.fixed is not None:
            out[self.fixed] = 0.0
        return out

    def __call__(self, t: float, x: FloatArray, v: FloatArray) -> FloatArray:
        return self.into(t, x, v, np.empty_like(x))

    def force(self, t: float, x: FloatArray, v: FloatArray) -> FloatArray:
        """Total forces ``m a``, ``(N, 3)``."""
        return self.masses[:, None] * self(t, x, v)

    def jacobian_blocks(self, t: float, x: FloatArray, v: FloatArray) -> list[BlockJacobian]:
        """Force Jacobian blocks of every force that has them."""
        blocks: list[BlockJacobian] = []
        for f in self.forces:
            blocks.extend(f.jacobian(t, x, v, self.masses))
        if self.fixed is None:
            return blocks
        free = []
        for b in blocks:
            keep = ~(self.fixed[b.rows] | self.fixed[b.cols])
            free.append(BlockJacobian(b.rows[keep], b.cols[keep],
                                      None if b.dfdx is None else b.dfdx[keep],
                                      None if b.dfdv is None else b.dfdv[keep]))
        return free


# --------------------------------------------------------------------------------------------
# emitters
# --------------------------------------------------------------------------------------------


class EmitterShape(str, Enum):
    """Shapes particles are emitted from."""

    POINT = "point"
    SPHERE = "sphere"
    BOX = "box"
    DISC = "disc"
    MESH = "mesh"


def _count(n: int) -> int:
    if int(n) != n or n < 0:
        raise ValueError(f"particle count must be a non-negative integer, got {n!r}")
    return int(n)


def sample_sphere_directions(n: int, rng: np.random.Generator) -> FloatArray:
    """``(n, 3)`` unit vectors uniform on the sphere."""
    z = rng.uniform(-1.0, 1.0, size=n)
    phi = rng.uniform(0.0, 2.0 * math.pi, size=n)
    s = np.sqrt(1.0 - z * z)
    return np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=1)


def sample_cone(axis: Vec3, half_angle_deg: float, n: int, rng: np.random.Generator) -> FloatArray:
    """``(n, 3)`` unit vectors uniform on the spherical cap of ``half_angle_deg`` around ``axis``.

    ``cos θ`` is uniform in ``[cos α, 1]`` (equal solid angle), the azimuth uniform in ``[0, 2π)``.
    """
    ax = unit3("cone axis", axis)
    alpha = finite("cone angle", half_angle_deg)
    if not 0.0 <= alpha <= 180.0:
        raise ValueError(f"cone half-angle must be in [0, 180] degrees, got {half_angle_deg!r}")
    n = _count(n)
    cos_t = rng.uniform(math.cos(math.radians(alpha)), 1.0, size=n)
    phi = rng.uniform(0.0, 2.0 * math.pi, size=n)
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t * cos_t))
    e1, e2 = _orthonormal_basis(ax)
    return (sin_t * np.cos(phi))[:, None] * e1 + (sin_t * np.sin(phi))[:, None] * e2 + cos_t[:, None] * ax


def _mesh_arrays(vertices: npt.ArrayLike | None, faces: npt.ArrayLike | None) -> tuple[FloatArray, IntArray]:
    if vertices is None or faces is None:
        raise ValueError("mesh emitter needs vertices (V, 3) and faces (F, 3)")
    verts = points3("mesh vertices", vertices)
    tris = np.asarray(faces, dtype=np.int64)
    if tris.ndim != 2 or tris.shape[1] != 3 or tris.shape[0] == 0:
        raise ValueError(f"mesh faces must have shape (F, 3) with F > 0, got {tris.shape}")
    if tris.min() < 0 or tris.max() >= verts.shape[0]:
        raise ValueError("mesh faces index vertices that do not exist")
    return verts, tris


def sample_mesh_surface(
    vertices: npt.ArrayLike, faces: npt.ArrayLike, n: int, rng: np.random.Generator
) -> tuple[FloatArray, FloatArray]:
    """Area-weighted uniform points on a triangle mesh.

    Returns
    -------
    points : ``(n, 3)``.
    normals : ``(n, 3)`` unit normals of the chosen faces (right-hand rule on the winding).
    """
    verts, tris = _mesh_arrays(vertices, faces)
    a, b, c = verts[tris[:, 0]], verts[tris[:, 1]], verts[tris[:, 2]]
    cross = np.cross(b - a, c - a)
    area = np.linalg.norm(cross, axis=1)
    total = float(area.sum())
    if total <= 0.0:
        raise ValueError("mesh emitter has zero surface area")
    face = rng.choice(tris.shape[0], size=_count(n), p=area / total)
    r1 = np.sqrt(rng.uniform(size=face.size))
    r2 = rng.uniform(size=face.size)
    w = np.stack([1.0 - r1, r1 * (1.0 - r2), r1 * r2], axis=1)
    pts = w[:, :1] * a[face] + w[:, 1:2] * b[face] + w[:, 2:] * c[face]
    normals = cross[face] / np.maximum(area[face], _TINY)[:, None]
    return pts, normals


def _emit_positions(
    kind: EmitterShape, n: int, rng: np.random.Generator, p: dict[str, Any]
) -> tuple[FloatArray, FloatArray]:
    """Positions and natural directions (the shape's outward normal or random) for ``n`` particles."""
    center = vec3("center", p["center"])
    if kind is EmitterShape.POINT:
        return np.repeat(center[None], n, axis=0), sample_sphere_directions(n, rng)
    if kind is EmitterShape.SPHERE:
        radius = positive("radius", p["radius"])
        dirs = sample_sphere_directions(n, rng)
        r = np.full(n, radius) if p["surface"] else radius * np.cbrt(rng.uniform(size=n))
        return center + r[:, None] * dirs, dirs
    if kind is EmitterShape.BOX:
        size = vec3("size", np.broadcast_to(np.asarray(p["size"], dtype=np.float64), (3,)))
        if np.any(size < 0):
            raise ValueError(f"box size must be >= 0, got {p['size']!r}")
        return center + (rng.uniform(size=(n, 3)) - 0.5) * size, sample_sphere_directions(n, rng)
    if kind is EmitterShape.DISC:
        radius = nonneg("radius", p["radius"])
        normal = unit3("normal", p["normal"])
        e1, e2 = _orthonormal_basis(normal)
        r = radius * np.sqrt(rng.uniform(size=n))
        phi = rng.uniform(0.0, 2.0 * math.pi, size=n)
        pts = center + (r * np.cos(phi))[:, None] * e1 + (r * np.sin(phi))[:, None] * e2
        return pts, np.repeat(normal[None], n, axis=0)
    return sample_mesh_surface(p["vertices"], p["faces"], n, rng)


def emit(
    shape: str | EmitterShape,
    n: int,
    rng: np.random.Generator,
    *,
    center: Vec3 = (0.0, 0.0, 0.0),
    radius: float = 1.0,
    surface: bool = False,
    size: Vec3 | float = (1.0, 1.0, 1.0),
    normal: Vec3 = (0.0, 1.0, 0.0),
    vertices: npt.ArrayLike | None = None,
    faces: npt.ArrayLike | None = None,
    speed: float | npt.ArrayLike = 0.0,
    cone_axis: Vec3 | None = None,
    cone_angle_deg: float = 0.0,
    velocity: Vec3 = (0.0, 0.0, 0.0),
) -> tuple[FloatArray, FloatArray]:
    """Emit ``n`` particles from a shape.

    Parameters
    ----------
    shape : ``point`` (center) | ``sphere`` (center, radius, surface) | ``box`` (center, size) |
        ``disc`` (center, radius, normal) | ``mesh`` (vertices ``(V, 3)``, faces ``(F, 3)``,
        area-weighted).
    n : number of particles.
    rng : random source.
    speed : scalar or ``(n,)`` speeds.
    cone_axis, cone_angle_deg : if ``cone_axis`` is given, directions are uniform in that cone;
        otherwise the shape's natural direction (sphere: radial; disc: its normal; mesh: the
        face normal; point and box: uniform on the sphere).
    velocity : constant velocity added to every particle.

    Returns
    -------
    positions, velocities : ``(n, 3)`` each.
    """
    kind = _enum(EmitterShape, "emitter shape", shape)
    n = _count(n)
    params: dict[str, Any] = {"center": center, "radius": radius, "surface": bool(surface), "size": size}
    params.update(normal=normal, vertices=vertices, faces=faces)
    pos, dirs = _emit_positions(kind, n, rng, params)
    if cone_axis is not None:
        dirs = sample_cone(cone_axis, cone_angle_deg, n, rng)
    spd = np.broadcast_to(np.asarray(speed, dtype=np.float64), (n,))
    if not np.all(np.isfinite(spd)):
        raise ValueError("emitter speeds must be finite")
    return pos, dirs * spd[:, None] + vec3("emitter velocity", velocity)


def spawn_counts(rate: float, dt: float, steps: int, rng: np.random.Generator) -> IntArray:
    """Poisson-jittered birth counts: ``rng.poisson(rate * dt)`` for each of ``steps`` steps.

    Returns
    -------
    counts : ``(steps,)`` int64.
    """
    lam = nonneg("emission rate", rate) * _step_size(dt)
    return rng.poisson(lam, size=_count(steps)).astype(np.int64)


# --------------------------------------------------------------------------------------------
# colliders
# --------------------------------------------------------------------------------------------


class Collider(Protocol):
    """A static obstacle: signed distance (``>= 0`` is free space) and impact geometry."""

    restitution: float
    friction: float
    kill: bool

    def distance(self, x: FloatArray) -> FloatArray: ...

    def normal_at(self, x: FloatArray) -> FloatArray: ...

    def project(self, x: FloatArray) -> FloatArray: ...

    def time_of_impact(
        self, xs: FloatArray, vs: FloatArray, acc: FloatArray, rem: FloatArray, x_end: FloatArray
    ) -> FloatArray: ...


def _check_response(restitution: float, friction: float) -> None:
    r = finite("restitution", restitution)
    if not 0.0 <= r <= 1.0:
        raise ValueError(f"restitution must be in [0, 1], got {restitution!r}")
    nonneg("friction", friction)


def _smallest_root(a: FloatArray, b: FloatArray, c: FloatArray, hi: FloatArray) -> FloatArray:
    """Smallest root of ``a τ² + b τ + c`` in ``[0, hi]`` (NaN where there is none)."""
    disc = b * b - 4.0 * a * c
    sq = np.sqrt(np.maximum(disc, 0.0))
    q = -0.5 * (b + np.where(b >= 0.0, sq, -sq))
    with np.errstate(divide="ignore", invalid="ignore"):
        r1 = np.where(a != 0.0, q / np.where(a != 0.0, a, 1.0), np.nan)
        r2 = np.where(q != 0.0, c / np.where(q != 0.0, q, 1.0), np.nan)
    slack = 1e-12 * np.maximum(hi, 1.0)
    ok1 = (disc >= 0.0) & (r1 >= -slack) & (r1 <= hi + slack)
    ok2 = (disc >= 0.0) & (r2 >= -slack) & (r2 <= hi + slack)
    r1 = np.where(ok1, r1, np.inf)
    r2 = np.where(ok2, r2, np.inf)
    best = np.minimum(r1, r2)
    return np.where(np.isfinite(best), np.clip(best, 0.0, hi), np.nan)


@dataclass(frozen=True, slots=True)
class PlaneCollider:
    """The half-space ``n · x >= d`` (free side is where the normal points).

    Time of impact is exact for ballistic motion within a step (``x0 + v0 τ + a τ²/2`` with the
    step's mean acceleration), which covers gravity-only flight exactly.
    """

    normal: tuple[float, float, float] = (0.0, 1.0, 0.0)
    offset: float = 0.0
    restitution: float = 1.0
    friction: float = 0.0
    kill: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "normal", tuple(float(c) for c in unit3("plane normal", self.normal)))
        finite("plane offset", self.offset)
        _check_response(self.restitution, self.friction)

    def distance(self, x: FloatArray) -> FloatArray:
        n = self.normal
        axis = [i for i, c in enumerate(n) if c != 0.0]
        if len(axis) == 1:
            return n[axis[0]] * x[:, axis[0]] - self.offset
        return x @ np.asarray(n) - self.offset

    def normal_at(self, x: FloatArray) -> FloatArray:
        return np.broadcast_to(np.asarray(self.normal), x.shape)

    def project(self, x: FloatArray) -> FloatArray:
        return x - np.minimum(self.distance(x), 0.0)[:, None] * np.asarray(self.normal)

    def time_of_impact(
        self, xs: FloatArray, vs: FloatArray, acc: FloatArray, rem: FloatArray, x_end: FloatArray
    ) -> FloatArray:
        n = np.asarray(self.normal)
        phi0 = self.distance(xs)
        tau = _smallest_root(0.5 * (acc @ n), vs @ n, phi0, rem)
        phi1 = self.distance(x_end)
        linear = rem * np.clip(phi0 / np.where(phi0 - phi1 > 0.0, phi0 - phi1, 1.0), 0.0, 1.0)
        tau = np.where(np.isnan(tau), linear, tau)
        return np.where(phi0 <= 0.0, 0.0, tau)


@dataclass(frozen=True, slots=True)
class SphereCollider:
    """A sphere; particles stay outside it (``inside=False``) or inside it (``inside=True``).

    Time of impact is exact for straight-line motion from the sub-step's start to its end.
    """

    center: tuple[float, float, float]
    radius: float
    inside: bool = False
    restitution: float = 1.0
    friction: float = 0.0
    kill: bool = False

    def __post_init__(self) -> None:
        vec3("sphere center", self.center)
        positive("sphere radius", self.radius)
        _check_response(self.restitution, self.friction)

    def _radial(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        rel = x - np.asarray(self.center)
        r = np.sqrt(np.einsum("ij,ij->i", rel, rel))
        unit = np.where(
            (r > _TINY)[:, None], rel / np.where(r > _TINY, r, 1.0)[:, None], np.array([0.0, 1.0, 0.0])
        )
        return unit, r

    def distance(self, x: FloatArray) -> FloatArray:
        r = np.sqrt(np.einsum("ij,ij->i", x - np.asarray(self.center), x - np.asarray(self.center)))
        return self.radius - r if self.inside else r - self.radius

    def normal_at(self, x: FloatArray) -> FloatArray:
        unit, _ = self._radial(x)
        return -unit if self.inside else unit

    def project(self, x: FloatArray) -> FloatArray:
        unit, r = self._radial(x)
        bad = self.distance(x) < 0.0
        target = np.asarray(self.center) + self.radius * unit
        return np.where(bad[:, None], target, x)

    def time_of_impact(
        self, xs: FloatArray, vs: FloatArray, acc: FloatArray, rem: FloatArray, x_end: FloatArray
    ) -> FloatArray:
        d = xs - np.asarray(self.center)
        e = x_end - xs
        ee = np.einsum("ij,ij->i", e, e)
        de = np.einsum("ij,ij->i", d, e)
        cc = np.einsum("ij,ij->i", d, d) - self.radius**2
        if self.inside:
            disc = np.maximum(de * de - ee * cc, 0.0)
            s = (-de + np.sqrt(disc)) / np.where(ee > 0.0, ee, 1.0)
        else:
            s = _smallest_root(ee, 2.0 * de, cc, np.ones_like(ee))
            phi0, phi1 = self.distance(xs), self.distance(x_end)
            s = np.where(np.isnan(s), phi0 / np.where(phi0 - phi1 > 0.0, phi0 - phi1, 1.0), s)
        tau = rem * np.clip(s, 0.0, 1.0)
        return np.where(self.distance(xs) <= 0.0, 0.0, tau)


AnyCollider = Union[PlaneCollider, SphereCollider]


def _respond(v: FloatArray, n: FloatArray, restitution: float, friction: float) -> FloatArray:
    """Velocity after an impact on a surface with unit normal ``n`` (rows)."""
    vn = np.einsum("ij,ij->i", v, n)
    approaching = vn < 0.0
    vt = v - vn[:, None] * n
    speed_t = np.sqrt(np.einsum("ij,ij->i", vt, vt))
    dvn = (1.0 + restitution) * np.abs(vn)
    keep = np.clip(1.0 - friction * dvn / np.where(speed_t > _TINY, speed_t, 1.0), 0.0, 1.0)
    out = keep[:, None] * vt - (restitution * vn)[:, None] * n
    return np.where(approaching[:, None], out, v)


def resolve_collisions(
    colliders: Sequence[AnyCollider],
    x0: FloatArray,
    v0: FloatArray,
    x1: FloatArray,
    v1: FloatArray,
    dt: float,
    *,
    passes: int = 2,
) -> BoolArray:
    """Collide the step ``(x0, v0) -> (x1, v1)`` with static colliders, updating ``x1, v1`` in place.

    A particle that ends the step inside a collider is rewound to the exact time of impact
    (solved for the motion of the step, see each collider), its velocity split into normal
    and tangential parts (normal × ``-restitution``, tangential reduced by ``friction ·
    |Δv_n|``, clamped at zero), and the rest of the step is replayed ballistically with the
    step's mean acceleration.  Up to ``passes`` impacts per step are resolved; what is still
    inside after that is projected onto the surface with its inward velocity removed
    (resting contact).

    Parameters
    ----------
    colliders : plane and sphere colliders.
    x0, v0 : ``(N, 3)`` state at the start of the step.
    x1, v1 : ``(N, 3)`` state at the end of the step; modified in place.
    dt : the step.

    Returns
    -------
    killed : ``(N,)`` bool, particles that hit a ``kill`` collider (left at the impact point).
    """
    killed = np.zeros(x1.shape[0], dtype=bool)
    if not colliders or x1.shape[0] == 0:
        return killed
    idx = _penetrating(colliders, x1)
    if idx.size == 0:
        return killed
    sub = _Impacts(x0[idx], v0[idx], x1[idx], v1[idx], dt)
    for _ in range(passes):
        if not any([sub.impact(col) for col in colliders]):
            break
    for col in colliders:
        sub.rest_on(col)
    x1[idx], v1[idx] = sub.xe, sub.ve
    killed[idx] = sub.dead
    return killed


def _penetrating(colliders: Sequence[AnyCollider], x: FloatArray) -> IntArray:
    """Indices of the points inside any collider (one full pass per collider)."""
    if len(colliders) == 1:
        return np.flatnonzero(colliders[0].distance(x) < 0.0)
    inside = np.zeros(x.shape[0], dtype=bool)
    for c in colliders:
        inside |= c.distance(x) < 0.0
    return np.flatnonzero(inside)


class _Impacts:
    """The colliding particles of one step: start of the remaining sub-step, its end, time left."""

    def __init__(self, x0: FloatArray, v0: FloatArray, x1: FloatArray, v1: FloatArray, dt: float) -> None:
        self.xs, self.vs = x0, v0
        self.acc = (v1 - v0) / dt  # the step's mean acceleration: exact for ballistic motion
        self.rem = np.full(x0.shape[0], float(dt))
        self.xe, self.ve = x1, v1
        self.dead = np.zeros(x0.shape[0], dtype=bool)

    def impact(self, col: AnyCollider) -> bool:
        """Rewind the particles inside ``col`` to their impact, respond, replay the rest."""
        sel = np.flatnonzero((col.distance(self.xe) < 0.0) & ~self.dead)
        if sel.size == 0:
            return False
        acc = self.acc[sel]
        tau = col.time_of_impact(self.xs[sel], self.vs[sel], acc, self.rem[sel], self.xe[sel])
        xh = col.project(self.xs[sel] + self.vs[sel] * tau[:, None] + 0.5 * acc * (tau * tau)[:, None])
        vh = self.vs[sel] + acc * tau[:, None]
        if col.kill:
            self.dead[sel] = True
            self.xe[sel], self.ve[sel] = xh, vh
            return True
        vn = _respond(vh, col.normal_at(xh), col.restitution, col.friction)
        rest = self.rem[sel] - tau
        self.xs[sel], self.vs[sel], self.rem[sel] = xh, vn, rest
        self.xe[sel] = xh + vn * rest[:, None] + 0.5 * acc * (rest * rest)[:, None]
        self.ve[sel] = vn + acc * rest[:, None]
        return True

    def rest_on(self, col: AnyCollider) -> None:
        """Resting contact for what is still inside: project out, drop the inward velocity,
        and slow the sliding by Coulomb friction (``friction`` times the removed normal
        speed)."""
        sel = np.flatnonzero((col.distance(self.xe) < 0.0) & ~self.dead)
        if sel.size == 0:
            return
        self.xe[sel] = col.project(self.xe[sel])
        self.ve[sel] = _respond(self.ve[sel], col.normal_at(self.xe[sel]), 0.0, col.friction)


# --------------------------------------------------------------------------------------------
# neighbours and particle-particle collisions
# --------------------------------------------------------------------------------------------

def _matching(pairs: IntArray, n: int) -> BoolArray:
    """Pairs that are the lowest-numbered pair of both their particles (a matching)."""
    idx = np.arange(pairs.shape[0])
    lowest = np.full(n, pairs.shape[0], dtype=np.int64)
    np.minimum.at(lowest, pairs[:, 0], idx)
    np.minimum.at(lowest, pairs[:, 1], idx)
    return (lowest[pairs[:, 0]] == idx) & (lowest[pairs[:, 1]] == idx)


def collide_particles(
    x: npt.ArrayLike,
    v: npt.ArrayLike,
    masses: npt.ArrayLike,
    radius: float | npt.ArrayLike,
    restitution: float = 1.0,
    *,
    pairs: IntArray | None = None,
    rounds: int = 16,
    fixed: BoolArray | None = None,
) -> FloatArray:
    """Impulses between touching, approaching spheres (momentum-conserving; elastic for ``e = 1``).

    For a contact with line of centres ``n = (x_j - x_i)/|x_j - x_i|`` and approach speed
    ``u = (v_i - v_j) · n > 0``, the impulse ``J = (1 + e) u / (1/m_i + 1/m_j)`` is applied as
    ``v_i -= J n / m_i``, ``v_j += J n / m_j``.  Contacts are resolved in rounds of disjoint
    pairs (a matching), so each impulse is an exact binary collision.

    Parameters
    ----------
    x, v : ``(N, 3)`` positions and velocities.
    masses : ``(N,)`` masses.
    radius : particle radius, scalar or ``(N,)``; contact when distance ``< r_i + r_j``.
    restitution : ``e`` in ``[0, 1]``.
    pairs : candidate pairs ``(P, 2)`` (default: :func:`neighbour_pairs` at twice the largest radius).
    rounds : at most this many rounds of disjoint contacts.
    fixed : ``(N,)`` bool, pinned particles: immovable (infinite mass) in every contact.

    Returns
    -------
    v_new : ``(N, 3)`` velocities after the impulses.
    """
    pos, vel = _state(x, v)
    m = np.asarray(masses, dtype=np.float64).reshape(-1)
    if m.size != pos.shape[0] or np.any(~np.isfinite(m)) or np.any(m <= 0):
        raise ValueError("masses must be (N,), finite and > 0")
    rad = np.broadcast_to(np.asarray(radius, dtype=np.float64), (pos.shape[0],))
    if np.any(~np.isfinite(rad)) or np.any(rad <= 0):
        raise ValueError("particle radius must be finite and > 0")
    e = finite("restitution", restitution)
    if not 0.0 <= e <= 1.0:
        raise ValueError(f"restitution must be in [0, 1], got {restitution!r}")
    vel = vel.copy()
    if pos.shape[0] < 2:
        return vel
    cand = (
        neighbour_pairs(pos, 2.0 * float(rad.max())) if pairs is None else np.asarray(pairs, dtype=np.int64)
    )
    d = pos[cand[:, 1]] - pos[cand[:, 0]]
    dist = np.sqrt(np.einsum("ij,ij->i", d, d))
    touching = (dist < rad[cand[:, 0]] + rad[cand[:, 1]]) & (dist > 0.0)
    cand, normal = cand[touching], d[touching] / dist[touching, None]
    inv = 1.0 / m
    if fixed is not None:
        inv = np.where(fixed, 0.0, inv)
    for _ in range(rounds):
        u = np.einsum("ij,ij->i", vel[cand[:, 0]] - vel[cand[:, 1]], normal)
        live = u > 0.0
        cand, normal, u = cand[live], normal[live], u[live]
        if cand.shape[0] == 0:
            break
        now = _matching(cand, pos.shape[0])
        i, j, nrm = cand[now, 0], cand[now, 1], normal[now]
        impulse = (1.0 + e) * u[now] / np.maximum(inv[i] + inv[j], _TINY)
        vel[i] -= (impulse * inv[i])[:, None] * nrm
        vel[j] += (impulse * inv[j])[:, None] * nrm
        cand, normal = cand[~now], normal[~now]
    return vel


# --------------------------------------------------------------------------------------------
# the particle-system driver
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, eq=False)
class Keyframes:
    """A value over a particle's life: linear interpolation between keys.

    Attributes
    ----------
    times : ``(K,)`` increasing life fractions in ``[0, 1]`` (age / lifetime).
    values : ``(K,)`` or ``(K, C)`` values at those fractions.
    """

    times: FloatArray
    values: FloatArray

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=np.float64)
        val = np.asarray(self.values, dtype=np.float64)
        if t.ndim != 1 or t.size == 0 or val.shape[0] != t.size or val.ndim > 2:
            raise ValueError("keyframes need times (K,) and values (K,) or (K, C) with K >= 1")
        if np.any(np.diff(t) < 0) or t[0] < 0 or t[-1] > 1 or not np.all(np.isfinite(val)):
            raise ValueError("keyframe times must increase within [0, 1] and values be finite")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "values", val)

    def at(self, life: FloatArray) -> FloatArray:
        """Values at life fractions ``life`` ``(N,)``: ``(N,)`` or ``(N, C)``."""
        if self.values.ndim == 1:
            return np.interp(life, self.times, self.values)
        return np.stack(
            [np.interp(life, self.times, self.values[:, c]) for c in range(self.values.shape[1])], axis=1
        )


@dataclass(frozen=True, slots=True)
class SubEmitterSpec:
    """Particles spawned where a particle dies (fireworks, sparklers).

    Attributes
    ----------
    count : children per dying parent.
    speed, speed_spread : child speed, uniform in ``speed ± speed_spread``.
    lifetime, lifetime_spread : child lifetime, uniform in ``lifetime ± lifetime_spread``.
    inherit_velocity : fraction of the parent's velocity the children keep.
    cone_axis, cone_angle_deg : direction cone, axis and half-angle in degrees (default: isotropic).
    mass : child mass.
    size, colour : over-life keyframes (default size 1, colour white).
    on_death : grandchildren, if any.
    on_kill : also spawn when the parent hits a ``kill`` collider.
    """

    count: int
    speed: float = 1.0
    speed_spread: float = 0.0
    lifetime: float = 1.0
    lifetime_spread: float = 0.0
    inherit_velocity: float = 0.0
    cone_axis: tuple[float, float, float] | None = None
    cone_angle_deg: float = 180.0
    mass: float = 1.0
    size: Keyframes | None = None
    colour: Keyframes | None = None
    on_death: SubEmitterSpec | None = None
    on_kill: bool = True


@dataclass(frozen=True, slots=True)
class EmitterSpec:
    """An emitter of a particle system.

    Attributes
    ----------
    shape : emitter shape (see :func:`emit`).
    params : shape parameters passed to :func:`emit` (center, radius, normal, size, ...).
    rate : particles per second (Poisson-jittered per step).
    count : burst of particles at ``t = 0``.
    lifetime, lifetime_spread : lifetime uniform in ``lifetime ± spread`` (``inf`` = immortal).
    speed, speed_spread : speed uniform in ``speed ± spread``.
    cone_axis, cone_angle_deg : velocity direction cone, axis and half-angle in degrees
        (default: the shape's natural direction).
    velocity : constant velocity added to each particle.
    mass : particle mass.
    size, colour : over-life keyframes (default size 1, colour white).
    on_death : sub-emitter fired where these particles die.
    """

    shape: EmitterShape | str = EmitterShape.POINT
    params: Mapping[str, Any] = field(default_factory=dict)
    rate: float = 0.0
    count: int = 0
    lifetime: float = math.inf
    lifetime_spread: float = 0.0
    speed: float = 0.0
    speed_spread: float = 0.0
    cone_axis: tuple[float, float, float] | None = None
    cone_angle_deg: float = 0.0
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mass: float = 1.0
    size: Keyframes | None = None
    colour: Keyframes | None = None
    on_death: SubEmitterSpec | None = None


@dataclass(frozen=True, slots=True)
class SelfCollision:
    """Particle–particle collisions: spheres of ``radius``, restitution ``e`` (1 = elastic)."""

    radius: float
    restitution: float = 1.0


@dataclass(frozen=True, slots=True)
class ParticleSystemSpec:
    """A whole particle system, with resolved numbers.

    Attributes
    ----------
    emitters : the emitters.
    forces : forces (:class:`Springs` pairs are particle ids here).
    colliders : static colliders.
    integrator : integrator name.
    dt, duration : time step and simulated time.
    self_collision : particle–particle collisions, or ``None``.
    trail_length : number of final steps whose positions are kept for motion trails.
    rtol, atol : tolerances of ``rk45``.
    """

    emitters: tuple[EmitterSpec, ...]
    forces: tuple[Force, ...] = ()
    colliders: tuple[AnyCollider, ...] = ()
    integrator: Integrator | str = Integrator.RK4
    dt: float = 1.0 / 240.0
    duration: float = 1.0
    self_collision: SelfCollision | None = None
    trail_length: int = 0
    rtol: float = 1e-6
    atol: float = 1e-9


@dataclass(frozen=True, slots=True, eq=False)
class ParticleState:
    """Particles alive at the end of a simulation (all arrays share the first axis ``N``).

    Attributes
    ----------
    positions, velocities : ``(N, 3)``.
    masses, ages, lifetimes, sizes : ``(N,)``.
    colours : ``(N, 3)``.
    ids : ``(N,)`` int64, unique and increasing in order of birth.
    emitter : ``(N,)`` int64 index of the root emitter in the spec.
    generation : ``(N,)`` int64, 0 for emitted particles, 1 for their sub-emitter children, ...
    alive : ``(N,)`` bool (all true after compaction; kept for the structure-of-arrays contract).
    trail : ``(k, N, 3)`` positions at the last ``k`` steps (oldest first, NaN before birth) or ``None``.
    time : simulated time.
    """

    positions: FloatArray
    velocities: FloatArray
    masses: FloatArray
    ages: FloatArray
    lifetimes: FloatArray
    sizes: FloatArray
    colours: FloatArray
    ids: IntArray
    emitter: IntArray
    generation: IntArray
    alive: BoolArray
    trail: FloatArray | None
    time: float


_POOL_FIELDS = ("x", "v", "m", "age", "life", "ids", "kind")


@dataclass(frozen=True, slots=True)
class _Kind:
    spec: EmitterSpec | SubEmitterSpec
    root: int
    generation: int
    child: int  # kind index of the on_death children, -1 if none


def _kinds(emitters: Sequence[EmitterSpec]) -> list[_Kind]:
    """Flatten emitters and their sub-emitter chains into a list of particle kinds."""
    kinds: list[_Kind] = [_Kind(e, i, 0, -1) for i, e in enumerate(emitters)]
    k = 0
    while k < len(kinds):
        sub = kinds[k].spec.on_death
        if sub is not None:
            if kinds[k].generation >= 8:
                raise ValueError("sub-emitters nest deeper than 8 generations")
            kinds[k] = _Kind(kinds[k].spec, kinds[k].root, kinds[k].generation, len(kinds))
            kinds.append(_Kind(sub, kinds[k].root, kinds[k].generation + 1, -1))
        k += 1
    return kinds


_SHAPE_PARAMS = frozenset({"center", "radius", "surface", "size", "normal", "vertices", "faces"})


def _check_emitter(e: EmitterSpec | SubEmitterSpec) -> None:
    positive("particle mass", e.mass)
    life = float(e.lifetime)
    if math.isnan(life) or life <= 0.0:
        raise ValueError(f"lifetime must be > 0, got {e.lifetime!r}")
    if nonneg("lifetime spread", e.lifetime_spread) >= life:
        raise ValueError(f"lifetime spread {e.lifetime_spread:g} must be smaller than the lifetime {life:g}")
    finite("speed", e.speed)
    nonneg("speed spread", e.speed_spread)
    _count(e.count)
    if e.cone_axis is not None:
        unit3("cone axis", e.cone_axis)
    if isinstance(e, SubEmitterSpec):
        finite("inherited velocity factor", e.inherit_velocity)
        return
    nonneg("emission rate", e.rate)
    _enum(EmitterShape, "emitter shape", e.shape)
    unknown = sorted(set(e.params) - _SHAPE_PARAMS)
    if unknown:
        raise ValueError(
            f"unknown emitter parameter {unknown[0]!r}; expected {', '.join(sorted(_SHAPE_PARAMS))}"
        )


def _predicted_total(kinds: list[_Kind], births: list[int]) -> float:
    """Upper bound on particles ever created: emitted ones plus every possible sub-emission."""
    made = [0.0] * len(kinds)
    for k, kind in enumerate(kinds):
        if kind.generation == 0:
            made[k] = float(births[kind.root])
    for k, kind in enumerate(kinds):
        if kind.child >= 0:
            made[kind.child] = made[k] * float(kind.spec.on_death.count)  # type: ignore[union-attr]
    return sum(made)


def _uniform_spread(mean: float, spread: float, n: int, rng: np.random.Generator) -> FloatArray:
    if spread == 0.0:
        return np.full(n, float(mean))
    return mean + spread * rng.uniform(-1.0, 1.0, size=n)


class _Pool:
    """Mutable structure of arrays for the live particles (internal to :func:`simulate`)."""

    def __init__(self) -> None:
        self.x = np.zeros((0, 3))
        self.v = np.zeros((0, 3))
        self.m = np.zeros(0)
        self.age = np.zeros(0)
        self.life = np.zeros(0)
        self.ids = np.zeros(0, dtype=np.int64)
        self.kind = np.zeros(0, dtype=np.int64)
        self.next_id = 0

    def add(self, x: FloatArray, v: FloatArray, mass: float, life: FloatArray, kind: int) -> None:
        n = x.shape[0]
        if n == 0:
            return
        self.x = np.concatenate([self.x, x])
        self.v = np.concatenate([self.v, v])
        self.m = np.concatenate([self.m, np.full(n, float(mass))])
        self.age = np.concatenate([self.age, np.zeros(n)])
        self.life = np.concatenate([self.life, life])
        self.ids = np.concatenate([self.ids, np.arange(self.next_id, self.next_id + n, dtype=np.int64)])
        self.kind = np.concatenate([self.kind, np.full(n, kind, dtype=np.int64)])
        self.next_id += n

    def keep(self, mask: BoolArray) -> None:
        for name in _POOL_FIELDS:
            setattr(self, name, getattr(self, name)[mask])


def _spawn_primary(pool: _Pool, kind: int, e: EmitterSpec, n: int, rng: np.random.Generator) -> None:
    if n == 0:
        return
    speeds = _uniform_spread(e.speed, e.speed_spread, n, rng)
    params = dict(e.params)
    pos, vel = emit(
        e.shape,
        n,
        rng,
        speed=speeds,
        cone_axis=e.cone_axis,
        cone_angle_deg=e.cone_angle_deg,
        velocity=e.velocity,
        **params,
    )
    pool.add(pos, vel, e.mass, _uniform_spread(e.lifetime, e.lifetime_spread, n, rng), kind)


def _spawn_children(
    pool: _Pool, kinds: list[_Kind], dying: BoolArray, killed: BoolArray, rng: np.random.Generator
) -> None:
    """Fire the sub-emitters of every dying particle (children are appended to the pool).

    ``dying`` and ``killed`` are ``(n0,)`` masks over the particles present before the call.
    """
    kind_now = pool.kind[: dying.size].copy()
    for k, kind in enumerate(kinds):
        sub = kind.spec.on_death
        if sub is None or sub.count == 0:
            continue
        fire = dying & (kind_now == k) & (sub.on_kill | ~killed)
        parents = np.flatnonzero(fire)
        if parents.size == 0:
            continue
        src = np.repeat(parents, sub.count)
        n = src.size
        if sub.cone_axis is None:
            dirs = sample_sphere_directions(n, rng)
        else:
            dirs = sample_cone(sub.cone_axis, sub.cone_angle_deg, n, rng)
        speeds = _uniform_spread(sub.speed, sub.speed_spread, n, rng)
        vel = sub.inherit_velocity * pool.v[src] + dirs * speeds[:, None]
        pool.add(
            pool.x[src].copy(),
            vel,
            sub.mass,
            _uniform_spread(sub.lifetime, sub.lifetime_spread, n, rng),
            kind.child,
        )


def _bind_forces(forces: Sequence[Force], ids: IntArray) -> list[Force]:
    return [f.for_ids(ids) if isinstance(f, Springs) else f for f in forces]


def _appearance(pool: _Pool, kinds: list[_Kind]) -> tuple[FloatArray, FloatArray]:
    n = pool.x.shape[0]
    sizes, colours = np.ones(n), np.ones((n, 3))
    with np.errstate(invalid="ignore", divide="ignore"):
        life = np.where(np.isfinite(pool.life), pool.age / pool.life, 0.0)
    for k, kind in enumerate(kinds):
        sel = np.flatnonzero(pool.kind == k)
        if kind.spec.size is not None:
            sizes[sel] = kind.spec.size.at(life[sel]).reshape(sel.size, -1)[:, 0]
        if kind.spec.colour is not None:
            value = kind.spec.colour.at(life[sel]).reshape(sel.size, -1)
            colours[sel] = np.broadcast_to(value[:, :3], (sel.size, 3))
    return sizes, colours


def _assemble_trail(history: deque[tuple[IntArray, FloatArray]], ids: IntArray) -> FloatArray:
    trail = np.full((len(history), ids.size, 3), np.nan)
    for s, (hid, hx) in enumerate(history):
        if hid.size == 0 or ids.size == 0:
            continue
        pos = np.searchsorted(hid, ids).clip(0, hid.size - 1)
        found = hid[pos] == ids
        trail[s, found] = hx[pos[found]]
    return trail


def simulate(
    system: ParticleSystemSpec,
    rng: np.random.Generator,
    *,
    max_particles: int,
    on_step: StepCallback | None = None,
) -> ParticleState:
    """Run a particle system from ``t = 0`` to ``system.duration``.

    Each step: spawn (burst at step 0, Poisson counts per step), integrate all live particles,
    collide with static colliders (exact time of impact), collide particles with each other
    (optional), age them, fire sub-emitters for the dying, and compact the arrays.

    Parameters
    ----------
    system : the specification.
    rng : the only random source (same rng state, same result).
    max_particles : limit on the number of particles ever created; a larger prediction
        (bursts + drawn rate counts + every possible sub-emission) raises ``ValueError``.
    on_step : ``on_step(t, positions, velocities)`` after each step, over the live particles in
        birth order (the arrays are replaced every step; copy to keep).

    Returns
    -------
    state : the particles alive at the end.
    """
    kinds = _kinds(system.emitters)
    for kind in kinds:
        _check_emitter(kind.spec)
    integrator = _enum(Integrator, "integrator", system.integrator)
    steps, h = _fixed_steps(positive("duration", system.duration), _step_size(system.dt), 10_000_000)
    counts = [spawn_counts(e.rate, h, steps, rng) for e in system.emitters]
    births = [int(e.count) + int(c.sum()) for e, c in zip(system.emitters, counts)]
    predicted = _predicted_total(kinds, births)
    if predicted > max_particles:
        raise ValueError(
            f"particle system would create up to {predicted:.0f} particles, "
            f"more than max_particles={max_particles}"
        )
    pool = _Pool()
    history: deque[tuple[IntArray, FloatArray]] = deque(maxlen=max(0, int(system.trail_length)))
    work = Workspace()
    for step in range(steps):
        t = step * h
        for k, e in enumerate(system.emitters):
            _spawn_primary(pool, k, e, int(counts[k][step]) + (int(e.count) if step == 0 else 0), rng)
        _advance_pool(pool, system, integrator, t, h, work, kinds, rng)
        if history.maxlen:
            history.append((pool.ids.copy(), pool.x.copy()))
        if on_step is not None:
            on_step(t + h, pool.x, pool.v)
    sizes, colours = _appearance(pool, kinds)
    n = pool.x.shape[0]
    kind_root = np.array([k.root for k in kinds], dtype=np.int64)
    kind_gen = np.array([k.generation for k in kinds], dtype=np.int64)
    return ParticleState(
        positions=pool.x,
        velocities=pool.v,
        masses=pool.m,
        ages=pool.age,
        lifetimes=pool.life,
        sizes=sizes,
        colours=colours,
        ids=pool.ids,
        emitter=kind_root[pool.kind],
        generation=kind_gen[pool.kind],
        alive=np.ones(n, dtype=bool),
        trail=_assemble_trail(history, pool.ids) if history.maxlen else None,
        time=steps * h,
    )


def _advance_pool(
    pool: _Pool,
    system: ParticleSystemSpec,
    integrator: Integrator,
    t: float,
    h: float,
    work: Workspace,
    kinds: list[_Kind],
    rng: np.random.Generator,
) -> None:
    """One step of the live particles: integrate, collide, age, die, spawn children, compact."""
    if pool.x.shape[0] == 0:
        return
    field = ForceField(_bind_forces(system.forces, pool.ids), pool.m)
    x1, v1 = advance(integrator, field, t, pool.x, pool.v, h, work=work, rtol=system.rtol, atol=system.atol)
    x1, v1 = x1.copy(), v1.copy()
    killed = resolve_collisions(system.colliders, pool.x, pool.v, x1, v1, h)
    if system.self_collision is not None:
        sc = system.self_collision
        v1 = collide_particles(x1, v1, pool.m, sc.radius, sc.restitution)
    pool.x, pool.v = x1, v1
    pool.age = pool.age + h
    dying = killed | (pool.age >= pool.life)
    if np.any(dying):
        _spawn_children(pool, kinds, dying, killed, rng)
        alive = np.ones(pool.x.shape[0], dtype=bool)
        alive[: dying.size] = ~dying
        pool.keep(alive)
