"""Statistics of a built scene for `procc stats`: per generator counts and bounding boxes."""

from __future__ import annotations

from typing import Any

import numpy as np

from procc.compiler import ir


def _clean(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return _clean(v.tolist())
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return round(f, 12) if np.isfinite(f) else None
    if isinstance(v, (np.integer,)):
        return int(v)
    return v


# Solids with more parts than this are not meshed for stats (a level-3 Menger sponge is 8000
# boxes and takes about 2 s; a level-4 one, 160 000, would take a minute).
MAX_MESHED_PARTS = 50_000


def _parts(scene: ir.Scene, placed: ir.Placed, depth: int = 0) -> int:
    """How many primitives meshing ``placed`` would take (to keep `stats` quick)."""
    sh = placed.shape
    if depth > 32:
        return MAX_MESHED_PARTS + 1
    if isinstance(sh, (ir.SphereBatch,)):
        return len(sh.centers)
    if isinstance(sh, ir.ConeBatch):
        return 2 * len(sh.starts)
    if isinstance(sh, (ir.Csg, ir.Group)):
        return sum(_parts(scene, c, depth + 1) for c in sh.children)
    if isinstance(sh, ir.Ref):
        return _parts(scene, scene.declarations[sh.name], depth + 1)
    if isinstance(sh, ir.InstanceBatch):
        return len(sh.transforms) * _parts(scene, scene.declarations[sh.ref], depth + 1)
    if isinstance(sh, ir.Mesh):
        return max(1, len(sh.faces) // 1000)
    return 1


# Generators whose output is a solid worth measuring (a plant's tubes or a particle cloud are
# not): their declaration is meshed once and the numbers join the generator's entry.
SOLID_KINDS = {"ifs", "rock", "planet"}


def _mesh(scene: ir.Scene, placed: ir.Placed) -> dict[str, Any]:
    from procc.backends.mesh import mesh_stats
    from procc.errors import BackendError
    if _parts(scene, placed) > MAX_MESHED_PARTS:
        return {"meshed": False, "reason": "too many parts for stats"}
    sub = ir.Scene(objects=(placed,), declarations=scene.declarations, materials=scene.materials)
    try:
        return {"meshed": True, **_clean(mesh_stats(sub))}
    except BackendError as err:
        return {"meshed": False, "reason": err.message}


def solid_stats(scene: ir.Scene) -> list[dict[str, Any]]:
    """Triangles, watertight, volume, area and bbox of every placed primitive or CSG solid,
    measured on the mesh the STL, OBJ and PLY exports write; generators are measured once per
    declaration in `scene_stats`."""
    out = []
    for k, placed in enumerate(scene.objects):
        if isinstance(placed.shape, (ir.Ref, ir.Plane, ir.Medium, ir.JuliaFractal)):
            continue
        name = placed.name or f"{type(placed.shape).__name__.lower()}#{k + 1}"
        out.append({"name": name, **_mesh(scene, placed)})
    return out


def scene_stats(scene: ir.Scene, solids: bool = True) -> dict[str, Any]:
    """One JSON-ready dict: ``objects`` (one entry per generator; solid generators such as
    ``ifs`` add triangles, watertight, volume and area), ``solids`` (one per placed solid:
    triangles, watertight, volume, area, bbox) and scene totals."""
    objects = [_clean(dict(s)) for s in scene.stats]
    if solids:
        for obj in objects:
            if obj.get("kind") in SOLID_KINDS and obj["name"] in scene.declarations:
                m = _mesh(scene, ir.Placed(ir.Ref(obj["name"])))
                if m.pop("meshed"):
                    obj.update({k: v for k, v in m.items() if k not in ("bbox", "surface_area")})
    from procc.compiler.framing import placed_boxes
    boxes = placed_boxes(scene)
    placements = [{"name": o.name or f"{type(o.shape).__name__.lower()}#{k + 1}",
                   "bbox": None if b is None else [_clean(list(map(float, b[0]))),
                                                   _clean(list(map(float, b[1])))]}
                  for k, (o, b) in enumerate(zip(scene.objects, boxes))]
    known = [b for b in boxes if b is not None]
    whole = [_clean([float(x) for x in np.min([b[0] for b in known], axis=0)]),
             _clean([float(x) for x in np.max([b[1] for b in known], axis=0)])] if known else None
    return {
        "source": scene.source,
        "bbox": whole,
        "placements": placements,
        "objects": objects,
        "solids": solid_stats(scene) if solids else [],
        "placed": len(scene.objects),
        "materials": sorted(scene.materials),
        "size": list(scene.size),
    }
