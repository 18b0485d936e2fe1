"""Unit tests of the cloth kernel: pins, stability, stretch limiting, collisions and the catenary limit."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from procc.compiler.kernels import cloth as C

RNG = np.random.default_rng(0)


def _hanging(nx: int = 10, ny: int = 8, **overrides) -> C.ClothSpec:
    base = dict(
        nx=nx,
        ny=ny,
        spacing=0.05,
        origin=(0.0, 2.0, 0.0),
        pins=tuple(C.pins_from_names("corners top", nx, ny)),
        structural=800.0,
        shear=300.0,
        bend=50.0,
        damping=2.0,
        duration=0.5,
    )
    base.update(overrides)
    return C.ClothSpec(**base)


def test_pin_names() -> None:
    assert C.pins_from_names("corners top", 40, 30) == [(0, 0), (39, 0)]
    assert C.pins_from_names(["corners"], 4, 3) == [(0, 0), (3, 0), (0, 2), (3, 2)]
    assert C.pins_from_names("top", 3, 2) == [(0, 0), (1, 0), (2, 0)]
    assert C.pins_from_names("left right", 3, 2) == [(0, 0), (2, 0), (0, 1), (2, 1)]
    assert C.pins_from_names("bottom-right center", 5, 5) == [(2, 2), (4, 4)]
    with pytest.raises(ValueError, match="unknown pin name"):
        C.pins_from_names("middle", 4, 4)


def test_faces_and_normals_of_the_flat_grid() -> None:
    spec = _hanging(nx=5, ny=4, duration=1 / 60, pins=tuple(C.pins_from_names("all", 5, 4)))
    result = C.simulate_cloth(spec, RNG)
    assert result.faces.shape == (2 * 4 * 3, 3) and result.faces.dtype == np.int32
    assert np.unique(result.faces).size == 20
    x = result.positions.reshape(-1, 3)
    tri = result.faces.astype(int)
    cross = np.cross(x[tri[:, 1]] - x[tri[:, 0]], x[tri[:, 2]] - x[tri[:, 0]])
    np.testing.assert_allclose(
        cross, np.broadcast_to([0.0, 0.0, -(0.05**2)], cross.shape), atol=1e-15
    )  # u x v = -z
    np.testing.assert_allclose(result.normals.reshape(-1, 3), np.broadcast_to([0.0, 0.0, -1.0], (20, 3)))
    np.testing.assert_allclose(result.positions[1, 2], [0.1, 1.95, 0.0])  # column 2, row 1: right and down


@pytest.mark.parametrize(
    ("integrator", "substeps"), [("implicit", 1), ("xpbd", 1), ("explicit", 20), ("verlet", 20)]
)
def test_pinned_points_stay_exactly_where_they_were(integrator: str, substeps: int) -> None:
    spec = _hanging(integrator=integrator, substeps=substeps, wind=(1.0, 0.0, 3.0), wind_drag=0.5)
    start = C.ClothModel(spec).rest_positions()
    result = C.simulate_cloth(spec, RNG)
    x = result.positions.reshape(-1, 3)
    for i, j in spec.pins:
        assert np.array_equal(x[j * spec.nx + i], start[j * spec.nx + i])
    assert np.all(np.isfinite(x))
    assert np.abs(x - start).max() > 0.01  # while the rest of the cloth moved


def test_implicit_survives_stiff_springs_where_explicit_euler_explodes() -> None:
    stiff = _hanging(
        nx=10, ny=10, structural=5000.0, shear=2000.0, bend=200.0, duration=2.0, stretch_limit=None
    )
    result = C.simulate_cloth(stiff, RNG)
    assert np.all(np.isfinite(result.positions)) and np.all(np.isfinite(result.velocities))
    assert result.max_stretch.max() < 0.05
    with pytest.raises(ValueError, match="diverged"):
        C.simulate_cloth(dataclasses.replace(stiff, integrator="explicit"), RNG)


def test_stretch_limiting_bounds_the_structural_strain() -> None:
    soft = _hanging(
        nx=8, ny=12, structural=30.0, shear=10.0, bend=0.0, mass=0.05, duration=1.0, stretch_limit=None
    )
    assert C.simulate_cloth(soft, RNG).max_stretch.max() > 0.2  # without the limiter it stretches a lot
    limited = C.simulate_cloth(dataclasses.replace(soft, stretch_limit=0.1), RNG)
    assert limited.max_stretch.max() <= 0.1 * (1 + 1e-9)


def test_cloth_dropped_on_a_sphere_stays_outside_it() -> None:
    centre, radius = np.array([0.0, 0.3, 0.0]), 0.4
    spec = C.ClothSpec(
        nx=13,
        ny=13,
        spacing=0.1,
        origin=(-0.6, 1.0, -0.6),
        u_axis=(1, 0, 0),
        v_axis=(0, 0, 1),
        structural=2000.0,
        shear=500.0,
        bend=20.0,
        damping=2.0,
        air_drag=0.01,
        obstacles=(C.SphereObstacle(tuple(centre), radius),),
        duration=1.0,
        stretch_limit=0.1,
    )
    result = C.simulate_cloth(spec, RNG)
    dist = np.linalg.norm(result.positions.reshape(-1, 3) - centre, axis=1)
    assert dist.min() >= radius + spec.collision_margin - 1e-12
    middle = result.positions[6, 6]
    assert middle[1] == pytest.approx(centre[1] + radius + spec.collision_margin, abs=1e-9)  # resting on top
    assert result.positions[0, 0, 1] < centre[1]  # the corners drape below the sphere's centre


def test_wind_force_on_a_flat_sheet() -> None:
    spec = _hanging(
        nx=6,
        ny=5,
        gravity=(0.0, 0.0, 0.0),
        structural=0.0,
        shear=0.0,
        bend=0.0,
        wind=(1.0, 0.0, 2.0),
        wind_drag=0.7,
    )
    model = C.ClothModel(spec)
    f = model.forces(model.rest_positions(), np.zeros((30, 3)))
    area = 5 * 4 * 0.05**2
    # n = -z for every triangle, (w . n) n = (0, 0, 2)
    np.testing.assert_allclose(f.sum(axis=0), [0.0, 0.0, 0.7 * area * 2.0], rtol=1e-12, atol=1e-15)


def _elastic_catenary_sag(length: float, span: float, weight: float, ea: float) -> tuple[float, float]:
    """Mid-span sag and horizontal tension of an elastic catenary (Irvine 1981), supports level."""
    v = weight * length / 2

    def span_error(h: float) -> float:
        return h * length / ea + 2 * h / weight * math.asinh(v / h) - span

    h = brentq(span_error, 1e-9, 1e6, xtol=1e-15)
    return (math.hypot(h, v) - h) / weight + weight * length**2 / (8 * ea), h


def test_hanging_chain_converges_to_the_elastic_catenary_as_n_to_the_minus_two() -> None:
    # chain of unstretched length 1.2 between level supports 1.0 apart; EA = k * l is held fixed,
    # so each discrete chain approximates the same elastic catenary (Irvine's closed form)
    length, span, mu, g, ea = 1.2, 1.0, 0.1, 9.81, 50.0
    weight = mu * g
    sag, h = _elastic_catenary_sag(length, span, weight, ea)
    v = weight * length / 2
    errors = []
    for n in (10, 20, 40):
        seg = length / n
        s = np.arange(n + 1) * seg
        start = np.zeros((1, n + 1, 3))  # start from the continuous shape; ends exactly at the supports
        start[0, :, 0] = h * s / ea + h / weight * (np.arcsinh(v / h) - np.arcsinh((v - weight * s) / h))
        start[0, :, 1] = (np.sqrt(h * h + (v - weight * s) ** 2) - math.hypot(h, v)) / weight + (
            weight * s * s / 2 - v * s
        ) / ea
        start[0, -1, :2] = (span, 0.0)
        spec = C.ClothSpec(
            nx=n + 1,
            ny=1,
            spacing=seg,
            mass=mu * seg,
            structural=ea / seg,
            shear=0.0,
            bend=0.0,
            damping=0.0,
            pins=((0, 0), (n, 0)),
            stretch_limit=None,
            integrator="implicit",
            dt=10.0,
            duration=200.0,
            cg_rtol=1e-13,
            initial_positions=start,
        )
        result = C.simulate_cloth(spec, RNG)
        residual = C.ClothModel(spec).forces(result.positions.reshape(-1, 3), np.zeros((n + 1, 3)))[1:-1]
        assert np.abs(residual).max() < 1e-10  # at rest: the implicit steps converged to equilibrium
        errors.append(-result.positions[0, n // 2, 1] - sag)
    assert errors[0] > errors[1] > errors[2] > 0
    assert errors[0] / errors[1] == pytest.approx(4.0, abs=0.1)
    assert errors[1] / errors[2] == pytest.approx(4.0, abs=0.1)
    assert errors[2] < 2e-4 * sag * 4  # about 0.03 % of the sag at N = 40


def test_invalid_specs_raise() -> None:
    with pytest.raises(ValueError, match="outside"):
        C.simulate_cloth(_hanging(pins=((10, 0),)), RNG)
    with pytest.raises(ValueError, match="unknown cloth integrator"):
        C.simulate_cloth(_hanging(integrator="rk4"), RNG)
    with pytest.raises(ValueError, match="max_vertices"):
        C.simulate_cloth(_hanging(nx=2000, ny=2000), RNG)


# --------------------------------------------------------------------------------------------
# cloth from a triangle mesh
# --------------------------------------------------------------------------------------------


def _ring_disc(rings: int, dr: float) -> tuple[np.ndarray, np.ndarray]:
    """A disc in the x–z plane: the centre, then ring ``k`` of ``6 k`` vertices at radius ``k dr``.

    Neighbouring rings are zipped together in order of angle (an inner and an outer vertex
    advance in turn), so ring band ``k`` has ``12 k - 6`` triangles, ``6 R²`` in all; every
    triangle is wound counter-clockwise in (x, z), so its normal is ``x × z = -y``.
    """
    points = [np.zeros((1, 3))]
    faces = []
    first = 0
    for k in range(1, rings + 1):
        n = 6 * k
        t = 2 * math.pi * np.arange(n) / n
        points.append(np.stack([k * dr * np.cos(t), np.zeros(n), k * dr * np.sin(t)], axis=1))
        m = 1 if k == 1 else 6 * (k - 1)
        inner_keys = np.zeros(0) if k == 1 else (np.arange(m) + 0.5) / m
        outer = np.concatenate([np.zeros(inner_keys.size, bool), np.ones(n, bool)])
        outer = outer[np.argsort(np.concatenate([inner_keys, (np.arange(n) + 0.5) / n]), kind="stable")]
        i = np.cumsum(~outer) - ~outer  # inner and outer vertices passed before each triangle
        j = np.cumsum(outer) - outer
        a, b = first + i % m, first + m + j % n
        third = np.where(outer, first + m + (j + 1) % n, first + (i + 1) % m)
        faces.append(np.stack([a, b, third], axis=1))
        first += m
    return np.concatenate(points), np.concatenate(faces)


def _split_icosphere(level: int, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """An icosphere whose subdivided faces do not share vertices (every seam split)."""
    g = (1 + math.sqrt(5)) / 2
    v = np.array(
        [[-1, g, 0], [1, g, 0], [-1, -g, 0], [1, -g, 0], [0, -1, g], [0, 1, g],
         [0, -1, -g], [0, 1, -g], [g, 0, -1], [g, 0, 1], [-g, 0, -1], [-g, 0, 1]], dtype=float
    )  # fmt: skip
    f = np.array(
        [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
         [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
         [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    )  # fmt: skip
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    local = np.array([[0, 3, 5], [3, 1, 4], [5, 4, 2], [3, 4, 5]])  # corners a b c, midpoints ab bc ca
    for _ in range(level):
        a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
        six = np.stack([a, b, c, (a + b) / 2, (b + c) / 2, (c + a) / 2], axis=1).reshape(-1, 3)
        f = (6 * np.arange(f.shape[0])[:, None, None] + local[None]).reshape(-1, 3)
        v = six / np.linalg.norm(six, axis=1, keepdims=True)
    return radius * v, f


def _holed_flag(nx: int = 9, ny: int = 6, spacing: float = 0.05) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A flag in the x–y plane (normals -z) with a 2 × 2-quad hole; vertices, faces, pole vertices."""
    grid = C.ClothModel(C.ClothSpec(nx=nx, ny=ny, spacing=spacing)).rest_positions()
    faces = C.grid_faces(nx, ny).astype(np.int64)
    quad = np.arange(faces.shape[0]) // 2
    qi, qj = quad % (nx - 1), quad // (nx - 1)
    faces = faces[~((qi >= 4) & (qi < 6) & (qj >= 2) & (qj < 4))]
    used, faces = np.unique(faces, return_inverse=True)  # drop the vertex in the hole
    pole = np.flatnonzero(used % nx == 0)
    return grid[used], faces.reshape(-1, 3), pole


def test_mesh_springs_of_the_triangulated_grid() -> None:
    nx, ny, s = 6, 5, 0.05
    verts = C.ClothModel(C.ClothSpec(nx=nx, ny=ny, spacing=s)).rest_positions()
    mesh = C.mesh_springs(verts, C.grid_faces(nx, ny), 800.0, 300.0, 50.0)
    grid = C.grid_springs(nx, ny, s, 800.0, 300.0, 50.0)

    def pair_set(pairs: np.ndarray) -> set[tuple[int, int]]:
        return {(min(a, b), max(a, b)) for a, b in pairs.tolist()}

    # structural: the grid's structural springs plus the diagonal each quad is split along,
    # (i + 1, j) - (i, j + 1), which on the grid is the (-1, 1) shear family
    diagonals = grid.pairs[grid.pairs[:, 1] - grid.pairs[:, 0] == nx - 1]
    assert diagonals.shape[0] == (nx - 1) * (ny - 1)
    struct = mesh.pairs[mesh.structural]
    assert struct.shape[0] == (nx - 1) * ny + nx * (ny - 1) + (nx - 1) * (ny - 1) == 69
    assert np.sum(grid.structural) == (nx - 1) * ny + nx * (ny - 1)
    assert pair_set(struct) == pair_set(grid.pairs[grid.structural]) | pair_set(diagonals)
    np.testing.assert_allclose(np.sort(mesh.rest[mesh.structural])[[0, -1]], [s, s * math.sqrt(2)], rtol=1e-12)
    # flexion springs: one per interior edge; across each diagonal the other diagonal (the grid's
    # (1, 1) shear springs), across the other interior edges a knight's move of length s √5
    flex, flex_rest = mesh.pairs[~mesh.structural], mesh.rest[~mesh.structural]
    assert flex.shape[0] == (nx - 1) * (ny - 1) + (nx - 1) * (ny - 2) + (nx - 2) * (ny - 1) == 51
    short = np.isclose(flex_rest, s * math.sqrt(2), rtol=1e-12)
    assert pair_set(flex[short]) == pair_set(grid.pairs[grid.pairs[:, 1] - grid.pairs[:, 0] == nx + 1])
    np.testing.assert_allclose(flex_rest[~short], s * math.sqrt(5), rtol=1e-12)
    np.testing.assert_array_equal(mesh.stiffness, np.where(mesh.structural, 800.0, 50.0))
    # the groups are matchings that cover every spring once, structural springs first
    order = np.concatenate(mesh.groups)
    np.testing.assert_array_equal(np.sort(order), np.arange(mesh.rest.size))
    for g in mesh.groups:
        assert np.unique(mesh.pairs[g]).size == 2 * g.size
        assert np.all(mesh.structural[g]) or not np.any(mesh.structural[g])
    assert np.all(np.diff(mesh.structural[order].astype(int)) <= 0)
    # a triangle mesh has no quads: shear is unused, zero stiffness drops a kind
    no_shear = C.mesh_springs(verts, C.grid_faces(nx, ny), 800.0, 0.0, 50.0)
    np.testing.assert_array_equal(no_shear.pairs, mesh.pairs)
    assert C.mesh_springs(verts, C.grid_faces(nx, ny), 800.0, 300.0, 0.0).pairs.shape[0] == 69


def test_flexion_springs_skip_pairs_that_are_edges_and_non_manifold_edges() -> None:
    tetra = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    closed = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    springs = C.mesh_springs(tetra, closed, 1.0, 1.0, 1.0)
    # every edge is interior, but the vertices opposite it are joined by an edge already
    assert springs.pairs.shape[0] == 6 and np.all(springs.structural)
    # three triangles on edge 0-1 (a non-manifold fin), every other edge on one: no flexion springs
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)
    fin = C.mesh_springs(points[:5], [[0, 1, 2], [0, 1, 3], [0, 1, 4]], 1.0, 1.0, 1.0)
    assert fin.pairs.shape[0] == 7 and np.all(fin.structural)
    # two separate edges, 0-1 and 2-3, each between triangles with apexes 4 and 5: one spring 4-5
    twice = C.mesh_springs(points, [[0, 1, 4], [1, 0, 5], [2, 3, 4], [3, 2, 5]], 1.0, 1.0, 1.0)
    np.testing.assert_array_equal(twice.pairs[~twice.structural], [[4, 5]])
    assert twice.rest[~twice.structural] == pytest.approx([2.0])


def test_lumped_vertex_areas_of_the_grid() -> None:
    nx, ny, s = 5, 4, 0.1
    verts = C.ClothModel(C.ClothSpec(nx=nx, ny=ny, spacing=s)).rest_positions()
    areas = C.vertex_areas(verts, C.grid_faces(nx, ny)).reshape(ny, nx)
    # six triangles of area s²/2 meet at an interior vertex; one at the top-left corner, two at
    # the top-right (the split diagonal runs from top-right to bottom-left of each quad)
    np.testing.assert_allclose(areas[1:-1, 1:-1], s * s, rtol=1e-12)
    np.testing.assert_allclose([areas[0, 0], areas[0, -1], areas[-1, 0], areas[-1, -1]],
                               [s * s / 6, s * s / 3, s * s / 3, s * s / 6], rtol=1e-12)  # fmt: skip
    assert areas.sum() == pytest.approx((nx - 1) * (ny - 1) * s * s, rel=1e-12)


def test_welding_the_split_seams_of_an_icosphere() -> None:
    split_v, split_f = _split_icosphere(2, 0.3)
    assert split_v.shape == (80 * 6, 3)
    split = C.mesh_springs(split_v, split_f, 800.0, 0.0, 50.0)
    # unwelded, the sphere is 80 separate patches of 4 triangles: 9 edges, 3 of them interior
    assert np.sum(split.structural) == 80 * 9 and np.sum(~split.structural) == 80 * 3
    verts, faces = C.dedupe_vertices(split_v, split_f, 1e-9)
    assert verts.shape == (10 * 4**2 + 2, 3) and faces.shape == (320, 3)
    np.testing.assert_allclose(np.linalg.norm(verts, axis=1), 0.3, rtol=1e-12)
    welded = C.mesh_springs(verts, faces, 800.0, 0.0, 50.0)
    edges = int(np.sum(welded.structural))
    assert verts.shape[0] - edges + faces.shape[0] == 2  # Euler characteristic of a sphere
    assert edges == 3 * 320 // 2 and np.sum(~welded.structural) == edges  # closed: every edge interior
    # winding kept: every welded face still points out of the sphere
    a, b, c = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    assert np.all(np.einsum("ij,ij->i", np.cross(b - a, c - a), a + b + c) > 0)


def test_dedupe_merges_within_the_tolerance_and_drops_collapsed_faces() -> None:
    verts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0], [1, 1, 0], [0, 1e-6, 0]], dtype=float)
    faces = np.array([[0, 1, 2], [3, 4, 2], [0, 5, 1]])
    v0, f0 = C.dedupe_vertices(verts, faces, 0.0)  # exact duplicates only: 1 and 3
    np.testing.assert_array_equal(v0, verts[[0, 1, 2, 4, 5]])
    np.testing.assert_array_equal(f0, [[0, 1, 2], [1, 3, 2], [0, 4, 1]])
    v1, f1 = C.dedupe_vertices(verts, faces, 1e-5)  # 5 joins 0 too, and face [0, 5, 1] collapses
    np.testing.assert_array_equal(v1, verts[[0, 1, 2, 4]])
    np.testing.assert_array_equal(f1, [[0, 1, 2], [1, 3, 2]])
    with pytest.raises(ValueError, match="max_pairs"):
        C.dedupe_vertices(verts, faces, 10.0, max_pairs=3)


def test_round_tablecloth_hanging_from_its_centre() -> None:
    verts, faces = _ring_disc(5, 0.05)
    assert verts.shape == (1 + 3 * 5 * 6, 3) and faces.shape == (6 * 25, 3)
    top = np.array([0.0, 2.0, 0.0])
    pinned = (0, 1, 4)  # the centre and two opposite vertices of the first ring
    loose = C.ClothSpec(
        mesh_vertices=verts + top,
        mesh_faces=faces,
        pin_vertices=pinned,
        mass=2.0 * C.vertex_areas(verts, faces),  # 2 kg/m²
        structural=100.0,
        bend=2.0,
        duration=1.0,
        stretch_limit=None,
    )
    assert C.simulate_cloth(loose, RNG).max_stretch.max() > 0.15  # soft enough to need the limiter
    result = C.simulate_cloth(dataclasses.replace(loose, stretch_limit=0.1), RNG)
    x = result.positions
    assert x.shape == result.velocities.shape == result.normals.shape == (1, verts.shape[0], 3)
    np.testing.assert_array_equal(result.faces, faces)
    assert np.all(np.isfinite(x)) and np.all(np.isfinite(result.velocities))
    for k in pinned:
        assert np.array_equal(x[0, k], verts[k] + top)
    assert result.max_stretch.max() <= 0.1 * (1 + 1e-6)
    free = np.setdiff1d(np.arange(verts.shape[0]), pinned)
    assert np.all(x[0, free, 1] < top[1])  # everything else hangs below the pins
    rim = x[0, -30:]  # the outer ring (radius 0.25) has fallen well below the centre
    assert rim[:, 1].max() < top[1] - 0.1
    assert np.all(np.linalg.norm((rim - top)[:, [0, 2]], axis=1) < 0.2)  # and drawn in from 0.25


def test_sphere_shell_dropped_on_a_plane_collapses_onto_it() -> None:
    verts, faces = C.dedupe_vertices(*_split_icosphere(2, 0.3), 1e-9)
    floor = C.PlaneObstacle((0.0, 1.0, 0.0), 0.0)
    spec = C.ClothSpec(
        mesh_vertices=verts + [0.0, 0.5, 0.0],
        mesh_faces=faces,
        mass=0.01,
        structural=200.0,
        bend=5.0,
        obstacles=(floor,),
        integrator="implicit",
        duration=1.5,
    )
    result = C.simulate_cloth(spec, RNG)
    y = result.positions[0, :, 1]
    assert np.all(np.isfinite(result.positions))
    assert y.min() >= spec.collision_margin - 1e-12  # above the plane, outside the margin
    assert y.min() == pytest.approx(spec.collision_margin, abs=1e-9)  # resting on it
    assert y.max() - y.min() < 0.5 * 0.6  # flattened: less than half its diameter high
    assert result.max_stretch.max() <= 0.1 + 1e-6


@pytest.mark.parametrize("integrator", ["implicit", "xpbd"])
def test_wind_blows_a_mesh_flag_with_a_hole_downwind(integrator: str) -> None:
    verts, faces, pole = _holed_flag()
    assert faces.shape == (2 * 8 * 5 - 8, 3) and verts.shape == (9 * 6 - 1, 3)
    base = dict(
        mesh_vertices=verts, mesh_faces=faces, pin_vertices=tuple(pole.tolist()), wind_drag=0.5,
        integrator=integrator, duration=0.5,
    )  # fmt: skip
    ahead = C.simulate_cloth(C.ClothSpec(wind=(0.0, 0.0, 4.0), **base), RNG).positions[0]
    behind = C.simulate_cloth(C.ClothSpec(wind=(0.0, 0.0, -4.0), **base), RNG).positions[0]
    np.testing.assert_array_equal(ahead[pole], verts[pole])
    free = np.setdiff1d(np.arange(verts.shape[0]), pole)
    assert ahead[free, 2].mean() > 0.02  # carried along +z (it flutters: not every vertex is ahead)
    # the flag and gravity are symmetric under z -> -z, so the opposite wind mirrors the flag
    np.testing.assert_allclose(behind, ahead * [1.0, 1.0, -1.0], rtol=0.0, atol=1e-12)


def test_wind_force_on_a_flat_mesh_flag() -> None:
    verts, faces, pole = _holed_flag()
    spec = C.ClothSpec(
        mesh_vertices=verts, mesh_faces=faces, gravity=(0.0, 0.0, 0.0), wind=(1.0, 0.0, 2.0), wind_drag=0.7
    )
    model = C.ClothModel(spec)
    force = model.forces(model.rest_positions(), np.zeros_like(verts))
    area = faces.shape[0] * 0.05**2 / 2  # the flag less its hole
    # every face has n = -z and the mesh is at rest length: only the wind, (w . n) n = (0, 0, 2)
    np.testing.assert_allclose(force.sum(axis=0), [0.0, 0.0, 0.7 * area * 2.0], rtol=1e-12, atol=1e-15)


def test_invalid_mesh_cloths_raise() -> None:
    verts, faces = _ring_disc(2, 0.1)

    def mesh(**overrides: object) -> None:
        C.simulate_cloth(C.ClothSpec(**{"mesh_vertices": verts, "mesh_faces": faces, **overrides}), RNG)

    bad = faces.copy()
    bad[3, 1] = verts.shape[0]
    with pytest.raises(ValueError, match="face 3 .* outside 0..18"):
        mesh(mesh_faces=bad)
    bad[3, 1] = bad[3, 0]
    with pytest.raises(ValueError, match="face 3 .* repeats a vertex"):
        mesh(mesh_faces=bad)
    with pytest.raises(ValueError, match="at least 3 vertices"):
        mesh(mesh_vertices=verts[:2], mesh_faces=[[0, 1, 0]])
    nan = verts.copy()
    nan[5, 2] = np.nan
    with pytest.raises(ValueError, match="vertex 5 is not finite"):
        mesh(mesh_vertices=nan)
    with pytest.raises(ValueError, match="pinned vertex 19"):
        mesh(pin_vertices=(0, 19))
    with pytest.raises(ValueError, match="max_vertices"):
        mesh(max_vertices=10)
    with pytest.raises(ValueError, match="pin_vertices"):
        mesh(pins=((0, 0),))
    with pytest.raises(ValueError, match="leave them out"):
        mesh(nx=4, ny=5)
    with pytest.raises(ValueError, match="both mesh_vertices and mesh_faces"):
        mesh(mesh_faces=None)
    with pytest.raises(ValueError, match="mass"):
        mesh(mass=np.full(5, 0.01))
    with pytest.raises(ValueError, match="zero length"):
        mesh(mesh_vertices=np.concatenate([verts, verts[:1]]), mesh_faces=np.concatenate([faces, [[19, 0, 1]]]))
    with pytest.raises(ValueError, match="integer"):
        mesh(mesh_faces=faces + 0.5)
