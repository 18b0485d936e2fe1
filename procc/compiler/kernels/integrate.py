"""Evaluate-stage kernel: time integration of first-order ODEs and of particles (``x' = v, v' = a``).

Explicit Runge–Kutta from Butcher tableaux (Euler, midpoint, RK4, adaptive Dormand–Prince),
velocity Verlet, and linearised backward Euler (Baraff & Witkin 1998) with its sparse block
system and CG solve.  States are ``(N, 3)`` position and velocity arrays; the steppers reuse
the buffers of a :class:`Workspace` so a long run allocates nothing per step.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Any, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from procc.compiler.kernels.arrays import (FloatArray, IntArray, choice, finite, nonneg,
                                           particle_state, positive)
from procc.compiler.kernels.arrays import LazyModule

sp = LazyModule("scipy.sparse")
spla = LazyModule("scipy.sparse.linalg")

Accel = Callable[[float, FloatArray, FloatArray], FloatArray]
"""``accel(t, x, v) -> a`` with x, v, a all ``(N, 3)``."""
Deriv = Callable[[float, FloatArray], FloatArray]
"""``f(t, y) -> dy/dt`` for a first-order system, y of any shape."""
StepCallback = Callable[[float, FloatArray, FloatArray], None]

_TINY = 1e-300


def _step_size(dt: float) -> float:
    return positive("dt", dt)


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
    kind = choice(OdeMethod, "ODE method", method)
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


@runtime_checkable
class ImplicitField(Protocol):
    """Forces that know their Jacobians, as the implicit integrator needs: a
    :class:`procc.compiler.kernels.forces.ForceField`."""

    masses: FloatArray

    def force(self, t: float, x: FloatArray, v: FloatArray) -> FloatArray: ...

    def jacobian_blocks(self, t: float, x: FloatArray, v: FloatArray) -> list[BlockJacobian]: ...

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
    x, v = particle_state(x, v)
    return _rk_second_order(tableau, accel, float(t), x, v, _step_size(dt), work or Workspace())


def step_euler(
    accel: Accel, t: float, x: FloatArray, v: FloatArray, dt: float, *, work: Workspace | None = None
) -> tuple[FloatArray, FloatArray]:
    """Explicit (forward) Euler step: ``x += dt v``, ``v += dt a(t, x, v)``.

    Parameters
    ----------
    accel : ``accel(t, x, v) -> a``, all ``(N, 3)``; a
        :class:`~procc.compiler.kernels.forces.ForceField` avoids copies.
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
    x, v = particle_state(x, v)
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
    x, v = particle_state(x, v, check_finite=True)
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
    field: ImplicitField,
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
    field : the forces and masses (a :class:`~procc.compiler.kernels.forces.ForceField`, which
        knows the Jacobians).
    t, dt : time and step.
    x, v : ``(N, 3)`` state; not modified.
    rtol : CG relative tolerance.
    dv_guess : ``(N, 3)`` warm start for ``dv``.

    Returns
    -------
    x1, v1 : ``(N, 3)`` state at ``t + dt``.
    """
    if not isinstance(field, ImplicitField):
        raise ValueError(
            "the implicit integrator needs a ForceField (forces with Jacobians), not a bare function"
        )
    x, v = particle_state(x, v, check_finite=True)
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
        if not isinstance(accel, ImplicitField):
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
    accel : ``accel(t, x, v) -> a``; must be a
        :class:`~procc.compiler.kernels.forces.ForceField` for ``implicit``.
    integrator : ``euler`` | ``midpoint`` | ``rk4`` | ``rk45`` | ``verlet`` | ``implicit``.
    dt : step (for ``rk45``: the frame step, subdivided adaptively to meet rtol/atol).
    duration : total time (``> 0``).
    on_step : ``on_step(t, x, v)`` after every step (buffers are reused: copy to keep).
    max_steps : limit on the number of steps.

    Returns
    -------
    x, v : ``(N, 3)`` state at ``t0 + duration`` (fresh arrays).
    """
    kind = choice(Integrator, "integrator", integrator)
    if kind is Integrator.IMPLICIT and not isinstance(accel, ImplicitField):
        raise ValueError(
            "the implicit integrator needs a ForceField (forces with Jacobians), not a bare function"
        )
    x, v = particle_state(*state, check_finite=True)
    n, h = _fixed_steps(positive("duration", duration), _step_size(dt), max_steps)
    work = Workspace()
    for k in range(n):
        t = t0 + k * h
        x, v = advance(kind, accel, t, x, v, h, work=work, rtol=rtol, atol=atol)
        if on_step is not None:
            on_step(t + h, x, v)
    return x.copy(), v.copy()

