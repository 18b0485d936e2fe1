"""Emit stage, mesh backend: turns an IR Scene into STL, OBJ, PLY, 3MF and glTF/GLB bytes.

Geometry comes from procc.meshing: every closed object is unioned by manifold3d;
open surface meshes (``ir.Mesh(solid=False)``) outside CSG are appended as they are.  The solid
part is validated (every edge shared by exactly two faces of opposite orientation), made safe
for the files' precision (``manifold.export_solid``: no vertices merged and no triangle
flattened by rounding to float32 or ten digits) and welded (one vertex per position) before
anything is written.  The last scene's mesh is kept, so writing one scene to several formats
meshes it once.

Coordinates
-----------
procc is y-up and left-handed.

* STL, OBJ, PLY and 3MF are written **z-up, right-handed** (what slicers expect) with the map
  ``(x, y, z) -> (x, z, y)``.
* glTF/GLB is **y-up, right-handed** (glTF's own convention) with the map
  ``(x, y, z) -> (x, y, -z)``.

Both maps are reflections, which would turn the counter-clockwise-from-outside faces into
clockwise ones, so every triangle's vertex order is reversed after the map: all files have
counter-clockwise outward faces and a positive signed volume.  Units are the scene's units
(3MF declares them as millimetres).  Output bytes are deterministic: fixed headers, no
timestamps, zip entries dated 1980-01-01.  Written by hand with struct, zipfile and json.

Not exported: colours and materials (every format gets geometry only).
"""

from __future__ import annotations

import base64
import io
import json
import struct
import zipfile
from dataclasses import dataclass
from typing import Any

import numpy as np
from manifold3d import Manifold

from procc import meshing
from procc.backends._fmt import header_text
from procc.compiler import ir
from procc.errors import BackendError

FORMATS = ("stl", "obj", "ply", "3mf", "glb", "gltf")
_ZUP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])     # (x, y, z) -> (x, z, y)
_GLTF = np.diag([1.0, 1.0, -1.0])                                        # (x, y, z) -> (x, y, -z)
_SHARP = 60.0                       # glTF normals: edges sharper than this (degrees) stay hard
_CHUNK = 65536


@dataclass(frozen=True, eq=False)
class _Geometry:
    solid: Manifold
    vertices: np.ndarray            # (V, 3) procc coordinates, solid part first
    faces: np.ndarray               # (F, 3) int64
    solid_faces: int                # the first ``solid_faces`` faces are the solid part
    open_vertices: np.ndarray
    open_faces: np.ndarray


# The last scene meshed, so that writing one scene to several formats meshes it once.
_LAST: list[tuple[ir.Scene, int, _Geometry]] = []


def _geometry(scene: ir.Scene, segments: int) -> _Geometry:
    for known, segs, g in _LAST:
        if known is scene and segs == segments:
            return g
    g = _build_geometry(scene, segments)
    _LAST[:] = [(scene, segments, g)]
    return g


def _build_geometry(scene: ir.Scene, segments: int) -> _Geometry:
    """The written mesh: the solid part checked, made safe for the files' precision and welded
    (one vertex per position), then the open surfaces."""
    geo = meshing.scene_geometry(scene, segments=segments)
    solid = meshing.export_solid(geo.solid)
    sv, sf = meshing.mesh_arrays(solid)
    if len(sf):
        validate_mesh(sv, sf, solid=True)
    sv, sf = meshing.weld(sv, sf)
    ov, of = geo.open_vertices, _without_flat(geo.open_vertices, geo.open_faces)
    verts = np.concatenate([sv, ov]) if len(ov) else sv
    faces = np.concatenate([sf, of + len(sv)]) if len(of) else sf
    if len(faces) == 0:
        raise BackendError("the scene has nothing that can be meshed (no solid objects or "
                           "surface meshes)")
    return _Geometry(solid, verts, faces, len(sf), ov, of)


def _without_flat(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Faces (F', 3) int64 of an open surface without the triangles of zero area in float64,
    float32 or 10 digits (a petal's tip, a collapsed cloth cell): a file reader would find them
    degenerate, and an open surface loses no coverage by dropping them."""
    f = np.asarray(f, dtype=np.int64).reshape(-1, 3)
    keep = np.ones(len(f), dtype=bool)
    for r in (v, v.astype(np.float32).astype(float), meshing.round_significant(v, 10)):
        t = r[f]
        keep &= np.any(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]) != 0, axis=1)
    return f[keep]


# ---------------------------------------------------------------------------------------------
# Validation and statistics.


def validate_mesh(vertices: np.ndarray, faces: np.ndarray, *,
                  solid: bool = False) -> dict[str, Any]:
    """Check a triangle mesh's topology.

    Parameters
    ----------
    vertices : ndarray, shape (V, 3)
    faces : ndarray, shape (F, 3), integer
    solid : bool
        The mesh is meant to bound a solid: raise BackendError when it is not manifold.

    Returns
    -------
    dict
        ``manifold`` (every edge shared by exactly two faces, in opposite directions),
        ``watertight`` (every edge shared by exactly two faces), ``degenerate`` (triangles of
        zero area: repeated vertices, or twice the area below 1e-12 of the longest edge
        squared), ``boundary_edges``, ``nonmanifold_edges``, ``triangles``, ``vertices``.
    """
    v = np.asarray(vertices, dtype=float)
    f = np.asarray(faces, dtype=np.int64)
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
        raise BackendError(f"a mesh needs (V, 3) vertices and (F, 3) faces, got {v.shape} and "
                           f"{f.shape}")
    if len(f) and (f.min() < 0 or f.max() >= len(v)):
        raise BackendError(f"mesh face indices must lie in 0..{len(v) - 1}")
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    twice = np.linalg.norm(np.cross(b - a, c - a), axis=1)
    longest = np.max([np.sum((b - a) ** 2, 1), np.sum((c - b) ** 2, 1), np.sum((a - c) ** 2, 1)],
                     axis=0) if len(f) else np.zeros(0)
    repeated = (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 2] == f[:, 0])
    degenerate = int(np.count_nonzero(repeated | (twice <= 1e-12 * longest)))
    directed = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    n = max(len(v), 1)
    dkey = directed[:, 0] * n + directed[:, 1]
    ukey = np.minimum(directed[:, 0], directed[:, 1]) * n + np.maximum(directed[:, 0],
                                                                       directed[:, 1])
    _, ucount = np.unique(ukey, return_counts=True)
    boundary = int(np.count_nonzero(ucount == 1))
    nonmanifold = int(np.count_nonzero(ucount > 2))
    watertight = bool(len(f) > 0 and boundary == 0 and nonmanifold == 0)
    oriented = len(np.unique(dkey)) == len(dkey)
    manifold = bool(watertight and oriented and not np.any(repeated))
    if solid and not manifold:
        raise BackendError(f"the solid geometry is not a closed manifold mesh ({boundary} open "
                           f"edges, {nonmanifold} edges shared by more than two faces, "
                           f"{'consistent' if oriented else 'inconsistent'} orientation)")
    return {"manifold": manifold, "watertight": watertight, "degenerate": degenerate,
            "boundary_edges": boundary, "nonmanifold_edges": nonmanifold,
            "triangles": int(len(f)), "vertices": int(len(v))}


def mesh_stats(scene: ir.Scene, *, segments: int = 48) -> dict[str, Any]:
    """Triangle count, watertightness, volume, area and bounding box of a scene's mesh, all
    measured on the mesh that ``export_mesh`` writes.

    Returns
    -------
    dict
        ``triangles`` (solid and open surfaces); ``watertight``: a reader of the STL, OBJ or
        PLY file (which merges vertices by rounded position) finds every edge shared by
        exactly two triangles wound in opposite directions and no triangle of zero area;
        ``volume`` and ``area`` of the solid union (open surfaces add their one-sided area;
        ``surface_area`` is the same number); ``bbox`` ``[[xmin, ymin, zmin], [xmax, ymax,
        zmax]]`` in procc's coordinates (y up).
    """
    g = _geometry(scene, segments)
    ov, of = g.open_vertices, g.open_faces
    open_area = 0.0
    if len(of):
        open_area = float(np.linalg.norm(np.cross(ov[of[:, 1]] - ov[of[:, 0]],
                                                  ov[of[:, 2]] - ov[of[:, 0]]), axis=1).sum() / 2)
    defects = meshing.rounding_defects(g.vertices, g.faces)
    area = float(g.solid.surface_area()) + open_area
    return {"triangles": int(len(g.faces)), "watertight": not any(defects.values()),
            "volume": float(g.solid.volume()), "area": area, "surface_area": area,
            "bbox": [g.vertices.min(axis=0).tolist(), g.vertices.max(axis=0).tolist()]}


# ---------------------------------------------------------------------------------------------
# Writers.


def _converted(g: _Geometry, m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vertices mapped by the reflection ``m`` and faces re-wound (module docstring)."""
    return g.vertices @ m.T, g.faces[:, ::-1]


def _numbers(a: np.ndarray, digits: int = 10) -> np.ndarray:
    """Strings of numbers (``%.{digits}g``, no ``-0``), vectorised."""
    a = np.asarray(a, dtype=float)
    if a.size and not np.all(np.isfinite(a)):
        raise BackendError("cannot write non-finite coordinates")
    return np.char.mod(f"%.{digits}g", np.where(a == 0, 0.0, a))


def _fill(template: str, strs: np.ndarray) -> str:
    """``template`` (``%s`` per column) for every row of ``strs``, one C-level % per chunk."""
    out = []
    for a in range(0, len(strs), _CHUNK):
        chunk = strs[a:a + _CHUNK]
        out.append((template * len(chunk)) % tuple(chunk.ravel().tolist()))
    return "".join(out)


def _stl(g: _Geometry, source: str) -> bytes:
    v, f = _converted(g, _ZUP)
    tri = v[f]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.where(length > 0, n / np.where(length > 0, length, 1.0), 0.0)
    rec = np.zeros(len(f), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    rec["n"], rec["v"] = n, tri
    header = f"procc binary STL, z up, from {header_text(source)}".encode("ascii")[:80]
    return header.ljust(80, b" ") + struct.pack("<I", len(f)) + rec.tobytes()


def _obj(g: _Geometry, source: str) -> bytes:
    v, f = _converted(g, _ZUP)
    head = (f"# procc OBJ export from {header_text(source)}\n"
            "# z up, right-handed; faces counter-clockwise seen from outside\no procc\n")
    body = _fill("v %s %s %s\n", _numbers(v)) + _fill("f %s %s %s\n",
                                                      np.char.mod("%d", f + 1))
    return (head + body).encode("ascii")


def _ply(g: _Geometry, source: str) -> bytes:
    v, f = _converted(g, _ZUP)
    head = ("ply\nformat binary_little_endian 1.0\n"
            f"comment procc export from {header_text(source)} (z up)\n"
            f"element vertex {len(v)}\nproperty double x\nproperty double y\nproperty double z\n"
            f"element face {len(f)}\nproperty list uchar int vertex_indices\nend_header\n")
    rec = np.zeros(len(f), dtype=[("n", "u1"), ("i", "<i4", 3)])
    rec["n"], rec["i"] = 3, f
    return head.encode("ascii") + v.astype("<f8").tobytes() + rec.tobytes()


_CONTENT_TYPES = ('<?xml version="1.0" encoding="UTF-8"?>\n<Types xmlns="http://schemas.openxml'
                  'formats.org/package/2006/content-types"><Default Extension="rels" ContentType='
                  '"application/vnd.openxmlformats-package.relationships+xml"/><Default Extension'
                  '="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>'
                  '</Types>\n')
_RELS = ('<?xml version="1.0" encoding="UTF-8"?>\n<Relationships xmlns="http://schemas.openxml'
         'formats.org/package/2006/relationships"><Relationship Target="/3D/3dmodel.model" '
         'Id="rel0" Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>'
         '</Relationships>\n')


def _xml_text(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")


def _3mf_object(oid: int, kind: str, v: np.ndarray, f: np.ndarray) -> str:
    verts = _fill('<vertex x="%s" y="%s" z="%s"/>\n', _numbers(v))
    tris = _fill('<triangle v1="%s" v2="%s" v3="%s"/>\n', np.char.mod("%d", f))
    return (f'<object id="{oid}" type="{kind}"><mesh>\n<vertices>\n{verts}</vertices>\n'
            f"<triangles>\n{tris}</triangles>\n</mesh></object>\n")


def _3mf(g: _Geometry, source: str) -> bytes:
    v, f = _converted(g, _ZUP)
    split = g.solid_faces
    objects: list[str] = []
    items: list[str] = []
    parts = [("model", f[:split]), ("other", f[split:])]
    for kind, faces in parts:
        if len(faces) == 0:
            continue
        used, local = np.unique(faces, return_inverse=True)
        oid = len(objects) + 1
        objects.append(_3mf_object(oid, kind, v[used], local.reshape(-1, 3)))
        items.append(f'<item objectid="{oid}"/>')
    model = ('<?xml version="1.0" encoding="UTF-8"?>\n<model unit="millimeter" xml:lang="en-US" '
             'xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02">\n'
             '<metadata name="Application">procc</metadata>\n'
             f'<metadata name="Title">{_xml_text(header_text(source or "procc scene"))}'
             '</metadata>\n'
             "<resources>\n" + "".join(objects) + "</resources>\n<build>" + "".join(items)
             + "</build>\n</model>\n")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for name, text in (("[Content_Types].xml", _CONTENT_TYPES), ("_rels/.rels", _RELS),
                           ("3D/3dmodel.model", model)):
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 3
            info.external_attr = 0o644 << 16
            z.writestr(info, text.encode("utf-8"))
    return buf.getvalue()


def _vertex_normals(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals (V, 3) of a triangle list (zero where undefined)."""
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    acc = np.zeros_like(v)
    for k in range(3):
        np.add.at(acc, f[:, k], n)
    length = np.linalg.norm(acc, axis=1, keepdims=True)
    return np.where(length > 0, acc / np.where(length > 0, length, 1.0), 0.0)


def _gltf_arrays(g: _Geometry) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """glTF positions, normals (V, 3) float32 and indices (3F,) uint32, already mapped.

    The solid part takes manifold3d's normals, split along edges sharper than 60 degrees so
    boxes stay crisp and spheres smooth; open surfaces take area-weighted vertex normals."""
    pos, nrm, idx = [], [], []
    if g.solid_faces:
        with_n = g.solid.calculate_normals(_SHARP).to_mesh64()
        props = np.asarray(with_n.vert_properties, dtype=float)
        pos.append(props[:, :3])
        nrm.append(props[:, 3:6])
        idx.append(np.asarray(with_n.tri_verts, dtype=np.int64).reshape(-1, 3))
    if len(g.open_faces):
        base = sum(len(p) for p in pos)
        pos.append(g.open_vertices)
        nrm.append(_vertex_normals(g.open_vertices, g.open_faces))
        idx.append(g.open_faces + base)
    p = np.concatenate(pos) @ _GLTF.T
    n = np.concatenate(nrm) @ _GLTF.T
    f = np.concatenate(idx)[:, ::-1]
    return p.astype("<f4"), n.astype("<f4"), f.reshape(-1).astype("<u4")


def _gltf_parts(g: _Geometry, source: str) -> tuple[dict[str, Any], bytes]:
    p, n, f = _gltf_arrays(g)
    blobs = [p.tobytes(), n.tobytes(), f.tobytes()]
    views, offset = [], 0
    for blob, target in zip(blobs, (34962, 34962, 34963)):
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(blob),
                      "target": target})
        offset += len(blob)              # every blob is a multiple of 4 bytes long
    doc = {
        "asset": {"version": "2.0", "generator": "procc"},
        "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": source or "procc"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1},
                                    "indices": 2, "mode": 4}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": len(p), "type": "VEC3",
             "min": [float(x) for x in p.min(axis=0)], "max": [float(x) for x in p.max(axis=0)]},
            {"bufferView": 1, "componentType": 5126, "count": len(n), "type": "VEC3"},
            {"bufferView": 2, "componentType": 5125, "count": len(f), "type": "SCALAR"},
        ],
        "bufferViews": views,
        "buffers": [{"byteLength": offset}],
    }
    return doc, b"".join(blobs)


def _glb(g: _Geometry, source: str) -> bytes:
    doc, blob = _gltf_parts(g, source)
    text = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    text += b" " * (-len(text) % 4)
    blob += b"\0" * (-len(blob) % 4)
    total = 12 + 8 + len(text) + 8 + len(blob)
    return (struct.pack("<4sII", b"glTF", 2, total) + struct.pack("<I4s", len(text), b"JSON")
            + text + struct.pack("<I4s", len(blob), b"BIN\0") + blob)


def _gltf(g: _Geometry, source: str) -> bytes:
    doc, blob = _gltf_parts(g, source)
    doc["buffers"][0]["uri"] = ("data:application/octet-stream;base64,"
                                + base64.b64encode(blob).decode("ascii"))
    return (json.dumps(doc, indent=1) + "\n").encode("utf-8")


_WRITERS = {"stl": _stl, "obj": _obj, "ply": _ply, "3mf": _3mf, "glb": _glb, "gltf": _gltf}


def export_mesh(scene: ir.Scene, fmt: str, *, segments: int = 48) -> bytes:
    """Mesh a scene with manifold3d and write it in one of the mesh formats.

    Parameters
    ----------
    scene : ir.Scene
    fmt : {"stl", "obj", "ply", "3mf", "glb", "gltf"}
        Binary STL, Wavefront OBJ, binary little-endian PLY, 3MF (zip), binary glTF 2.0, or
        glTF 2.0 JSON with the buffer embedded as a data: URI.
    segments : int
        Segments around a full circle.

    Returns
    -------
    bytes
        The file's contents (deterministic).
    """
    writer = _WRITERS.get(fmt.lower().lstrip("."))
    if writer is None:
        raise BackendError(f"unknown mesh format '{fmt}' (expected one of {', '.join(FORMATS)})")
    from procc.backends.pov import warn_pov_only
    warn_pov_only(scene, fmt.lower().lstrip(".").upper())
    return writer(_geometry(scene, segments), scene.source)
