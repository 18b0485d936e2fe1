"""Evaluate stage: reading triangle meshes (STL, OBJ) named by `mesh("file")`."""

from __future__ import annotations

import os
import struct

import numpy as np

MAX_MESH_BYTES = 512 * 1024 * 1024


# Peak bytes per byte of the file while reading and converting it (measured: OBJ about 6,
# binary STL about 5 with the welding sort, ASCII STL about 12 with its per-line lists), and
# the mesh's later copies in the scene.
_BYTES_PER_FILE_BYTE = {".obj": 8, ".stl": 14}


def estimate_bytes(path: str) -> int:
    """The memory reading ``path`` with :func:`read_mesh` is expected to need (0 when the file
    cannot be looked at: reading it reports that)."""
    try:
        size = os.path.getsize(path)
    except OSError:
        return 0
    return size * _BYTES_PER_FILE_BYTE.get(os.path.splitext(path)[1].lower(), 1)


def read_mesh(path: str) -> tuple[np.ndarray, np.ndarray]:
    """Read an STL (binary or ASCII) or OBJ file into (vertices (V,3), faces (F,3) int32).

    Files are taken as z-up (as slicers and OpenSCAD write them) and converted to procc's
    y-up space with ``(x, y, z) -> (x, z, y)`` (re-winding faces, since that map is a reflection).
    """
    with open(path, "rb") as f:
        data = f.read(MAX_MESH_BYTES + 1)
    if len(data) > MAX_MESH_BYTES:
        raise ValueError(f"the file is larger than {MAX_MESH_BYTES // 2**20} MiB")
    lower = path.lower()
    if lower.endswith(".obj"):
        verts, faces = _read_obj(data)
    elif lower.endswith(".stl"):
        verts, faces = _read_stl(data)
    else:
        raise ValueError("unknown mesh format (use .stl or .obj)")
    if len(faces) == 0:
        raise ValueError("the mesh has no triangles")
    if not np.isfinite(verts).all():
        raise ValueError("the mesh has non-finite vertex coordinates")
    return verts[:, [0, 2, 1]], np.ascontiguousarray(faces[:, ::-1], dtype=np.int32)


def _weld(tris: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    flat = tris.reshape(-1, 3)
    verts, inverse = np.unique(flat, axis=0, return_inverse=True)
    return verts.astype(float), inverse.reshape(-1, 3)


def _read_stl(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    if len(data) >= 84:
        (n,) = struct.unpack_from("<I", data, 80)
        if 84 + 50 * n == len(data):
            rec = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)),
                                                      ("a", "<u2")]), count=n, offset=84)
            return _weld(rec["v"].astype(float))
    text = data.decode("ascii", "replace")
    if not text.lstrip().startswith("solid"):
        raise ValueError("not a valid STL file")
    nums = [line.split()[1:4] for line in text.splitlines() if line.strip().startswith("vertex")]
    try:
        v = np.array(nums, dtype=float)
    except ValueError:
        raise ValueError("bad vertex line in ASCII STL") from None
    if len(v) % 3:
        raise ValueError("ASCII STL facets must have three vertices")
    return _weld(v.reshape(-1, 3, 3))


_OBJ_CHUNK = 1 << 22          # bytes of lines read into Python lists before becoming arrays


def _read_obj(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and (fan-triangulated) faces of an OBJ file, read a few MiB of lines at a
    time so the Python lists stay small: the arrays, not per-number objects, hold the mesh."""
    vert_parts: list[np.ndarray] = []
    face_parts: list[np.ndarray] = []
    nverts = 0
    start, end = 0, len(data)
    while start < end:
        stop = data.find(b"\n", min(start + _OBJ_CHUNK, end))
        stop = end if stop < 0 else stop
        verts: list[list[float]] = []
        faces: list[list[int]] = []
        for line in data[start:stop].decode("utf-8", "replace").splitlines():
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "v":
                verts.append([float(c) for c in parts[1:4]])
            elif parts[0] == "f":
                idx = [int(p.split("/")[0]) for p in parts[1:]]
                idx = [i - 1 if i > 0 else nverts + len(verts) + i for i in idx]
                faces.extend([idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1))
        start = stop + 1
        vert_parts.append(_obj_vertices(verts))
        face_parts.append(np.array(faces, dtype=np.int64).reshape(-1, 3))
        nverts += len(verts)
    v = np.concatenate(vert_parts) if vert_parts else np.zeros((0, 3))
    f = np.concatenate(face_parts) if face_parts else np.zeros((0, 3), np.int64)
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        raise ValueError("a face refers to a vertex that does not exist")
    return v, f


def _obj_vertices(rows: list[list[float]]) -> np.ndarray:
    try:
        return np.array(rows, dtype=float).reshape(-1, 3)
    except ValueError:
        raise ValueError("a vertex line needs three numbers") from None
