"""Unit tests of the particle kernel: published values (shared/reference/VALUES.md), derived facts."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from procc.compiler.kernels import particles as P

G = 9.81


def _slope(hs: list[float], errors: list[float]) -> float:
    return float(np.polyfit(np.log(hs), np.log(errors), 1)[0])


# ---------------------------------------------------------------------------------------------
# ODE integrators
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("method", "order"), [("euler", 1), ("midpoint", 2), ("rk4", 4)])
def test_global_error_order_on_exponential_decay(method: str, order: int) -> None:
    hs = [1 / 20, 1 / 40, 1 / 80, 1 / 160]
    errors = [
        abs(P.solve_ode(lambda t, y: -y, np.array([1.0]), 1.0, h, method)[0] - math.exp(-1.0)) for h in hs
    ]
    assert abs(_slope(hs, errors) - order) < 0.05


def test_second_order_steppers_match_the_first_order_method_on_the_packed_state() -> None:
    # x'' = -4x as the first-order system (x, v): both forms must give the same RK4 numbers
    x0, v0 = np.array([[1.0, 0.5, -0.2]]), np.array([[0.0, 1.0, 0.3]])
    x1, v1 = P.integrate((x0, v0), lambda t, x, v: -4.0 * x, "rk4", 0.01, 1.0)
    y1 = P.solve_ode(lambda t, y: np.stack([y[1], -4.0 * y[0]]), np.stack([x0, v0]), 1.0, 0.01, "rk4")
    np.testing.assert_allclose(x1, y1[0], rtol=0, atol=1e-14)
    np.testing.assert_allclose(v1, y1[1], rtol=0, atol=1e-14)
    exact = x0 * math.cos(2.0) + v0 / 2.0 * math.sin(2.0)
    np.testing.assert_allclose(x1, exact, atol=1e-8)


def test_rk45_meets_its_tolerance_and_adapts_the_step() -> None:
    y = P.solve_ode(lambda t, y: -y, np.array([1.0]), 1.0, 0.5, "rk45", rtol=1e-10, atol=1e-12)
    assert abs(y[0] - math.exp(-1.0)) < 1e-9
    x, v = np.array([[1.0, 0.0, 0.0]]), np.zeros((1, 3))
    x1, v1, taken, nxt = P.step_rk45(lambda t, x, v: -100.0 * x, 0.0, x, v, 1.0, rtol=1e-8, atol=1e-10)
    assert taken < 1.0 and nxt > 0.0  # a step of 1 s on omega = 10 is rejected and shrunk
    assert abs(x1[0, 0] - math.cos(10.0 * taken)) < 1e-7


@pytest.mark.parametrize("k", [10.0, 3.0])
def test_explicit_euler_stability_threshold_and_implicit_decay(k: float) -> None:
    f = lambda t, y: -k * y  # noqa: E731
    jac = lambda t, y: np.array([[-k]])  # noqa: E731
    above, below = 2.0 / k * 1.05, 2.0 / k * 0.95
    assert abs(P.solve_ode(f, np.array([1.0]), 400 * above, above, "euler")[0]) > 1e3
    trace: list[float] = []
    P.solve_ode(f, np.array([1.0]), 400 * below, below, "euler", on_step=lambda t, y: trace.append(abs(y[0])))
    assert max(trace) <= 1.0
    for dt in (below, above, 10.0 / k, 1000.0 / k):
        decay: list[float] = []
        P.solve_ode(
            f, np.array([1.0]), 20 * dt, dt, "implicit", jac=jac, on_step=lambda t, y: decay.append(y[0])
        )
        assert all(0.0 < b < a for a, b in zip([1.0] + decay, decay))
        assert decay[-1] == pytest.approx((1.0 / (1.0 + k * dt)) ** 20, rel=1e-12)


def test_spring_mass_oscillator_period_from_zero_crossings() -> None:
    # two unit masses on a spring of k = 20 oscillate with the reduced mass m = 0.5
    field = P.ForceField([P.springs([[0, 1]], 20.0, 1.0)], [1.0, 1.0])
    x0 = np.array([[0.0, 0.0, 0.0], [1.1, 0.0, 0.0]])
    times, stretch = [], []

    def record(t: float, x: np.ndarray, v: np.ndarray) -> None:
        times.append(t)
        stretch.append(x[1, 0] - x[0, 0] - 1.0)

    P.integrate((x0, np.zeros((2, 3))), field, "rk4", 2e-3, 4.0, record)
    t, s = np.array(times), np.array(stretch)
    up = np.flatnonzero((s[:-1] < 0.0) & (s[1:] >= 0.0))
    crossings = t[up] + (t[up + 1] - t[up]) * (-s[up]) / (s[up + 1] - s[up])
    assert len(crossings) >= 4
    period = float(np.mean(np.diff(crossings)))
    assert abs(period - 0.993459) < 1e-4
    assert abs(period - 2.0 * math.pi * math.sqrt(0.5 / 20.0)) < 1e-6


def test_kepler_orbit_period_energy_and_rk4_drift() -> None:
    # two bodies of 0.5 (G M = 1), relative orbit a = 1, e = 0.5, starting at perihelion
    gravity = P.NBodyGravity(G=1.0)
    m = np.array([0.5, 0.5])
    vp = math.sqrt(3.0)  # sqrt(GM (1 + e) / (a (1 - e)))
    x0 = np.array([[-0.25, 0.0, 0.0], [0.25, 0.0, 0.0]])
    v0 = np.array([[0.0, -vp / 2, 0.0], [0.0, vp / 2, 0.0]])
    field = P.ForceField([gravity], m)

    def energy(x: np.ndarray, v: np.ndarray) -> float:
        return 0.5 * float(np.sum(m[:, None] * v * v)) + gravity.potential_energy(x, m)

    assert energy(x0, v0) == pytest.approx(-0.125, abs=1e-15)
    period = 2.0 * math.pi
    rel_y: list[tuple[float, float]] = []
    x1, v1 = P.integrate(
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
    field = P.ForceField([P.springs([[0, 1]], 1000.0, 1.0)], [1.0, 1.0])
    x0 = np.array([[0.0, 0.0, 0.0], [1.2, 0.0, 0.0]])

    def amplitude(integrator: str) -> float:
        x, _ = P.integrate((x0, np.zeros((2, 3))), field, integrator, 0.1, 5.0)
        return abs(x[1, 0] - x[0, 0] - 1.0)

    assert amplitude("euler") > 1e6
    assert amplitude("implicit") < 0.2
    with pytest.raises(ValueError, match="ForceField"):
        P.integrate((x0, np.zeros((2, 3))), lambda t, x, v: -x, "implicit", 0.1, 1.0)


def test_velocity_verlet_conserves_the_modified_oscillator_energy_exactly() -> None:
    # for x'' = -x, velocity Verlet conserves v^2/2 + (1 - h^2/4) x^2/2 exactly (no drift)
    h = 0.05
    x0, v0 = np.array([[1.0, 0.0, 0.0]]), np.zeros((1, 3))
    x1, v1 = P.integrate((x0, v0), lambda t, x, v: -x, "verlet", h, 200.0)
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


def _dense(blocks: list[P.BlockJacobian], n: int, which: str) -> np.ndarray:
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
    spr = P.springs([[0, 1], [1, 2], [2, 3]], [10.0, 20.0, 5.0], 0.1, [0.3, 0.0, 1.0])  # all stretched
    att = P.Attractor((0.2, 0.1, -0.3), 2.0, softening=0.1)
    still = np.zeros_like(
        v
    )  # the x-derivative of the damping term is neglected (Baraff-Witkin): test at v = 0
    for force in (spr, att):
        field = P.ForceField([force], m)
        fx = lambda xx: field.force(0.0, xx, still)  # noqa: E731
        fv = lambda vv: field.force(0.0, x, vv)  # noqa: E731
        np.testing.assert_allclose(
            _dense(force.jacobian(0.0, x, still, m), 4, "dfdx"), _numeric_jacobian(fx, x), atol=1e-6
        )
        if isinstance(force, P.Springs):
            np.testing.assert_allclose(
                _dense(force.jacobian(0.0, x, v, m), 4, "dfdv"), _numeric_jacobian(fv, v), atol=1e-6
            )


def test_turbulence_is_divergence_free_with_the_requested_rms() -> None:
    rng = np.random.default_rng(7)
    turb = P.turbulence(0.5, 2.0, rng, modes=16)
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
    vortex = P.Vortex(center=(1.0, 0.0, 2.0), axis=(0.0, 1.0, 0.0), strength=3.0, radius=0.5)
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
    field = P.ForceField([P.Gravity((0.0, -G, 0.0)), P.Drag(0.5), P.Wind((2.0, 0.0, 0.0), 0.25)], m)
    expected = np.array([0.0, -G, 0.0]) + (-0.5 * v + 0.25 * (np.array([2.0, 0.0, 0.0]) - v)) / m[:, None]
    np.testing.assert_allclose(field(0.0, np.zeros((3, 3)), v), expected, rtol=1e-15)
    big = P.ForceField([P.Gravity((0.0, -G, 0.0)), P.Drag(0.1)], np.full(5000, 2.0))
    vb = np.random.default_rng(0).normal(size=(5000, 3))
    np.testing.assert_allclose(big(0.0, vb, vb), np.array([0.0, -G, 0.0]) - 0.05 * vb, rtol=1e-14)


# ---------------------------------------------------------------------------------------------
# collisions
# ---------------------------------------------------------------------------------------------


def test_1d_elastic_collision_gives_minus_two_and_two() -> None:
    v = P.collide_particles(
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
    v1 = P.collide_particles(x, v, m, 0.5)
    p0, p1 = m @ v, m @ v1
    e0, e1 = 0.5 * m @ np.sum(v * v, axis=1), 0.5 * m @ np.sum(v1 * v1, axis=1)
    assert np.linalg.norm(p1 - p0) <= 1e-12 * float(np.sum(m * np.linalg.norm(v, axis=1)))
    assert abs(e1 - e0) <= 1e-12 * e0
    assert not np.allclose(v1, v)  # the collisions happened
    approach = np.einsum("ij,ij->i", v1[:n_pairs] - v1[n_pairs:], offset)
    assert np.all(approach <= 1e-12)  # every pair now separates


def test_restitution_scales_the_normal_relative_velocity() -> None:
    v = P.collide_particles(
        [[0, 0, 0], [0.5, 0.5, 0]], [[1.0, 1.0, 0.0], [-1.0, 0.0, 0.0]], [2.0, 1.0], 0.5, 0.25
    )
    n = np.array([1.0, 1.0, 0.0]) / math.sqrt(2.0)
    before = (np.array([1.0, 1.0, 0.0]) - np.array([-1.0, 0.0, 0.0])) @ n
    after = (v[0] - v[1]) @ n
    assert after == pytest.approx(-0.25 * before, rel=1e-14)


@pytest.mark.parametrize("integrator", ["rk4", "verlet", "midpoint", "rk45"])
def test_ball_bounce_apex_heights_scale_by_restitution_squared(integrator: str) -> None:
    c = 0.7
    spec = P.ParticleSystemSpec(
        emitters=(P.EmitterSpec(shape="point", params={"center": (0.0, 1.0, 0.0)}, count=1),),
        forces=(P.Gravity((0.0, -G, 0.0)),),
        colliders=(P.PlaneCollider((0.0, 1.0, 0.0), 0.0, restitution=c),),
        integrator=integrator,
        dt=1 / 240,
        duration=2.5,
    )
    samples: list[tuple[float, float]] = []
    P.simulate(
        spec,
        np.random.default_rng(0),
        max_particles=1,
        on_step=lambda t, x, v: samples.append((x[0, 1], v[0, 1])),
    )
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
    plane = P.PlaneCollider((0.0, 1.0, 0.0), 0.0, restitution=0.5, friction=0.2)
    x0, v0 = np.array([[0.0, 1.0, 0.0]]), np.array([[2.0, -2.0, 0.0]])
    dt = 0.75
    x1, v1 = x0 + v0 * dt, v0.copy()
    P.resolve_collisions([plane], x0, v0, x1, v1, dt)
    vt = 2.0 - 0.2 * (1.0 + 0.5) * 2.0  # Coulomb: tangential loses mu |dv_n|
    np.testing.assert_allclose(v1, [[vt, 1.0, 0.0]], atol=1e-14)
    np.testing.assert_allclose(x1, [[1.0 + vt * 0.25, 0.25, 0.0]], atol=1e-14)  # hit at t = 0.5


def test_sphere_collider_outside_and_inside() -> None:
    ball = P.SphereCollider((0.0, 0.0, 0.0), 1.0)
    x0, v0 = np.array([[0.0, 2.0, 0.0]]), np.array([[0.0, -10.0, 0.0]])
    x1, v1 = x0 + 0.15 * v0, v0.copy()
    P.resolve_collisions([ball], x0, v0, x1, v1, 0.15)
    np.testing.assert_allclose(x1, [[0.0, 1.5, 0.0]], atol=1e-12)
    np.testing.assert_allclose(v1, [[0.0, 10.0, 0.0]], atol=1e-12)
    bowl = P.SphereCollider((0.0, 0.0, 0.0), 1.0, inside=True, restitution=1.0)
    x0, v0 = np.array([[0.0, 0.0, 0.0]]), np.array([[0.0, 0.0, 4.0]])
    x1, v1 = x0 + 0.5 * v0, v0.copy()
    P.resolve_collisions([bowl], x0, v0, x1, v1, 0.5)
    np.testing.assert_allclose(x1, [[0.0, 0.0, 0.0]], atol=1e-12)  # out to the wall at 0.25 s and back
    np.testing.assert_allclose(v1, [[0.0, 0.0, -4.0]], atol=1e-12)


def test_kill_collider_removes_particles() -> None:
    spec = P.ParticleSystemSpec(
        emitters=(
            P.EmitterSpec(shape="box", params={"center": (0.0, 1.0, 0.0), "size": (1.0, 0.2, 1.0)}, count=50),
        ),
        forces=(P.Gravity((0.0, -G, 0.0)),),
        colliders=(P.PlaneCollider((0.0, 1.0, 0.0), 0.0, kill=True),),
        integrator="rk4",
        dt=1 / 120,
        duration=0.3,
    )
    short = P.simulate(spec, np.random.default_rng(1), max_particles=100)
    assert short.positions.shape == (50, 3)  # not yet fallen 0.9 m: t = sqrt(1.8 / g) = 0.43 s
    done = P.simulate(dataclasses.replace(spec, duration=0.6), np.random.default_rng(1), max_particles=100)
    assert done.positions.shape == (0, 3)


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


def _fountain(**overrides) -> P.ParticleSystemSpec:
    emitter = P.EmitterSpec(
        shape="disc",
        params={"center": (0, 0, 0), "radius": 0.05, "normal": (0, 1, 0)},
        rate=2000.0,
        lifetime=0.4,
        lifetime_spread=0.1,
        speed=4.0,
        speed_spread=0.4,
        cone_axis=(0.0, 1.0, 0.0),
        cone_angle_deg=10.0,
        mass=0.01,
        size=P.Keyframes(np.array([0.0, 1.0]), np.array([1.0, 0.0])),
    )
    base = dict(
        emitters=(emitter,),
        forces=(P.Gravity((0, -G, 0)), P.Drag(0.001)),
        colliders=(P.PlaneCollider((0, 1, 0), 0.0, restitution=0.4, friction=0.3),),
        integrator="rk4",
        dt=1 / 240,
        duration=0.5,
        trail_length=4,
    )
    base.update(overrides)
    return P.ParticleSystemSpec(**base)


def test_simulate_is_deterministic_and_keeps_lifetimes() -> None:
    a = P.simulate(_fountain(), np.random.default_rng(42), max_particles=5000)
    b = P.simulate(_fountain(), np.random.default_rng(42), max_particles=5000)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.ids, b.ids)
    assert a.time == pytest.approx(0.5)
    assert np.all(a.ages < a.lifetimes) and np.all(np.diff(a.ids) > 0)
    # steady state: alive ~ rate * mean lifetime; births in the last 0.4 s all still alive or dying
    assert 0.2 * 2000 * 0.4 < len(a.ids) < 2000 * 0.5
    assert np.all(a.positions[:, 1] >= 0.0)
    np.testing.assert_allclose(a.sizes, 1.0 - a.ages / a.lifetimes)
    assert a.trail is not None and a.trail.shape == (4, len(a.ids), 3)
    np.testing.assert_array_equal(a.trail[-1], a.positions)


def test_simulate_refuses_too_many_particles() -> None:
    with pytest.raises(ValueError, match="max_particles"):
        P.simulate(_fountain(), np.random.default_rng(0), max_particles=100)


def test_sub_emitters_fire_on_death_with_inherited_velocity() -> None:
    rocket = P.EmitterSpec(
        shape="point",
        params={"center": (0, 0, 0)},
        count=5,
        lifetime=0.5,
        speed=10.0,
        cone_axis=(0, 1, 0),
        cone_angle_deg=0.0,
        on_death=P.SubEmitterSpec(count=12, speed=0.0, lifetime=10.0, inherit_velocity=1.0),
    )
    spec = P.ParticleSystemSpec(emitters=(rocket,), integrator="rk4", dt=0.01, duration=0.7)
    state = P.simulate(spec, np.random.default_rng(3), max_particles=100)
    assert np.all(state.generation == 1) and len(state.ids) == 60
    np.testing.assert_allclose(state.velocities, np.broadcast_to([0.0, 10.0, 0.0], (60, 3)), atol=1e-12)
    np.testing.assert_allclose(state.positions[:, 1], 10.0 * 0.7, atol=1e-9)  # no forces: straight flight
    with pytest.raises(ValueError, match="max_particles"):
        P.simulate(spec, np.random.default_rng(3), max_particles=64)


def test_self_collision_in_the_driver_conserves_momentum() -> None:
    emitter = P.EmitterSpec(
        shape="box", params={"center": (0, 0, 0), "size": (0.6, 0.6, 0.6)}, count=200, speed=1.0
    )
    spec = P.ParticleSystemSpec(
        emitters=(emitter,),
        integrator="verlet",
        dt=0.01,
        duration=0.2,
        self_collision=P.SelfCollision(radius=0.03, restitution=1.0),
    )
    momenta: list[np.ndarray] = []
    hit = P.simulate(
        spec, np.random.default_rng(12), max_particles=500, on_step=lambda t, x, v: momenta.append(v.sum(0))
    )
    np.testing.assert_allclose(momenta[-1], momenta[0], atol=1e-12)
    free = P.simulate(
        dataclasses.replace(spec, self_collision=None), np.random.default_rng(12), max_particles=500
    )
    assert not np.allclose(hit.velocities, free.velocities)  # collisions did happen
    speed2 = lambda s: float(np.sum(s.velocities**2))  # noqa: E731
    assert speed2(hit) == pytest.approx(speed2(free), rel=1e-12)  # elastic, equal masses: energy kept


def test_bad_emitter_specs_raise() -> None:
    rng = np.random.default_rng(0)
    bad_param = P.EmitterSpec(shape="sphere", params={"radius": 1.0, "colour": 2}, count=1)
    with pytest.raises(ValueError, match="unknown emitter parameter 'colour'"):
        P.simulate(P.ParticleSystemSpec(emitters=(bad_param,)), rng, max_particles=10)
    bad_life = P.EmitterSpec(count=1, lifetime=1.0, lifetime_spread=1.5)
    with pytest.raises(ValueError, match="lifetime spread"):
        P.simulate(P.ParticleSystemSpec(emitters=(bad_life,)), rng, max_particles=10)
    with pytest.raises(ValueError, match="unknown integrator"):
        P.simulate(
            P.ParticleSystemSpec(emitters=(P.EmitterSpec(count=1),), integrator="leapfrog"),
            rng,
            max_particles=10,
        )


def test_springs_between_particle_ids_in_the_implicit_driver() -> None:
    # two particles tied by a damped spring (ids 0 and 1): momentum is conserved by the implicit
    # solve (spring blocks sum to zero) and the pair settles at the rest length
    emitter = P.EmitterSpec(
        shape="box", params={"size": (1.0, 1.0, 1.0)}, count=2, velocity=(1.0, 0.0, 0.0), mass=0.5
    )
    spring = P.springs([[0, 1]], 50.0, 0.3, 2.0)
    spec = P.ParticleSystemSpec(
        emitters=(emitter,), forces=(spring,), integrator="implicit", dt=0.01, duration=3.0
    )
    momenta: list[np.ndarray] = []
    state = P.simulate(
        spec,
        np.random.default_rng(5),
        max_particles=2,
        on_step=lambda t, x, v: momenta.append(0.5 * v.sum(0)),
    )
    np.testing.assert_allclose(momenta[-1], [1.0, 0.0, 0.0], atol=1e-9)
    assert np.linalg.norm(state.positions[1] - state.positions[0]) == pytest.approx(0.3, abs=1e-3)


