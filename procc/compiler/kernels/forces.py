"""Evaluate-stage kernel: forces on particles and their Jacobians for the implicit integrator.

Each force adds ``F / m`` to an ``(N, 3)`` acceleration buffer and, where it has one, returns
3×3 Jacobian blocks (:class:`~procc.compiler.kernels.integrate.BlockJacobian`).
:class:`ForceField` sums a set of forces over particles of given masses; :class:`IdSprings`
and :class:`ConnectSprings` are springs named by particle id, bound to the live particles at
every step of the driver.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from procc.compiler.kernels.arrays import (BoolArray, FloatArray, IntArray, finite, nonneg,
                                           positive, unit3, vec3)
from procc.compiler.kernels.integrate import BlockJacobian
from procc.compiler.kernels.neighbours import neighbour_pairs

_TINY = 1e-300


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
    pairs : ``(S, 2)`` int64 particle indices (rows of ``x``; :class:`IdSprings` names ids).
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




# ---- springs between particle ids, bound to the live particles at every step ------------------


@dataclass
class IdSprings:
    """Hooke springs between particles named by id (ids count from 0 in birth order).

    A spring acts while both of its particles are alive.  A rest length of NaN is taken from
    the particles' distance at the first step both are alive.

    Attributes
    ----------
    pairs : ``(S, 2)`` int64 particle ids.
    k, rest, damping : ``(S,)`` stiffness, rest length (NaN: measured) and damping.
    """

    pairs: IntArray
    k: FloatArray
    rest: FloatArray
    damping: FloatArray

    def fresh(self) -> IdSprings:
        """A copy with the rest lengths still to be measured unset again (for a re-run)."""
        return dataclasses.replace(self, rest=self.rest.copy())

    def largest_id(self) -> int:
        return int(self.pairs.max()) if self.pairs.size else -1

    def bind(self, ids: IntArray, x: FloatArray) -> Springs:
        """The kernel springs between the alive particles (``ids`` sorted, rows of ``x``)."""
        if ids.size == 0 or self.pairs.size == 0:
            return Springs(np.zeros((0, 2), np.int64), np.zeros(0), np.zeros(0), np.zeros(0))
        pos = np.searchsorted(ids, self.pairs).clip(0, ids.size - 1)
        alive = np.all(ids[pos] == self.pairs, axis=1)
        unset = alive & np.isnan(self.rest)
        if np.any(unset):
            d = x[pos[unset, 1]] - x[pos[unset, 0]]
            self.rest[unset] = np.sqrt(np.einsum("ij,ij->i", d, d))
        return Springs(pos[alive], self.k[alive], self.rest[alive], self.damping[alive])


@dataclass
class ConnectSprings:
    """A spring between every two particles closer than ``radius`` at the first step (a soft
    body or a net), each at its length then, with stiffness ``k`` and ``damping``."""

    radius: float
    k: float
    damping: float
    max_pairs: int = 10_000_000
    springs: IdSprings | None = None

    def __post_init__(self) -> None:
        if self.radius <= 0 or self.k < 0 or self.damping < 0:
            raise ValueError("radius must be > 0, k and damping ≥ 0")

    def fresh(self) -> ConnectSprings:
        return dataclasses.replace(self, springs=None)

    def largest_id(self) -> int:
        return -1

    def bind(self, ids: IntArray, x: FloatArray) -> Springs:
        if self.springs is None:
            rows = neighbour_pairs(x, self.radius, max_pairs=self.max_pairs)
            n = rows.shape[0]
            d = x[rows[:, 1]] - x[rows[:, 0]]
            self.springs = IdSprings(ids[rows], np.full(n, self.k),
                                     np.sqrt(np.einsum("ij,ij->i", d, d)),
                                     np.full(n, self.damping))
        return self.springs.bind(ids, x)


BOUND_FORCES = (IdSprings, ConnectSprings)
"""Forces named by particle id: bound to the live particles (``bind(ids, x)``) at every step."""
