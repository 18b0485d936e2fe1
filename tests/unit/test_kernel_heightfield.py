"""Unit tests of the heightfield collider kernel: plane equivalences and derived geometric facts."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from procc.compiler.kernels import collide as Co
from procc.compiler.kernels import forces as Fo
from procc.compiler.kernels import particles as P
from procc.compiler.kernels.heightfield import HeightfieldCollider
from procc.compiler.kernels.integrate import Integrator

G = 9.81


def _system(kinds: list[P.ParticleKind], colliders: list, integrator: Integrator, dt: float,
            duration: float) -> P.ParticleSystem:
    """Gravity and ``colliders`` over ``duration`` in equal steps of at most ``dt``."""
    steps = math.ceil(duration / dt - 1e-9)
    return P.ParticleSystem(kinds, [Fo.Gravity((0.0, -G, 0.0))], P.Colliders(colliders), integrator,
                            steps, duration / steps)
GRAV = np.array([0.0, -G, 0.0])


def _ballistic(x0: np.ndarray, v0: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact constant-gravity step."""
    return x0 + v0 * dt + 0.5 * GRAV * dt * dt, v0 + GRAV * dt


def _sine_field(n: int = 33) -> HeightfieldCollider:
    x = np.linspace(-2.0, 2.0, n)
    z = np.linspace(-1.5, 1.5, n)
    h = 0.3 * np.sin(2.0 * x)[None, :] * np.cos(3.0 * z)[:, None]
    return HeightfieldCollider(h, 4.0, 3.0, center=(0.0, 0.1, 0.0), restitution=1.0)


# ---------------------------------------------------------------------------------------------
# flat grid == horizontal plane
# ---------------------------------------------------------------------------------------------


def test_flat_heightfield_time_of_impact_equals_the_plane() -> None:
    rng = np.random.default_rng(3)
    flat = HeightfieldCollider(np.full((4, 6), 0.75), 6.0, 4.0, center=(0.5, -0.5, -0.25))
    plane = Co.PlaneCollider((0.0, 1.0, 0.0), 0.25)
    n, dt = 400, 0.05
    xs = np.column_stack([rng.uniform(-2, 3, n), rng.uniform(0.26, 0.6, n), rng.uniform(-2, 1.5, n)])
    vs = rng.normal(0.0, 3.0, (n, 3))
    vs[:, 1] = rng.uniform(-12.0, -1.0, n)
    acc = np.tile(GRAV, (n, 1))
    rem = np.full(n, dt)
    # exact ballistic end points (parabola root) and symplectic-Euler end points, which the
    # parabola may miss (the straight segment xs -> x_end is searched then, as the plane does)
    ends = [_ballistic(xs, vs, dt)[0], xs + (vs + GRAV * dt) * dt]
    checked = 0
    for x_end in ends:
        inside = plane.distance(x_end) < 0.0
        args = (xs[inside], vs[inside], acc[inside], rem[inside], x_end[inside])
        got, want = flat.time_of_impact(*args), plane.time_of_impact(*args)
        np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-12 * dt)
        assert np.all(got <= want + 1e-15)  # the last free time of the bracket
        checked += int(inside.sum())
    assert checked > 300
    # a start on or below the surface is an impact at 0
    on = np.array([[0.0, 0.25, 0.0], [0.0, 0.1, 0.0]])
    assert np.array_equal(flat.time_of_impact(on, -on, np.zeros_like(on), np.ones(2), on), [0.0, 0.0])


def test_flat_heightfield_response_equals_the_plane() -> None:
    rng = np.random.default_rng(5)
    flat = HeightfieldCollider(np.zeros((3, 3)), 10.0, 10.0, restitution=0.6, friction=0.3)
    plane = Co.PlaneCollider((0.0, 1.0, 0.0), 0.0, restitution=0.6, friction=0.3)
    n, dt = 300, 1.0 / 60.0
    x0 = np.column_stack([rng.uniform(-3, 3, n), rng.uniform(0.0, 0.2, n), rng.uniform(-3, 3, n)])
    v0 = np.column_stack([rng.normal(0, 2, n), rng.uniform(-15.0, -1.0, n), rng.normal(0, 2, n)])
    x1, v1 = _ballistic(x0, v0, dt)
    assert np.count_nonzero(x1[:, 1] < 0.0) > 100
    results = []
    for col in (flat, plane):
        xa, va = x1.copy(), v1.copy()
        killed = Co.resolve_collisions([col], x0, v0, xa, va, dt)
        assert not killed.any()
        results.append((xa, va))
    np.testing.assert_allclose(results[0][0], results[1][0], rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(results[0][1], results[1][1], rtol=0.0, atol=1e-10)


@pytest.mark.parametrize("integrator", ["rk4", "verlet"])
def test_ball_bounce_on_a_flat_grid_scales_apex_heights_by_restitution_squared(integrator: str) -> None:
    c = 0.7
    ground = HeightfieldCollider(np.full((3, 4), 0.5), 8.0, 8.0, center=(1.0, -0.25, 2.0), restitution=c)
    system = _system([P.ParticleKind(0, 0, "point", {"center": (0.3, 1.25, 1.7)}, count=1)],
                     [ground], Integrator(integrator), dt=1 / 240, duration=2.5)
    samples: list[tuple[float, float]] = []
    P.Simulation(system, np.random.default_rng(0), 1).run(
        on_step=lambda t, x, v: samples.append((x[0, 1], v[0, 1])))
    y, vy = np.array(samples).T
    ground_y = 0.25
    apex = y - ground_y + vy * vy / (2 * G)  # ballistic apex of the current flight above ground
    rebound = np.flatnonzero((vy[:-1] < 0.0) & (vy[1:] >= 0.0)) + 1
    heights = apex[rebound]
    assert len(heights) >= 4
    assert heights[0] == pytest.approx(c * c * 1.0, rel=1e-9)
    np.testing.assert_allclose(heights[1:] / heights[:-1], c * c, rtol=1e-6)
    assert y.min() >= ground_y


# ---------------------------------------------------------------------------------------------
# a tilted plane (z-ramp): analytic distance and normal, same response as the plane
# ---------------------------------------------------------------------------------------------


def test_z_ramp_gives_the_analytic_distance_and_normal() -> None:
    s, cy, cz = 0.5, 0.2, 1.0  # h = cy + s (z - cz)
    zs = np.linspace(cz - 2.0, cz + 2.0, 5)
    grid = np.repeat((s * (zs - cz))[:, None], 3, axis=1)
    ramp = HeightfieldCollider(grid, 6.0, 4.0, center=(0.0, cy, cz))
    rng = np.random.default_rng(7)
    pts = np.column_stack(
        [rng.uniform(-3, 3, 200), rng.uniform(-2, 2, 200), rng.uniform(cz - 2, cz + 2, 200)]
    )
    root = math.sqrt(1.0 + s * s)
    want = (pts[:, 1] - cy - s * (pts[:, 2] - cz)) / root
    np.testing.assert_allclose(ramp.distance(pts), want, atol=1e-14)
    normal = np.tile([0.0, 1.0 / root, -s / root], (200, 1))
    np.testing.assert_allclose(ramp.normal_at(pts), normal, atol=1e-15)
    proj = ramp.project(pts)
    below = pts[:, 1] < cy + s * (pts[:, 2] - cz)
    assert 50 < below.sum() < 150
    np.testing.assert_allclose(proj[below, 1], cy + s * (pts[below, 2] - cz), atol=1e-14)
    assert np.array_equal(proj[~below], pts[~below])
    assert np.all(ramp.distance(proj) >= 0.0)
    np.testing.assert_allclose(proj[:, [0, 2]], pts[:, [0, 2]], rtol=0, atol=0)  # vertical moves


def test_z_ramp_bounce_matches_the_tilted_plane_collider() -> None:
    s = 0.4
    zs = np.linspace(-5.0, 5.0, 6)
    grid = np.repeat((s * zs)[:, None], 2, axis=1)
    ramp = HeightfieldCollider(grid, 10.0, 10.0, restitution=0.8, friction=0.1)
    plane = Co.PlaneCollider((0.0, 1.0, -s), 0.0, restitution=0.8, friction=0.1)
    rng = np.random.default_rng(11)
    n, dt = 200, 1.0 / 50.0
    x0 = np.column_stack([rng.uniform(-3, 3, n), np.zeros(n), rng.uniform(-3, 3, n)])
    x0[:, 1] = s * x0[:, 2] + rng.uniform(0.0, 0.1, n)
    v0 = np.column_stack([rng.normal(0, 2, n), rng.uniform(-12.0, -2.0, n), rng.normal(0, 2, n)])
    x1, v1 = _ballistic(x0, v0, dt)
    assert np.count_nonzero(plane.distance(x1) < 0.0) > 60
    results = []
    for col in (ramp, plane):
        xa, va = x1.copy(), v1.copy()
        Co.resolve_collisions([col], x0, v0, xa, va, dt)
        results.append((xa, va))
    np.testing.assert_allclose(results[0][0], results[1][0], rtol=0.0, atol=1e-11)
    np.testing.assert_allclose(results[0][1], results[1][1], rtol=0.0, atol=1e-9)


# ---------------------------------------------------------------------------------------------
# bilinear geometry, border clamping
# ---------------------------------------------------------------------------------------------


def test_nodes_cells_and_gradient_of_the_bilinear_surface() -> None:
    rng = np.random.default_rng(2)
    h = rng.uniform(-1.0, 1.0, (4, 5))
    col = HeightfieldCollider(h, 8.0, 3.0, center=(1.0, 0.5, -1.0))
    gx, gz = np.meshgrid(np.linspace(-3.0, 5.0, 5), np.linspace(-2.5, 0.5, 4))
    np.testing.assert_allclose(col.height(gx, gz), 0.5 + h, atol=1e-15)  # grid nodes
    # a point inside cell (row 1, column 2) at fractions fu = 0.25, fw = 0.6
    fu, fw = 0.25, 0.6
    x, z = -3.0 + 2.0 * (2 + fu), -2.5 + 1.0 * (1 + fw)
    want = 0.5 + (1 - fw) * ((1 - fu) * h[1, 2] + fu * h[1, 3]) + fw * ((1 - fu) * h[2, 2] + fu * h[2, 3])
    assert float(col.height(x, z)) == pytest.approx(want, abs=1e-15)
    hx = ((1 - fw) * (h[1, 3] - h[1, 2]) + fw * (h[2, 3] - h[2, 2])) / 2.0  # cell 2 wide in x
    hz = ((1 - fu) * (h[2, 2] - h[1, 2]) + fu * (h[2, 3] - h[1, 3])) / 1.0  # 1 deep in z
    norm = math.sqrt(1 + hx * hx + hz * hz)
    pt = np.array([[x, 3.0, z]])
    np.testing.assert_allclose(col.normal_at(pt), [[-hx / norm, 1 / norm, -hz / norm]], atol=1e-15)
    assert float(col.distance(pt)[0]) == pytest.approx((3.0 - want) / norm, abs=1e-15)


def test_points_outside_the_grid_use_the_border_height() -> None:
    rng = np.random.default_rng(4)
    h = rng.uniform(0.0, 2.0, (3, 4))
    col = HeightfieldCollider(h, 3.0, 2.0, center=(0.0, 1.0, 0.0))  # x in [-1.5, 1.5], z in [-1, 1]
    # beyond the corners: the corner samples
    corners = col.height([-9.0, 9.0, -9.0, 9.0], [-7.0, -7.0, 7.0, 7.0])
    np.testing.assert_allclose(corners, 1.0 + np.array([h[0, 0], h[0, -1], h[-1, 0], h[-1, -1]]), atol=0)
    # beyond the x edges at z = 0 (row 1 exactly): the edge columns; on the z edges at x = -0.5
    np.testing.assert_allclose(col.height([-4.0, 4.0], [0.0, 0.0]), 1.0 + h[1, [0, -1]], atol=1e-15)
    np.testing.assert_allclose(col.height([-0.5, -0.5], [-5.0, 5.0]), 1.0 + h[[0, -1], 1], atol=1e-15)
    # outside, the height does not change along the clamped axis, and the normal has no slope there
    z = rng.uniform(-1.0, 1.0, 20)
    far = np.column_stack([np.full(20, 2.0), np.full(20, 5.0), z])
    farther = far + [10.0, 0.0, 0.0]
    np.testing.assert_array_equal(col.height(far[:, 0], z), col.height(farther[:, 0], z))
    np.testing.assert_array_equal(col.height(far[:, 0], z), col.height(np.full(20, 1.5), z))
    assert np.all(col.normal_at(far)[:, 0] == 0.0)
    assert np.all(np.abs(col.normal_at(far)[:, 2]) > 0.0)  # still sloped along the edge in z


def test_from_sampler_samples_like_the_terrain_sampler() -> None:
    from procc.compiler.generators.terrain import TerrainSampler

    rng = np.random.default_rng(8)
    h = rng.uniform(0.0, 3.0, (9, 9))
    terrain = TerrainSampler(heights=h, slopes=np.zeros_like(h), size=(6.0, 3.0, 4.0))
    col = HeightfieldCollider.from_sampler(terrain, restitution=0.5)
    x, z = rng.uniform(-5.0, 5.0, 300), rng.uniform(-4.0, 4.0, 300)  # in and out of the grid
    np.testing.assert_array_equal(col.height(x, z), terrain.height(x, z))
    assert col.restitution == 0.5 and col.size_x == 6.0 and col.size_z == 4.0


# ---------------------------------------------------------------------------------------------
# a curved grid: first crossing, no tunnelling
# ---------------------------------------------------------------------------------------------


def test_time_of_impact_is_the_first_root_of_the_gap_on_a_sine_grid() -> None:
    col = _sine_field()
    rng = np.random.default_rng(9)
    n, dt = 40, 0.25
    xs = np.column_stack([rng.uniform(-1.5, 1.5, n), np.zeros(n), rng.uniform(-1.2, 1.2, n)])
    xs[:, 1] = col.height(xs[:, 0], xs[:, 2]) + rng.uniform(0.05, 0.5, n)
    vs = np.column_stack([rng.normal(0, 3, n), rng.uniform(-4, 2, n), rng.normal(0, 3, n)])
    acc = np.tile(GRAV, (n, 1))
    x_end, _ = _ballistic(xs, vs, dt)
    keep = col.distance(x_end) < 0.0
    assert keep.sum() >= 20
    xs, vs, acc, x_end = xs[keep], vs[keep], acc[keep], x_end[keep]
    tau = col.time_of_impact(xs, vs, acc, np.full(len(xs), dt), x_end)
    for k in range(len(xs)):  # reference: dense scan of the gap, then Brent on the first bracket
        def gap(t: float, k: int = k) -> float:
            p = xs[k] + vs[k] * t + 0.5 * acc[k] * t * t
            return float(p[1] - col.height(p[0], p[2]))

        ts = np.linspace(0.0, dt, 4001)
        pts = xs[k] + vs[k] * ts[:, None] + 0.5 * acc[k] * (ts * ts)[:, None]
        g = pts[:, 1] - col.height(pts[:, 0], pts[:, 2])
        first = int(np.argmax(g <= 0.0))
        root = brentq(gap, ts[first - 1], ts[first], xtol=1e-15, rtol=1e-15)
        assert tau[k] == pytest.approx(root, abs=2e-12 * dt)
        assert gap(float(tau[k])) >= 0.0


def test_a_fast_path_meets_a_one_cell_ridge_before_the_end_of_the_step() -> None:
    # a tent one node high at x = 0 on a 0.1 m grid; the particle flies level at y = 0.5
    h = np.zeros((3, 101))
    h[:, 50] = 1.0
    col = HeightfieldCollider(h, 10.0, 1.0)
    xs, vs = np.array([[-4.0, 0.5, 0.0]]), np.array([[100.0, 0.0, 0.0]])
    x_end = xs + vs * 0.1  # ends free at x = 6, beyond the ridge
    tau = col.time_of_impact(xs, vs, np.zeros((1, 3)), np.array([0.1]), x_end)
    assert tau[0] == pytest.approx((-0.05 + 4.0) / 100.0, abs=1e-13)  # flank y = 10 (x + 0.1)
    # a path that crosses the ridge and ends inside the raised floor beyond it: the first crossing
    h2 = np.zeros((3, 101))
    h2[:, 50] = 1.0
    h2[:, 80:] = 2.0
    col2 = HeightfieldCollider(h2, 10.0, 1.0, samples=1, max_samples=512)
    tau2 = col2.time_of_impact(xs, vs, np.zeros((1, 3)), np.array([0.1]), x_end)
    assert tau2[0] == pytest.approx(0.0395, abs=1e-13)
    # no crossing at all: the whole step
    low = col.time_of_impact(xs + [0, 1.5, 0], vs, np.zeros((1, 3)), np.array([0.1]), x_end + [0, 1.5, 0])
    assert low[0] == 0.1


def test_no_particle_ends_below_a_sine_grid_over_many_random_steps() -> None:
    col = _sine_field()
    rng = np.random.default_rng(12)
    n, dt = 400, 1.0 / 30.0
    x = np.column_stack([rng.uniform(-1.8, 1.8, n), np.zeros(n), rng.uniform(-1.3, 1.3, n)])
    x[:, 1] = col.height(x[:, 0], x[:, 2]) + rng.uniform(0.0, 1.0, n)
    v = rng.normal(0.0, 2.0, (n, 3))
    impacts = 0
    for _ in range(150):
        x1, v1 = _ballistic(x, v, dt)
        v1 += rng.normal(0.0, 0.5, (n, 3))  # a kick: the end is off the parabola
        impacts += int(np.count_nonzero(col.distance(x1) < 0.0))
        killed = Co.resolve_collisions([col], x, v, x1, v1, dt)
        assert not killed.any()
        assert np.all(col.distance(x1) >= 0.0)
        assert np.all(np.isfinite(x1)) and np.all(np.isfinite(v1))
        x, v = x1, v1
    assert impacts > 2000


def test_elastic_impacts_on_a_sine_grid_keep_the_speed_at_impact() -> None:
    col = _sine_field()
    rng = np.random.default_rng(13)
    n, dt = 300, 0.05
    x0 = np.column_stack([rng.uniform(-1.5, 1.5, n), np.zeros(n), rng.uniform(-1.1, 1.1, n)])
    x0[:, 1] = col.height(x0[:, 0], x0[:, 2]) + rng.uniform(0.0, 0.05, n)
    v0 = np.column_stack([rng.normal(0, 1, n), rng.uniform(-6.0, -3.0, n), rng.normal(0, 1, n)])
    x1, v1 = _ballistic(x0, v0, dt)
    hit = col.distance(x1) < 0.0
    Co.resolve_collisions([col], x0, v0, x1, v1, dt)
    # one impact per step here: the energy of ballistic flight (per unit mass) is conserved
    e0 = 0.5 * np.einsum("ij,ij->i", v0, v0) + G * x0[:, 1]
    e1 = 0.5 * np.einsum("ij,ij->i", v1, v1) + G * x1[:, 1]
    assert hit.sum() > 200
    np.testing.assert_allclose(e1[hit], e0[hit], rtol=1e-9)
    assert np.all(col.distance(x1) >= 0.0)


# ---------------------------------------------------------------------------------------------
# kill, validation
# ---------------------------------------------------------------------------------------------


def test_kill_heightfield_stops_particles_at_the_impact_point() -> None:
    base = _sine_field()
    col = HeightfieldCollider(base.heights, 4.0, 3.0, center=(0.0, 0.1, 0.0), kill=True)
    rng = np.random.default_rng(14)
    n, dt = 200, 0.1
    x0 = np.column_stack([rng.uniform(-1.5, 1.5, n), np.zeros(n), rng.uniform(-1.1, 1.1, n)])
    x0[:, 1] = col.height(x0[:, 0], x0[:, 2]) + rng.uniform(0.0, 0.5, n)
    v0 = rng.normal(0.0, 2.0, (n, 3))
    x1, v1 = _ballistic(x0, v0, dt)
    inside = col.distance(x1) < 0.0
    killed = Co.resolve_collisions([col], x0, v0, x1, v1, dt)
    assert 20 < inside.sum() < n
    assert np.array_equal(killed, inside)
    np.testing.assert_allclose(x1[killed, 1], col.height(x1[killed, 0], x1[killed, 2]), atol=1e-9)
    # through simulate: a flat killing floor empties a falling box of particles
    floor = HeightfieldCollider(np.zeros((2, 2)), 20.0, 20.0, kill=True)
    box = P.ParticleKind(0, 0, "box", {"center": (0.0, 1.0, 0.0), "size": (1.0, 0.2, 1.0)}, count=50)
    short = _system([box], [floor], Integrator.RK4, dt=1 / 120, duration=0.3)
    assert P.Simulation(short, np.random.default_rng(1), 100).run().x.shape == (50, 3)
    long = _system([box], [floor], Integrator.RK4, dt=1 / 120, duration=0.6)
    assert P.Simulation(long, np.random.default_rng(1), 100).run().x.shape == (0, 3)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"heights": np.zeros(5)}, "grid"),
        ({"heights": np.zeros((1, 5))}, "n_z, n_x >= 2"),
        ({"heights": np.array([[0.0, np.nan], [0.0, 0.0]])}, "NaN"),
        ({"size_x": 0.0}, "size x"),
        ({"size_z": -1.0}, "size z"),
        ({"size_x": math.inf}, "finite"),
        ({"center": (0.0, 1.0)}, "center"),
        ({"center": (0.0, math.nan, 0.0)}, "center"),
        ({"restitution": 1.5}, "restitution"),
        ({"restitution": -0.1}, "restitution"),
        ({"friction": -1.0}, "friction"),
        ({"kill": "yes"}, "kill"),
        ({"samples": 0}, "samples"),
        ({"samples": 2.5}, "integer"),
        ({"samples": 300, "max_samples": 200}, "exceed"),
        ({"max_samples": 10**6}, "max_samples"),
    ],
)
def test_invalid_parameters_raise(kwargs: dict[str, object], message: str) -> None:
    args: dict[str, object] = {"heights": np.zeros((2, 3)), "size_x": 1.0, "size_z": 1.0}
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        HeightfieldCollider(**args)  # type: ignore[arg-type]


def test_heights_are_copied_and_read_only() -> None:
    h = np.zeros((2, 2))
    col = HeightfieldCollider(h, 1.0, 1.0)
    h[0, 0] = 5.0
    assert col.heights[0, 0] == 0.0
    with pytest.raises(ValueError):
        col.heights[0, 0] = 1.0
