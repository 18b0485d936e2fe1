"""Unit tests of the particle kernel: published values (shared/reference/VALUES.md), derived facts."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from procc.compiler.kernels import collide as Co
from procc.compiler.kernels import forces as Fo
from procc.compiler.kernels import integrate as Int
from procc.compiler.kernels import particles as P

G = 9.81


def _system(kinds: list[P.ParticleKind], forces: list | None = None,
            colliders: list | P.Colliders | None = None, integrator: str = "rk4",
            dt: float = 1 / 240, duration: float = 1.0, **kw) -> P.ParticleSystem:
    """A system over ``duration`` in equal steps of at most ``dt``, as the language makes it."""
    steps = max(1, math.ceil(duration / dt - 1e-9))
    col = colliders if isinstance(colliders, P.Colliders) else P.Colliders(list(colliders or []))
    return P.ParticleSystem(kinds, list(forces or []), col, Int.Integrator(integrator), steps,
                            duration / steps, **kw)


def _run(system: P.ParticleSystem, seed: int, max_particles: int, on_step=None) -> P.SimResult:
    return P.Simulation(system, np.random.default_rng(seed), max_particles).run(on_step=on_step)


def _const(value) -> P.Sample:
    """The same value for every particle of a batch."""
    return lambda n, rng: np.array(np.broadcast_to(np.asarray(value, float), (n, *np.shape(value))))


def _spread(mean: float, spread: float) -> P.Sample:
    """Values uniform in ``mean ± spread``."""
    return lambda n, rng: mean + spread * rng.uniform(-1.0, 1.0, size=n)


def _slope(hs: list[float], errors: list[float]) -> float:
    return float(np.polyfit(np.log(hs), np.log(errors), 1)[0])


# ---------------------------------------------------------------------------------------------
# ODE integrators
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("method", "order"), [("euler", 1), ("midpoint", 2), ("rk4", 4)])
def test_global_error_order_on_exponential_decay(method: str, order: int) -> None:
    hs = [1 / 20, 1 / 40, 1 / 80, 1 / 160]
    errors = [
        abs(Int.solve_ode(lambda t, y: -y, np.array([1.0]), 1.0, h, method)[0] - math.exp(-1.0)) for h in hs
    ]
    assert abs(_slope(hs, errors) - order) < 0.05


def test_second_order_steppers_match_the_first_order_method_on_the_packed_state() -> None:
    # x'' = -4x as the first-order system (x, v): both forms must give the same RK4 numbers
    x0, v0 = np.array([[1.0, 0.5, -0.2]]), np.array([[0.0, 1.0, 0.3]])
    x1, v1 = Int.integrate((x0, v0), lambda t, x, v: -4.0 * x, "rk4", 0.01, 1.0)
    y1 = Int.solve_ode(lambda t, y: np.stack([y[1], -4.0 * y[0]]), np.stack([x0, v0]), 1.0, 0.01, "rk4")
    np.testing.assert_allclose(x1, y1[0], rtol=0, atol=1e-14)
    np.testing.assert_allclose(v1, y1[1], rtol=0, atol=1e-14)
    exact = x0 * math.cos(2.0) + v0 / 2.0 * math.sin(2.0)
    np.testing.assert_allclose(x1, exact, atol=1e-8)


def test_rk45_meets_its_tolerance_and_adapts_the_step() -> None:
    y = Int.solve_ode(lambda t, y: -y, np.array([1.0]), 1.0, 0.5, "rk45", rtol=1e-10, atol=1e-12)
    assert abs(y[0] - math.exp(-1.0)) < 1e-9
    x, v = np.array([[1.0, 0.0, 0.0]]), np.zeros((1, 3))
    x1, v1, taken, nxt = Int.step_rk45(lambda t, x, v: -100.0 * x, 0.0, x, v, 1.0, rtol=1e-8, atol=1e-10)
    assert taken < 1.0 and nxt > 0.0  # a step of 1 s on omega = 10 is rejected and shrunk
    assert abs(x1[0, 0] - math.cos(10.0 * taken)) < 1e-7


@pytest.mark.parametrize("k", [10.0, 3.0])
def test_explicit_euler_stability_threshold_and_implicit_decay(k: float) -> None:
    f = lambda t, y: -k * y  # noqa: E731
    jac = lambda t, y: np.array([[-k]])  # noqa: E731
    above, below = 2.0 / k * 1.05, 2.0 / k * 0.95
    assert abs(Int.solve_ode(f, np.array([1.0]), 400 * above, above, "euler")[0]) > 1e3
    trace: list[float] = []
    Int.solve_ode(f, np.array([1.0]), 400 * below, below, "euler", on_step=lambda t, y: trace.append(abs(y[0])))
    assert max(trace) <= 1.0
    for dt in (below, above, 10.0 / k, 1000.0 / k):
        decay: list[float] = []
        Int.solve_ode(
            f, np.array([1.0]), 20 * dt, dt, "implicit", jac=jac, on_step=lambda t, y: decay.append(y[0])
        )
        assert all(0.0 < b < a for a, b in zip([1.0] + decay, decay))
        assert decay[-1] == pytest.approx((1.0 / (1.0 + k * dt)) ** 20, rel=1e-12)


def test_spring_mass_oscillator_period_from_zero_crossings() -> None:
    # two unit masses on a spring of k = 20 oscillate with the reduced mass m = 0.5
    field = Fo.ForceField([Fo.springs([[0, 1]], 20.0, 1.0)], [1.0, 1.0])
    x0 = np.array([[0.0, 0.0, 0.0], [1.1, 0.0, 0.0]])
    times, stretch = [], []

    def record(t: float, x: np.ndarray, v: np.ndarray) -> None:
        times.append(t)
        stretch.append(x[1, 0] - x[0, 0] - 1.0)

    Int.integrate((x0, np.zeros((2, 3))), field, "rk4", 2e-3, 4.0, record)
    t, s = np.array(times), np.array(stretch)
    up = np.flatnonzero((s[:-1] < 0.0) & (s[1:] >= 0.0))
    crossings = t[up] + (t[up + 1] - t[up]) * (-s[up]) / (s[up + 1] - s[up])
    assert len(crossings) >= 4
    period = float(np.mean(np.diff(crossings)))
    assert abs(period - 0.993459) < 1e-4
    assert abs(period - 2.0 * math.pi * math.sqrt(0.5 / 20.0)) < 1e-6


def test_kepler_orbit_period_energy_and_rk4_drift() -> None:
    # two bodies of 0.5 (G M = 1), relative orbit a = 1, e = 0.5, starting at perihelion
    gravity = Fo.NBodyGravity(G=1.0)
    m = np.array([0.5, 0.5])
    vp = math.sqrt(3.0)  # sqrt(GM (1 + e) / (a (1 - e)))
    x0 = np.array([[-0.25, 0.0, 0.0], [0.25, 0.0, 0.0]])
    v0 = np.array([[0.0, -vp / 2, 0.0], [0.0, vp / 2, 0.0]])
    field = Fo.ForceField([gravity], m)

    def energy(x: np.ndarray, v: np.ndarray) -> float:
        return 0.5 * float(np.sum(m[:, None] * v * v)) + gravity.potential_energy(x, m)

    assert energy(x0, v0) == pytest.approx(-0.125, abs=1e-15)
    period = 2.0 * math.pi
    rel_y: list[tuple[float, float]] = []
    x1, v1 = Int.integrate(
        (x0, v0),
        field,
        "rk4",
        period / 1000,
        2 * period,
        lambda t, x, v: rel_y.append((t, x[1, 1] - x[0, 1])),
    )
    drift_per_orbit = abs(energy(x1, v1) - energy(x0, v0)) / 2
    assert drift_per_orbit < 1e-9
    t, y = np.array(rel_y).T
    up = np.flatnonzero((y[:-1] < 0.0) & (y[1:] >= 0.0))  # relative vector crosses +x axis
    crossing = t[up[0]] + (t[up[0] + 1] - t[up[0]]) * (-y[up[0]]) / (y[up[0] + 1] - y[up[0]])
    assert abs(crossing - period) < 1e-5
    np.testing.assert_allclose(x1, x0, atol=1e-6)
    np.testing.assert_allclose(m @ v1, [0.0, 0.0, 0.0], atol=1e-14)


def test_implicit_step_is_stable_where_explicit_euler_grows() -> None:
    field = Fo.ForceField([Fo.springs([[0, 1]], 1000.0, 1.0)], [1.0, 1.0])
    x0 = np.array([[0.0, 0.0, 0.0], [1.2, 0.0, 0.0]])

    def amplitude(integrator: str) -> float:
        x, _ = Int.integrate((x0, np.zeros((2, 3))), field, integrator, 0.1, 5.0)
        return abs(x[1, 0] - x[0, 0] - 1.0)

    assert amplitude("euler") > 1e6
    assert amplitude("implicit") < 0.2
    with pytest.raises(ValueError, match="ForceField"):
        Int.integrate((x0, np.zeros((2, 3))), lambda t, x, v: -x, "implicit", 0.1, 1.0)


def test_velocity_verlet_conserves_the_modified_oscillator_energy_exactly() -> None:
    # for x'' = -x, velocity Verlet conserves v^2/2 + (1 - h^2/4) x^2/2 exactly (no drift)
    h = 0.05
    x0, v0 = np.array([[1.0, 0.0, 0.0]]), np.zeros((1, 3))
    x1, v1 = Int.integrate((x0, v0), lambda t, x, v: -x, "verlet", h, 200.0)
    modified = 0.5 * v1[0, 0] ** 2 + 0.5 * (1 - h * h / 4) * x1[0, 0] ** 2
    assert abs(modified - 0.5 * (1 - h * h / 4)) < 1e-13


# ---------------------------------------------------------------------------------------------
# forces
# ---------------------------------------------------------------------------------------------


def _numeric_jacobian(fn, x: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    n = x.size
    jac = np.zeros((n, n))
    for k in range(n):
        dx = np.zeros(n)
        dx[k] = eps
        jac[:, k] = (
            fn((x.reshape(-1) + dx).reshape(x.shape)) - fn((x.reshape(-1) - dx).reshape(x.shape))
        ).reshape(-1) / (2 * eps)
    return jac


def _dense(blocks: list[Int.BlockJacobian], n: int, which: str) -> np.ndarray:
    out = np.zeros((3 * n, 3 * n))
    for blk in blocks:
        mat = getattr(blk, which)
        for r, c, b in zip(blk.rows, blk.cols, mat):
            out[3 * r : 3 * r + 3, 3 * c : 3 * c + 3] += b
    return out


def test_spring_and_attractor_jacobians_match_finite_differences() -> None:
    rng = np.random.default_rng(3)
    x = rng.normal(size=(4, 3))
    v = rng.normal(size=(4, 3))
    m = np.array([1.0, 2.0, 0.5, 3.0])
    spr = Fo.springs([[0, 1], [1, 2], [2, 3]], [10.0, 20.0, 5.0], 0.1, [0.3, 0.0, 1.0])  # all stretched
    att = Fo.Attractor((0.2, 0.1, -0.3), 2.0, softening=0.1)
    still = np.zeros_like(
        v
    )  # the x-derivative of the damping term is neglected (Baraff-Witkin): test at v = 0
    for force in (spr, att):
        field = Fo.ForceField([force], m)
        fx = lambda xx: field.force(0.0, xx, still)  # noqa: E731
        fv = lambda vv: field.force(0.0, x, vv)  # noqa: E731
        np.testing.assert_allclose(
            _dense(force.jacobian(0.0, x, still, m), 4, "dfdx"), _numeric_jacobian(fx, x), atol=1e-6
        )
        if isinstance(force, Fo.Springs):
            np.testing.assert_allclose(
                _dense(force.jacobian(0.0, x, v, m), 4, "dfdv"), _numeric_jacobian(fv, v), atol=1e-6
            )


def test_turbulence_is_divergence_free_with_the_requested_rms() -> None:
    rng = np.random.default_rng(7)
    turb = Fo.turbulence(0.5, 2.0, rng, modes=16)
    pts = rng.uniform(-5.0, 5.0, size=(200, 3))
    eps = 1e-5
    div = np.zeros(len(pts))
    for axis in range(3):
        d = np.zeros(3)
        d[axis] = eps
        div += (turb.field(0.0, pts + d)[:, axis] - turb.field(0.0, pts - d)[:, axis]) / (2 * eps)
    scale = np.abs(turb.field(0.0, pts)).max() / 2.0  # |grad u| ~ |u| / scale
    assert np.abs(div).max() < 1e-8 * scale
    many = rng.uniform(-50.0, 50.0, size=(40000, 3))
    rms = math.sqrt(float(np.mean(np.sum(turb.field(0.0, many) ** 2, axis=1))))
    assert rms == pytest.approx(0.5, rel=0.05)


def test_vortex_is_tangential_with_peak_strength_at_its_radius() -> None:
    vortex = Fo.Vortex(center=(1.0, 0.0, 2.0), axis=(0.0, 1.0, 0.0), strength=3.0, radius=0.5)
    x = np.array([[1.5, 0.7, 2.0], [1.0, -2.0, 2.5], [1.0, 0.0, 4.0]])
    a = np.zeros_like(x)
    vortex.accumulate(0.0, x, np.zeros_like(x), np.ones(3), np.ones(3), a)
    radial = x - np.array([1.0, 0.0, 2.0])
    radial[:, 1] = 0.0
    np.testing.assert_allclose(np.einsum("ij,ij->i", a, radial), 0.0, atol=1e-15)
    np.testing.assert_allclose(a[:, 1], 0.0, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(a, axis=1), [3.0, 3.0, 3.0 * 2 * 0.5 * 2.0 / (4.0 + 0.25)])


def test_affine_forces_fold_into_one_evaluation_with_the_right_values() -> None:
    m = np.array([1.0, 2.0, 4.0])
    v = np.array([[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, -3.0]])
    field = Fo.ForceField([Fo.Gravity((0.0, -G, 0.0)), Fo.Drag(0.5), Fo.Wind((2.0, 0.0, 0.0), 0.25)], m)
    expected = np.array([0.0, -G, 0.0]) + (-0.5 * v + 0.25 * (np.array([2.0, 0.0, 0.0]) - v)) / m[:, None]
    np.testing.assert_allclose(field(0.0, np.zeros((3, 3)), v), expected, rtol=1e-15)
    big = Fo.ForceField([Fo.Gravity((0.0, -G, 0.0)), Fo.Drag(0.1)], np.full(5000, 2.0))
    vb = np.random.default_rng(0).normal(size=(5000, 3))
    np.testing.assert_allclose(big(0.0, vb, vb), np.array([0.0, -G, 0.0]) - 0.05 * vb, rtol=1e-14)


# ---------------------------------------------------------------------------------------------
# collisions
# ---------------------------------------------------------------------------------------------


def test_1d_elastic_collision_gives_minus_two_and_two() -> None:
    v = Co.collide_particles(
        [[0.0, 0.0, 0.0], [0.9, 0.0, 0.0]], [[4.0, 0.0, 0.0], [0.0, 0.0, 0.0]], [1.0, 3.0], 0.5
    )
    np.testing.assert_allclose(v, [[-2.0, 0.0, 0.0], [2.0, 0.0, 0.0]], atol=1e-15)


def test_oblique_3d_collisions_conserve_momentum_and_energy() -> None:
    rng = np.random.default_rng(11)
    n_pairs = 300
    centres = 10.0 * np.stack(
        np.meshgrid(np.arange(10), np.arange(10), np.arange(3), indexing="ij"), -1
    ).reshape(-1, 3)
    offset = rng.normal(size=(n_pairs, 3))
    offset *= 0.9 / np.linalg.norm(offset, axis=1, keepdims=True)  # overlapping spheres of radius 0.5
    x = np.concatenate([centres - offset / 2, centres + offset / 2])
    v = rng.normal(size=(2 * n_pairs, 3)) * 3.0
    rel = v[:n_pairs] - v[n_pairs:]
    flip = np.einsum("ij,ij->i", rel, offset) < 0.0  # make every pair approach
    v[n_pairs:][flip] += 2.0 * rel[flip]
    m = rng.uniform(0.2, 5.0, size=2 * n_pairs)
    v1 = Co.collide_particles(x, v, m, 0.5)
    p0, p1 = m @ v, m @ v1
    e0, e1 = 0.5 * m @ np.sum(v * v, axis=1), 0.5 * m @ np.sum(v1 * v1, axis=1)
    assert np.linalg.norm(p1 - p0) <= 1e-12 * float(np.sum(m * np.linalg.norm(v, axis=1)))
    assert abs(e1 - e0) <= 1e-12 * e0
    assert not np.allclose(v1, v)  # the collisions happened
    approach = np.einsum("ij,ij->i", v1[:n_pairs] - v1[n_pairs:], offset)
    assert np.all(approach <= 1e-12)  # every pair now separates


def test_restitution_scales_the_normal_relative_velocity() -> None:
    v = Co.collide_particles(
        [[0, 0, 0], [0.5, 0.5, 0]], [[1.0, 1.0, 0.0], [-1.0, 0.0, 0.0]], [2.0, 1.0], 0.5, 0.25
    )
    n = np.array([1.0, 1.0, 0.0]) / math.sqrt(2.0)
    before = (np.array([1.0, 1.0, 0.0]) - np.array([-1.0, 0.0, 0.0])) @ n
    after = (v[0] - v[1]) @ n
    assert after == pytest.approx(-0.25 * before, rel=1e-14)


@pytest.mark.parametrize("integrator", ["rk4", "verlet", "midpoint", "rk45"])
def test_ball_bounce_apex_heights_scale_by_restitution_squared(integrator: str) -> None:
    c = 0.7
    system = _system(
        [P.ParticleKind(0, 0, "point", {"center": (0.0, 1.0, 0.0)}, count=1)],
        forces=[Fo.Gravity((0.0, -G, 0.0))],
        colliders=[Co.PlaneCollider((0.0, 1.0, 0.0), 0.0, restitution=c)],
        integrator=integrator,
        dt=1 / 240,
        duration=2.5,
    )
    samples: list[tuple[float, float]] = []
    _run(system, 0, 1, on_step=lambda t, x, v: samples.append((x[0, 1], v[0, 1])))
    y, vy = np.array(samples).T
    apex = y + vy * vy / (2 * G)  # ballistic apex of the current flight
    rebound = np.flatnonzero((vy[:-1] < 0.0) & (vy[1:] >= 0.0)) + 1
    heights = apex[rebound]
    assert len(heights) >= 4
    assert heights[0] == pytest.approx(c * c * 1.0, rel=1e-9)
    np.testing.assert_allclose(heights[1:] / heights[:-1], c * c, rtol=1e-6)
    assert y.min() >= 0.0


def test_plane_impact_friction_and_time_of_impact() -> None:
    # no gravity: straight flight into the plane y = 0 at 45 degrees
    plane = Co.PlaneCollider((0.0, 1.0, 0.0), 0.0, restitution=0.5, friction=0.2)
    x0, v0 = np.array([[0.0, 1.0, 0.0]]), np.array([[2.0, -2.0, 0.0]])
    dt = 0.75
    x1, v1 = x0 + v0 * dt, v0.copy()
    Co.resolve_collisions([plane], x0, v0, x1, v1, dt)
    vt = 2.0 - 0.2 * (1.0 + 0.5) * 2.0  # Coulomb: tangential loses mu |dv_n|
    np.testing.assert_allclose(v1, [[vt, 1.0, 0.0]], atol=1e-14)
    np.testing.assert_allclose(x1, [[1.0 + vt * 0.25, 0.25, 0.0]], atol=1e-14)  # hit at t = 0.5


def test_sphere_collider_outside_and_inside() -> None:
    ball = Co.SphereCollider((0.0, 0.0, 0.0), 1.0)
    x0, v0 = np.array([[0.0, 2.0, 0.0]]), np.array([[0.0, -10.0, 0.0]])
    x1, v1 = x0 + 0.15 * v0, v0.copy()
    Co.resolve_collisions([ball], x0, v0, x1, v1, 0.15)
    np.testing.assert_allclose(x1, [[0.0, 1.5, 0.0]], atol=1e-12)
    np.testing.assert_allclose(v1, [[0.0, 10.0, 0.0]], atol=1e-12)
    bowl = Co.SphereCollider((0.0, 0.0, 0.0), 1.0, inside=True, restitution=1.0)
    x0, v0 = np.array([[0.0, 0.0, 0.0]]), np.array([[0.0, 0.0, 4.0]])
    x1, v1 = x0 + 0.5 * v0, v0.copy()
    Co.resolve_collisions([bowl], x0, v0, x1, v1, 0.5)
    np.testing.assert_allclose(x1, [[0.0, 0.0, 0.0]], atol=1e-12)  # out to the wall at 0.25 s and back
    np.testing.assert_allclose(v1, [[0.0, 0.0, -4.0]], atol=1e-12)


def test_kill_collider_removes_particles() -> None:
    box = P.ParticleKind(0, 0, "box", {"center": (0.0, 1.0, 0.0), "size": (1.0, 0.2, 1.0)}, count=50)
    parts = dict(forces=[Fo.Gravity((0.0, -G, 0.0))],
                 colliders=[Co.PlaneCollider((0.0, 1.0, 0.0), 0.0, kill=True)], dt=1 / 120)
    short = _run(_system([box], duration=0.3, **parts), 1, 100)
    assert short.x.shape == (50, 3)  # not yet fallen 0.9 m: t = sqrt(1.8 / g) = 0.43 s
    done = _run(_system([box], duration=0.6, **parts), 1, 100)
    assert done.x.shape == (0, 3) and done.died == 50 and done.born == 50


# ---------------------------------------------------------------------------------------------
# emitters
# ---------------------------------------------------------------------------------------------


def test_spawn_counts_are_poisson_with_the_right_mean() -> None:
    counts = P.spawn_counts(1000.0, 0.01, 4000, np.random.default_rng(5))
    assert counts.shape == (4000,) and counts.dtype == np.int64
    assert abs(counts.mean() - 10.0) < 4 * math.sqrt(10.0 / 4000)
    assert abs(counts.var() - 10.0) < 1.0  # Poisson: variance = mean


def test_cone_directions_lie_in_the_cone_and_cover_the_cap_uniformly() -> None:
    axis = np.array([0.0, 1.0, 1.0]) / math.sqrt(2.0)
    dirs = P.sample_cone(axis, 20.0, 20000, np.random.default_rng(2))
    np.testing.assert_allclose(np.linalg.norm(dirs, axis=1), 1.0, atol=1e-12)
    cos_t = dirs @ axis
    assert cos_t.min() >= math.cos(math.radians(20.0)) - 1e-12
    mean, sd = (1 + math.cos(math.radians(20.0))) / 2, (1 - math.cos(math.radians(20.0))) / math.sqrt(12)
    assert abs(cos_t.mean() - mean) < 4 * sd / math.sqrt(len(cos_t))


def test_disc_emitter_points_lie_on_the_disc() -> None:
    centre, normal = np.array([1.0, 2.0, 3.0]), np.array([0.0, 0.6, 0.8])
    pos, vel = P.emit(
        "disc", 20000, np.random.default_rng(4), center=centre, radius=0.5, normal=normal, speed=2.0
    )
    rel = pos - centre
    np.testing.assert_allclose(rel @ normal, 0.0, atol=1e-12)
    r2 = np.sum(rel * rel, axis=1)
    assert r2.max() <= 0.25
    assert abs(r2.mean() - 0.125) < 4 * (0.25 / math.sqrt(12)) / math.sqrt(
        len(r2)
    )  # uniform area: r^2 ~ U(0, R^2)
    np.testing.assert_allclose(vel, np.broadcast_to(2.0 * normal, vel.shape), atol=1e-15)


def test_sphere_box_and_mesh_emitters() -> None:
    rng = np.random.default_rng(6)
    surf, vel = P.emit("sphere", 5000, rng, center=(1, 0, 0), radius=2.0, surface=True, speed=1.0)
    np.testing.assert_allclose(np.linalg.norm(surf - [1, 0, 0], axis=1), 2.0, rtol=1e-12)
    np.testing.assert_allclose(vel, (surf - [1, 0, 0]) / 2.0, atol=1e-12)  # radial
    vol, _ = P.emit("sphere", 20000, rng, radius=2.0)
    r3 = np.linalg.norm(vol, axis=1) ** 3 / 8.0  # uniform volume: (r/R)^3 ~ U(0, 1)
    assert r3.max() <= 1.0 and abs(r3.mean() - 0.5) < 4 * (1 / math.sqrt(12)) / math.sqrt(len(r3))
    box, _ = P.emit("box", 5000, rng, center=(0, 1, 0), size=(2, 4, 6))
    assert np.all(np.abs(box - [0, 1, 0]) <= [1, 2, 3])
    verts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [3, 0, 0], [3, 3, 0], [6, 0, 0]], dtype=float)
    faces = np.array([[0, 1, 2], [3, 5, 4]])  # areas 0.5 and 4.5
    pts, vel = P.emit("mesh", 20000, rng, vertices=verts, faces=faces, speed=1.0)
    frac_small = float(np.mean(pts[:, 0] + pts[:, 1] <= 1.0 + 1e-12))
    assert abs(frac_small - 0.1) < 4 * math.sqrt(0.09 / 20000)
    np.testing.assert_allclose(pts[:, 2], 0.0)
    np.testing.assert_allclose(np.abs(vel[:, 2]), 1.0)


def test_unknown_shape_and_bad_parameters_raise() -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="unknown emitter shape"):
        P.emit("torus", 3, rng)
    with pytest.raises(ValueError, match="half-angle"):
        P.sample_cone((0, 1, 0), 200.0, 3, rng)
    with pytest.raises(ValueError, match="non-zero"):
        P.emit("disc", 3, rng, normal=(0, 0, 0))


# ---------------------------------------------------------------------------------------------
# the particle-system driver
# ---------------------------------------------------------------------------------------------


def _fountain(**overrides) -> P.ParticleSystem:
    emitter = P.ParticleKind(
        0, 0, "disc", {"center": (0, 0, 0), "radius": 0.05, "normal": (0, 1, 0)},
        cone=((0.0, 1.0, 0.0), 10.0),
        rate=2000.0,
        lifetime=_spread(0.4, 0.1),
        speed=_spread(4.0, 0.4),
        mass=_const(0.01),
    )
    base = dict(
        forces=[Fo.Gravity((0, -G, 0)), Fo.Drag(0.001)],
        colliders=[Co.PlaneCollider((0, 1, 0), 0.0, restitution=0.4, friction=0.3)],
        integrator="rk4",
        dt=1 / 240,
        duration=0.5,
        trail_stride=1,
        trail_samples=4,
    )
    base.update(overrides)
    return _system([emitter], **base)


def test_simulate_is_deterministic_and_keeps_lifetimes() -> None:
    a = _run(_fountain(), 42, 5000)
    b = _run(_fountain(), 42, 5000)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.ids, b.ids)
    assert a.time == pytest.approx(0.5) and a.steps == 120
    assert np.all(a.age < a.life) and np.all(np.diff(a.ids) > 0)
    # steady state: alive ~ rate * mean lifetime; births in the last 0.4 s all still alive or dying
    assert 0.2 * 2000 * 0.4 < len(a.ids) < 2000 * 0.5
    assert a.born == len(a.ids) + a.died
    assert np.all(a.x[:, 1] >= 0.0)
    np.testing.assert_allclose(a.m, 0.01)
    steps_lived = np.round(a.age * 240.0)
    np.testing.assert_array_equal(a.age, steps_lived * (0.5 / 120))   # age = steps · h exactly
    # trails: the last 4 steps, and a birth row before them; the newest row is the state
    assert a.trail is not None and a.trail.shape == (5, len(a.ids), 3)
    np.testing.assert_array_equal(a.trail[-1], a.x)


def test_keyframes_interpolate_over_life() -> None:
    size = P.Keyframes(np.array([0.0, 0.5, 1.0]), np.array([1.0, 3.0, 0.0]))
    np.testing.assert_allclose(size.at(np.array([0.0, 0.25, 0.5, 0.75, 1.0])),
                               [1.0, 2.0, 3.0, 1.5, 0.0])
    colour = P.Keyframes(np.array([0.0, 1.0]), np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]))
    np.testing.assert_allclose(colour.at(np.array([0.25])), [[0.75, 0.0, 0.25]])
    with pytest.raises(ValueError, match="increase"):
        P.Keyframes(np.array([0.5, 0.2]), np.array([1.0, 0.0]))


def test_simulate_refuses_too_many_particles() -> None:
    with pytest.raises(P.SimulationError, match="more than the limit of 100") as err:
        _run(_fountain(), 0, 100)
    assert err.value.reason == "limit" and err.value.predicted > 900


def test_sub_emitters_fire_on_death_with_inherited_velocity() -> None:
    rocket = P.ParticleKind(0, 0, "point", {"center": (0, 0, 0)}, cone=((0, 1, 0), 0.0), count=5,
                            lifetime=_const(0.5), speed=_const(10.0), children=[1])
    sparks = P.ParticleKind(0, 1, count=12, lifetime=_const(10.0), inherit=1.0, trigger="death")
    system = _system([rocket, sparks], integrator="rk4", dt=0.01, duration=0.7)
    state = _run(system, 3, 100)
    assert np.all(state.kind == 1) and len(state.ids) == 60 and state.died == 5
    np.testing.assert_allclose(state.v, np.broadcast_to([0.0, 10.0, 0.0], (60, 3)), atol=1e-12)
    np.testing.assert_allclose(state.x[:, 1], 10.0 * 0.7, atol=1e-9)  # no forces: straight flight
    with pytest.raises(P.SimulationError, match="more than the limit"):
        _run(system, 3, 64)


def test_sub_emitters_on_hit_fire_only_for_particles_a_collider_killed() -> None:
    # two drops fall from 1 m at 2 m/s; one lives 0.2 s (dies in the air), the other hits a
    # killing floor at t = 0.5 s
    drop = P.ParticleKind(0, 0, "box", {"center": (0, 1, 0), "size": (0, 0, 0)}, count=2,
                          velocity=_const((0.0, -2.0, 0.0)),
                          lifetime=lambda n, rng: np.array([0.2, 5.0]), children=[1])
    splash = P.ParticleKind(0, 1, count=3, lifetime=_const(10.0), trigger="hit")
    system = _system([drop, splash], colliders=[Co.PlaneCollider((0, 1, 0), 0.0, kill=True)],
                     dt=0.01, duration=1.0)
    state = _run(system, 4, 100)
    assert state.died == 2 and len(state.ids) == 3 and np.all(state.kind == 1)
    np.testing.assert_allclose(state.x[:, 1], 0.0, atol=1e-9)   # born where the drop hit


def test_self_collision_in_the_driver_conserves_momentum() -> None:
    emitter = P.ParticleKind(0, 0, "box", {"center": (0, 0, 0), "size": (0.6, 0.6, 0.6)},
                             count=200, speed=_const(1.0))
    momenta: list[np.ndarray] = []
    hit = _run(_system([emitter], integrator="verlet", dt=0.01, duration=0.2,
                       colliders=P.Colliders([], self_radius=0.03, self_restitution=1.0)),
               12, 500, on_step=lambda t, x, v: momenta.append(v.sum(0)))
    np.testing.assert_allclose(momenta[-1], momenta[0], atol=1e-12)
    free = _run(_system([emitter], integrator="verlet", dt=0.01, duration=0.2), 12, 500)
    assert not np.allclose(hit.v, free.v)  # collisions did happen
    speed2 = lambda s: float(np.sum(s.v**2))  # noqa: E731
    assert speed2(hit) == pytest.approx(speed2(free), rel=1e-12)  # elastic, equal masses: energy kept


def test_pinned_particles_stay_where_they_were_born() -> None:
    emitter = P.ParticleKind(0, 0, "box", {"size": (1.0, 1.0, 1.0)}, count=3,
                             velocity=_const((1.0, 0.0, 0.0)))
    system = _system([emitter], forces=[Fo.Gravity((0, -G, 0))], dt=0.01, duration=0.5,
                     pins=np.array([1], dtype=np.int64))
    first = _run(dataclasses.replace(system, steps=1), 6, 10)
    state = _run(system, 6, 10)
    np.testing.assert_array_equal(state.x[1], first.x[1])
    np.testing.assert_array_equal(state.v[1], 0.0)
    np.testing.assert_allclose(state.v[[0, 2]], [[1.0, -G * 0.5, 0.0]] * 2, rtol=1e-12)
    with pytest.raises(P.SimulationError, match="pin: particle 3 is never born"):
        _run(dataclasses.replace(system, pins=np.array([3], dtype=np.int64)), 6, 10)


def test_bad_emitters_and_integrators_raise() -> None:
    bad_param = P.ParticleKind(0, 0, "sphere", {"radius": 1.0, "colour": 2}, count=1)
    with pytest.raises(P.SimulationError, match="unknown emitter parameter 'colour'") as err:
        _run(_system([bad_param]), 0, 10)
    assert err.value.reason == "emit" and err.value.kind == 0
    bad_radius = P.ParticleKind(0, 0, "sphere", {"radius": -1.0}, count=1)
    with pytest.raises(P.SimulationError, match="radius must be > 0") as err:
        _run(_system([bad_radius]), 0, 10)
    assert err.value.reason == "emit" and err.value.kind == 0
    with pytest.raises(ValueError, match="unknown integrator"):
        Int.integrate((np.zeros((1, 3)), np.zeros((1, 3))), lambda t, x, v: x, "leapfrog", 0.1, 1.0)


def test_springs_between_particle_ids_in_the_implicit_driver() -> None:
    # two particles tied by a damped spring (ids 0 and 1): momentum is conserved by the implicit
    # solve (spring blocks sum to zero) and the pair settles at the rest length
    emitter = P.ParticleKind(0, 0, "box", {"size": (1.0, 1.0, 1.0)}, count=2,
                             velocity=_const((1.0, 0.0, 0.0)), mass=_const(0.5))
    spring = Fo.IdSprings(np.array([[0, 1]]), np.array([50.0]), np.array([0.3]), np.array([2.0]))
    system = _system([emitter], forces=[spring], integrator="implicit", dt=0.01, duration=3.0)
    momenta: list[np.ndarray] = []
    state = _run(system, 5, 2, on_step=lambda t, x, v: momenta.append(0.5 * v.sum(0)))
    np.testing.assert_allclose(momenta[-1], [1.0, 0.0, 0.0], atol=1e-9)
    assert np.linalg.norm(state.x[1] - state.x[0]) == pytest.approx(0.3, abs=1e-3)
    far = Fo.IdSprings(np.array([[0, 2]]), np.array([50.0]), np.array([0.3]), np.array([2.0]))
    with pytest.raises(P.SimulationError, match="particle 2 is never born") as err:
        _run(dataclasses.replace(system, forces=[far]), 5, 2)
    assert err.value.force == 0


def test_a_nan_rest_length_is_measured_when_both_particles_are_alive() -> None:
    emitter = P.ParticleKind(0, 0, "box", {"size": (2.0, 2.0, 2.0)}, count=2)
    spring = Fo.IdSprings(np.array([[0, 1]]), np.array([50.0]), np.array([np.nan]), np.array([0.0]))
    system = _system([emitter], forces=[spring], dt=0.01, duration=1.0)
    sim = P.Simulation(system, np.random.default_rng(8), 2)
    first = sim.run(stop=1)
    d0 = float(np.linalg.norm(first.x[1] - first.x[0]))
    end = P.Simulation(system, np.random.default_rng(8), 2).run()
    assert float(np.linalg.norm(end.x[1] - end.x[0])) == pytest.approx(d0, rel=1e-9)  # at rest
    assert np.isnan(spring.rest[0])       # the system's spring is not changed by a run
