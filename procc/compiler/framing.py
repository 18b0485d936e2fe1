"""Camera framing: ``camera { fit tree  view iso  margin 0.1 }`` places the camera so that the
world bounding box of an object (or of the whole scene, ``fit scene``) fills the picture.

The box is taken from the placed shapes' triangles (procc/meshing.py lowers them, as the mesh
backends do; infinite planes and media have no extent and are left out).  The camera looks at
the box's centre from the view's direction, at the distance where the box's bounding sphere,
grown by the margin, just fits the narrower of the horizontal and vertical fields of view.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from procc.compiler import ir
from procc.errors import BackendError, EvalError, SourceSpan

#: Named views: the direction from the object to the camera (y up, the picture's left-handed
#: frame: x to the right, z into the picture).
VIEWS: dict[str, tuple[float, float, float]] = {
    "front": (0.0, 0.0, -1.0), "back": (0.0, 0.0, 1.0), "left": (-1.0, 0.0, 0.0),
    "right": (1.0, 0.0, 0.0), "top": (0.0, 1.0, 0.0), "bottom": (0.0, -1.0, 0.0),
    "iso": (1.0, 1.0, -1.0),
}
DEFAULT_DIRECTION = (0.0, 0.5, -1.0)      # a little above the front
DEFAULT_MARGIN = 0.05


@dataclass(frozen=True)
class Fit:
    """What a camera block asks to frame."""

    target: str                      # a placed object's name, or "scene"
    direction: tuple[float, float, float]
    margin: float
    angle: float
    orthographic: bool
    span: SourceSpan | None


def world_box(objects: tuple[ir.Placed, ...], declarations: dict[str, ir.Placed],
              target: str, span: SourceSpan | None, max_triangles: int
              ) -> tuple[np.ndarray, np.ndarray]:
    """The world bounding box (lo, hi) of the objects named ``target`` (all for "scene")."""
    from procc import meshing
    chosen = [o for o in objects if target == "scene" or o.name == target
              or (isinstance(o.shape, ir.Ref) and o.shape.name == target)]
    if not chosen:
        names = sorted({o.name for o in objects if o.name})
        raise EvalError(f"the camera cannot fit '{target}': no object of that name is placed",
                        span, hint=f"placed objects: {', '.join(names[:12])}" if names
                        else "place it, or write fit scene")
    scene = ir.Scene(objects=tuple(chosen), declarations=declarations,
                     max_triangles=max_triangles)
    boxes = _Boxes(meshing.ManifoldBuilder(scene, segments=16), declarations)
    found = [b for o in chosen for b in boxes.of(o.shape, o.transform, 0)]
    if not found:
        raise EvalError(f"the camera cannot fit '{target}': it has no finite extent", span)
    return (np.min([b[0] for b in found], axis=0), np.max([b[1] for b in found], axis=0))


Box = tuple[np.ndarray, np.ndarray]


def placed_boxes(scene: ir.Scene) -> list[Box | None]:
    """The world box of each of ``scene.objects`` (None for one without extent)."""
    from procc import meshing
    boxes = _Boxes(meshing.ManifoldBuilder(scene, segments=16), scene.declarations)
    out: list[Box | None] = []
    for o in scene.objects:
        found = boxes.of(o.shape, o.transform, 0)
        out.append((np.min([b[0] for b in found], axis=0), np.max([b[1] for b in found], axis=0))
                   if found else None)
    return out


def _corners(box: Box, transforms: np.ndarray) -> Box:
    """The box around ``box``'s eight corners under each of ``transforms`` (N, 4, 4)."""
    lo, hi = box
    pts = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                    for z in (lo[2], hi[2])])
    moved = np.einsum("nij,kj->nki", transforms, pts)[..., :3].reshape(-1, 3)
    return moved.min(axis=0), moved.max(axis=0)


class _Boxes:
    """World boxes of placed shapes from their triangles: a declaration is measured once in
    its own frame and its placements and instances by the corners of that box (no declaration
    is meshed into one solid); planes and media, which have no extent, give none."""

    def __init__(self, builder: object, declarations: dict[str, ir.Placed]) -> None:
        self.builder = builder
        self.declarations = declarations
        self.local: dict[str, list[Box]] = {}

    def declared(self, name: str, depth: int) -> list[Box]:
        if name not in self.local:
            inner = self.declarations.get(name)
            self.local[name] = [] if inner is None else self.of(inner.shape, inner.transform,
                                                                depth + 1)
        return self.local[name]

    def of(self, s: ir.Shape, m: np.ndarray, depth: int) -> list[Box]:
        if depth > 64 or isinstance(s, (ir.Plane, ir.Medium)):
            return []
        if isinstance(s, ir.Ref):
            return [_corners(b, m[None]) for b in self.declared(s.name, depth)]
        if isinstance(s, ir.InstanceBatch):
            return [_corners(b, m[None] @ s.transforms) for b in self.declared(s.ref, depth)]
        if isinstance(s, ir.Group):
            return [b for c in s.children for b in self.of(c.shape, m @ c.transform, depth + 1)]
        if isinstance(s, ir.SphereBatch) and len(s.centers):      # no need to mesh them
            r = np.asarray(s.radii, dtype=float)[:, None]
            return [_corners((np.min(s.centers - r, axis=0), np.max(s.centers + r, axis=0)),
                             m[None])]
        try:
            return [self.builder.bounds(ir.Placed(s, m))]  # type: ignore[attr-defined]
        except BackendError:
            return []                           # no extent (an empty shape)


def fit_camera(fit: Fit, lo: np.ndarray, hi: np.ndarray, size: tuple[int, int]) -> ir.Camera:
    """The camera that frames the box [lo, hi] as ``fit`` asks, for a picture of ``size``."""
    d = np.asarray(fit.direction, dtype=float)
    n = float(np.linalg.norm(d))
    if not n > 0:
        raise EvalError("the camera's view direction is zero", fit.span)
    d = d / n
    center = (lo + hi) / 2.0
    radius = max(float(np.linalg.norm(hi - lo)) / 2.0, 1e-9) * (1.0 + fit.margin)
    half_h = math.radians(fit.angle) / 2.0
    w, h = size
    half_v = math.atan(math.tan(half_h) * h / w)
    distance = radius / math.sin(min(half_h, half_v))
    location = center + d * distance
    return ir.Camera(tuple(float(c) for c in location), tuple(float(c) for c in center),
                     fit.angle, fit.orthographic, fit.span)
