"""Tests of the manifold3d evaluation of IR shapes (procc.meshing).

Expected values are closed forms: exact polygonal volumes where manifold3d's tessellation is
known (n-gon prisms and frusta, revolved n-gons), the analytic solids within the tessellation
error, and the Menger sponge's published volume (20/27)^n and area 2(20/9)^n + 4(8/9)^n.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from procc import meshing
from procc.compiler import ir
from procc.errors import BackendError, SourceSpan

P = ir.Placed
N = 96                                   # segments used for the curved solids below


def solid(shape: ir.Shape, m: np.ndarray | None = None, scene: ir.Scene | None = None,
          segments: int = N) -> meshing.Manifold:
    placed = P(shape, ir.IDENTITY.copy() if m is None else m)
    return meshing.to_manifold(placed, scene or ir.Scene(), segments=segments)


def ngon_area(r: float, n: int = N) -> float:
    """Area of the regular n-gon inscribed in a circle of radius r."""
    return n / 2 * r * r * math.sin(2 * math.pi / n)


def menger_cells(level: int) -> np.ndarray:
    """Integer cells (20**level, 3) of a Menger sponge on a 3**level grid."""
    keep = np.array([p for p in itertools.product(range(3), repeat=3)
                     if sum(c == 1 for c in p) < 2], dtype=float)
    cells = np.zeros((1, 3))
    for _ in range(level):
        cells = (cells[:, None, :] * 3 + keep[None]).reshape(-1, 3)
    return cells


def menger_area(level: int) -> float:
    return 2 * (20 / 9) ** level + 4 * (8 / 9) ** level


def voxel_area(cells: np.ndarray, n: int) -> int:
    """Exposed unit faces of a set of integer cells (the derived area of their union)."""
    grid = np.zeros((n + 2,) * 3, dtype=np.int64)
    c = cells.astype(int) + 1
    grid[c[:, 0], c[:, 1], c[:, 2]] = 1
    return int(sum(np.count_nonzero(np.diff(grid, axis=a)) for a in range(3)))


# ---------------------------------------------------------------------------------------------
# Primitives.


def test_box_volume_and_area_are_exact() -> None:
    m = solid(ir.Box((1.0, 2.0, 3.0)))
    assert m.volume() == pytest.approx(6.0, rel=1e-15)
    assert m.surface_area() == pytest.approx(22.0, rel=1e-15)
    assert m.bounding_box() == pytest.approx((-0.5, -1.0, -1.5, 0.5, 1.0, 1.5))


def test_sphere_volume_and_area_within_tessellation_error() -> None:
    m = solid(ir.Sphere(2.0))
    assert m.volume() == pytest.approx(4 / 3 * math.pi * 8, rel=1e-2)
    assert m.surface_area() == pytest.approx(4 * math.pi * 4, rel=1e-2)
    coarse = solid(ir.Sphere(2.0), segments=24)
    # inscribed polyhedra: finer is closer to the sphere, both stay inside it
    assert coarse.volume() < m.volume() < 4 / 3 * math.pi * 8


def test_cylinder_stands_on_origin_along_y_with_exact_prism_volume() -> None:
    m = solid(ir.Cylinder(height=2.0, radius=1.5))
    assert m.volume() == pytest.approx(ngon_area(1.5) * 2.0, rel=1e-12)
    assert m.volume() == pytest.approx(math.pi * 1.5 ** 2 * 2.0, rel=1e-2)
    lo, hi = np.array(m.bounding_box()).reshape(2, 3)
    assert lo[1] == pytest.approx(0.0) and hi[1] == pytest.approx(2.0)


def test_cone_frustum_volume_is_exact_for_its_polygon() -> None:
    a1, a2 = ngon_area(1.0), ngon_area(0.5)
    m = solid(ir.Cone(height=3.0, r1=1.0, r2=0.5))
    assert m.volume() == pytest.approx(3.0 / 3 * (a1 + a2 + math.sqrt(a1 * a2)), rel=1e-12)
    assert m.volume() == pytest.approx(math.pi * 3.0 / 3 * (1 + 0.25 + 0.5), rel=1e-2)


@pytest.mark.parametrize("r1, r2", [(1.0, 0.0), (0.0, 1.0)])
def test_pointed_cone_volume_and_tip(r1: float, r2: float) -> None:
    m = solid(ir.Cone(height=2.0, r1=r1, r2=r2))
    assert m.volume() == pytest.approx(2.0 / 3 * ngon_area(1.0), rel=1e-12)
    verts, _ = meshing.mesh_arrays(m)
    tip_y = 2.0 if r2 == 0 else 0.0
    tip = verts[np.isclose(verts[:, 1], tip_y)]
    assert len(tip) == 1 and np.allclose(tip[0], (0.0, tip_y, 0.0))


def test_torus_lies_in_xz_plane_with_exact_revolved_volume() -> None:
    major, minor = 2.0, 0.5
    m = solid(ir.Torus(major, minor))
    # Pappus for a revolved n-gon with n steps: n sin(2 pi / n) * area * centroid radius
    exact = N * math.sin(2 * math.pi / N) * ngon_area(minor) * major
    assert m.volume() == pytest.approx(exact, rel=1e-12)
    assert m.volume() == pytest.approx(2 * math.pi ** 2 * major * minor ** 2, rel=1e-2)
    lo, hi = np.array(m.bounding_box()).reshape(2, 3)
    assert hi[1] == pytest.approx(minor) and lo[1] == pytest.approx(-minor)
    assert hi[0] == pytest.approx(major + minor) and hi[2] == pytest.approx(major + minor, rel=1e-3)
    assert m.genus() == 1


def test_solid_mesh_with_split_seams_is_welded() -> None:
    # a unit cube with 4 vertices per face (24 in all), as an exporter with normals writes it
    quads = [(0, 2, 6, 4), (1, 5, 7, 3), (0, 4, 5, 1), (2, 3, 7, 6), (0, 1, 3, 2), (4, 6, 7, 5)]
    corners = np.array(list(itertools.product((0.0, 1.0), repeat=3)))
    verts = np.concatenate([corners[list(q)] for q in quads])
    faces = np.concatenate([[[4 * k, 4 * k + 1, 4 * k + 2], [4 * k, 4 * k + 2, 4 * k + 3]]
                            for k in range(6)]).astype(np.int32)
    m = solid(ir.Mesh(verts, faces))
    assert m.volume() == pytest.approx(1.0, rel=1e-14)
    assert m.num_vert() == 8


def test_mirroring_transform_keeps_volume_positive() -> None:
    m = solid(ir.Cone(2.0, 1.0, 0.5), ir.scale((-1.0, 1.0, 1.0)) @ ir.rotate((10, 20, 30)))
    assert m.volume() > 0
    assert m.volume() == pytest.approx(solid(ir.Cone(2.0, 1.0, 0.5)).volume(), rel=1e-12)


def test_transform_is_column_vector_and_applied() -> None:
    m = solid(ir.Cylinder(1.0, 0.5), ir.translate((1.0, 2.0, 3.0)) @ ir.rotate((0, 0, -90)))
    # rotate z by -90 maps +y to +x: the cylinder lies along +x from (1, 2, 3)
    lo, hi = np.array(m.bounding_box()).reshape(2, 3)
    assert lo[0] == pytest.approx(1.0) and hi[0] == pytest.approx(2.0)
    assert (lo[1] + hi[1]) / 2 == pytest.approx(2.0) and (lo[2] + hi[2]) / 2 == pytest.approx(3.0)


# ---------------------------------------------------------------------------------------------
# CSG.


def test_box_minus_sphere() -> None:
    csg = ir.Csg(ir.CsgOp.DIFFERENCE, (P(ir.Box((2.0, 2.0, 2.0))), P(ir.Sphere(1.0))))
    assert solid(csg).volume() == pytest.approx(8 - 4 * math.pi / 3, rel=1e-2)


def test_intersection_of_offset_boxes_is_exact() -> None:
    csg = ir.Csg(ir.CsgOp.INTERSECTION, (P(ir.Box((2.0, 2.0, 2.0))),
                                         P(ir.Box((2.0, 2.0, 2.0)), ir.translate((1.0, 0.5, 0.0)))))
    m = solid(csg)
    assert m.volume() == pytest.approx(1.0 * 1.5 * 2.0, rel=1e-14)
    assert m.surface_area() == pytest.approx(2 * (1.5 + 2.0 + 3.0), rel=1e-14)


def test_union_of_overlapping_boxes_is_exact() -> None:
    # [0,2]^3 and the same moved by (1, 1, 0): volume 16 - 2; area 48 - 8 hidden - 2 shared caps
    csg = ir.Csg(ir.CsgOp.UNION, (P(ir.Box((2.0, 2.0, 2.0)), ir.translate((1.0, 1.0, 1.0))),
                                  P(ir.Box((2.0, 2.0, 2.0)), ir.translate((2.0, 2.0, 1.0)))))
    m = solid(csg)
    assert m.volume() == pytest.approx(14.0, rel=1e-14)
    assert m.surface_area() == pytest.approx(38.0, rel=1e-14)


def test_group_of_disjoint_parts_is_composed() -> None:
    g = ir.Group(tuple(P(ir.Box((1.0, 1.0, 1.0)), ir.translate((3.0 * i, 0.0, 0.0)))
                       for i in range(5)))
    m = solid(g)
    assert m.volume() == pytest.approx(5.0, rel=1e-14)
    assert len(m.decompose()) == 5


def test_union_of_touching_cells_matches_voxel_count() -> None:
    # random clusters of touching cells, scaled by 1/7 (not exact in binary): faces, edges and
    # corners touch in every way, the case manifold3d's plain batch union gets wrong
    rng = np.random.default_rng(7)
    for _ in range(3):
        cells = np.unique(rng.integers(0, 5, size=(70, 3)), axis=0).astype(float)
        s = 1 / 7
        kids = tuple(P(ir.Box((s, s, s)), ir.translate((c + 0.5) * s)) for c in cells)
        m = solid(ir.Csg(ir.CsgOp.UNION, kids))
        assert m.volume() == pytest.approx(len(cells) * s ** 3, rel=1e-9)
        assert m.surface_area() == pytest.approx(voxel_area(cells, 5) * s * s, rel=1e-9)


def test_menger_level2_as_difference() -> None:
    bars = []
    for k in (1, 2):
        s = 1 / 3 ** k
        for j, l in itertools.product(range(3 ** k), repeat=2):
            if j % 3 == 1 and l % 3 == 1:
                for axis in range(3):
                    size = [s, s, s]
                    size[axis] = 1.5
                    centre = np.zeros(3)
                    centre[[a for a in range(3) if a != axis]] = ((j + 0.5) * s - 0.5,
                                                                  (l + 0.5) * s - 0.5)
                    bars.append(P(ir.Box((size[0], size[1], size[2])), ir.translate(centre)))
    m = solid(ir.Csg(ir.CsgOp.DIFFERENCE, (P(ir.Box((1.0, 1.0, 1.0))), *bars)))
    assert m.volume() == pytest.approx((20 / 27) ** 2, rel=1e-12)
    assert m.surface_area() == pytest.approx(menger_area(2), rel=1e-12)


def test_menger_level2_as_union_of_400_cubes() -> None:
    s = 1 / 9
    kids = tuple(P(ir.Box((s, s, s)), ir.translate((c + 0.5) * s - 0.5)) for c in menger_cells(2))
    assert len(kids) == 400
    m = solid(ir.Csg(ir.CsgOp.UNION, kids))
    assert m.volume() == pytest.approx((20 / 27) ** 2, rel=1e-9)
    assert m.surface_area() == pytest.approx(menger_area(2), rel=1e-9)   # no internal faces


def test_menger_level2_as_instances_and_refs() -> None:
    s = 1 / 9
    mats = np.stack([ir.translate((c + 0.5) * s - 0.5) @ ir.scale(s) for c in menger_cells(2)])
    scene = ir.Scene(declarations={"cell": P(ir.Box((1.0, 1.0, 1.0)))})
    b = meshing.ManifoldBuilder(scene)
    m = b.build(P(ir.InstanceBatch("cell", mats)))
    assert b.declarations_meshed == 1
    assert m.volume() == pytest.approx((20 / 27) ** 2, rel=1e-9)
    assert m.surface_area() == pytest.approx(menger_area(2), rel=1e-9)
    # recursive declarations: level k is 20 copies of level k - 1 at a third of the size
    keep = menger_cells(1)
    decls = {"m0": P(ir.Box((1.0, 1.0, 1.0)))}
    for k in (1, 2):
        decls[f"m{k}"] = P(ir.Group(tuple(P(ir.Ref(f"m{k - 1}"),
                                            ir.translate((c - 1) / 3) @ ir.scale(1 / 3))
                                          for c in keep)))
    b = meshing.ManifoldBuilder(ir.Scene(declarations=decls))
    m = b.build(P(ir.Ref("m2")))
    assert b.declarations_meshed == 3
    assert m.volume() == pytest.approx((20 / 27) ** 2, rel=1e-12)
    assert m.surface_area() == pytest.approx(menger_area(2), rel=1e-12)


def test_ref_used_1000_times_is_meshed_once() -> None:
    scene = ir.Scene(declarations={"ball": P(ir.Sphere(0.2))})
    uses = tuple(P(ir.Ref("ball"), ir.translate((i % 10, i // 10 % 10, i // 100)))
                 for i in range(1000))
    b = meshing.ManifoldBuilder(scene, segments=12)
    m = b.build(P(ir.Group(uses)))
    assert b.declarations_meshed == 1
    single = meshing.to_manifold(P(ir.Sphere(0.2)), scene, segments=12)
    assert m.volume() == pytest.approx(1000 * single.volume(), rel=1e-12)
    assert m.num_tri() == 1000 * single.num_tri()      # disjoint copies: composed, not cut


# ---------------------------------------------------------------------------------------------
# Batches.


def test_sphere_batch_union_of_overlapping_spheres() -> None:
    # two unit spheres 1 apart: union = 8 pi / 3 - lens, lens = pi (4 r + d)(2 r - d)^2 / 12
    batch = ir.SphereBatch(np.array([[0.0, 0, 0], [1.0, 0, 0], [5.0, 0, 0]]),
                           np.array([1.0, 1.0, 0.5]), np.zeros(3, np.int32))
    m = solid(batch)
    lens = math.pi * 5 * 1 / 12
    assert m.volume() == pytest.approx(8 * math.pi / 3 - lens + 4 / 3 * math.pi / 8, rel=1e-2)
    assert len(m.decompose()) == 2


def test_cone_batch_segment_between_points() -> None:
    batch = ir.ConeBatch(np.array([[1.0, 1.0, 1.0]]), np.array([[1.0, 1.0, 3.0]]),
                         np.array([0.5]), np.array([0.5]), np.zeros(1, np.int32), joints=False)
    m = solid(batch)
    assert m.volume() == pytest.approx(ngon_area(0.5) * 2.0, rel=1e-12)
    lo, hi = np.array(m.bounding_box()).reshape(2, 3)
    assert lo[2] == pytest.approx(1.0) and hi[2] == pytest.approx(3.0)


def test_cone_batch_joints() -> None:
    # two collinear segments of equal radius: one joint sphere, at the first start only
    starts, ends = np.array([[0.0, 0, 0], [0.0, 1, 0]]), np.array([[0.0, 1, 0], [0.0, 2, 0]])
    r = np.array([0.25, 0.25])
    with_j = solid(ir.ConeBatch(starts, ends, r, r, np.zeros(2, np.int32), joints=True))
    assert with_j.volume() == pytest.approx(math.pi * 0.25 ** 2 * 2 + 2 / 3 * math.pi * 0.25 ** 3,
                                            rel=1e-2)
    assert len(with_j.decompose()) == 1
    assert meshing.joint_mask(starts, ends, r, r, np.array([True, True])).tolist() == [True, False]


# ---------------------------------------------------------------------------------------------
# Planes and errors.


def test_plane_cuts_in_intersection_and_difference() -> None:
    box = P(ir.Box((2.0, 2.0, 2.0)))
    half = P(ir.Plane((0.0, 1.0, 0.0), 0.5))
    m = solid(ir.Csg(ir.CsgOp.INTERSECTION, (box, half)))
    assert m.volume() == pytest.approx(2 * 2 * 1.5, rel=1e-14)
    assert m.bounding_box()[4] == pytest.approx(0.5)
    m = solid(ir.Csg(ir.CsgOp.DIFFERENCE, (box, half)))
    assert m.volume() == pytest.approx(2 * 2 * 0.5, rel=1e-14)
    tilted = P(ir.Plane((1.0, 1.0, 0.0), 0.0), ir.translate((0.0, 0.0, 0.0)))
    assert solid(ir.Csg(ir.CsgOp.DIFFERENCE, (box, tilted))).volume() == pytest.approx(4.0)
    moved = P(ir.Plane((0.0, 1.0, 0.0), 0.0), ir.translate((0.0, 0.5, 0.0)))
    assert solid(ir.Csg(ir.CsgOp.INTERSECTION, (box, moved))).volume() == pytest.approx(6.0)


def test_halfspace_box_face_covers_the_bound() -> None:
    n = np.array([0.0, 0.6, 0.8])
    m = meshing.halfspace_box(n, 0.3, np.array([-1.0, -2, -3]), np.array([1.0, 2, 3]))
    corners = np.array(list(itertools.product((-0.5, 0.5), repeat=3))) @ m[:3, :3].T + m[:3, 3]
    assert (corners @ n).max() == pytest.approx(0.3)                 # its top face is the plane
    bound = np.array(list(itertools.product((-1.0, 1), (-2.0, 2), (-3.0, 3))))
    local = (bound - m[:3, 3]) @ np.linalg.inv(m[:3, :3]).T
    assert np.all(np.abs(local[:, :2]) < 0.5) and np.all(local[:, 2] > -0.5)


@pytest.mark.parametrize("shape, message", [
    (ir.Plane((0.0, 1.0, 0.0), 0.0), "an infinite plane cannot be meshed"),
    (ir.JuliaFractal((0.1, 0.2, 0.3, 0.0)), "only in POV-Ray"),
    (ir.Medium((1.0, 1.0, 1.0), np.ones((2, 2, 2))), "only in POV-Ray"),
    (ir.Csg(ir.CsgOp.UNION, (P(ir.Sphere(1.0)), P(ir.Plane((0.0, 1, 0), 0.0)))), "infinite"),
    (ir.Ref("nowhere"), "unknown declaration"),
    (ir.Mesh(np.eye(3), np.array([[0, 1, 2]], np.int32), solid=False), "not a solid"),
    (ir.Box((1.0, 0.0, 1.0)), "box size"),
    (ir.Torus(0.5, 1.0), "major radius > minor"),
])
def test_unmeshable_shapes_raise(shape: ir.Shape, message: str) -> None:
    with pytest.raises(BackendError, match=message):
        solid(shape)


def test_errors_carry_the_source_span() -> None:
    span = SourceSpan.point("scene.proc", 3, 7, 5)
    with pytest.raises(BackendError) as err:
        meshing.to_manifold(P(ir.Group((P(ir.Plane((0.0, 1, 0), 0.0), origin=span),))), ir.Scene())
    assert err.value.span == span


def test_recursive_declaration_is_an_error() -> None:
    scene = ir.Scene(declarations={"a": P(ir.Group((P(ir.Ref("b")),))),
                                   "b": P(ir.Group((P(ir.Ref("a")),)))})
    with pytest.raises(BackendError, match="uses itself"):
        meshing.to_manifold(P(ir.Ref("a")), scene)


def test_triangle_limit_names_the_predicted_size() -> None:
    batch = ir.SphereBatch(np.zeros((10_000, 3)), np.ones(10_000), np.zeros(10_000, np.int32))
    b = meshing.ManifoldBuilder(ir.Scene(), segments=48, max_triangles=100_000)
    with pytest.raises(BackendError, match="11,520,000 triangles"):
        b.build(P(batch))


def test_mesh_arrays_and_scene_manifold() -> None:
    scene = ir.Scene(objects=(P(ir.Box((1.0, 1.0, 1.0))),
                              P(ir.Sphere(0.5), ir.translate((3.0, 0.0, 0.0)))),
                     ground="grass")
    m = meshing.scene_manifold(scene, segments=24)
    v, f = meshing.mesh_arrays(m)
    assert v.dtype == np.float64 and v.shape[1] == 3
    assert f.dtype == np.int32 and f.shape == (m.num_tri(), 3)
    signed = np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() / 6
    assert signed == pytest.approx(m.volume(), rel=1e-12) and signed > 0


# ---------------------------------------------------------------------------------------------
# Export precision: welding, rounding defects and the clean-up before writing.

SLIVER = ir.Csg(ir.CsgOp.DIFFERENCE, (P(ir.Box((2.0, 2.0, 2.0))),
                                      P(ir.Box((2.0, 2.0, 2.0)), ir.translate((1e-9, 0.5, 0.5)))))


def test_weld_merges_equal_positions_and_keeps_the_order() -> None:
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0], [2, 0, 0], [1, 1, 0]])
    f = np.array([[0, 1, 2], [3, 4, 5]])
    wv, wf = meshing.weld(v, f)
    assert wv.tolist() == [[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0], [1, 1, 0]]
    assert wf.tolist() == [[0, 1, 2], [1, 3, 4]]
    assert np.array_equal(wv[wf], v[f])
    same_v, same_f = meshing.weld(v[:3], f[:1])
    assert np.array_equal(same_v, v[:3]) and same_f.tolist() == [[0, 1, 2]]


def test_round_significant_matches_printf() -> None:
    a = np.array([2 / 3, -1e-7 / 3, 12345.678901234, 0.0, 1.0 + 2e-12])
    expected = np.array([float(f"{x:.10g}") for x in a])
    assert np.array_equal(meshing.round_significant(a, 10), expected)


def test_a_sliver_that_float32_flattens_is_cleaned_before_export() -> None:
    m = solid(SLIVER)
    v, f = meshing.mesh_arrays(m)
    assert not any(meshing.rounding_defects(v, f, exact=True).values())   # fine in float64
    found = meshing.rounding_defects(v, f)
    assert found["degenerate"] > 0 and found["merged"] > 0           # broken in float32
    clean = meshing.export_solid(m)
    cv, cf = meshing.mesh_arrays(clean)
    assert not any(meshing.rounding_defects(cv, cf).values())
    # only the 1e-9 slab went: the volume of the 2x2x2 box minus the 2 x 1.5 x 1.5 overlap
    assert clean.volume() == pytest.approx(8 - 2 * 1.5 * 1.5, abs=1e-8)


def test_a_clean_solid_is_exported_as_it_is() -> None:
    m = solid(ir.Sphere(1.0), segments=24)
    assert meshing.export_solid(m) is m


def test_edge_contact_is_a_defect_of_the_shape_not_of_rounding() -> None:
    pair = ir.Group((P(ir.Box((1.0, 1.0, 1.0))), P(ir.Box((1.0, 1.0, 1.0)),
                                                    ir.translate((1.0, 1.0, 0.0)))))
    m = solid(pair)
    assert meshing.export_solid(m) is m                  # nothing a clean-up could mend
    v, f = meshing.mesh_arrays(m)
    exact = meshing.rounding_defects(v, f, exact=True)
    assert exact["nonmanifold_edges"] == 1 and exact["merged"] == 2
    assert meshing.rounding_defects(v, f) == exact


def test_menger_level2_instances_survive_rounding() -> None:
    s = 1 / 9
    mats = np.stack([ir.translate((c + 0.5) * s - 0.5) @ ir.scale(s) for c in menger_cells(2)])
    scene = ir.Scene(declarations={"cell": P(ir.Box((1.0, 1.0, 1.0)))})
    m = meshing.ManifoldBuilder(scene).build(P(ir.InstanceBatch("cell", mats)))
    v, f = meshing.mesh_arrays(m)
    assert not any(meshing.rounding_defects(v, f).values())
    assert meshing.export_solid(m) is m
