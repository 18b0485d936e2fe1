"""The IR: the resolved scene graph that the evaluator builds and every backend reads.

Conventions
-----------
* Coordinates are POV-Ray's: y up, left-handed (x right, z into the screen).  Backends for
  right-handed z-up targets (OpenSCAD, meshes) map ``(x, y, z) -> (x, z, y)``.
* Transforms are 4×4 float64 matrices acting on column vectors, ``p' = M @ p``; composing
  ``translate A rotate R`` in written order gives ``M = R @ T``.  Rotations use the usual
  numeric formulas, which are exactly POV-Ray's ``rotate <x, y, z>`` (x first, then y, then z).
* Geometry is resolved: backends see numbers and arrays, never syntax.
* Every node may carry ``origin``, the source span of what made it, for error messages.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any, Union

import numpy as np

from procc.errors import SourceSpan

IDENTITY = np.eye(4)


class CsgOp(enum.Enum):
    """A boolean operation."""

    UNION = "union"
    DIFFERENCE = "difference"
    INTERSECTION = "intersection"


@dataclass(frozen=True, slots=True)
class Material:
    """A surface appearance (POV-Ray texture + interior; OpenSCAD colour)."""

    name: str
    color: tuple[float, float, float] = (0.8, 0.8, 0.8)
    transmit: float = 0.0          # 0 opaque .. 1 fully transparent (POV transmit)
    filter: float = 0.0            # coloured transparency (POV filter)
    ambient: float = 0.0
    diffuse: float = 0.7
    specular: float = 0.0
    roughness: float = 0.05
    phong: float = 0.0
    reflection: float = 0.0
    metallic: float = 0.0
    ior: float = 1.0
    translucency: float = 0.0      # POV 3.7 subsurface-free back-lighting (diffuse albedo split)
    emission: float = 0.0
    image: str | None = None       # image map file name (an entry of Scene.assets)
    image_scale: float | tuple[float, float] = 1.0   # the image's size: uniform, or along u, v
    normal_bumps: float = 0.0      # bump amplitude (POV normal { bumps })
    normal_scale: float = 1.0
    # The image's own mapping, independent of the object's transform: the unit square is
    # scaled, turned by image_rotate degrees in its plane, moved by image_translate (u, v), and
    # projected along image_axis ("z": POV-Ray's default, "y": onto floors, "x"); image_repeat
    # is "tiled" (POV-Ray's default), "once" (one copy over the material's colour) or "mirror"
    # (every other copy flipped, so neighbouring copies meet without a seam).
    image_axis: str = "z"
    image_repeat: str = "tiled"
    image_rotate: float = 0.0
    image_translate: tuple[float, float] = (0.0, 0.0)
    # Raw POV-Ray SDL written where the material is applied to an object, after its texture and
    # interior (checked by compiler/povraw.py; other backends ignore it, with a warning).
    pov: tuple[str, ...] = ()
    origin: SourceSpan | None = None


@dataclass(frozen=True, slots=True)
class Camera:
    location: tuple[float, float, float] = (0.0, 2.0, -10.0)
    look_at: tuple[float, float, float] = (0.0, 0.0, 0.0)
    angle: float = 40.0            # horizontal field of view in degrees
    orthographic: bool = False
    origin: SourceSpan | None = None


@dataclass(frozen=True, slots=True)
class Light:
    location: tuple[float, float, float]
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    shadows: bool = True
    area: float = 0.0              # soft shadows: area light size (0 = point light)
    origin: SourceSpan | None = None


# ---------------------------------------------------------------------------------------------
# Shapes.  A shape has no position or material of its own: a `Placed` gives it both.


@dataclass(frozen=True, slots=True)
class Sphere:
    radius: float


@dataclass(frozen=True, slots=True)
class Box:
    """An axis-aligned box centred at the origin."""

    size: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class Cylinder:
    """A cylinder standing on the origin along +y (base y = 0, top y = height)."""

    height: float
    radius: float


@dataclass(frozen=True, slots=True)
class Cone:
    """A truncated cone standing on the origin along +y (radius r1 at y = 0, r2 at y = height)."""

    height: float
    r1: float
    r2: float


@dataclass(frozen=True, slots=True)
class Torus:
    """A torus in the xz plane centred at the origin (POV-Ray's torus)."""

    major: float
    minor: float


@dataclass(frozen=True, slots=True)
class Plane:
    """The half-space ``dot(normal, p) <= offset``; its surface is an infinite plane."""

    normal: tuple[float, float, float]
    offset: float


@dataclass(frozen=True, slots=True, eq=False)
class Mesh:
    """A triangle mesh.  Faces wind counter-clockwise seen from outside in a right-handed
    reading of the numbers, i.e. ``cross(v1 - v0, v2 - v0)`` points outward."""

    vertices: np.ndarray                 # (V, 3) float64
    faces: np.ndarray                    # (F, 3) int32
    normals: np.ndarray | None = None    # (V, 3) float64 smooth vertex normals, or None
    solid: bool = True                   # closed and manifold (usable in CSG)
    colors: np.ndarray | None = None     # (V, 3) float64 per-vertex colour, or None


@dataclass(frozen=True, slots=True, eq=False)
class SphereBatch:
    """Many spheres (particles, joints, fruit) with one material index each."""

    centers: np.ndarray                  # (N, 3)
    radii: np.ndarray                    # (N,)
    material_index: np.ndarray           # (N,) int32 into `materials`
    materials: tuple[str | None, ...] = (None,)
    colors: np.ndarray | None = None     # (N, 3) per-sphere colour overriding the material's


@dataclass(frozen=True, slots=True, eq=False)
class ConeBatch:
    """Many truncated cones between point pairs (branch segments, trails)."""

    starts: np.ndarray                   # (N, 3)
    ends: np.ndarray                     # (N, 3)
    r_start: np.ndarray                  # (N,)
    r_end: np.ndarray                    # (N,)
    material_index: np.ndarray           # (N,) int32 into `materials`
    materials: tuple[str | None, ...] = (None,)
    joints: bool = True                  # add a sphere at each start so bends look continuous

    def checked(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The arrays as float64 starts (N, 3), ends (N, 3), radii (N,) (N,) and int64
        material indices (N,), checked for every backend: matching lengths, finite numbers,
        radii >= 0, indices into ``materials``.  Raises ValueError."""
        a = np.asarray(self.starts, dtype=float).reshape(-1, 3)
        b = np.asarray(self.ends, dtype=float).reshape(-1, 3)
        r0 = np.asarray(self.r_start, dtype=float).reshape(-1)
        r1 = np.asarray(self.r_end, dtype=float).reshape(-1)
        mi = np.asarray(self.material_index, dtype=np.int64).reshape(-1)
        n = len(a)
        if not (len(b) == len(r0) == len(r1) == len(mi) == n):
            raise ValueError(f"a cone batch has {n} starts, {len(b)} ends, {len(r0)} start "
                             f"radii, {len(r1)} end radii and {len(mi)} material indices")
        if not all(np.all(np.isfinite(x)) for x in (a, b, r0, r1)):
            raise ValueError("a cone batch contains non-finite numbers")
        if np.any(r0 < 0) or np.any(r1 < 0):
            raise ValueError("cone batch radii must be >= 0")
        if n and (mi.min() < 0 or mi.max() >= len(self.materials)):
            raise ValueError(f"material_index must lie in 0..{len(self.materials) - 1}")
        return a, b, r0, r1, mi


@dataclass(frozen=True, slots=True)
class Csg:
    op: CsgOp
    children: tuple["Placed", ...]


@dataclass(frozen=True, slots=True)
class Group:
    """Several placed things without boolean meaning (POV-Ray union, OpenSCAD group)."""

    children: tuple["Placed", ...]


@dataclass(frozen=True, slots=True)
class Ref:
    """A use of a shape declared once in `Scene.declarations` (instancing)."""

    name: str


@dataclass(frozen=True, slots=True, eq=False)
class InstanceBatch:
    """Many placements of one declared shape: ``transforms`` is (N, 4, 4)."""

    ref: str
    transforms: np.ndarray
    materials: tuple[str | None, ...] | None = None   # per instance, or None


@dataclass(frozen=True, slots=True)
class JuliaFractal:
    """POV-Ray's native quaternion Julia set."""

    c: tuple[float, float, float, float]
    iterations: int = 20
    precision: float = 15.0
    slice_normal: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    slice_distance: float = 0.0


@dataclass(frozen=True, slots=True, eq=False)
class Medium:
    """A participating medium in a box (smoke, clouds, fire).

    ``density`` is a (nx, ny, nz) grid over the box [-size/2, size/2] with ny along y."""

    size: tuple[float, float, float]
    density: np.ndarray
    scattering: tuple[float, float, float] = (0.6, 0.6, 0.6)
    absorption: tuple[float, float, float] = (0.0, 0.0, 0.0)
    emission: tuple[float, float, float] = (0.0, 0.0, 0.0)
    asset: str | None = None             # density file name in Scene.assets (df3)


Shape = Union[Sphere, Box, Cylinder, Cone, Torus, Plane, Mesh, SphereBatch, ConeBatch, Csg, Group,
              Ref, InstanceBatch, JuliaFractal, Medium]


@dataclass(frozen=True, slots=True, eq=False)
class Placed:
    """A shape with a transform, an optional material name and an optional display name."""

    shape: Shape
    transform: np.ndarray = field(default_factory=lambda: IDENTITY.copy())
    material: str | None = None
    name: str | None = None
    origin: SourceSpan | None = None


@dataclass(frozen=True, slots=True, eq=False)
class Scene:
    """Everything a backend needs: camera, lights, materials, declarations and objects."""

    objects: tuple[Placed, ...] = ()
    declarations: dict[str, Placed] = field(default_factory=dict)   # name -> shape, in order
    materials: dict[str, Material] = field(default_factory=dict)
    camera: Camera = field(default_factory=Camera)
    lights: tuple[Light, ...] = ()
    sky: tuple[tuple[float, float, float], ...] = ((0.55, 0.7, 0.95),)   # 1 colour or a gradient
    ground: str | None = None            # material name of the y = 0 ground plane, or None
    size: tuple[int, int] = (640, 480)
    antialias: float = 0.3
    quality: int = 9
    assets: dict[str, bytes] = field(default_factory=dict)   # files written beside the output
    source: str = ""                     # path of the main .proc file (for headers)
    stats: tuple[dict, ...] = ()         # per-generator statistics for `procc stats`
    warnings: tuple[Any, ...] = ()       # ProcWarnings found while building (results that may be wrong)
    max_triangles: int = 20_000_000      # the triangle limit of meshed output (--max-triangles)
    max_memory: int | None = 4096        # MiB a backend may allocate (--max-memory); None: none
    frames: int = 1                      # an animation's frame count (1: a still)
    fps: float = 24.0                    # its frames per second
    frame: int = 0                       # the frame this scene shows
    # Raw POV-Ray SDL (scene `render pov`): files to #include (asset names written beside the
    # .pov, or standard include names) and top-level text, both checked by compiler/povraw.py
    pov_includes: tuple[str, ...] = ()
    pov: tuple[str, ...] = ()
    pov_origin: SourceSpan | None = None  # the first scene `render pov` (for warnings)


# ---------------------------------------------------------------------------------------------
# Transform helpers shared by the evaluator and backends.


def translate(v: tuple[float, float, float] | np.ndarray) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = v
    return m


def scale(s: float | tuple[float, float, float] | np.ndarray) -> np.ndarray:
    m = np.eye(4)
    m[[0, 1, 2], [0, 1, 2]] = np.broadcast_to(np.asarray(s, dtype=float), (3,))
    return m


def rotate(degrees: tuple[float, float, float] | np.ndarray) -> np.ndarray:
    """POV-Ray's ``rotate <rx, ry, rz>``: about x, then y, then z."""
    rx, ry, rz = np.radians(np.asarray(degrees, dtype=float))
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    mx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    my = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    mz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    m = np.eye(4)
    m[:3, :3] = mz @ my @ mx
    return m


def is_identity(m: np.ndarray) -> bool:
    return bool(np.allclose(m, IDENTITY, rtol=0, atol=1e-12))
