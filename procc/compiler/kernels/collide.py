"""Evaluate-stage kernel: collisions of particles with static colliders and with each other.

Static colliders (planes, spheres, and :mod:`procc.compiler.kernels.heightfield` terrains) follow
the :class:`Collider` protocol: a signed distance, a normal, a projection and an exact time of
impact within a step.  :func:`resolve_collisions` rewinds penetrating particles to the impact,
responds (restitution, Coulomb friction) and replays the rest of the step;
:func:`collide_particles` exchanges impulses between touching spheres in rounds of disjoint
pairs (:func:`matching`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, Union

import numpy as np
import numpy.typing as npt

from procc.compiler.kernels.arrays import (BoolArray, FloatArray, IntArray, finite, nonneg,
                                           particle_state, positive, unit3, vec3)
from procc.compiler.kernels.neighbours import neighbour_pairs

_TINY = 1e-300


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


def check_response(restitution: float, friction: float) -> None:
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
        check_response(self.restitution, self.friction)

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
        check_response(self.restitution, self.friction)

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


# ---- particle-particle collisions -------------------------------------------------------------


def matching(pairs: IntArray, n: int) -> BoolArray:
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
    pos, vel = particle_state(x, v)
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
        now = matching(cand, pos.shape[0])
        i, j, nrm = cand[now, 0], cand[now, 1], normal[now]
        impulse = (1.0 + e) * u[now] / np.maximum(inv[i] + inv[j], _TINY)
        vel[i] -= (impulse * inv[i])[:, None] * nrm
        vel[j] += (impulse * inv[j])[:, None] * nrm
        cand, normal = cand[~now], normal[~now]
    return vel

