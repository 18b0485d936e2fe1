"""Tests for the emit stage's POV-Ray backend (procc.backends.pov)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from procc.backends.pov import df3_bytes, emit_pov, pov_transform
from procc.compiler import ir
from procc.errors import BackendError, SourceSpan

needs_povray = pytest.mark.skipif(shutil.which("povray") is None, reason="povray not installed")

RED = ir.Material("red", color=(0.9, 0.1, 0.1), specular=0.2)


def scene(*objects: ir.Placed, **kw: object) -> ir.Scene:
    kw.setdefault("materials", {"red": RED})
    kw.setdefault("lights", (ir.Light((10.0, 20.0, -15.0)),))
    kw.setdefault("size", (48, 36))
    return ir.Scene(objects=tuple(objects), **kw)  # type: ignore[arg-type]


def cube_mesh() -> ir.Mesh:
    v = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]], np.int32)
    return ir.Mesh(vertices=v, faces=f, normals=v / np.sqrt(3.0))


def tree_batch() -> ir.ConeBatch:
    """A trunk of two collinear pieces, two branches from one point, one zero-length piece."""
    starts = np.array([[0, 0, 0], [0, 1, 0], [0, 2, 0], [0, 2, 0], [1, 3, 0]], dtype=float)
    ends = np.array([[0, 1, 0], [0, 2, 0], [1, 3, 0], [-1, 3, 0], [1, 3, 0]], dtype=float)
    return ir.ConeBatch(starts=starts, ends=ends,
                        r_start=np.array([0.2, 0.2, 0.1, 0.1, 0.05]),
                        r_end=np.array([0.2, 0.1, 0.05, 0.05, 0.05]),
                        material_index=np.zeros(5, np.int32), materials=("red",))


def full_scene() -> ir.Scene:
    """Every IR node the backend writes, small enough to render in a fraction of a second."""
    rng = np.random.default_rng(7)
    mats = {"red": RED,
            "glass": ir.Material("glass", color=(0.9, 0.95, 1.0), transmit=0.8, ior=1.5,
                                 reflection=0.1, metallic=0.3, translucency=0.2,
                                 normal_bumps=0.3, normal_scale=0.2),
            "grass": ir.Material("grass", color=(0.25, 0.55, 0.15))}
    mesh = cube_mesh()
    coloured = ir.Mesh(vertices=mesh.vertices, faces=mesh.faces,
                       colors=np.abs(mesh.vertices) * 0.5 + 0.25 * (mesh.vertices > 0))
    spheres = ir.SphereBatch(centers=rng.normal(size=(6, 3)), radii=np.full(6, 0.15),
                             material_index=np.array([0, 1, 0, 1, 1, 0], np.int32),
                             materials=(None, "glass"))
    painted = ir.SphereBatch(centers=rng.normal(size=(3, 3)), radii=np.full(3, 0.2),
                             material_index=np.zeros(3, np.int32),
                             colors=rng.uniform(size=(3, 3)))
    decls = {"leaf": ir.Placed(ir.Sphere(0.3), material="grass"),
             "tree": ir.Placed(ir.Group((ir.Placed(tree_batch()),
                                         ir.Placed(ir.Ref("leaf"), ir.translate((1, 3, 0))))))}
    forest = ir.InstanceBatch("tree", np.stack([ir.translate((3.0 * i, 0, 4)) for i in range(3)]),
                              materials=("red", None, "glass"))
    objs = (
        ir.Placed(ir.Sphere(1.0), ir.translate((0, 1, 0)), material="red", name="ball"),
        ir.Placed(ir.Box((1, 2, 3)), ir.translate((2, 0, 0)) @ ir.scale((1, 0.5, 1))),
        ir.Placed(ir.Csg(ir.CsgOp.DIFFERENCE, (ir.Placed(ir.Box((2, 2, 2))),
                                               ir.Placed(ir.Sphere(1.3), material="glass"))),
                  ir.translate((-3, 1, 0))),
        ir.Placed(ir.Csg(ir.CsgOp.INTERSECTION, (ir.Placed(mesh), ir.Placed(ir.Sphere(1.2)))),
                  ir.translate((0, 1, 3)), material="red"),
        ir.Placed(coloured, ir.rotate((10, 20, 30)) @ ir.translate((4, 1, 2))),
        ir.Placed(spheres), ir.Placed(painted, material="red"), ir.Placed(forest),
        ir.Placed(ir.Torus(1.0, 0.2), ir.translate((0, 0.2, -2))),
        ir.Placed(ir.Cone(1.0, 0.5, 0.1)),
        ir.Placed(ir.Cylinder(1.0, 0.3), ir.translate((1, 0, -1))),
        ir.Placed(ir.JuliaFractal((-0.083, 0.0, -0.83, -0.025), iterations=8),
                  ir.translate((-2, 2.5, 0))),
        ir.Placed(ir.Medium((1.0, 1.0, 1.0), np.full((4, 4, 4), 0.5), asset="smoke.df3"),
                  ir.translate((2, 2.5, 0))),
        ir.Placed(ir.Plane((0.0, 0.0, 2.0), 20.0)),
    )
    return ir.Scene(objects=objs, declarations=decls, materials=mats, size=(48, 36),
                    lights=(ir.Light((10, 20, -15), area=1.0),
                            ir.Light((-5, 8, -5), shadows=False)),
                    sky=((0.9, 0.9, 1.0), (0.6, 0.7, 0.95), (0.3, 0.4, 0.9)), ground="grass",
                    source="tests/full.proc")


# ---------------------------------------------------------------------------------------------
# Text.


def test_emission_is_deterministic() -> None:
    assert emit_pov(full_scene()) == emit_pov(full_scene())


def test_header_then_version_then_global_settings() -> None:
    text = emit_pov(full_scene(), version="9.8.7")
    lines = text.splitlines()
    assert lines[0] == "// Generated by procc 9.8.7 from tests/full.proc"
    code = [ln for ln in lines if ln.strip() and not ln.startswith("//")]
    assert code[0] == "#version 3.7;"
    assert code[1] == "global_settings { assumed_gamma 1.0 max_trace_level 10 }"
    assert "right x*48/36" in text


def test_identifiers_are_sanitised_and_distinct() -> None:
    mats = {"my-mat 2": ir.Material("my-mat 2"), "a b": ir.Material("a b"),
            "a-b": ir.Material("a-b")}
    decls = {"tree #1": ir.Placed(ir.Sphere(1.0))}
    text = emit_pov(scene(ir.Placed(ir.Sphere(1.0), material="my-mat 2"),
                          ir.Placed(ir.Ref("tree #1"), material="a-b"),
                          materials=mats, declarations=decls))
    assert "#declare T_my_mat_2 = texture {" in text
    assert "texture { T_my_mat_2 }" in text
    assert "#declare T_a_b = texture {" in text and "#declare T_a_b_2 = texture {" in text
    assert "object { D_tree__1 texture { T_a_b_2 } }" in text
    for name in re.findall(r"#declare (\S+) =", text):
        assert re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name)


def _section(text: str, keyword: str) -> tuple[int, str]:
    m = re.search(keyword + r" \{\s*(\d+),(.*?)\}", text, re.S)
    assert m is not None, keyword
    return int(m.group(1)), m.group(2)


def test_mesh2_counts_match_the_arrays() -> None:
    text = emit_pov(scene(ir.Placed(cube_mesh())))
    n, body = _section(text, "vertex_vectors")
    assert n == 8 and body.count("<") == 8
    n, body = _section(text, "normal_vectors")
    assert n == 8 and body.count("<") == 8
    n, body = _section(text, "face_indices")
    assert n == 12 and body.count("<") == 12
    assert "inside_vector y" in text


def test_mesh_vertex_colours_use_one_texture_per_distinct_colour() -> None:
    m = cube_mesh()
    colors = np.where(m.vertices[:, :1] > 0, [[1.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]])
    text = emit_pov(scene(ir.Placed(ir.Mesh(m.vertices, m.faces, colors=colors), material="red")))
    n, _ = _section(text, "texture_list")
    assert n == 2 and text.count("texture { T_red pigment") == 2
    assert text.index("rgb <0,0,1>") < text.index("rgb <1,0,0>")     # index 0 blue, 1 red
    n, faces = _section(text, "face_indices")
    rows = re.findall(r"<(\d+),(\d+),(\d+)>,(\d+),(\d+),(\d+)", faces)
    assert n == 12 and len(rows) == 12
    for row in rows:      # texture index of each corner = colour class of that vertex
        corners, tex = [int(i) for i in row[:3]], [int(i) for i in row[3:]]
        assert tex == [int(m.vertices[c, 0] > 0) for c in corners]


def test_instance_batch_declares_once_and_references_n_times() -> None:
    decls = {"bush": ir.Placed(cube_mesh(), material="red")}
    t = np.stack([ir.translate((i, 0, 0)) for i in range(7)])
    text = emit_pov(scene(ir.Placed(ir.InstanceBatch("bush", t)), declarations=decls))
    assert text.count("#declare D_bush = mesh2") == 1
    assert text.count("object { D_bush") == 7
    assert text.count("vertex_vectors") == 1
    assert text.index("#declare D_bush") < text.index("object { D_bush")
    assert "object { D_bush translate <6,0,0> }" in text


def test_thousand_instances_stay_small() -> None:
    u, v = np.meshgrid(np.linspace(0, np.pi, 20), np.linspace(0, 2 * np.pi, 25))
    verts = np.stack([np.sin(u) * np.cos(v), np.cos(u), np.sin(u) * np.sin(v)], -1).reshape(-1, 3)
    faces = np.array([[i, i + 1, i + 20] for i in range(len(verts) - 21)], np.int32)
    mesh_text = emit_pov(scene(ir.Placed(ir.Mesh(verts, faces))))
    decls = {"blob": ir.Placed(ir.Mesh(verts, faces))}
    rng = np.random.default_rng(3)
    t = np.stack([ir.translate(p) @ ir.rotate((0, a, 0))
                  for p, a in zip(rng.uniform(-50, 50, (1000, 3)), rng.uniform(0, 360, 1000))])
    text = emit_pov(scene(ir.Placed(ir.InstanceBatch("blob", t)), declarations=decls))
    assert text.count("vertex_vectors") == 1
    assert len(text) < len(mesh_text) + 1000 * 200    # one matrix line per instance


def test_transform_forms() -> None:
    assert pov_transform(np.eye(4)) == ""
    assert pov_transform(ir.translate((1, -2, 3.5))) == "translate <1,-2,3.5>"
    assert pov_transform(ir.scale(2.0)) == "scale <2,2,2>"
    assert pov_transform(ir.translate((0, 1, 0)) @ ir.scale((1, 3, 1))) == \
        "scale <1,3,1> translate <0,1,0>"
    assert pov_transform(ir.rotate((0, 180, 0))) == "scale <-1,1,-1>"
    assert pov_transform(ir.rotate((0, 30, 0))).startswith("matrix <")


@pytest.mark.parametrize("angles", [(0, 90, 0), (20, 35, 50), (-70, 10, 115)])
def test_matrix_numbers_are_povray_row_vector_convention(angles: tuple[float, ...]) -> None:
    m = ir.translate((1.5, -2, 0.25)) @ ir.rotate(angles) @ ir.scale((1, 2, 3))
    nums = [float(x) for x in re.fullmatch(r"matrix <(.*)>", pov_transform(m)).group(1).split(",")]
    rows = np.array(nums).reshape(4, 3)     # POV-Ray: p' = [x y z 1] · rows
    for p in np.random.default_rng(0).normal(size=(5, 3)):
        np.testing.assert_allclose(np.append(p, 1.0) @ rows, (m @ np.append(p, 1.0))[:3],
                                   rtol=1e-9, atol=1e-9)


def test_plane_is_normalised_normal_and_distance() -> None:
    text = emit_pov(scene(ir.Placed(ir.Plane((0.0, 2.0, 0.0), 3.0))))
    assert "plane { <0, 1, 0>, 1.5 texture { T__procc_default } }" in text


def test_primitives_follow_the_ir_conventions() -> None:
    text = emit_pov(scene(ir.Placed(ir.Box((1, 2, 4))), ir.Placed(ir.Cylinder(3, 0.5)),
                          ir.Placed(ir.Cone(2, 1, 0.25)), ir.Placed(ir.Torus(2, 0.5))))
    assert "box { <-0.5, -1, -2>, <0.5, 1, 2>" in text
    assert "cylinder { <0,0,0>, <0,3,0>, 0.5" in text
    assert "cone { <0,0,0>, 1, <0,2,0>, 0.25" in text
    assert "torus { 2, 0.5" in text


def test_cone_batch_cylinders_joints_and_skipped_segments() -> None:
    text = emit_pov(scene(ir.Placed(tree_batch())))
    assert text.count("cylinder{") == 1                   # the piece with equal radii
    assert text.count("cone{") == 3                       # the zero-length piece is skipped
    assert "cone{<0,1,0>,0.2,<0,2,0>,0.1}" in text
    # joints: the root start, and one (deduplicated) at the fork; none on the straight trunk
    assert sorted(re.findall(r"sphere\{([^}]*)\}", text)) == ["<0,0,0>,0.2", "<0,2,0>,0.1"]


def test_cone_batch_without_joints_has_no_spheres() -> None:
    b = tree_batch()
    flat = ir.ConeBatch(b.starts, b.ends, b.r_start, b.r_end, b.material_index, b.materials,
                        joints=False)
    assert "sphere{" not in emit_pov(scene(ir.Placed(flat)))


def test_sphere_batch_groups_materials_and_colours() -> None:
    batch = ir.SphereBatch(centers=np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0.0]]),
                           radii=np.array([0.5, 0.25, 0.125]),
                           material_index=np.array([0, 1, 1], np.int32), materials=(None, "red"))
    text = emit_pov(scene(ir.Placed(batch)))
    assert re.search(r"union \{\s*sphere\{<1,0,0>,0.25\}\s*sphere\{<2,0,0>,0.125\}\s*"
                     r"texture \{ T_red \}", text)
    painted = ir.SphereBatch(centers=np.zeros((2, 3)), radii=np.ones(2),
                             material_index=np.zeros(2, np.int32),
                             colors=np.array([[1, 0, 0], [0, 0.5, 1.0]]))
    text = emit_pov(scene(ir.Placed(painted, material="red")))
    assert "sphere{<0,0,0>,1 texture{T_red pigment{rgb <0,0.5,1>}}}" in text


def test_material_goes_after_the_body_and_before_the_transform() -> None:
    text = emit_pov(scene(ir.Placed(ir.Sphere(2.0), ir.translate((0, 1, 0)), material="red")))
    assert "sphere { <0,0,0>, 2 texture { T_red } translate <0,1,0> }" in text


def test_csg_children_without_material_inherit_the_outer_one() -> None:
    csg = ir.Csg(ir.CsgOp.DIFFERENCE, (ir.Placed(ir.Box((2, 2, 2))), ir.Placed(ir.Sphere(1.2))))
    text = emit_pov(scene(ir.Placed(csg, material="red")))
    assert re.search(r"difference \{\s*box \{ [^}]* \}\s*sphere \{ <0,0,0>, 1.2 \}\s*"
                     r"texture \{ T_red \}\s*\}", text)


def test_materials_finish_and_interior() -> None:
    glass = ir.Material("glass", transmit=0.9, filter=0.1, ior=1.5, reflection=0.2, metallic=1.0,
                        diffuse=0.6, translucency=0.5, emission=0.1, normal_bumps=0.4,
                        normal_scale=0.5)
    img = ir.Material("photo", image="bark map.png", image_scale=2.0)
    text = emit_pov(scene(ir.Placed(ir.Sphere(1.0), material="glass"),
                          materials={"glass": glass, "photo": img}))
    assert "pigment { rgbft <0.8, 0.8, 0.8, 0.1, 0.9> }" in text
    assert "diffuse 0.3, 0.3" in text and "reflection { 0.2 metallic 1 }" in text
    assert "emission 0.1" in text and "normal { bumps 0.4 scale 0.5 }" in text
    assert "#declare I_glass = interior { ior 1.5 }" in text
    assert "texture { T_glass } interior { I_glass }" in text
    assert 'pigment { image_map { png "bark map.png" interpolate 2 } scale 2 }' in text


def test_sky_single_colour_and_gradient() -> None:
    one = emit_pov(scene(sky=((0.1, 0.2, 0.3),)))
    assert "background { rgb <0.1, 0.2, 0.3> }" in one
    assert "sky_sphere { pigment { rgb <0.1, 0.2, 0.3> } }" in one
    grad = emit_pov(scene(sky=((1, 1, 1), (0, 0, 1))))
    assert "gradient y" in grad and "[0.5 rgb <1, 1, 1>]" in grad and "[1 rgb <0, 0, 1>]" in grad


def test_lights_shadowless_and_area() -> None:
    text = emit_pov(scene(lights=(ir.Light((1, 2, 3), (1, 0.5, 0.25), shadows=False),
                                  ir.Light((0, 9, 0), area=2.0))))
    assert "color rgb <1, 0.5, 0.25>\n  shadowless" in text
    assert "area_light <2,0,0>, <0,0,2>, 5, 5 adaptive 1 circular orient" in text
    assert "jitter" not in text


def test_camera_orthographic_and_straight_down() -> None:
    cam = ir.Camera(location=(0, 10, 0), look_at=(0, 0, 0), angle=30, orthographic=True)
    text = emit_pov(scene(camera=cam))
    assert "orthographic" in text and "sky z" in text and "angle 30" in text


def test_non_finite_number_names_the_object_and_keeps_its_span() -> None:
    span = SourceSpan.point("x.proc", 3, 7, 4)
    bad = ir.Placed(ir.Sphere(float("nan")), name="ball", origin=span)
    with pytest.raises(BackendError, match="ball") as err:
        emit_pov(scene(bad))
    assert err.value.span == span
    batch = ir.SphereBatch(centers=np.array([[0.0, np.inf, 0.0]]), radii=np.ones(1),
                           material_index=np.zeros(1, np.int32))
    outer = ir.Placed(ir.Group((ir.Placed(batch),)), name="cloud", origin=span)
    with pytest.raises(BackendError, match="SphereBatch inside 'cloud'") as err:
        emit_pov(scene(outer))
    assert err.value.span == span


def test_unknown_material_and_declaration_are_backend_errors() -> None:
    with pytest.raises(BackendError, match="unknown material 'nope'"):
        emit_pov(scene(ir.Placed(ir.Sphere(1.0), material="nope")))
    with pytest.raises(BackendError, match="'ghost' is not declared"):
        emit_pov(scene(ir.Placed(ir.Ref("ghost"))))
    with pytest.raises(BackendError, match="singular"):
        emit_pov(scene(ir.Placed(ir.Sphere(1.0), ir.scale((1, 0, 1)))))


def test_df3_layout() -> None:
    nx, ny, nz = 2, 3, 4
    i, j, k = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    flat_index = i + nx * (j + ny * k)                    # x fastest, then y, then z
    data = df3_bytes(flat_index / 23.0)
    assert data[:6] == b"\x00\x02\x00\x03\x00\x04"
    voxels = np.frombuffer(data[6:], np.uint8)
    np.testing.assert_array_equal(voxels, np.rint(np.arange(24) / 23.0 * 255))
    assert df3_bytes(np.array([[[-1.0, 2.0]]]))[6:] == b"\x00\xff"
    with pytest.raises(ValueError):
        df3_bytes(np.zeros((2, 2)))


def test_batch_formatter_writes_numbers_exactly_as_array_rows() -> None:
    from procc.backends._fmt import array_rows
    from procc.backends.pov import _fill

    rng = np.random.default_rng(9)
    a = rng.normal(size=(50, 3)) * 10.0 ** rng.integers(-9, 9, size=(50, 1))
    a[0] = [-0.0, 0.0, 1e-300]
    a[1] = [123456789.123, -1.0 / 3.0, 5e20]
    ours = _fill("<#,#,#>", a).split("\n")
    theirs = array_rows(a, per_line=1).split(",\n")
    assert ours == theirs
    assert ours[0] == "<0,0,1e-300>"


def test_a_million_segment_tree_is_written_quickly() -> None:
    """Formatting is vectorised: this would take minutes with a Python loop per number.

    A random walk has no straight run, so every segment is written; its taper per segment is
    far below the batch tolerance, so each is a cylinder; a joint is written at the root and
    at every bend whose notch 2 r sin(angle / 2) exceeds the tolerance."""
    n = 200_000
    rng = np.random.default_rng(5)
    pts = np.cumsum(rng.normal(size=(n + 1, 3)), axis=0)
    r = np.linspace(0.5, 0.01, n + 1)
    batch = ir.ConeBatch(pts[:-1], pts[1:], r[:-1], r[1:], np.zeros(n, np.int32), ("red",))
    text = emit_pov(scene(ir.Placed(batch)))
    assert text.count("cylinder{") == n and "cone{" not in text
    d = np.diff(pts, axis=0)
    u = d / np.linalg.norm(d, axis=1)[:, None]
    angle = np.arccos(np.clip(np.einsum("ij,ij->i", u[1:], u[:-1]), -1.0, 1.0))
    tol = 2e-4 * np.linalg.norm(pts.max(axis=0) - pts.min(axis=0))
    notch = 2 * r[1:-1] * np.sin(angle / 2)
    assert text.count("sphere{") == 1 + np.count_nonzero(notch > tol)
    assert 1000 < text.count("sphere{") < n


# ConeBatch simplification: straight runs, cylinders and joints within the batch tolerance,
# 2e-4 of the batch's extent (the diagonal of its bounding box).


def cones(starts: list, ends: list, r0: list, r1: list, mat: list | None = None,
          materials: tuple = ("red",)) -> ir.ConeBatch:
    n = len(starts)
    return ir.ConeBatch(np.array(starts, float), np.array(ends, float), np.array(r0, float),
                        np.array(r1, float), np.array(mat or [0] * n, np.int32), materials)


def primitives(text: str) -> tuple[list[str], list[str], list[str]]:
    return (re.findall(r"cylinder\{([^}]*)\}", text), re.findall(r"cone\{([^}]*)\}", text),
            re.findall(r"sphere\{([^}]*)\}", text))


def test_a_straight_run_of_equal_radii_is_one_cylinder() -> None:
    # F -> FF internodes: four collinear pieces; the start points carry rounding noise, as the
    # turtle's do (start = end - step)
    y = np.array([0.0, 0.1, 0.2, 0.30000000000000004, 0.4])
    starts = [[0, y[i] - 1e-17 * i, 0] for i in range(4)]
    ends = [[0, y[i + 1], 0] for i in range(4)]
    cyl, cone, sph = primitives(emit_pov(scene(ir.Placed(cones(starts, ends, [0.01] * 4,
                                                                 [0.01] * 4)))))
    assert cyl == ["<0,0,0>,<0,0.4,0>,0.01"] and cone == []
    assert sph == ["<0,0,0>,0.01"]                       # the root only


def test_a_straight_run_with_a_linear_taper_is_one_cone() -> None:
    starts, ends = [[0, i, 0] for i in range(3)], [[0, i + 1, 0] for i in range(3)]
    cyl, cone, _ = primitives(emit_pov(scene(ir.Placed(
        cones(starts, ends, [0.3, 0.25, 0.2], [0.25, 0.2, 0.15])))))
    assert cone == ["<0,0,0>,0.3,<0,3,0>,0.15"] and cyl == []


def test_a_taper_change_or_a_radius_step_splits_a_run() -> None:
    starts, ends = [[0, i, 0] for i in range(3)], [[0, i + 1, 0] for i in range(3)]
    # tolerance: 2e-4 * 3 = 6e-4; the slope changes by 0.05 at the second joint
    cyl, cone, sph = primitives(emit_pov(scene(ir.Placed(
        cones(starts, ends, [0.3, 0.25, 0.2], [0.25, 0.2, 0.2])))))
    assert cone == ["<0,0,0>,0.3,<0,2,0>,0.2"] and cyl == ["<0,2,0>,<0,3,0>,0.2"]
    assert sph == ["<0,0,0>,0.3"]                        # no joint inside a straight run
    # a radius step of 0.01 at a joint: two cylinders
    cyl, cone, _ = primitives(emit_pov(scene(ir.Placed(
        cones(starts[:2], ends[:2], [0.3, 0.29], [0.3, 0.29])))))
    assert cyl == ["<0,0,0>,<0,1,0>,0.3", "<0,1,0>,<0,2,0>,0.29"] and cone == []


def test_runs_do_not_merge_across_materials() -> None:
    starts, ends = [[0, i, 0] for i in range(2)], [[0, i + 1, 0] for i in range(2)]
    text = emit_pov(scene(ir.Placed(cones(starts, ends, [0.2, 0.2], [0.2, 0.2], [0, 1],
                                          ("red", None)))))
    assert text.count("cylinder{") == 2


def test_a_taper_below_the_tolerance_is_a_cylinder_of_the_mean_radius() -> None:
    # extent 10.0000005 -> tolerance 0.002; radii 0.1 -> 0.0995 (a bend, so no run)
    cyl, cone, _ = primitives(emit_pov(scene(ir.Placed(
        cones([[0, 0, 0], [0, 5, 0]], [[0, 5, 0], [5, 5, 0]], [0.1, 0.0995], [0.0995, 0.0995])))))
    assert cyl == ["<0,0,0>,<0,5,0>,0.09975", "<0,5,0>,<5,5,0>,0.0995"] and cone == []


def test_joints_at_visible_bends_only() -> None:
    def joints(r: float, angle: float) -> list[str]:
        t = np.radians(angle)
        batch = cones([[0, 0, 0], [0, 1, 0]], [[0, 1, 0], [np.sin(t), 1 + np.cos(t), 0]],
                      [r, r], [r, r])
        return primitives(emit_pov(scene(ir.Placed(batch))))[2]
    # extent sqrt(0.5^2 + 1.866^2) = 1.93, tolerance 3.9e-4; the notch 2 r sin(angle / 2)
    assert joints(0.1, 30) == ["<0,0,0>,0.1", "<0,1,0>,0.1"]       # 0.052: visible
    assert joints(0.0005, 30) == ["<0,0,0>,0.0005"]                 # 2.6e-4: only the root


def test_a_straight_continuation_fills_the_joint_of_a_thinner_branch() -> None:
    def joints(branch_r: float) -> list[str]:
        batch = cones([[0, 0, 0], [0, 1, 0], [0, 1, 0]], [[0, 1, 0], [-1, 2, 0], [0, 2, 0]],
                      [0.1, branch_r, 0.1], [0.1, branch_r, 0.1])
        return primitives(emit_pov(scene(ir.Placed(batch))))[2]
    assert joints(0.05) == ["<0,0,0>,0.1"]
    assert joints(0.2) == ["<0,0,0>,0.1", "<0,1,0>,0.2"]          # thicker: not filled


def test_a_fork_at_the_end_of_an_axis_has_one_joint_of_the_thickest_branch() -> None:
    batch = cones([[0, 0, 0], [0, 1, 0], [0, 1, 0]], [[0, 1, 0], [0.5, 2, 0], [-0.5, 2, 0]],
                  [0.2, 0.1, 0.15], [0.2, 0.1, 0.15])
    assert primitives(emit_pov(scene(ir.Placed(batch))))[2] == ["<0,0,0>,0.2", "<0,1,0>,0.15"]


# ---------------------------------------------------------------------------------------------
# POV-Ray parses and renders what we write.


def _render(text: str, folder: Path, name: str, size: tuple[int, int] = (48, 36)) -> np.ndarray:
    from procc.renderers import render_pov

    pov = folder / f"{name}.pov"
    pov.write_text(text)
    render_pov(str(pov), str(folder / f"{name}.png"), size=size, quiet=True, threads=1)
    with Image.open(folder / f"{name}.png") as im:
        return np.asarray(im.convert("RGB"))


@needs_povray
def test_povray_renders_every_node(tmp_path: Path) -> None:
    (tmp_path / "smoke.df3").write_bytes(df3_bytes(np.full((4, 4, 4), 0.5)))
    img = _render(emit_pov(full_scene()), tmp_path, "full")
    assert img.shape == (36, 48, 3) and img.std() > 0


@needs_povray
def test_ir_rotation_matches_povray_rotate(tmp_path: Path) -> None:
    box = ir.Placed(ir.Box((2.0, 0.5, 1.0)), material="red")
    plain = emit_pov(scene(box))
    assert "box { <-1, -0.25, -0.5>, <1, 0.25, 0.5> texture { T_red } }" in plain
    rendered = {}
    for angles in [(0, 90, 0), (20, 35, 50)]:
        m = ir.rotate(angles) @ ir.translate((1.5, 0, 0))
        ours = emit_pov(scene(ir.Placed(box.shape, m, material="red")))
        own = plain.replace("texture { T_red } }", "texture { T_red } translate <1.5,0,0> "
                            f"rotate <{angles[0]},{angles[1]},{angles[2]}> }}")
        rendered[angles] = a = _render(ours, tmp_path, "ours")
        b = _render(own, tmp_path, "own")
        assert a.std() > 0
        np.testing.assert_array_equal(a, b)
    # the check can fail: the transposed (column-vector) reading renders something else
    m = ir.rotate((20, 35, 50)) @ ir.translate((1.5, 0, 0))
    wrong = m.copy()
    wrong[:3, :3] = m[:3, :3].T
    other = _render(emit_pov(scene(ir.Placed(box.shape, wrong, material="red"))), tmp_path, "x")
    assert not np.array_equal(rendered[(20, 35, 50)], other)


def test_a_segment_shorter_than_the_point_grid_does_not_continue_itself() -> None:
    """A trail of a particle at rest: a drawn segment shorter than the grid that matches
    points (2**-21 of the extent) starts and ends on one grid point; it must not count as its
    own straight continuation (that was an endless chain walk)."""
    tiny = 1e-5
    starts = [[50, 0, 0], [50 + tiny, 0, 0], [0, 0, 0]]
    ends = [[50 + tiny, 0, 0], [50 + 2 * tiny, 0, 0], [50, 0, 0]]
    text = emit_pov(scene(ir.Placed(cones(starts, ends, [0.1] * 3, [0.1] * 3))))
    assert 1 <= text.count("cylinder{") <= 3


def _random_walk(n: int, seed: int = 3) -> ir.ConeBatch:
    pts = np.cumsum(np.random.default_rng(seed).normal(size=(n + 1, 3)), axis=0)
    r = np.linspace(0.3, 0.01, n + 1)
    return ir.ConeBatch(pts[:-1], pts[1:], r[:-1], r[1:], np.zeros(n, np.int32), ("red",))


@pytest.mark.parametrize("uses", [1, 2])
def test_a_large_declaration_used_once_is_written_in_place(uses: int) -> None:
    """POV-Ray copies a declared union on use: a large one used once is not declared."""
    from procc.backends.pov import INLINE_MIN
    big = ir.Placed(_random_walk(INLINE_MIN), material="red")
    small = ir.Placed(_random_walk(10), material="red")
    objects = [ir.Placed(ir.Ref("big"))] * uses + [ir.Placed(ir.Ref("small"))]
    text = emit_pov(scene(*objects, declarations={"big": big, "small": small}))
    assert ("#declare D_big" in text) == (uses == 2)
    assert "#declare D_small" in text
    assert text.count("cylinder{") + text.count("cone{") == INLINE_MIN + 10


def test_batch_coordinates_are_written_short_but_within_the_tolerance() -> None:
    batch = _random_walk(500)
    text = emit_pov(scene(ir.Placed(batch)))
    rows = re.findall(r"(?:cylinder|cone)\{<([^>]*)>", text)
    starts = np.array([[float(c) for c in row.split(",")] for row in rows])
    ext = np.linalg.norm(np.ptp(np.concatenate([batch.starts, batch.ends]), axis=0))
    assert np.abs(starts - batch.starts[: len(starts)]).max() <= 2e-4 * ext / 20
    assert max(len(c) for row in rows for c in row.split(",")) <= 8


@pytest.mark.parametrize("copies", [2, 8])
def test_a_much_instanced_declaration_writes_its_branches_as_shared_mesh_tubes(copies: int) -> None:
    """POV-Ray shares a mesh's triangles between copies but copies a union of cones."""
    from procc.backends.pov import TUBES_FROM_USES
    assert TUBES_FROM_USES == 8
    batch = _random_walk(40)
    plant = ir.Placed(ir.Group((ir.Placed(batch, material="red"),)))
    transforms = np.stack([np.eye(4)] * copies)
    text = emit_pov(scene(ir.Placed(ir.InstanceBatch("plant", transforms)),
                          declarations={"plant": plant}))
    if copies == 2:
        assert text.count("cylinder{") + text.count("cone{") == 40 and "mesh2" not in text
        return
    assert "cylinder{" not in text and "cone{" not in text and text.count("mesh2") == 1
    block = re.search(r"vertex_vectors \{\s*(\d+),([^}]*)\}", text)
    verts = np.array([[float(c) for c in v.split(",")]
                      for v in re.findall(r"<([^>]*)>", block.group(2))])
    assert len(verts) == int(block.group(1))
    # every tube vertex lies on the surface of its segment's cone (8 per ring, 2 rings each)
    rings = verts[: 16 * 40].reshape(40, 2, 8, 3)
    for end, pts, radii in ((0, batch.starts, batch.r_start), (1, batch.ends, batch.r_end)):
        dist = np.linalg.norm(rings[:, end] - pts[:, None], axis=2)
        np.testing.assert_allclose(dist, np.repeat(radii[:, None], 8, axis=1), rtol=1e-3, atol=1e-4)


def test_copies_through_a_declaration_count_for_the_ones_it_uses() -> None:
    from procc.backends.pov import _uses
    inner = ir.Placed(_random_walk(5))
    outer = ir.Placed(ir.Group((ir.Placed(ir.Ref("inner")), ir.Placed(ir.Ref("inner")))))
    sc = scene(ir.Placed(ir.InstanceBatch("outer", np.stack([np.eye(4)] * 5))),
               declarations={"inner": inner, "outer": outer})
    assert _uses(sc) == {"outer": 5, "inner": 10}


def test_segments_that_continue_each_other_in_a_loop_are_cut() -> None:
    """Two tiny segments zig-zagging across a point-grid boundary each continue the other."""
    from procc.backends.pov import _cone_plan
    ext = np.sqrt(3.0)
    s = (2**21 - 2) / ext
    yb = (1000 + 0.5 - 0.3819660112501051) / s          # a rounding boundary in y
    x0 = (2000 - 0.3819660112501051 - 0.45) / s
    step = 1e-7
    a = np.array([[0, 0, 0], [x0, yb - 1e-14, 0.3], [x0 + step, yb + 1e-14, 0.3]])
    b = np.array([[1, 1, 1], [x0 + step, yb + 1e-14, 0.3], [x0 + 2 * step, yb - 1e-14, 0.3]])
    plan = _cone_plan(a, b, np.full(3, 0.01), np.full(3, 0.01), np.zeros(3, np.int64), True)
    assert 1 <= len(plan.starts) <= 3


def test_a_segment_shorter_than_the_rounding_grid_is_not_written_degenerate() -> None:
    """POV-Ray stops on a cylinder whose two ends are equal."""
    a = np.array([[0, 0, 0], [5, 5, 5.0]])
    b = np.array([[10, 0, 0], [5, 5, 5.00002]])
    batch = ir.ConeBatch(a, b, np.array([0.1, 0.01]), np.array([0.1, 0.01]),
                         np.zeros(2, np.int32), ("red",), False)
    text = emit_pov(scene(ir.Placed(batch)))
    rows = re.findall(r"cylinder\{<([^>]*)>,<([^>]*)>", text)
    assert rows and all(p != q for p, q in rows)


@pytest.mark.parametrize(("change", "message"), [
    ({"r_start": np.array([0.1, -0.1])}, "radii must be >= 0"),
    ({"ends": np.zeros((3, 3))}, "2 starts, 3 ends"),
    ({"starts": np.array([[0, 0, 0], [np.nan, 0, 0]])}, "non-finite"),
    ({"material_index": np.array([0, 1], dtype=np.int32)}, "material_index must lie in 0..0"),
])
def test_every_backend_refuses_a_bad_cone_batch_alike(change: dict, message: str) -> None:
    """The checks live on ir.ConeBatch.checked: the POV and OpenSCAD backends say the same."""
    from procc.backends.scad import emit_scad
    from procc.errors import BackendError
    base = dict(starts=np.zeros((2, 3)), ends=np.array([[0, 1, 0], [0, 2, 0]], dtype=float),
                r_start=np.array([0.1, 0.1]), r_end=np.array([0.05, 0.05]),
                material_index=np.zeros(2, dtype=np.int32))
    batch = ir.ConeBatch(**{**base, **change})
    with pytest.raises(ValueError, match=message):
        batch.checked()
    scene = ir.Scene(objects=(ir.Placed(batch),))
    with pytest.raises((ValueError, BackendError), match=message):
        emit_pov(scene)
    with pytest.raises(BackendError, match=message):
        emit_scad(scene, mode="csg")
