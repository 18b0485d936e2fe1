"""Evaluate stage: `cloth` declarations -> a simulated cloth, a smooth double-sided mesh in the IR.

A cloth is a grid (``grid NX x NY``, ``spacing``, ``axes``, pinned by edge words or grid points)
or any triangle mesh (``shape disc(…)``, a primitive or a declared object, pinned by words or
vertex ids), with springs, the forces gravity, drag and wind, obstacles (planes, spheres,
solids, meshes, declared objects, terrains) and optional self-collision.  It is read into a
:class:`procc.compiler.kernels.cloth.ClothSpec` and run by
:func:`procc.compiler.kernels.cloth.simulate_cloth`.
"""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any

import numpy as np

from procc import progress
from procc.compiler.generators import declare
from procc.compiler import ir
from procc.compiler.plugin import Built, GenContext, generator
from procc.compiler.expr import CallValue, did_you_mean
from procc.compiler.generators.particles import (COLLIDE_BLOCK, COLLIDE_MODIFIERS, FORCE_WORDS,
                                                 Entry, bbox,
                                                 bind_call, collide_shape, entries, force_values,
                                                 num_arg, particle_ids, read_material, read_steps,
                                                 static_collider, style_value, surface_mesh,
                                                 vec_arg)
from procc.compiler.kernels import cloth
from procc.compiler.kernels.collide import PlaneCollider, SphereCollider
from procc.compiler.props import Props, as_vec
from procc.dsl import ast
from procc.errors import EvalError, LimitExceeded, SourceSpan, warn


# `pin center` reaches the checker as `pin` + `center` (a property word) and is joined again.
CLOTH = declare("cloth", {
    **FORCE_WORDS, "integrator": "implicit", "grid": None, "shape": None, "spacing": 0.05,
    "at": None, "axes": None, "pin": None, "springs": None, "stretch_limit": None,
    "mass": 0.01, "substeps": 1, "color": None, "center": None, "pressure": 0.0,
    "rotate": None,                   # places a collider, as at and scale do after collide
}, blocks={"springs": {k: None for k in ("structural", "shear", "bend", "damping")},
           "collide": COLLIDE_BLOCK, **{k: COLLIDE_BLOCK for k in COLLIDE_MODIFIERS}},
   symbolic={"force", "collide", "integrator", "material", "pin", "shape"},
   runtime={("cloth", "color"): {"u", "v"}})        # per-vertex cloth colours


_AT = (0.0, 0.0, 0.0)     # where a cloth is without `at` (the schema's `at` is also a
                          # collider's placement, which takes a block)

# Peak bytes of a cloth simulation per vertex (measured: about 3,800 between 150 x 150 and
# 300 x 300 grids): springs, the implicit integrator's sparse system, frames, collisions.
CLOTH_BYTES_PER_VERTEX = 4096
_CLOTH_INTEGRATORS = [m.value for m in cloth.ClothIntegrator]


def _pins(p: Props, ents: list[Entry], nx: int, ny: int) -> tuple[tuple[int, int], ...]:
    pins: set[tuple[int, int]] = set()
    for ent in ents:
        if ent.key != "pin":
            continue
        if not ent.args:
            raise EvalError("pin takes edge words (pin corners top) or grid points "
                            "(pin [[0, 0], [39, 0]])", ent.span)
        if all(isinstance(a, ast.Name) for a in ent.args):
            try:
                pins.update(cloth.pins_from_names([a.dotted for a in ent.args], nx, ny))
            except ValueError as err:
                raise EvalError(str(err), ent.span) from None
            continue
        for a in ent.args:
            v = p.value(a)
            arr = np.asarray(v, dtype=float) if isinstance(v, np.ndarray) else None
            if arr is not None and arr.ndim == 1:
                arr = arr.reshape(1, -1)
            if arr is None or arr.ndim != 2 or arr.shape[1] != 2 or \
                    not np.all(arr == np.round(arr)):
                raise EvalError("pin points are [column, row] pairs of whole numbers: "
                                "pin [[0, 0], [39, 0]]", a.span)
            for i, j in arr.astype(int).tolist():
                if not (0 <= i < nx and 0 <= j < ny):
                    raise EvalError(f"pin [{i}, {j}] is outside the {nx} x {ny} grid "
                                    f"(columns 0..{nx - 1}, rows 0..{ny - 1})", a.span)
                pins.add((i, j))
    return tuple(sorted(pins, key=lambda q: (q[1], q[0])))


def _cloth_forces(p: Props, ents: list[Entry]) -> dict[str, Any]:
    out: dict[str, Any] = {"gravity": np.zeros(3), "air_drag": 0.0, "wind": (0.0, 0.0, 0.0),
                           "wind_drag": 0.0}
    for ent in ents:
        if ent.key != "force":
            continue
        name, b, span = force_values(p, ent)
        what = f"force {name}"
        if name == "gravity":
            out["gravity"] = out["gravity"] + np.array(vec_arg(b, "acceleration", span, what,
                                                               (0.0, -9.81, 0.0)))
        elif name == "drag":
            out["air_drag"] += _nonneg(num_arg(b, "k", span, what), span, "drag")
        elif name == "wind":
            if out["wind_drag"]:
                raise EvalError("a cloth takes one wind", span)
            out["wind"] = vec_arg(b, "velocity", span, what)
            out["wind_drag"] = _nonneg(num_arg(b, "k", span, what, 1.0), span, "wind")
        else:
            raise EvalError(f"a cloth takes the forces gravity, drag and wind, not {name}", span)
    out["gravity"] = tuple(float(c) for c in out["gravity"])
    return out


def _nonneg(v: float, span: SourceSpan, what: str) -> float:
    if v < 0:
        raise EvalError(f"{what} must be ≥ 0, got {v:g}", span)
    return v


def _cloth_obstacles(ctx: GenContext, p: Props, ents: list[Entry]) -> tuple[Any, ...]:
    """The obstacles of ``collide …`` entries: planes and spheres as the cloth kernel's own,
    every other collider (solids, meshes, objects, terrains) as the particles' (its friction
    is used; cloth contact is inelastic)."""
    out: list[Any] = []
    for ent in ents:
        if ent.key == "rotate":
            raise EvalError("'rotate' places a collider: write it after the collider's shape, "
                            "on its line (collide box(1) rotate [0, 30, 0] { … })", ent.span)
        if ent.key != "collide":
            continue
        cs = collide_shape(ctx, p, ent)
        body = p.sub(ent.block, ent.span)
        takes = ("radius",) if cs.kind == "self" else ("friction", "margin")
        for bad in ("restitution", "kill", "radius", "friction", "margin"):
            if bad not in takes and body.has(bad):
                what = "cloth self-collision" if cs.kind == "self" else "a cloth collision"
                also = " (and margin)" if len(takes) > 1 else ""
                raise EvalError(f"{what} takes {takes[0]} only{also}, not {bad}",
                                body.item(bad).span)
        if cs.kind == "self":
            continue                      # read by _cloth_self
        fr = body.num("friction", 0.0, lo=0.0)
        if cs.kind == "sphere" and cs.args.get("inside"):
            raise EvalError("a cloth collides with the outside of a sphere", cs.span)
        col = static_collider(ctx, cs, 0.0, fr, False, body.num("margin", 0.0, lo=0.0))
        if isinstance(col, PlaneCollider):
            col = cloth.PlaneObstacle(col.normal, col.offset, fr)
        elif isinstance(col, SphereCollider):
            col = cloth.SphereObstacle(col.center, col.radius, fr)
        if col is not None:
            out.append(col)
    return tuple(out)


def _cloth_self(p: Props, ents: list[Entry], edge: float) -> float | None:
    """``collide self { radius r }``: the thickness kept between unjoined vertices (default
    0.6 of the mean edge length ``edge``), or None."""
    out = None
    for ent in ents:
        if ent.key != "collide" or not ent.args or not (
                isinstance(ent.args[0], ast.Name) and ent.args[0].dotted == "self"):
            continue
        body = p.sub(ent.block, ent.span)
        out = body.num("radius", 0.6 * edge, lo=0.0, lo_open=True)
    return out


def read_cloth(ctx: GenContext) -> tuple[cloth.ClothSpec, list[Entry]]:
    p = ctx.props
    ents = entries(ctx.decl.body, ())
    placing = {id(it) for ent in ents for it in ent.joined}   # `at` of a collider, not the cloth's
    p.entries = [e for e in p.entries if id(e) not in placing]
    for ent in ents:
        if ent.key == "center":
            raise EvalError("'center' is not a cloth property (pin center pins the middle "
                            "vertex; move a cloth with at)", ent.span)
        if ent.key in ("drag", "water", "scale"):
            raise EvalError(f"'{ent.key}' is not a cloth property" +
                            (" (write force drag 0.5)" if ent.key == "drag" else ""), ent.span)
    name = f"cloth '{ctx.decl.name}'"
    if p.has("shape"):
        return _read_mesh_cloth(ctx, ents, name), ents
    if p.has("pressure"):
        raise EvalError("pressure needs a closed shape (shape sphere(0.3)), not a grid",
                        p.item("pressure").span)
    if not p.has("grid"):
        raise EvalError(f"{name} needs a grid (grid 40 x 30) or a shape (shape disc(radius: 0.5,"
                        " rings: 12), shape sphere(0.3) or a declared object)",
                        ctx.decl.name_span)
    nx, ny = p.dims("grid", None)
    if nx < 2 or ny < 2:
        raise EvalError(f"a cloth grid needs at least 2 x 2 vertices, got {nx} x {ny}",
                        p.item("grid").span)
    if nx * ny > ctx.options.max_particles:
        raise LimitExceeded(f"{name}: a {nx} x {ny} grid has {nx * ny:,} vertices, more than "
                            f"the limit of {ctx.options.max_particles:,}", p.item("grid").span,
                            hint="use a coarser grid, or raise the limit with --max-particles N")
    ctx.budget(CLOTH_BYTES_PER_VERTEX * nx * ny, p.item("grid").span, "its grid")
    u, v = np.array([1.0, 0.0, 0.0]), np.array([0.0, -1.0, 0.0])
    axes = p.item("axes")
    if axes is not None:
        vals = p.args(axes)
        if len(vals) != 2:
            raise EvalError("axes takes two directions: axes [1, 0, 0] [0, 0, 1] (columns, rows)",
                            axes.span)
        u = as_vec(vals[0], axes.args[0].value.span, "axes")
        v = as_vec(vals[1], axes.args[1].value.span, "axes")
        if np.linalg.norm(np.cross(u, v)) < 1e-9 * max(np.linalg.norm(u) * np.linalg.norm(v),
                                                       1e-300):
            raise EvalError("the two cloth axes must not be parallel", axes.span)
    spacing = p.num("spacing", lo=0.0, lo_open=True)
    spec = cloth.ClothSpec(
        nx=nx, ny=ny, spacing=spacing,
        origin=tuple(float(c) for c in p.vec("at", _AT)),
        u_axis=tuple(float(c) for c in u), v_axis=tuple(float(c) for c in v),
        pins=_pins(p, ents, nx, ny), self_collision=_cloth_self(p, ents, spacing),
        **_cloth_common(ctx, ents, name))
    return spec, ents


def _cloth_common(ctx: GenContext, ents: list[Entry], name: str) -> dict[str, Any]:
    """The ClothSpec fields a grid and a mesh cloth share: springs, forces, obstacles, time."""
    p = ctx.props
    springs = p.sub(p.item("springs").block if p.has("springs") else None)
    limit_it = p.item("stretch_limit")
    stretch: float | None = 0.1
    if limit_it is not None:
        val = p.value(limit_it.args[0].value) if limit_it.args else None
        if isinstance(val, (bool, np.bool_)) and not val:
            stretch = None
        else:
            stretch = p.num("stretch_limit", lo=0.0, lo_open=True)
    steps_sub = p.int("substeps", lo=1, hi=1000)
    frames, h, duration = read_steps(p, name, 1.0 / 60.0, 2.0, ctx.decl.name_span,
                                 ctx.options.max_steps)
    if frames * steps_sub > ctx.options.max_steps:
        raise LimitExceeded(f"{name}: {frames * steps_sub:,} sub-steps, more than "
                            f"{ctx.options.max_steps:,}",
                            p.item("substeps").span if p.has("substeps") else ctx.decl.name_span)
    forces = _cloth_forces(p, ents)
    return dict(
        mass=p.num("mass", lo=0.0, lo_open=True),
        structural=springs.num("structural", 800.0, lo=0.0),
        shear=springs.num("shear", 300.0, lo=0.0), bend=springs.num("bend", 50.0, lo=0.0),
        damping=springs.num("damping", 2.0, lo=0.0), air_drag=forces["air_drag"],
        gravity=forces["gravity"], wind=forces["wind"],
        wind_drag=forces["wind_drag"], obstacles=_cloth_obstacles(ctx, p, ents),
        stretch_limit=stretch,
        integrator=p.sym("integrator", None, _CLOTH_INTEGRATORS), dt=h,
        duration=duration, substeps=steps_sub, max_vertices=ctx.options.max_particles)


_MESH_PIN_WORDS = ("center", "top", "bottom", "left", "right", "front", "back", "boundary",
                   "all")


def _cloth_mesh(ctx: GenContext, name: str) -> tuple[np.ndarray, np.ndarray]:
    """The rest mesh of ``shape …``: ``disc(radius, rings)``, a primitive or a declared
    object, welded, and moved by ``at``."""
    p = ctx.props
    it = p.item("shape")
    if len(it.args) != 1 or it.block is not None:
        raise EvalError("shape takes one shape: shape disc(radius: 0.5, rings: 12)", it.span)
    e = it.args[0].value
    span = e.span
    v = style_value(p, e, ("disc",))
    if isinstance(v, CallValue) and v.name == "disc":
        b = bind_call("disc", ("radius", "rings"), list(v.args), list(v.kwargs.items()), span)
        rings = num_arg(b, "rings", span, "disc", 12.0)
        try:
            verts, faces = cloth.disc_mesh(num_arg(b, "radius", span, "disc", 0.5), rings)
        except ValueError as err:
            raise EvalError(f"{name}: {err}", span) from None
    else:
        raw_v, raw_f = surface_mesh(ctx, v, span, "a cloth's shape")
        ext = float(np.ptp(raw_v, axis=0).max()) if raw_v.size else 0.0
        verts, faces = cloth.dedupe_vertices(raw_v, raw_f, 1e-9 * max(ext, 1e-300))
    n = verts.shape[0]
    if n > ctx.options.max_particles:
        raise LimitExceeded(f"{name}: the shape has {n:,} vertices, more than the limit of "
                            f"{ctx.options.max_particles:,}", span,
                            hint="use a coarser shape, or raise the limit with --max-particles N")
    ctx.budget(CLOTH_BYTES_PER_VERTEX * n, span, "its shape's vertex count")
    return verts + p.vec("at", _AT), faces


def _mesh_pins(p: Props, ents: list[Entry], verts: np.ndarray, faces: np.ndarray
               ) -> tuple[int, ...]:
    """Pinned vertex ids of a mesh cloth: words (extremes of the rest shape, its centre, its
    boundary) or vertex ids."""
    pins = [np.zeros(0, dtype=np.int64)]
    ext = float(np.ptp(verts, axis=0).max())
    tol = 1e-6 * max(ext, 1e-300)
    n = verts.shape[0]
    for ent in ents:
        if ent.key != "pin":
            continue
        if not ent.args:
            raise EvalError(f"pin takes words ({', '.join(_MESH_PIN_WORDS)}) or vertex ids "
                            "(pin [0, 12])", ent.span)
        for a in ent.args:
            if isinstance(a, ast.Name):
                word = a.dotted
                if word not in _MESH_PIN_WORDS:
                    raise EvalError(f"unknown pin '{word}' for a cloth shape", a.span,
                                    hint=did_you_mean(word, list(_MESH_PIN_WORDS)) or
                                    f"use {', '.join(_MESH_PIN_WORDS)} or vertex ids")
                pins.append(_pin_word(word, verts, faces, tol))
                continue
            ids = particle_ids(p.value(a), a.span, "pin")
            if ids.max() >= n:
                raise EvalError(f"pin {int(ids.max())}: the shape has vertices 0..{n - 1}",
                                a.span)
            pins.append(ids)
    return tuple(np.unique(np.concatenate(pins)).tolist())


def _pin_word(word: str, verts: np.ndarray, faces: np.ndarray, tol: float) -> np.ndarray:
    if word == "all":
        return np.arange(verts.shape[0])
    if word == "center":
        return np.array([int(np.argmin(np.linalg.norm(verts - verts.mean(axis=0), axis=1)))])
    if word == "boundary":              # vertices of edges used by one triangle
        edges, uses, _ = cloth.mesh_edges(faces)
        return np.unique(edges[uses == 1])
    axis, high = {"top": (1, True), "bottom": (1, False), "left": (0, False),
                  "right": (0, True), "front": (2, False), "back": (2, True)}[word]
    c = verts[:, axis]
    return np.flatnonzero(c >= c.max() - tol) if high else np.flatnonzero(c <= c.min() + tol)


def _read_mesh_cloth(ctx: GenContext, ents: list[Entry], name: str) -> cloth.ClothSpec:
    p = ctx.props
    for key in ("grid", "spacing", "axes"):
        if p.has(key):
            raise EvalError(f"'{key}' belongs to a grid cloth; this cloth has a shape",
                            p.item(key).span)
    verts, faces = _cloth_mesh(ctx, name)
    edges = cloth.mesh_edges(faces)[0]
    edge = float(np.linalg.norm(verts[edges[:, 1]] - verts[edges[:, 0]], axis=1).mean())
    return cloth.ClothSpec(mesh_vertices=verts, mesh_faces=faces,
                           self_collision=_cloth_self(p, ents, edge),
                           pin_vertices=_mesh_pins(p, ents, verts, faces),
                           pressure=p.num("pressure", lo=0.0),
                           **_cloth_common(ctx, ents, name))


def cloth_state_lines(res: cloth.ClothResult, nx: int) -> str:
    """One JSON object per cloth vertex: id, column, row, position, velocity."""
    x = res.positions.reshape(-1, 3)
    v = res.velocities.reshape(-1, 3)
    return "".join(json.dumps({"id": k, "i": k % nx, "j": k // nx, "position": x[k].tolist(),
                               "velocity": v[k].tolist()}) + "\n"
                   for k in range(x.shape[0]))   # text output, one line per vertex


def _cloth_uv(spec: cloth.ClothSpec, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-vertex ``u, v`` in [0, 1]: column and row fractions of a grid, or the rest shape's
    x and z across its bounding box."""
    if spec.mesh_vertices is None:
        j, i = np.divmod(np.arange(n), spec.nx)
        return i / max(spec.nx - 1, 1), j / max(spec.ny - 1, 1)
    rest = np.asarray(spec.mesh_vertices, dtype=float)
    lo, span = rest.min(axis=0), np.ptp(rest, axis=0)
    span = np.where(span > 0, span, 1.0)
    return (rest[:, 0] - lo[0]) / span[0], (rest[:, 2] - lo[2]) / span[2]


def _cloth_colours(p: Props, spec: cloth.ClothSpec, n: int
                   ) -> tuple[tuple[float, float, float], np.ndarray | None]:
    """``color c`` (one colour) or an expression of ``u`` and ``v`` (one colour per vertex,
    e.g. the stripes of a flag): the material colour and the per-vertex colours or None."""
    it = p.item("color")
    default = (0.75, 0.12, 0.12)
    if it is None or not it.args:
        return default, None
    u, v = _cloth_uv(spec, n)
    e = it.args[0].value
    got = p.value(e, env={"u": u, "v": v}, n=n)
    val = np.asarray(got, dtype=float) if isinstance(got, (np.ndarray, int, float)) else None
    if val is None or val.shape not in ((3,), (n, 3)) or not np.all(np.isfinite(val)):
        raise EvalError("a cloth's color is a colour [r, g, b], or an expression of u and v "
                        "giving one per vertex", e.span)
    if val.shape == (3,):
        return (float(val[0]), float(val[1]), float(val[2])), None
    return tuple(float(c) for c in val.mean(axis=0)), np.clip(val, 0.0, 1.0)  # type: ignore


def _warn_blown_up(ctx: GenContext, spec: cloth.ClothSpec, res: cloth.ClothResult) -> None:
    """A run whose structural strain went past :func:`cloth.blown_up_strain` is a warning."""
    if not res.max_stretch.size:
        return
    peak, limit = float(res.max_stretch.max()), cloth.blown_up_strain(spec)
    if peak > limit:
        at = int(np.argmax(res.max_stretch) + 1) * res.time / res.max_stretch.size
        cause = ("or a stretch_limit (stretch_limit 0.1)" if spec.stretch_limit is None else
                 f"(collisions pushed it past stretch_limit {spec.stretch_limit:g})")
        warn(f"cloth '{ctx.decl.name}' blew up: a structural spring reached {peak + 1:.3g} times "
             f"its rest length (peak_stretch {peak:.3g} at t = {at:.3g} s; more than {limit:g} "
             f"is not a stretch but a failed simulation)", ctx.decl.name_span,
             hint=f"use a smaller dt or more substeps {cause}")


@generator("cloth")
def build_cloth(ctx: GenContext) -> Built:
    spec, ents = read_cloth(ctx)
    if ctx.checking:                   # the springs and pins are made and checked, not run
        cloth.ClothModel(spec)
        n = spec.nx * spec.ny if spec.mesh_vertices is None else len(spec.mesh_vertices)
        colour = _cloth_colours(ctx.props, spec, n)[0]
        return ctx.stand_in(read_material(ctx, ctx.props, ents, f"{ctx.name}.cloth", colour))
    try:
        run = cloth.ClothRun(spec, max_steps=ctx.options.max_steps)
        stop = None
        if ctx.frames > 1:   # an animation: run on to this frame's time, once for all frames
            stop = min(run.frames, round(ctx.time / run.frame_time))
            run = ctx.session(("cloth", run.frames, run.h), lambda: run,
                              lambda old: old.done <= stop)
        frames = run.frames
        with progress.Progress(f"simulate {ctx.name}", max(
                (run.frames if stop is None else stop) - run.done, 1)) as bar:
            start = run.done

            def tick(t: float, x: np.ndarray) -> None:
                bar.update(run.done - start)
            run.advance(stop, tick)
        res = run.result()
    except ValueError as err:
        raise EvalError(f"cloth '{ctx.decl.name}': {err}", ctx.decl.name_span) from None
    colour, vertex_colours = _cloth_colours(ctx.props, spec, len(res.positions.reshape(-1, 3)))
    material = read_material(ctx, ctx.props, ents, f"{ctx.name}.cloth", colour)
    if material == f"{ctx.name}.cloth":
        ctx.ev.materials[material] = dataclasses.replace(
            ctx.ev.materials[material], specular=0.05, roughness=0.3, diffuse=0.8)
    verts = res.positions.reshape(-1, 3)
    mesh = ir.Mesh(verts.copy(), res.faces.astype(np.int32), res.normals.reshape(-1, 3).copy(),
                   solid=False, colors=vertex_colours)
    pinned = len(spec.pins) + len(spec.pin_vertices)
    stats = {
        "name": ctx.name, "kind": "cloth", "vertices": int(verts.shape[0]),
        "triangles": int(res.faces.shape[0]), "pinned": int(pinned),
        "steps": int(run.done * spec.substeps), "duration": float(res.time),
        "integrator": str(cloth.ClothIntegrator(spec.integrator).value),
        "max_stretch": float(res.max_stretch[-1]) if res.max_stretch.size else 0.0,
        "peak_stretch": float(res.max_stretch.max()) if res.max_stretch.size else 0.0,
        "bbox": bbox([verts]),
    }
    _warn_blown_up(ctx, spec, res)
    nx = int(res.positions.shape[1])     # a mesh cloth is one row of V vertices

    def dump_state(step: int | None) -> str:
        if step is not None:
            raise EvalError("--step is not available for a cloth; it dumps the final state")
        return cloth_state_lines(res, nx)

    placed = ir.Placed(mesh, material=material, name=ctx.name, origin=ctx.decl.span)
    return Built(placed, stats, {"dump_state": dump_state, "cloth": res, "spec": spec})


__all__ = ["build_cloth", "read_cloth", "cloth_state_lines"]
