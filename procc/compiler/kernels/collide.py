"""Evaluate-stage kernel: collisions of particles with static colliders and with each other.

Static colliders (planes, spheres, the placed solids of :mod:`procc.compiler.kernels.sdf` —
boxes, cylinders, cones, tori — closed meshes on a signed-distance grid, and
:mod:`procc.compiler.kernels.heightfield` terrains) follow the :class:`Collider` protocol: a
signed distance, a normal, a projection and a time of impact within a step.
:func:`resolve_collisions` rewinds penetrating particles (and, for solids and meshes, those
whose step passes through one) to the impact, responds (restitution, Coulomb friction) and
replays the rest of the step; :func:`collide_particles` exchanges impulses between touching
spheres in rounds of disjoint pairs (:func:`matching`); :func:`surface_contact` keeps cloth
vertices off a signed-distance obstacle.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, Union

import numpy as np
import numpy.typing as npt

from procc.compiler.kernels.arrays import (BoolArray, FloatArray, IntArray, finite, nonneg,
                                           particle_state, positive, unit3, vec3)
from procc.compiler.kernels.neighbours import neighbour_pairs
from procc.compiler.kernels.sdf import MeshSDF, Solid, first_hit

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


def _sdf_impact(dist: Callable[[FloatArray], FloatArray], xs: FloatArray, vs: FloatArray,
                acc: FloatArray, rem: FloatArray, x_end: FloatArray, *, lipschitz: bool,
                cell: float = 0.0) -> tuple[FloatArray, BoolArray]:
    """Time of impact on a signed-distance surface: the first crossing of the ballistic
    path ``xs + vs τ + acc τ²/2``, or of the straight segment ``xs -> x_end`` when the
    parabola stays free (the integrator's end differs from it); 0 where ``xs`` is inside.
    Returns the times and whether a crossing was found."""
    rem = np.asarray(rem, dtype=np.float64)
    tau, found = first_hit(dist, xs, vs, 0.5 * acc, rem, lipschitz=lipschitz, cell=cell)
    miss = np.flatnonzero(~found & (rem > 0.0))
    if miss.size:
        b = (x_end[miss] - xs[miss]) / rem[miss][:, None]
        t2, f2 = first_hit(dist, xs[miss], b, np.zeros_like(b), rem[miss], lipschitz=lipschitz,
                           cell=cell)
        tau[miss], found[miss] = t2, f2
    return tau, found


def _within_reach(dist: Callable[[FloatArray], FloatArray], xs: FloatArray, vs: FloatArray,
                  acc: FloatArray, rem: FloatArray) -> BoolArray:
    """Free points whose ballistic path over ``rem`` is long enough to reach the surface."""
    d = dist(xs)
    travel = np.sqrt(np.einsum("ij,ij->i", vs, vs)) * rem + \
        0.5 * np.sqrt(np.einsum("ij,ij->i", acc, acc)) * rem * rem
    return (d > 0.0) & (d <= travel)


@dataclass(frozen=True, slots=True, eq=False, kw_only=True)
class _Swept:
    """Solids and meshes are swept: a path that passes through a thin part within a step
    (and ends outside) is caught too, not only one that ends inside.  A subclass holds the
    shape and gives it by ``_shape()``; the response and the margin are given by name."""

    restitution: float = 1.0
    friction: float = 0.0
    kill: bool = False
    margin: float = 0.0

    def __post_init__(self: Any) -> None:
        check_response(self.restitution, self.friction)
        nonneg("collider margin", self.margin)

    def evaluate(self: Any, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        d, n = self._shape().evaluate(x)
        return d - self.margin, n

    def distance(self: Any, x: FloatArray) -> FloatArray:
        return self._shape().evaluate(x)[0] - self.margin

    def clearance(self: Any, x: FloatArray, length: float) -> FloatArray:
        return self._shape().edge_clearance(x, length)

    def normal_at(self: Any, x: FloatArray) -> FloatArray:
        return self._shape().evaluate(x)[1]

    def project(self: Any, x: FloatArray) -> FloatArray:
        d, n = self.evaluate(x)
        return np.where((d < 0.0)[:, None], x - d[:, None] * n, x)

    def reach(self: Any, xs: FloatArray, vs: FloatArray, acc: FloatArray, rem: FloatArray
              ) -> BoolArray:
        return _within_reach(self.distance, xs, vs, acc, rem)

    def time_of_impact(
        self: Any, xs: FloatArray, vs: FloatArray, acc: FloatArray, rem: FloatArray,
        x_end: FloatArray
    ) -> FloatArray:
        return self.sweep(xs, vs, acc, rem, x_end)[0]


@dataclass(frozen=True, slots=True, eq=False)
class SolidCollider(_Swept):
    """A placed primitive (:class:`procc.compiler.kernels.sdf.Solid`: box, sphere, cylinder,
    cone, torus) that particles stay outside of, ``margin`` off its surface.

    Its distance is exact, so the time of impact is found by conservative advancement along
    the step's ballistic path (which cannot pass the surface) and refined to ``1e-12`` of the
    step: exact for gravity-only flight up to rounding.
    """

    solid: Solid

    def _shape(self) -> Solid:
        return self.solid

    def sweep(
        self, xs: FloatArray, vs: FloatArray, acc: FloatArray, rem: FloatArray, x_end: FloatArray
    ) -> tuple[FloatArray, BoolArray]:
        return _sdf_impact(self.distance, xs, vs, acc, rem, x_end, lipschitz=True)


@dataclass(frozen=True, slots=True, eq=False)
class MeshCollider(_Swept):
    """A closed mesh on a signed-distance grid (:class:`procc.compiler.kernels.sdf.MeshSDF`),
    kept ``margin`` off.

    Distances near the surface are exact; the time of impact samples the step's path twice
    per grid cell travelled and refines the first crossing, so a part thinner than half a
    cell touched by a grazing path can be missed.
    """

    sdf: MeshSDF

    def _shape(self) -> MeshSDF:
        return self.sdf

    @property
    def feature(self) -> float:
        """The smallest detail a path search looks for: half of it is its sampling step."""
        return self.sdf.cell

    def sweep(
        self, xs: FloatArray, vs: FloatArray, acc: FloatArray, rem: FloatArray, x_end: FloatArray
    ) -> tuple[FloatArray, BoolArray]:
        return _sdf_impact(self.distance, xs, vs, acc, rem, x_end, lipschitz=False,
                           cell=self.sdf.cell)


AnyCollider = Union[PlaneCollider, SphereCollider, SolidCollider, MeshCollider]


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
    colliders : static colliders (planes, spheres, solids, meshes, heightfields).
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
    idx = _penetrating(colliders, x0, v0, x1, v1, dt)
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


def _penetrating(colliders: Sequence[AnyCollider], x0: FloatArray, v0: FloatArray,
                 x1: FloatArray, v1: FloatArray, dt: float) -> IntArray:
    """Indices of the points that end the step inside any collider, or whose step could pass
    through a swept one (one full pass per collider, two for a swept one)."""
    if len(colliders) == 1 and not isinstance(colliders[0], _Swept):
        return np.flatnonzero(colliders[0].distance(x1) < 0.0)
    inside = np.zeros(x1.shape[0], dtype=bool)
    rem = np.full(x1.shape[0], float(dt))
    for c in colliders:
        inside |= c.distance(x1) < 0.0
        if isinstance(c, _Swept):
            inside |= c.reach(x0, v0, (v1 - v0) / dt, rem)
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
        """Rewind the particles inside ``col`` (or, for a swept one, whose path crosses it)
        to their impact, respond, replay the rest."""
        ends_in = col.distance(self.xe) < 0.0
        if isinstance(col, _Swept):
            maybe = ends_in | col.reach(self.xs, self.vs, self.acc, self.rem)
            sel = np.flatnonzero(maybe & ~self.dead)
            if sel.size == 0:
                return False
            tau, found = col.sweep(self.xs[sel], self.vs[sel], self.acc[sel], self.rem[sel],
                                   self.xe[sel])
            keep = found | ends_in[sel]
            sel, tau = sel[keep], tau[keep]
            if sel.size == 0:
                return False
        else:
            sel = np.flatnonzero(ends_in & ~self.dead)
            if sel.size == 0:
                return False
            tau = col.time_of_impact(self.xs[sel], self.vs[sel], self.acc[sel], self.rem[sel],
                                     self.xe[sel])
        acc = self.acc[sel]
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


# ---- cloth vertices against signed-distance obstacles -----------------------------------------

_CONTACT_BISECTIONS = 12   # halvings of a step's path to the first contact
_CONTACT_SAMPLES = 16      # most samples of a step's path looking for it
_CONTACT_PUSHES = 3        # pushes along the normal of what is still too close

Probe = Callable[[FloatArray, FloatArray], tuple[FloatArray, FloatArray]]


def _probe(ob: Any) -> Probe:
    """``probe(points, keep) -> (distance, normal)``: a terrain's :meth:`surface_distance`
    (which needs to know how close matters), any other obstacle's ``evaluate``."""
    if hasattr(ob, "surface_distance"):
        return ob.surface_distance

    def probe(y: FloatArray, k: FloatArray) -> tuple[FloatArray, FloatArray]:
        return ob.evaluate(y)
    return probe


def surface_contact(ob: Any, x: FloatArray, x_prev: FloatArray | None, keep: FloatArray,
                    movable: BoolArray, length: float) -> tuple[IntArray, FloatArray] | None:
    """Keep vertices ``x`` ``(N, 3)`` at least ``keep`` ``(N,)`` from a signed-distance
    obstacle (a solid, a mesh or a terrain), in place; returns the vertices in contact and the
    normals there, or None.

    A vertex whose step ``x_prev -> x`` came within ``keep`` (sampled every half feature: a
    mesh's grid cell, a terrain's cell, else ``length``, so a step through a thin part is
    caught) is put where it first did and slides on along the surface by the rest of its
    step; any vertex still too close is pushed out along the normal at its closest point
    (never straight up).  ``movable`` ``(N,)`` is False for pinned vertices."""
    probe = _probe(ob)
    d, _ = probe(x, keep)
    cand = np.zeros(x.shape[0], dtype=bool)
    travel = np.zeros(x.shape[0])
    if x_prev is not None:
        travel = np.sqrt(np.einsum("ij,ij->i", x - x_prev, x - x_prev))
        d0, _ = probe(x_prev, keep)
        # those that started off the surface (by a tenth of their step: a vertex resting on
        # it is only pushed) and came near enough to reach it
        cand = (d0 >= keep + 0.1 * travel) & (np.minimum(d, d0) < keep + travel) & movable
    inside = np.flatnonzero(((d < keep) & movable) | cand)
    if inside.size == 0:
        return None
    xi, ki = x[inside], keep[inside]
    came = np.flatnonzero(cand[inside])
    if came.size:
        assert x_prev is not None
        a, b, kc = x_prev[inside[came]], xi[came], ki[came]
        feature = float(getattr(ob, "feature", 0.0)) or length
        k = int(np.clip(np.ceil(2.0 * travel[inside[came]].max() / max(feature, _TINY)), 1,
                        _CONTACT_SAMPLES))
        lo, hi = np.zeros(came.size), np.ones(came.size)
        hit = np.zeros(came.size, dtype=bool)
        for j in range(1, k + 1):                           # the first sample too close
            t = j / k
            low = ~hit & (probe(a + t * (b - a), kc)[0] < kc)
            hi[low], hit[low] = t, True
            lo[~hit] = t
        sel = np.flatnonzero(hit)
        a, b, kc, lo, hi = a[sel], b[sel], kc[sel], lo[sel], hi[sel]
        for _ in range(_CONTACT_BISECTIONS):                # where the path came within keep
            mid = 0.5 * (lo + hi)
            free = probe(a + mid[:, None] * (b - a), kc)[0] >= kc
            lo, hi = np.where(free, mid, lo), np.where(free, hi, mid)
        at = a + lo[:, None] * (b - a)
        n = probe(at, kc)[1]
        rn = np.einsum("ij,ij->i", b - at, n)
        xi[came[sel]] = b - np.minimum(rn, 0.0)[:, None] * n      # slide on from there
        rows = np.ones(inside.size, dtype=bool)
        rows[came[~hit]] = d[inside[came[~hit]]] < ki[came[~hit]]
        inside, xi, ki = inside[rows], xi[rows], ki[rows]
        if inside.size == 0:
            return None
    for _ in range(_CONTACT_PUSHES):
        dd, n = probe(xi, ki)
        low = dd < ki
        if not np.any(low):
            break
        xi[low] += (ki[low] - dd[low])[:, None] * n[low]
    if hasattr(ob, "gap"):                                  # a residue of bilinear cells
        under = ob.gap(xi) < 0.0
        if np.any(under):
            xi[under] = ob.project(xi[under])
    x[inside] = xi
    return inside, probe(xi, ki)[1]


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

