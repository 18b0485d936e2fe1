"""Tests of the mesh exports (procc.backends.mesh): every format is read back by a reader
written here, and volumes, counts and orientation are checked against manifold3d and closed
forms."""

from __future__ import annotations

import base64
import io
import json
import math
import struct
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

from procc import meshing
from procc.backends import mesh
from procc.compiler import ir
from procc.errors import BackendError

P = ir.Placed


def signed_volume(v: np.ndarray, f: np.ndarray) -> float:
    return float(np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() / 6)


def read_stl(data: bytes) -> np.ndarray:
    """Binary STL -> triangles (T, 3, 3) float64."""
    (count,) = struct.unpack("<I", data[80:84])
    assert len(data) == 84 + 50 * count
    rec = np.frombuffer(data, dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")],
                        offset=84)
    return rec["v"].astype(np.float64)


def read_obj(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    lines = data.decode("ascii").splitlines()
    v = np.array([[float(x) for x in ln.split()[1:]] for ln in lines if ln.startswith("v ")])
    f = np.array([[int(x) - 1 for x in ln.split()[1:]] for ln in lines if ln.startswith("f ")])
    return v, f


def read_ply(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii")
    assert "format binary_little_endian 1.0" in header
    nv = int(header.split("element vertex ")[1].split()[0])
    nf = int(header.split("element face ")[1].split()[0])
    v = np.frombuffer(data, dtype="<f8", count=3 * nv, offset=end).reshape(nv, 3)
    rec = np.frombuffer(data, dtype=[("n", "u1"), ("i", "<i4", 3)], count=nf, offset=end + 24 * nv)
    assert np.all(rec["n"] == 3)
    return v, rec["i"].astype(np.int64)


def read_3mf(data: bytes) -> tuple[list[tuple[np.ndarray, np.ndarray]], ET.Element]:
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        assert z.namelist() == ["[Content_Types].xml", "_rels/.rels", "3D/3dmodel.model"]
        assert all(i.date_time == (1980, 1, 1, 0, 0, 0) for i in z.infolist())
        root = ET.fromstring(z.read("3D/3dmodel.model"))
    ns = {"m": "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"}
    objects = []
    for obj in root.iterfind("m:resources/m:object", ns):
        v = np.array([[float(e.get(k, "nan")) for k in "xyz"]
                      for e in obj.iterfind(".//m:vertex", ns)])
        f = np.array([[int(e.get(k, "-1")) for k in ("v1", "v2", "v3")]
                      for e in obj.iterfind(".//m:triangle", ns)])
        objects.append((v, f))
    return objects, root


def read_glb(data: bytes) -> tuple[dict, bytes]:
    magic, version, total = struct.unpack("<4sII", data[:12])
    assert (magic, version, total) == (b"glTF", 2, len(data))
    jlen, jtype = struct.unpack("<I4s", data[12:20])
    assert jtype == b"JSON" and jlen % 4 == 0
    doc = json.loads(data[20:20 + jlen])
    blen, btype = struct.unpack("<I4s", data[20 + jlen:28 + jlen])
    assert btype == b"BIN\0"
    return doc, data[28 + jlen:28 + jlen + blen]


def gltf_arrays(doc: dict, blob: bytes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    acc, views = doc["accessors"], doc["bufferViews"]

    def get(i: int, dtype: str, width: int) -> np.ndarray:
        view = views[acc[i]["bufferView"]]
        a = np.frombuffer(blob, dtype=dtype, count=acc[i]["count"] * width,
                          offset=view["byteOffset"])
        return a.reshape(-1, width) if width > 1 else a

    prim = doc["meshes"][0]["primitives"][0]
    return (get(prim["attributes"]["POSITION"], "<f4", 3).astype(float),
            get(prim["attributes"]["NORMAL"], "<f4", 3).astype(float),
            get(prim["indices"], "<u4", 1).reshape(-1, 3).astype(np.int64))


def scene_of(*placed: ir.Placed) -> ir.Scene:
    return ir.Scene(objects=placed, source="test.proc")


# dyadic coordinates: exactly representable in float32, so STL loses nothing
DYADIC = scene_of(
    P(ir.Csg(ir.CsgOp.DIFFERENCE, (P(ir.Box((2.0, 1.0, 0.5))),
                                   P(ir.Box((0.5, 2.0, 0.25)), ir.translate((0.25, 0.0, 0.0)))))),
    P(ir.Box((0.5, 0.5, 0.5)), ir.translate((3.0, 0.25, 0.0))))
CONE = scene_of(P(ir.Cone(2.0, 1.0, 0.0), ir.translate((0.5, 0.0, 1.5))))
BALLS = scene_of(P(ir.Sphere(1.0)), P(ir.Cylinder(1.0, 0.5), ir.translate((3.0, 0.0, 0.0))))


def test_stl_round_trip_volume_exact_for_dyadic_geometry() -> None:
    tri = read_stl(mesh.export_mesh(DYADIC, "stl"))
    m = meshing.scene_manifold(DYADIC)
    assert m.volume() == pytest.approx(2 * 1 * 0.5 - 0.5 * 1 * 0.25 + 0.125, rel=1e-15)
    v, f = tri.reshape(-1, 3), np.arange(3 * len(tri)).reshape(-1, 3)
    assert signed_volume(v, f) == pytest.approx(m.volume(), rel=1e-9)
    assert len(tri) == m.num_tri()


def test_stl_round_trip_volume_of_curved_geometry() -> None:
    # float32 coordinates: the volume agrees to float32 rounding, not better
    tri = read_stl(mesh.export_mesh(BALLS, "stl"))
    v, f = tri.reshape(-1, 3), np.arange(3 * len(tri)).reshape(-1, 3)
    assert signed_volume(v, f) == pytest.approx(meshing.scene_manifold(BALLS).volume(), rel=1e-6)


def test_stl_is_z_up_with_the_cone_tip_on_top() -> None:
    tri = read_stl(mesh.export_mesh(CONE, "stl"))
    pts = tri.reshape(-1, 3)
    assert pts[:, 2].max() == pytest.approx(2.0) and pts[:, 2].min() == pytest.approx(0.0)
    top = pts[np.isclose(pts[:, 2], 2.0)]
    assert np.allclose(top, (0.5, 1.5, 2.0))          # procc (x, y, z) -> (x, z, y)
    rec = np.frombuffer(mesh.export_mesh(CONE, "stl"), offset=84,
                        dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    face_n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert np.allclose(np.linalg.norm(rec["n"], axis=1), 1.0, atol=1e-6)
    assert np.all(np.einsum("ij,ij->i", rec["n"].astype(float), face_n) > 0)


@pytest.mark.parametrize("fmt", ["obj", "ply"])
def test_obj_and_ply_round_trip(fmt: str) -> None:
    data = mesh.export_mesh(BALLS, fmt)
    v, f = read_obj(data) if fmt == "obj" else read_ply(data)
    m = meshing.scene_manifold(BALLS)
    assert len(f) == m.num_tri() and len(v) == m.num_vert()
    assert signed_volume(v, f) == pytest.approx(m.volume(), rel=1e-8)
    assert v[:, 2].max() == pytest.approx(1.0)                 # z up: the cylinder's top
    stats = mesh.validate_mesh(v, f)
    assert stats["manifold"] and stats["watertight"]


def test_3mf_round_trip() -> None:
    objects, root = read_3mf(mesh.export_mesh(DYADIC, "3mf"))
    assert root.get("unit") == "millimeter"
    (v, f), = objects
    m = meshing.scene_manifold(DYADIC)
    assert len(f) == m.num_tri()
    assert signed_volume(v, f) == pytest.approx(m.volume(), rel=1e-9)


def test_glb_round_trip_is_y_up_right_handed() -> None:
    doc, blob = read_glb(mesh.export_mesh(CONE, "glb"))
    assert doc["asset"]["version"] == "2.0"
    pos, nrm, tri = gltf_arrays(doc, blob)
    m = meshing.scene_manifold(CONE)
    assert len(tri) == m.num_tri()
    assert signed_volume(pos, tri) == pytest.approx(m.volume(), rel=1e-6)
    assert pos[:, 1].max() == pytest.approx(2.0)               # y up
    assert np.allclose(pos[np.isclose(pos[:, 1], 2.0)], (0.5, 2.0, -1.5))   # z -> -z
    assert doc["accessors"][0]["max"] == pytest.approx(pos.max(axis=0).tolist())
    assert np.allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-5)
    # normals point away from the solid: along each face normal of its triangles
    face_n = np.cross(pos[tri[:, 1]] - pos[tri[:, 0]], pos[tri[:, 2]] - pos[tri[:, 0]])
    assert np.all(np.einsum("ij,ij->i", nrm[tri[:, 0]], face_n) > 0)


def test_gltf_embeds_the_same_buffer_as_glb() -> None:
    doc = json.loads(mesh.export_mesh(CONE, "gltf"))
    uri = doc["buffers"][0]["uri"]
    assert uri.startswith("data:application/octet-stream;base64,")
    blob = base64.b64decode(uri.split(",", 1)[1])
    glb_doc, glb_blob = read_glb(mesh.export_mesh(CONE, "glb"))
    assert blob == glb_blob[:len(blob)] and len(blob) == doc["buffers"][0]["byteLength"]


@pytest.mark.parametrize("fmt", mesh.FORMATS)
def test_exports_are_deterministic(fmt: str) -> None:
    assert mesh.export_mesh(BALLS, fmt) == mesh.export_mesh(BALLS, fmt)


def test_no_inverted_faces_in_any_format() -> None:
    scene = scene_of(P(ir.Torus(1.0, 0.3), ir.scale((-1.0, 1.0, 1.0))),
                     P(ir.Cone(1.0, 0.5, 0.2), ir.translate((3.0, 0, 0)) @ ir.rotate((0, 0, 180))))
    stl = read_stl(mesh.export_mesh(scene, "stl"))
    vols = [signed_volume(stl.reshape(-1, 3), np.arange(3 * len(stl)).reshape(-1, 3)),
            signed_volume(*read_obj(mesh.export_mesh(scene, "obj"))),
            signed_volume(*read_ply(mesh.export_mesh(scene, "ply"))),
            signed_volume(*read_3mf(mesh.export_mesh(scene, "3mf"))[0][0])]
    doc, blob = read_glb(mesh.export_mesh(scene, "glb"))
    pos, _, tri = gltf_arrays(doc, blob)
    vols.append(signed_volume(pos, tri))
    expected = meshing.scene_manifold(scene).volume()
    assert all(v == pytest.approx(expected, rel=1e-6) for v in vols)


def test_open_surfaces_are_exported_beside_the_solid() -> None:
    leaf = ir.Mesh(np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]], np.int32),
                   solid=False)
    scene = scene_of(P(ir.Box((1.0, 1.0, 1.0))), P(leaf, ir.translate((2.0, 0.0, 0.0))))
    assert len(read_stl(mesh.export_mesh(scene, "stl"))) == 12 + 1
    objects, _ = read_3mf(mesh.export_mesh(scene, "3mf"))
    assert [len(f) for _, f in objects] == [12, 1]
    stats = mesh.mesh_stats(scene)
    assert stats["triangles"] == 13 and stats["volume"] == pytest.approx(1.0)
    assert stats["surface_area"] == pytest.approx(6.5)


# ---------------------------------------------------------------------------------------------
# Validation and statistics.

TETRA_V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
TETRA_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def test_validate_mesh_accepts_a_closed_oriented_mesh() -> None:
    assert mesh.validate_mesh(TETRA_V, TETRA_F) == {
        "manifold": True, "watertight": True, "degenerate": 0, "boundary_edges": 0,
        "nonmanifold_edges": 0, "triangles": 4, "vertices": 4}


def test_validate_mesh_finds_flips_holes_and_degenerate_faces() -> None:
    flipped = TETRA_F.copy()
    flipped[0] = flipped[0, ::-1]
    r = mesh.validate_mesh(TETRA_V, flipped)
    assert r["watertight"] and not r["manifold"]
    r = mesh.validate_mesh(TETRA_V, TETRA_F[1:])
    assert not r["watertight"] and r["boundary_edges"] == 3
    flat = np.vstack([TETRA_V, [[0.5, 0.5, 0.0]]])
    r = mesh.validate_mesh(flat, np.vstack([TETRA_F, [[1, 4, 2]]]))
    # a flat sliver on edge 1-2: that edge now has three faces, its other two edges one each
    assert (r["degenerate"], r["nonmanifold_edges"], r["boundary_edges"]) == (1, 1, 2)
    assert not r["watertight"]
    with pytest.raises(BackendError, match="not a closed manifold"):
        mesh.validate_mesh(TETRA_V, TETRA_F[1:], solid=True)


def test_exported_solids_validate() -> None:
    for scene in (DYADIC, BALLS, CONE):
        v, f = read_ply(mesh.export_mesh(scene, "ply"))
        r = mesh.validate_mesh(v, f)
        assert r["manifold"] and r["degenerate"] == 0


def test_mesh_stats_in_procc_coordinates() -> None:
    stats = mesh.mesh_stats(CONE, segments=32)
    m = meshing.scene_manifold(CONE, segments=32)
    assert stats["triangles"] == m.num_tri()
    assert stats["volume"] == pytest.approx(2 / 3 * 16 * math.sin(2 * math.pi / 32), rel=1e-12)
    assert stats["surface_area"] == pytest.approx(m.surface_area())
    assert stats["bbox"] == [pytest.approx([-0.5, 0.0, 0.5]), pytest.approx([1.5, 2.0, 2.5])]


def test_bad_requests_raise() -> None:
    with pytest.raises(BackendError, match="unknown mesh format"):
        mesh.export_mesh(CONE, "dxf")
    with pytest.raises(BackendError, match="nothing that can be meshed"):
        mesh.export_mesh(ir.Scene(), "stl")
    with pytest.raises(BackendError, match="only in POV-Ray"):
        mesh.export_mesh(scene_of(P(ir.JuliaFractal((0.1, 0.2, 0.3, 0.0)))), "stl")


# ---------------------------------------------------------------------------------------------
# What a mesh reader sees: welded vertices, rounding, watertightness in the stats.

SLIVER = scene_of(P(ir.Csg(ir.CsgOp.DIFFERENCE, (
    P(ir.Box((2.0, 2.0, 2.0))), P(ir.Box((2.0, 2.0, 2.0)), ir.translate((1e-9, 0.5, 0.5)))))))
EDGE_PAIR = scene_of(P(ir.Box((1.0, 1.0, 1.0))),
                     P(ir.Box((1.0, 1.0, 1.0)), ir.translate((1.0, 1.0, 0.0))))
CORNER_PAIR = scene_of(P(ir.Box((1.0, 1.0, 1.0))),
                       P(ir.Box((1.0, 1.0, 1.0)), ir.translate((1.0, 1.0, 1.0))))


def merged_edges(tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Faces of STL triangles (T, 3, 3) on vertices merged by position, and edge counts."""
    _, inverse = np.unique(tri.reshape(-1, 3), axis=0, return_inverse=True)
    f = inverse.reshape(-1, 3)
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    return f, counts


def test_a_float32_sliver_does_not_reach_the_stl() -> None:
    tri = read_stl(mesh.export_mesh(SLIVER, "stl"))
    area = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    assert np.all(area > 0)
    f, counts = merged_edges(tri)
    assert np.all(counts == 2) and len(np.unique(f)) == len(np.unique(tri.reshape(-1, 3), axis=0))
    v, pf = read_ply(mesh.export_mesh(SLIVER, "ply"))
    assert signed_volume(v, pf) == pytest.approx(8 - 2 * 1.5 * 1.5, abs=1e-8)
    stats = mesh.mesh_stats(SLIVER)
    assert stats["watertight"] is True and stats["volume"] == pytest.approx(3.5, abs=1e-8)


def test_parts_touching_at_a_corner_share_one_vertex() -> None:
    for fmt, read in (("obj", read_obj), ("ply", read_ply)):
        v, f = read(mesh.export_mesh(CORNER_PAIR, fmt))
        assert len(v) == 15 and len(np.unique(v, axis=0)) == 15      # 8 + 8 corners, 1 shared
        assert mesh.validate_mesh(v, f)["watertight"]
    stats = mesh.mesh_stats(CORNER_PAIR)
    assert stats["watertight"] is True and stats["volume"] == pytest.approx(2.0, rel=1e-15)


def test_an_edge_contact_is_reported_not_watertight() -> None:
    v, f = read_obj(mesh.export_mesh(EDGE_PAIR, "obj"))
    assert len(v) == 14 and mesh.validate_mesh(v, f)["nonmanifold_edges"] == 1
    stats = mesh.mesh_stats(EDGE_PAIR)
    assert stats["watertight"] is False and stats["volume"] == pytest.approx(2.0, rel=1e-15)


def test_stats_report_watertight_and_area() -> None:
    stats = mesh.mesh_stats(DYADIC)
    assert stats["watertight"] is True
    assert stats["area"] == stats["surface_area"] == pytest.approx(
        meshing.scene_manifold(DYADIC).surface_area(), rel=1e-15)
    leaf = ir.Mesh(np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]], np.int32),
                   solid=False)
    assert mesh.mesh_stats(scene_of(P(ir.Box((1.0, 1.0, 1.0))), P(leaf)))["watertight"] is False


def test_one_scene_written_to_several_formats_is_meshed_once(
        monkeypatch: pytest.MonkeyPatch) -> None:
    calls = []
    real = meshing.scene_geometry

    def counting(scene: ir.Scene, **kw: object) -> meshing.SceneGeometry:
        calls.append(scene)
        return real(scene, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(meshing, "scene_geometry", counting)
    scene = scene_of(P(ir.Box((1.0, 2.0, 3.0))))
    outputs = [mesh.export_mesh(scene, fmt) for fmt in ("stl", "obj", "ply")]
    assert len(calls) == 1
    assert mesh.mesh_stats(scene)["volume"] == pytest.approx(6.0)
    assert len(calls) == 1
    mesh.export_mesh(scene, "stl", segments=24)                 # other segments: meshed again
    other = scene_of(P(ir.Box((1.0, 2.0, 3.0))))
    assert mesh.export_mesh(other, "stl") == outputs[0]        # an equal scene: same bytes
    assert len(calls) == 3


def test_flat_triangles_of_open_surfaces_are_dropped() -> None:
    # a fan with a collapsed tip (zero area) and one flattened only by float32 rounding
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 1, 0], [2, 1, 0], [3, 1 + 1e-9, 0]])
    f = np.array([[0, 1, 2], [1, 2, 3], [2, 4, 5]], np.int32)
    leaf = ir.Mesh(v, f, solid=False)
    scene = scene_of(P(leaf))
    assert len(read_stl(mesh.export_mesh(scene, "stl"))) == 1
    ov, of = read_obj(mesh.export_mesh(scene, "obj"))
    assert of.tolist() == [[2, 1, 0]]                      # re-wound for z up, see the docstring
    assert mesh.mesh_stats(scene)["triangles"] == 1
