"""Evaluate-stage kernel for particle systems: emitters and THE driver (spawn, step, collide, die).

Particles are a structure of arrays: positions ``(N, 3)``, velocities ``(N, 3)``, masses ``(N,)``,
ages and lifetimes ``(N,)``, ids ``(N,)`` int64.  :class:`Simulation` runs a
:class:`ParticleSystem` (kinds of particles with their emitters and sub-emitters, forces from
:mod:`~procc.compiler.kernels.forces`, colliders from :mod:`~procc.compiler.kernels.collide`, an
integrator from :mod:`~procc.compiler.kernels.integrate`): one Python loop over time steps,
everything inside vectorised over particles.  All randomness comes from an explicit
``numpy.random.Generator``.  Failures are :class:`SimulationError` (a ``ValueError``) saying
which kind, force or time they belong to, so the compiler can point at the source.

Coordinates follow the language: y is up, gravity is usually ``[0, -9.81, 0]``; angles given to
this module are in degrees, as everywhere in ``.proc`` files.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np
import numpy.typing as npt

from procc.compiler.kernels.arrays import (FloatArray, IntArray, Vec3, choice, count, finite,
                                           nonneg, points3, positive, unit3, vec3)
from procc.compiler.kernels.collide import collide_particles, resolve_collisions
from procc.compiler.kernels.forces import BOUND_FORCES, ForceField, IdSprings
from procc.compiler.kernels.integrate import Integrator, StepCallback, Workspace, advance
from procc.compiler.kernels.neighbours import neighbour_pairs

_TINY = 1e-300


def _orthonormal_basis(axis: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Two unit vectors perpendicular to the unit vector ``axis`` and to each other."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(axis, e1)


# ---- emitters ---------------------------------------------------------------------------------


class EmitterShape(str, Enum):
    """Shapes particles are emitted from."""

    POINT = "point"
    SPHERE = "sphere"
    BOX = "box"
    DISC = "disc"
    MESH = "mesh"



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
    n = count(n)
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
    face = rng.choice(tris.shape[0], size=count(n), p=area / total)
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
    kind = choice(EmitterShape, "emitter shape", shape)
    n = count(n)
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
    lam = nonneg("emission rate", rate) * positive("dt", dt)
    return rng.poisson(lam, size=count(steps)).astype(np.int64)

# ---- the particle-system driver ---------------------------------------------------------------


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



Sample = Callable[[int, np.random.Generator], FloatArray]
"""``sample(n, rng)``: one value per particle of a batch being born, ``(n,)`` or ``(n, 3)``."""


@dataclass(eq=False)
class ParticleKind:
    """One kind of particle: the particles of one emitter, or of one sub-emitter.

    Attributes
    ----------
    root : index of the emitter it descends from.
    generation : 0 for an emitter, 1 for its sub-emitter, ...
    shape, params : :func:`emit` shape and its parameters (``shape`` None: born where the
        parent dies).
    cone : ``(axis, half-angle in degrees)`` of the emitted directions, or None (the shape's).
    rate : particles per second (Poisson counts per step; emitters only).
    count : burst at ``t = 0``, or children per dying parent.
    velocity, speed, lifetime, mass : per-particle samples (None: 0, 0, inf (children: 1), 1);
        a particle's velocity is ``velocity + speed · direction`` (+ ``inherit`` times its
        parent's velocity).
    trigger : children only: ``death`` (any death) or ``hit`` (killed by a collider).
    children : kind indices of the sub-emitters fired when these particles die.
    """

    root: int
    generation: int
    shape: str | None = None
    params: dict[str, Any] = field(default_factory=dict)
    cone: tuple[tuple[float, float, float], float] | None = None
    rate: float = 0.0
    count: int = 0
    velocity: Sample | None = None
    speed: Sample | None = None
    lifetime: Sample | None = None
    mass: Sample | None = None
    inherit: float = 0.0
    trigger: str = ""
    children: list[int] = field(default_factory=list)


@dataclass
class Colliders:
    """The static colliders and the particle–particle collision of a system."""

    static: list[Any]
    self_radius: float | None = None
    self_restitution: float = 1.0


@dataclass(eq=False)
class ParticleSystem:
    """A particle system with resolved numbers: what :class:`Simulation` runs.

    Attributes
    ----------
    kinds : the kinds of particles, each sub-emitter after its parent.
    forces : forces (:mod:`~procc.compiler.kernels.forces`; :data:`BOUND_FORCES` name ids).
    colliders : static colliders and self-collision.
    integrator : the integrator of every step.
    steps, h : number of steps and their length.
    pins : sorted particle ids held where they were born.
    trail_stride, trail_samples : record every ``trail_stride``-th step, keeping the last
        ``trail_samples`` (0: no trails).
    """

    kinds: Sequence[ParticleKind]
    forces: list[Any]
    colliders: Colliders
    integrator: Integrator
    steps: int
    h: float
    pins: IntArray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    trail_stride: int = 0
    trail_samples: int = 0


@dataclass
class SimResult:
    """The particles alive at the end (arrays share the first axis N)."""

    x: FloatArray
    v: FloatArray
    m: FloatArray
    age: FloatArray
    life: FloatArray
    ids: IntArray
    kind: IntArray
    trail: FloatArray | None               # (rows, N, 3), oldest first, NaN where not alive
    trail_age: FloatArray | None           # (rows, N) the particle's age at each row
    born: int
    died: int
    steps: int
    time: float


class SimulationError(ValueError):
    """A particle system that cannot be run, with what it concerns.

    ``reason`` is ``limit`` (``predicted`` particles, more than ``limit``), ``unborn`` (a pin
    or, with ``force`` set, a spring names a particle never born), ``emit`` (kind ``kind``
    cannot emit), ``force`` (force ``force`` cannot bind), ``step`` (a step at ``t`` failed)
    or ``diverged`` (non-finite state after the step at ``t``).
    """

    def __init__(self, message: str, reason: str, *, kind: int | None = None,
                 force: int | None = None, t: float | None = None, predicted: float = 0.0,
                 limit: int = 0) -> None:
        super().__init__(message)
        self.reason, self.kind, self.force, self.t = reason, kind, force, t
        self.predicted, self.limit = predicted, limit


def predict_total(kinds: Sequence[ParticleKind], counts: list[IntArray]) -> float:
    """Upper bound on the particles ever created (bursts, drawn rates, every sub-emission)."""
    made = [0.0] * len(kinds)
    for k, ks in enumerate(kinds):
        if ks.generation == 0:
            made[k] = float(ks.count) + float(counts[k].sum())
    for k, ks in enumerate(kinds):          # children come after their parents
        for c in ks.children:
            made[c] += made[k] * kinds[c].count
    return sum(made)


_SHAPE_PARAMS = frozenset({"center", "radius", "surface", "size", "normal", "vertices", "faces"})


def _check_kinds(kinds: Sequence[ParticleKind]) -> None:
    for k, ks in enumerate(kinds):
        unknown = sorted(set(ks.params) - _SHAPE_PARAMS)
        if unknown:
            raise SimulationError(f"unknown emitter parameter {unknown[0]!r}; expected "
                                  f"{', '.join(sorted(_SHAPE_PARAMS))}", "emit", kind=k)
        if any(c <= k or c >= len(kinds) for c in ks.children):
            raise ValueError(f"kind {k}: sub-emitters must come after their parent")


class _Pool:
    """Structure of arrays of the live particles."""

    FIELDS = ("x", "v", "m", "age", "steps", "life", "ids", "kind", "bx", "bt")

    def __init__(self) -> None:
        self.x = np.zeros((0, 3))
        self.v = np.zeros((0, 3))
        self.m = np.zeros(0)
        self.age = np.zeros(0)
        self.steps = np.zeros(0, dtype=np.int64)   # steps lived: age = steps · h, exactly
        self.life = np.zeros(0)
        self.ids = np.zeros(0, dtype=np.int64)
        self.kind = np.zeros(0, dtype=np.int64)
        self.bx = np.zeros((0, 3))          # birth position and time, for trails
        self.bt = np.zeros(0)
        self.next_id = 0

    def add(self, x: FloatArray, v: FloatArray, m: FloatArray, life: FloatArray, kind: int,
            t: float) -> None:
        n = x.shape[0]
        if n == 0:
            return
        new = {"x": x, "v": v, "m": m, "age": np.zeros(n), "steps": np.zeros(n, np.int64),
               "life": life,
               "ids": np.arange(self.next_id, self.next_id + n, dtype=np.int64),
               "kind": np.full(n, kind, dtype=np.int64), "bx": x.copy(), "bt": np.full(n, t)}
        for name in self.FIELDS:
            setattr(self, name, np.concatenate([getattr(self, name), new[name]]))
        self.next_id += n

    def keep(self, mask: npt.NDArray[np.bool_]) -> None:
        for name in self.FIELDS:
            setattr(self, name, getattr(self, name)[mask])


class Simulation:
    """Runs a :class:`ParticleSystem`: spawn, integrate, collide, age, fire sub-emitters,
    compact.

    Parameters
    ----------
    system : the system.
    rng : the only random source (same rng state, same result).
    max_particles : limit on the particles ever created; a larger prediction (bursts, drawn
        rate counts, every possible sub-emission) raises :class:`SimulationError` ``limit``.
    """

    def __init__(self, system: ParticleSystem, rng: np.random.Generator,
                 max_particles: int) -> None:
        self.system = system
        _check_kinds(system.kinds)
        self.rng_counts, self.rng = rng.spawn(2)
        self.counts = [spawn_counts(ks.rate, system.h, system.steps, self.rng_counts)
                       if ks.generation == 0 and ks.rate > 0 else np.zeros(0, dtype=np.int64)
                       for ks in system.kinds]
        predicted = predict_total(system.kinds, self.counts)
        if predicted > max_particles:
            raise SimulationError(f"up to {predicted:,.0f} particles, more than the limit of "
                                  f"{max_particles:,}", "limit", predicted=predicted,
                                  limit=max_particles)
        self.forces = [f.fresh() if isinstance(f, BOUND_FORCES) else f for f in system.forces]
        if system.pins.size and system.pins[-1] >= predicted:
            raise SimulationError(f"pin: particle {int(system.pins[-1])} is never born (this "
                                  f"system makes at most {predicted:,.0f} particles)", "unborn")
        for i, f in enumerate(self.forces):
            if isinstance(f, IdSprings) and f.largest_id() >= predicted:
                raise SimulationError(
                    f"force spring: particle {f.largest_id()} is never born (this system makes "
                    f"at most {predicted:,.0f} particles; ids count from 0 in birth order)",
                    "unborn", force=i)
        self.pool = _Pool()
        self.work = Workspace()
        self.history: deque[tuple[float, IntArray, FloatArray]] = deque(
            maxlen=max(system.trail_samples, 1))
        self.died = 0
        self.step = 0                   # steps run so far

    def run(self, stop: int | None = None, on_step: StepCallback | None = None) -> SimResult:
        """Run on to step ``stop`` (default: the last) from where the simulation stands, and
        return the state there; ``on_step(t, x, v)`` after each step, over the live particles
        in birth order (the arrays are replaced every step: copy to keep).  A later call goes
        on from there, so an animation runs its simulation once for all its frames."""
        system = self.system
        steps = system.steps if stop is None else min(stop, system.steps)
        if steps < self.step:
            raise ValueError(f"the simulation is at step {self.step}; it cannot go back to "
                             f"step {steps}")
        for step in range(self.step, steps):
            t = step * system.h
            for k, ks in enumerate(system.kinds):
                if ks.generation:
                    continue
                n = (int(self.counts[k][step]) if self.counts[k].size else 0) + \
                    (ks.count if step == 0 else 0)
                if n:
                    self._spawn_primary(k, n, t)
            self._advance(t)
            if system.trail_stride and (steps - 1 - step) % system.trail_stride == 0:
                self.history.append((t + system.h, self.pool.ids.copy(), self.pool.x.copy()))
            if on_step is not None:
                on_step(t + system.h, self.pool.x, self.pool.v)
            self.step = step + 1
        return self._result(steps)

    def _spawn_primary(self, k: int, n: int, t: float) -> None:
        ks = self.system.kinds[k]
        axis, angle = ks.cone if ks.cone is not None else (None, 0.0)
        try:
            pos, dirs = emit(ks.shape or "point", n, self.rng, speed=1.0, cone_axis=axis,
                             cone_angle_deg=angle, **ks.params)
        except ValueError as err:
            raise SimulationError(str(err), "emit", kind=k) from None
        self._add(k, pos, dirs, np.zeros((n, 3)), t)

    def _add(self, k: int, pos: FloatArray, dirs: FloatArray, vel: FloatArray, t: float) -> None:
        ks, n, rng = self.system.kinds[k], pos.shape[0], self.rng
        if ks.velocity is not None:
            vel = vel + ks.velocity(n, rng)
        if ks.speed is not None:
            vel = vel + ks.speed(n, rng)[:, None] * dirs
        default_life = 1.0 if ks.generation else math.inf
        life = ks.lifetime(n, rng) if ks.lifetime is not None else np.full(n, default_life)
        mass = ks.mass(n, rng) if ks.mass is not None else np.ones(n)
        self.pool.add(pos, np.ascontiguousarray(vel), np.array(mass), np.array(life), k, t)

    def _bind(self) -> list[Any]:
        pool, out = self.pool, []
        for i, f in enumerate(self.forces):
            if not isinstance(f, BOUND_FORCES):
                out.append(f)
                continue
            try:
                out.append(f.bind(pool.ids, pool.x))
            except ValueError as err:
                raise SimulationError(str(err), "force", force=i) from None
        return out

    def _integrate(self, t: float) -> tuple[FloatArray, FloatArray, npt.NDArray[np.bool_],
                                            npt.NDArray[np.bool_] | None]:
        """One step of the live particles: new positions and velocities, who hit a kill
        collider, and which are pinned (None: none)."""
        pool, system, col = self.pool, self.system, self.system.colliders
        forces = self._bind()
        held = np.isin(pool.ids, system.pins, assume_unique=True) if system.pins.size else None
        if held is not None:
            pool.v[held] = 0.0                   # a pinned particle is at rest from its birth
        fieldf = ForceField(forces, pool.m, held)
        x1, v1 = advance(system.integrator, fieldf, t, pool.x, pool.v, system.h, work=self.work)
        x1, v1 = x1.copy(), v1.copy()
        killed = resolve_collisions(col.static, pool.x, pool.v, x1, v1, system.h)
        if col.self_radius is not None:
            r = col.self_radius
            v1 = collide_particles(x1, v1, pool.m, r, col.self_restitution,
                                   pairs=neighbour_pairs(x1, 2.0 * r), fixed=held)
        return x1, v1, killed, held

    def _advance(self, t: float) -> None:
        pool, system = self.pool, self.system
        if pool.x.shape[0] == 0:
            return
        try:
            with np.errstate(over="ignore", invalid="ignore"):   # divergence is checked below
                x1, v1, killed, held = self._integrate(t)
        except SimulationError:
            raise
        except ValueError as err:
            raise SimulationError(str(err), "step", t=t) from None
        if not (np.all(np.isfinite(x1)) and np.all(np.isfinite(v1))):
            raise SimulationError(f"the simulation diverged at t = {t:.4g} s", "diverged", t=t)
        if held is not None:               # exact already; collisions must not move them
            x1[held], v1[held] = pool.x[held], 0.0
        pool.x, pool.v = x1, v1
        pool.steps = pool.steps + 1
        pool.age = pool.steps * system.h
        dying = killed | (pool.age >= pool.life * (1.0 - 1e-12))
        if np.any(dying):
            self._spawn_children(dying, killed, t + system.h)
            alive = np.ones(pool.x.shape[0], dtype=bool)
            alive[: dying.size] = ~dying
            self.died += int(np.count_nonzero(dying))
            pool.keep(alive)

    def _spawn_children(self, dying: npt.NDArray[np.bool_], killed: npt.NDArray[np.bool_],
                        t: float) -> None:
        pool, kinds = self.pool, self.system.kinds
        kind_now = pool.kind[: dying.size].copy()
        x_now, v_now = pool.x[: dying.size].copy(), pool.v[: dying.size].copy()
        for k, ks in enumerate(kinds):
            for c in ks.children:
                cs = kinds[c]
                fire = dying & (kind_now == k)
                if cs.trigger == "hit":
                    fire &= killed
                src = np.repeat(np.flatnonzero(fire), cs.count)
                if src.size == 0:
                    continue
                dirs = sample_sphere_directions(src.size, self.rng)
                self._add(c, x_now[src], dirs, cs.inherit * v_now[src], t)

    def _result(self, steps: int) -> SimResult:
        pool, system = self.pool, self.system
        trail = trail_age = None
        if system.trail_stride:
            trail, trail_age = self._trails(steps * system.h)
        return SimResult(pool.x, pool.v, pool.m, pool.age, pool.life, pool.ids, pool.kind, trail,
                         trail_age, pool.next_id, self.died, steps, steps * system.h)

    def _trails(self, t_end: float) -> tuple[FloatArray, FloatArray]:
        """Positions ``(rows, N, 3)`` at the recorded steps plus each particle's birth point
        (placed just before its first recorded position), oldest first."""
        pool = self.pool
        n = pool.ids.size
        rows = len(self.history) + 1
        trail = np.full((rows, n, 3), np.nan)
        times = np.empty(rows)
        times[0] = -math.inf
        for s, (t, hid, hx) in enumerate(self.history, start=1):
            times[s] = t
            if hid.size == 0 or n == 0:
                continue
            pos = np.searchsorted(hid, pool.ids).clip(0, hid.size - 1)
            found = hid[pos] == pool.ids
            trail[s, found] = hx[pos[found]]
        if n:
            valid = np.isfinite(trail[:, :, 0])
            first = np.argmax(valid, axis=0)
            window = times[1] - self.system.trail_stride * self.system.h if rows > 1 else -math.inf
            put = (first > 0) & (pool.bt >= np.where(first > 1, times[np.maximum(first - 1, 0)],
                                                      window))
            cols = np.flatnonzero(put)
            trail[first[cols] - 1, cols] = pool.bx[cols]
            times_of = np.where(np.isfinite(times), times, 0.0)[:, None]
            trail_age = pool.age[None, :] - (t_end - times_of)
            trail_age[first[cols] - 1, cols] = 0.0
        else:
            trail_age = np.zeros((rows, 0))
        return trail, np.maximum(trail_age, 0.0)
