"""Kernel: signed distances of placed solids (exact) and of closed meshes on a grid, the first
contact along a path, and the contact helpers the cloth uses (edge clearance, terrain
distance, stretch limiting with sliding vertices)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from procc.compiler.kernels import cloth as C
from procc.compiler.kernels import sdf
from procc.compiler.kernels.collide import MeshCollider, SolidCollider, resolve_collisions
from procc.compiler.kernels.heightfield import HeightfieldCollider

EYE = np.eye(3)
ZERO = np.zeros(3)


def _box_mesh(size: tuple[float, float, float] = (1.0, 1.0, 1.0),
              center: tuple[float, float, float] = (0.0, 0.0, 0.0)
              ) -> tuple[np.ndarray, np.ndarray]:
    h = np.asarray(size) / 2
    v = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    f = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
    return v + np.asarray(center), f


def _rotation(deg: tuple[float, float, float]) -> np.ndarray:
    rx, ry, rz = np.radians(deg)
    mx = np.array([[1, 0, 0], [0, math.cos(rx), -math.sin(rx)], [0, math.sin(rx), math.cos(rx)]])
    my = np.array([[math.cos(ry), 0, math.sin(ry)], [0, 1, 0], [-math.sin(ry), 0, math.cos(ry)]])
    mz = np.array([[math.cos(rz), -math.sin(rz), 0], [math.sin(rz), math.cos(rz), 0], [0, 0, 1]])
    return mz @ my @ mx


# ---- solids ------------------------------------------------------------------------------------

def test_box_distances_and_normals_are_exact() -> None:
    box = sdf.Solid("box", (2.0, 1.0, 4.0), EYE, ZERO)
    x = np.array([[0, 0, 0], [3, 0, 0], [2, 1.5, 0], [2, 1.5, 3], [0.9, 0.1, 0], [0, -0.3, 1.9]])
    d, n = box.evaluate(x.astype(float))
    np.testing.assert_allclose(d, [-0.5, 2.0, math.sqrt(2), math.sqrt(3), -0.1, -0.1])
    np.testing.assert_allclose(n[1], [1, 0, 0])
    np.testing.assert_allclose(n[2], np.array([1, 1, 0]) / math.sqrt(2))
    np.testing.assert_allclose(n[4], [1, 0, 0])
    np.testing.assert_allclose(n[5], [0, 0, 1])


def test_cylinder_cone_and_torus_distances_are_exact() -> None:
    cyl = sdf.Solid("cylinder", (2.0, 0.5), EYE, ZERO)
    x = np.array([[1.5, 1.0, 0.0], [0.0, 2.5, 0.0], [1.5, 3.0, 0.0], [0.2, 1.0, 0.0],
                  [0.0, 0.1, 0.3]])
    d, n = cyl.evaluate(x)
    np.testing.assert_allclose(d, [1.0, 0.5, math.sqrt(2), -0.3, -0.1])
    np.testing.assert_allclose(n[0], [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(n[4], [0, -1, 0], atol=1e-15)
    # a cone: points off its slanted side along the side's outward normal
    h, r1, r2 = 1.0, 0.8, 0.2
    cone = sdf.Solid("cone", (h, r1, r2), EYE, ZERO)
    slant = math.hypot(h, r1 - r2)
    normal = np.array([h, r1 - r2]) / slant                 # (radial, y)
    foot = np.array([0.5 * (r1 + r2), 0.5 * h])             # middle of the side
    for t in (0.05, -0.05, 0.2):
        rho, y = foot + t * normal
        (dd,), (nn,) = cone.evaluate(np.array([[0.0, y, rho]]))
        assert dd == pytest.approx(t, abs=1e-12)
        np.testing.assert_allclose(nn, [0.0, normal[1], normal[0]], atol=1e-12)
    tor = sdf.Solid("torus", (1.0, 0.25), EYE, ZERO)
    d, _ = tor.evaluate(np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 2.0], [0.0, 1.0, 0.0]]))
    np.testing.assert_allclose(d, [-0.25, 0.75, math.sqrt(2) - 0.25])


@pytest.mark.parametrize("kind,params", [("cylinder", (1.0, 0.4)), ("cone", (1.2, 0.6, 0.0)),
                                         ("cone", (0.8, 0.1, 0.5))])
def test_revolved_distances_match_a_dense_surface_sampling(kind: str, params: tuple) -> None:
    solid = sdf.Solid(kind, params, EYE, ZERO)
    h = params[0]
    r1, r2 = (params[1], params[1]) if kind == "cylinder" else params[1:]
    # the profile (bottom, side, top) sampled densely, revolved at the query's angle
    t = np.linspace(0.0, 1.0, 4001)[:, None]
    prof = np.concatenate([np.hstack([r1 * t, 0 * t]), np.hstack([r1 + (r2 - r1) * t, h * t]),
                           np.hstack([r2 * t, h + 0 * t])])
    rng = np.random.default_rng(3)
    x = rng.uniform([-1, -0.5, -1], [1, h + 0.5, 1], size=(300, 3))
    d = solid.distance(x)
    rho, y = np.hypot(x[:, 0], x[:, 2]), x[:, 1]
    brute = np.sqrt(((rho[:, None] - prof[None, :, 0]) ** 2 +
                     (y[:, None] - prof[None, :, 1]) ** 2).min(axis=1))
    np.testing.assert_allclose(np.abs(d), brute, atol=2e-4)
    r_at = r1 + (r2 - r1) * np.clip(y / h, 0, 1)
    inside = (y > 0) & (y < h) & (rho < r_at)
    assert np.array_equal(d < 0, inside)


def test_placement_moves_and_turns_the_field() -> None:
    rot = _rotation((20.0, 35.0, -50.0))
    t = np.array([0.3, -1.0, 2.0])
    placed = sdf.Solid("cone", (1.0, 0.5, 0.2), rot, t)
    local = sdf.Solid("cone", (1.0, 0.5, 0.2), EYE, ZERO)
    p = np.random.default_rng(0).uniform(-1, 1.5, size=(200, 3))
    d1, n1 = placed.evaluate(p @ rot.T + t)
    d0, n0 = local.evaluate(p)
    np.testing.assert_allclose(d1, d0, atol=1e-12)
    np.testing.assert_allclose(n1, n0 @ rot.T, atol=1e-12)


def test_axis_scales_fold_into_the_sizes_and_shears_do_not() -> None:
    m = np.eye(4)
    m[:3, :3] = _rotation((0, 30, 0)) @ np.diag([2.0, 0.5, 3.0])
    m[:3, 3] = [1, 2, 3]
    box = sdf.solid_from_matrix("box", (1.0, 1.0, 1.0), m)
    assert box is not None and box.params == pytest.approx((2.0, 0.5, 3.0))
    np.testing.assert_allclose(box.translation, [1, 2, 3])
    assert sdf.solid_from_matrix("cylinder", (1.0, 1.0), m) is None     # x and z differ
    even = np.eye(4)
    even[:3, :3] = 2.0 * _rotation((10, 20, 30))
    tor = sdf.solid_from_matrix("torus", (1.0, 0.2), even)
    assert tor is not None and tor.params == pytest.approx((2.0, 0.4))
    shear = np.eye(4)
    shear[:3, :3] = np.diag([2.0, 1.0, 1.0]) @ _rotation((0, 45, 0))   # rotate, then stretch
    assert sdf.solid_from_matrix("box", (1.0, 1.0, 1.0), shear) is None
    with pytest.raises(ValueError, match="scale an axis to zero"):
        sdf.solid_from_matrix("box", (1.0, 1.0, 1.0), np.diag([1.0, 0.0, 1.0, 1.0]))
    with pytest.raises(ValueError, match="sizes of a box must be > 0"):
        sdf.Solid("box", (1.0, -1.0, 1.0), EYE, ZERO)


def test_edge_clearance_ramps_from_a_box_edge() -> None:
    box = sdf.Solid("box", (2.0, 2.0, 2.0), EYE, ZERO)
    x = np.array([[0.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.95, 1.0, 0.0], [0.9, 1.0, 0.0],
                  [0.95, 1.01, 0.0]])
    np.testing.assert_allclose(box.edge_clearance(x, 0.1), [0.0, 0.05, 0.025, 0.0, 0.025],
                               atol=1e-15)
    assert not sdf.Solid("torus", (1, 0.2), EYE, ZERO).edge_clearance(x, 0.1).any()


# ---- meshes ------------------------------------------------------------------------------------

def test_closest_points_on_triangles_match_a_dense_sampling() -> None:
    rng = np.random.default_rng(1)
    a, b, c = rng.normal(size=(3, 50, 3))
    p = rng.normal(size=(50, 3)) * 2
    q, _ = sdf.closest_on_triangles(p, a, b, c)
    u, v = np.meshgrid(np.linspace(0, 1, 301), np.linspace(0, 1, 301))
    keep = u + v <= 1
    u, v = u[keep], v[keep]
    for k in range(50):
        pts = a[k] + u[:, None] * (b[k] - a[k]) + v[:, None] * (c[k] - a[k])
        brute = np.sqrt(((pts - p[k]) ** 2).sum(axis=1)).min()
        exact = np.linalg.norm(p[k] - q[k])
        assert exact <= brute + 1e-12 and exact == pytest.approx(brute, abs=0.02)


def test_a_box_mesh_field_is_exact_near_its_surface_and_signed_everywhere() -> None:
    v, f = _box_mesh((1.2, 0.5, 0.8), (0.1, 0.2, -0.3))
    grid = sdf.MeshSDF(v, f)
    box = sdf.Solid("box", (1.2, 0.5, 0.8), EYE, np.array([0.1, 0.2, -0.3]))
    rng = np.random.default_rng(2)
    x = rng.uniform(-1.5, 1.5, size=(20000, 3))
    # and as many again within a cell of the faces
    on = rng.uniform(-0.5, 0.5, size=(20000, 3)) * [1.2, 0.5, 0.8]
    axis = rng.integers(0, 3, 20000)
    on[np.arange(20000), axis] = np.sign(on[np.arange(20000), axis]) * (
        np.array([0.6, 0.25, 0.4])[axis] + rng.uniform(-0.02, 0.02, 20000))
    x = np.concatenate([x, on + [0.1, 0.2, -0.3]])
    d_mesh, n_mesh = grid.evaluate(x)
    d_box, n_box = box.evaluate(x)
    assert np.array_equal(d_mesh < 0, d_box < 0)
    near = np.abs(d_box) < grid.cell
    assert near.sum() > 10000
    np.testing.assert_allclose(d_mesh[near], d_box[near], atol=1e-12)
    np.testing.assert_allclose(n_mesh[near], n_box[near], atol=1e-9)
    nodes = np.indices(grid.shape).reshape(3, -1).T * grid.cell + grid.origin
    assert np.array_equal(grid.values.reshape(-1) < 0, box.distance(nodes) < 0)


def test_a_mesh_wound_inwards_is_turned_and_an_open_one_refused() -> None:
    v, f = _box_mesh()
    outward = sdf.MeshSDF(v, f)
    inward = sdf.MeshSDF(v, f[:, ::-1])
    x = np.random.default_rng(4).uniform(-1, 1, size=(500, 3))
    np.testing.assert_allclose(inward.distance(x), outward.distance(x))
    with pytest.raises(ValueError, match="not a closed surface"):
        tri = np.array([[0, 1, 3], [0, 3, 2], [0, 4, 5], [0, 5, 1], [0, 2, 6], [0, 6, 4]])
        sdf.MeshSDF(v, tri)                            # three faces of a cube, open
    with pytest.raises(ValueError, match="refer to vertices that do not exist"):
        sdf.MeshSDF(v, f + 1)
    with pytest.raises(ValueError, match="resolution"):
        sdf.MeshSDF(v, f, resolution=4)


def test_the_grid_stays_within_its_node_limit() -> None:
    v, f = _box_mesh((10.0, 0.1, 10.0))
    grid = sdf.MeshSDF(v, f, resolution=512, max_nodes=50_000)
    assert math.prod(grid.shape) <= 50_000
    d = grid.distance(np.array([[0.0, 0.06, 0.0], [0.0, 0.0, 0.0], [4.9, 0.0, 4.9]]))
    np.testing.assert_allclose(d, [0.01, -0.05, -0.05], atol=1e-12)


def test_mesh_edge_clearance_matches_the_box() -> None:
    v, f = _box_mesh((2.0, 2.0, 2.0))
    grid = sdf.MeshSDF(v, f)
    box = sdf.Solid("box", (2.0, 2.0, 2.0), EYE, ZERO)
    x = np.array([[0.0, 1.001, 0.0], [0.97, 1.001, 0.2], [0.99, 0.5, 1.001], [1.0, 1.0, 0.0]])
    np.testing.assert_allclose(grid.edge_clearance(x, 0.1), box.edge_clearance(x, 0.1),
                               atol=1e-9)


# ---- the first contact along a path ------------------------------------------------------------

def test_the_first_hit_of_a_falling_point_is_the_parabola_root() -> None:
    top = sdf.Solid("box", (2.0, 1.0, 2.0), EYE, np.array([0.0, 0.5, 0.0]))
    x0 = np.array([[0.2, 1.3, 0.0], [0.0, 1.01, 0.5]])
    v0 = np.array([[0.5, -2.0, 0.0], [0.0, 0.0, 0.0]])
    g = np.array([0.0, -9.81, 0.0])
    rem = np.array([0.2, 0.2])
    tau, found = sdf.first_hit(top.distance, x0, v0, np.broadcast_to(0.5 * g, (2, 3)), rem,
                               lipschitz=True)
    assert found.all()
    for k in range(2):                              # 1 + v t - g t²/2 = 0 above y = 1
        a, b, c = -0.5 * 9.81, v0[k, 1], x0[k, 1] - 1.0
        root = (-b - math.sqrt(b * b - 4 * a * c)) / (2 * a)
        assert tau[k] == pytest.approx(root, abs=1e-12)


def test_a_fast_point_does_not_pass_a_thin_slab_and_a_grazing_one_misses() -> None:
    slab = SolidCollider(sdf.Solid("box", (1.0, 0.01, 1.0), EYE, np.array([0.0, 0.5, 0.0])),
                         restitution=1.0)
    x0 = np.array([[0.0, 1.0, 0.0], [0.0, 0.52, -1.0]])
    v0 = np.array([[0.0, -100.0, 0.0], [0.0, 0.0, 100.0]])
    dt = 0.01
    x1, v1 = x0 + v0 * dt, v0.copy()
    resolve_collisions([slab], x0, v0, x1, v1, dt)
    np.testing.assert_allclose(v1[0], [0.0, 100.0, 0.0])
    np.testing.assert_allclose(x1[0], [0.0, 0.505 + 100.0 * (dt - 0.495 / 100.0), 0.0])
    np.testing.assert_allclose(x1[1], [0.0, 0.52, 0.0])          # 1.5 cm above: no contact
    np.testing.assert_allclose(v1[1], [0.0, 0.0, 100.0])


def test_a_mesh_collider_bounces_like_the_exact_box() -> None:
    v, f = _box_mesh((1.0, 1.0, 1.0), (0.0, 0.5, 0.0))
    mesh = MeshCollider(sdf.MeshSDF(v, f), restitution=0.5)
    exact = SolidCollider(sdf.Solid("box", (1.0, 1.0, 1.0), EYE, np.array([0.0, 0.5, 0.0])),
                          restitution=0.5)
    rng = np.random.default_rng(5)
    x0 = np.column_stack([rng.uniform(-0.4, 0.4, 50), np.full(50, 1.02),
                          rng.uniform(-0.4, 0.4, 50)])
    v0 = np.column_stack([rng.uniform(-1, 1, 50), rng.uniform(-6, -4, 50), rng.uniform(-1, 1, 50)])
    dt = 1 / 120
    out = []
    for col in (mesh, exact):
        x1, v1 = x0 + v0 * dt, v0.copy()
        resolve_collisions([col], x0, v0, x1, v1, dt)
        out.append((x1, v1))
    np.testing.assert_allclose(out[0][0], out[1][0], atol=1e-9)
    np.testing.assert_allclose(out[0][1], out[1][1], atol=1e-9)
    assert np.all(out[1][1][:, 1] > 0)


def test_a_margin_moves_the_surface_out() -> None:
    box = SolidCollider(sdf.Solid("box", (1.0, 1.0, 1.0), EYE, ZERO), margin=0.1)
    np.testing.assert_allclose(box.distance(np.array([[0.0, 0.7, 0.0]])), [0.1])
    np.testing.assert_allclose(box.project(np.array([[0.0, 0.55, 0.0]])), [[0.0, 0.6, 0.0]])
    with pytest.raises(ValueError, match="margin"):
        SolidCollider(sdf.Solid("box", (1.0, 1.0, 1.0), EYE, ZERO), margin=-1.0)


# ---- what the cloth uses -----------------------------------------------------------------------

def test_terrain_distance_beside_a_cliff_is_to_the_cliff_top_not_its_tangent_plane() -> None:
    h = np.zeros((9, 9))
    h[:, 5:] = 1.0                                  # a one-cell cliff between x = 0.25 and 0.5
    hf = HeightfieldCollider(h, 2.0, 2.0)
    x = np.array([[0.2, 1.05, 0.0], [-0.5, 0.02, 0.0], [0.9, 1.02, 0.0]])
    first, _ = hf.evaluate(x)
    d, n = hf.surface_distance(x, np.full(3, 0.1))
    assert first[0] < 0.062                         # the ramp's plane runs under the point
    assert d[0] == pytest.approx(math.hypot(0.05, 0.05), abs=1e-12)   # to the cliff's top edge
    np.testing.assert_allclose(n[0], np.array([-1.0, 1.0, 0.0]) / math.sqrt(2), atol=1e-12)
    np.testing.assert_allclose(d[1:], first[1:])    # flat ground: the plane's distance


def test_stretch_limiting_slides_resting_vertices_along_their_surface() -> None:
    spec = C.ClothSpec(nx=3, ny=1, spacing=0.1, pins=((0, 0),), stretch_limit=0.1)
    model = C.ClothModel(spec)
    x = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.35, 0.0, 0.0]])
    up = np.array([[0.0, 1.0, 0.0]])
    free = model.limit_stretch(x)
    held = model.limit_stretch(x, slide=(np.array([2]), up))
    assert np.linalg.norm(free[2] - free[1]) == pytest.approx(0.11, rel=1e-6)
    assert np.linalg.norm(held[2] - held[1]) == pytest.approx(0.11, rel=1e-6)
    assert held[2, 1] == 0.0 and held[1, 1] == 0.0  # nothing moved along the normal
    calm = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.2, 0.0, 0.0]])
    assert model.limit_stretch(calm) is calm        # nothing over the limit: not copied
