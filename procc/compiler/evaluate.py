"""Evaluate stage: a checked program + seed + params -> ir.Scene.

Generators (L-systems, fractals, terrain, particles, cloth, ecosystems) register a builder
through the plug-in API of compiler/plugin.py; each builds its geometry once per distinct set
of arguments, which is declared in the scene and instanced wherever it is placed.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import math
import re
import os

from typing import Any, Callable, Iterator

import numpy as np

from procc import sandbox
from procc.compiler import framing, ir, povraw, scatter
from procc.compiler.clock import ClockUse, fingerprint
from procc.compiler.plugin import (EVALUATING, GENERATORS, SHAPE_FUNCS, Built, GenContext,  # noqa: F401
                                   Unbuilt, generator)
from procc.compiler.expr import CallValue, Symbol, Value, describe
from procc.compiler.props import Props, as_float, as_vec, check_range
from procc.compiler.scope import (ChainResolver, DeclInstance, DeclRef, ModuleScope,
                                  apply_overrides, block_names, eval_in, iteration_name)
from procc.dsl import ast
from procc.dsl.imports import Program
from procc.settings import Options, decl_rng, derive_rng, lazy_rng
from procc.errors import (EvalError, LimitExceeded, ProcError, ProcErrors, SourceSpan,
                          check_memory, collect_warnings, did_you_mean, out_of_memory, warn)
from procc.limits import LIMIT


PRIMITIVES = ("sphere", "box", "cylinder", "cone", "torus", "plane", "mesh")
MAX_FRAMES = 100_000        # frames of one animation, at most
# The builds an Options.session keeps are checked against the declaration's content (see
# Evaluator.digest): a session may be shared by builds of edited texts (procc watch).
SESSION_CHECKS_CONTENT = True


class Evaluator:
    """Builds one ir.Scene from a loaded Program."""

    def __init__(self, program: Program, options: Options,
                 scopes: dict[str, ModuleScope] | None = None) -> None:
        self.program = program
        self.options = options
        self.scopes: dict[str, ModuleScope] = {} if scopes is None else scopes
        if program.main not in self.scopes:
            self.scopes[program.main] = ModuleScope(program, program.main, self.scopes,
                                                    options.seed)
        self.main = self.scopes[program.main]
        self.materials: dict[str, ir.Material] = {}
        self.declarations: dict[str, ir.Placed] = {}
        self.built: dict[str, Built] = {}
        self.building: set[str] = set()
        self.assets: dict[str, bytes] = {}          # files the compiler made (image maps)
        self.asset_names: set[str] = set()          # every asset name handed out
        self.repeat_count = 0
        self.clock_use = ClockUse()
        self.digests: dict[tuple[str, str], str] = {}   # (module, declaration) -> digest
        self.instances: dict[str, DeclInstance] = {}    # built key -> its instance
        self.scatter_stats: list[dict[str, Any]] = []   # one per `place … on … count N`
        self._predicted = False                     # inside a repeat whose total was foreseen
        self._here: tuple[str, ...] = ("unplaced",)   # the statement a shape function serves

    def rng_for(self, kind: str, span: SourceSpan | None = None,
                at: tuple[str, ...] | None = None) -> np.random.Generator:
        """The ``kind`` stream (``place``, ``primitive``, ``args`` …) of the statement named
        ``at``: the iterations of the repeats around it and its structural name (see
        ``scope.block_names``), never its file, line or column (``span`` is unused).  Without
        ``at``, the statement a shape function is serving."""
        names = self._here if at is None else at
        return lazy_rng(self.options.seed, "stmt", *names, kind)

    # -- entry point --
    def run(self) -> ir.Scene:
        """The scene.  In check mode an error stops only its own top-level statement or
        declaration: every one is evaluated and the errors are raised together.  Under
        --sandbox, files are read only from the scene's folder and the stdlib."""
        token = EVALUATING.set(self)
        try:
            with sandbox.confined(self.program.sandbox_root):
                return self._run()
        finally:
            EVALUATING.reset(token)

    def _run(self) -> ir.Scene:
        self.errors: list[ProcError] = []
        if self.options.sandbox and self.options.allow_pov_io:
            raise EvalError("--allow-pov-io is refused under --sandbox",
                            hint="a sandboxed scene may not use raw POV-Ray SDL at all")
        self.timeline = self.start_clock()
        if self.main.errors and not self.options.check_only:
            raise ProcErrors(list(self.main.errors))   # (check mode: check.py reports them)
        self.guard(apply_overrides, self.main, self.options.defines)
        for name in self.main.params:           # report bad constants even when unused
            self.guard(self.main.param_value, name)
        for decl in self.main.decls.values():   # and bad materials
            if decl.kind == "material" and not decl.formals:
                self.guard(build_material, DeclRef(decl, self.main), decl.name,
                           self.options.seed, {})
        settings = self.guard(self.scene_settings) or {}
        settings.update(self.timeline)
        fit = settings.pop("fit", None)
        if self.options.check_only:
            names = block_names(self.main.module.statements)     # once, not per statement
            objects = [o for s in self.main.module.statements
                       for o in self.guard(lambda: list(self.statements((s,), self.main,
                                                                        names=names)))
                       or ()]
        else:
            objects = list(self.statements(self.main.module.statements, self.main))
        if fit is not None and not self.options.check_only:
            lo, hi = framing.world_box(tuple(objects), self.declarations, fit.target, fit.span,
                                       self.options.max_triangles)
            settings["camera"] = framing.fit_camera(fit, lo, hi, settings.get("size", (640, 480)))
        if self.errors:
            raise ProcErrors(self.errors)
        stats = tuple(b.stats for b in self.built.values() if b.stats) + tuple(self.scatter_stats)
        return ir.Scene(objects=tuple(objects), declarations=dict(self.declarations),
                        materials=dict(self.materials), assets=dict(self.assets),
                        source=self.program.main, stats=stats,
                        max_triangles=self.options.max_triangles,
                        max_memory=self.options.max_memory, **settings)

    def guard(self, fn: Callable[..., Any], *args: Any) -> Any:
        """``fn(*args)``; in check mode a ProcError is collected (and None returned)."""
        if not self.options.check_only:
            return fn(*args)
        try:
            return fn(*args)
        except ProcErrors as err:
            self.errors.extend(err.errors)
        except ProcError as err:
            self.errors.append(err)
        return None

    # -- the scene block --
    def start_clock(self) -> dict[str, Any]:
        """The animation's `frames` and `fps` (the command line's first), and the names
        `frame` and `time` of the frame this build shows, in every module's scope."""
        clock = self.main.clock
        for scope in self.scopes.values():
            scope.clock = clock
        k = self.options.frame
        clock.update(frame=float(k), time=k / (self.options.fps or 24.0))
        block = next((s for s in self.main.module.statements if isinstance(s, ast.SceneStmt)),
                     None)
        p = Props(block.body if block else None, self.main, derive_rng(self.options.seed,
                                                                       "scene"))
        frames = self.options.frames or self.guard(
            lambda: p.int("frames", 1, lo=1, hi=MAX_FRAMES)) or 1
        fps = self.options.fps or self.guard(
            lambda: p.num("fps", 24.0, lo=0.0, hi=1000.0, lo_open=True)) or 24.0
        if k >= frames:
            raise EvalError(f"frame {k} is past the animation's last frame, {frames - 1}",
                            p.item("frames").span if p.has("frames") else None)
        clock.update(frame=float(k), time=k / fps)
        return {"frames": frames, "fps": fps, "frame": k}

    def scene_settings(self) -> dict[str, Any]:
        blocks = [s for s in self.main.module.statements if isinstance(s, ast.SceneStmt)]
        if len(blocks) > 1:
            raise EvalError("only one scene block is allowed", blocks[1].span)
        rng = derive_rng(self.options.seed, "scene")
        p = Props(blocks[0].body if blocks else None, self.main, rng)
        out: dict[str, Any] = {}
        cam = p.item("camera")
        if cam is not None and cam.block is not None and any(
                isinstance(e, ast.Item) and e.key == "fit" for e in cam.block.entries):
            out["fit"] = self.camera_fit(Props(cam.block, self.main, rng, cam.span), cam.span)
        elif cam is not None:
            c = Props(cam.block, self.main, rng, cam.span)
            out["camera"] = ir.Camera(tuple(float(x) for x in c.vec("at", (0, 2, -10))),
                                      tuple(float(x) for x in c.vec("look_at", (0, 0, 0))),
                                      c.num("angle", 40.0, lo=1e-3, hi=179.0),
                                      c.boolean("orthographic", False), cam.span)
            if np.allclose(out["camera"].location, out["camera"].look_at):
                raise EvalError("the camera is at the point it looks at", cam.span)
        lights = []
        for li in p.items("light"):
            lp = Props(li.block, self.main, rng, li.span)
            lights.append(ir.Light(tuple(float(x) for x in lp.vec("at", (30, 60, -40))),
                                   lp.color("color", (1, 1, 1)),
                                   lp.boolean("shadows", True), lp.num("area", 0.0, lo=0), li.span))
        out["lights"] = tuple(lights) if lights else (ir.Light((30.0, 60.0, -40.0)),)
        sky = p.first("sky")
        if sky is not None:
            v, it = sky
            arr = np.asarray(v, dtype=float) if isinstance(v, np.ndarray) else None
            if arr is None or arr.shape[-1] != 3 or arr.ndim > 2:
                raise EvalError(f"'sky' must be a colour [r, g, b] or a list of colours, got "
                                f"{describe(v)}", it.span)
            if not np.all((arr >= 0.0) & (arr <= 1.0)):
                raise EvalError("sky colour components must be between 0 and 1", it.span)
            out["sky"] = tuple(tuple(float(c) for c in row) for row in np.atleast_2d(arr))
        g = p.item("ground")
        if g is not None:
            gp = Props(g.block, self.main, rng, g.span)
            m = gp.first("material", symbolic=True)
            out["ground"] = self.material_name(m[0], m[1].span) if m else self.default_ground()
        size = self.options.size or p.dims("size", (640, 480))
        if max(size) > self.options.max_image:
            raise LimitExceeded(f"image size {size[0]} x {size[1]} is larger than "
                                f"{self.options.max_image}",
                                p.item("size").span if p.item("size") else None,
                                hint="lower the size, or raise the limit with --max-image N")
        out["size"] = size
        out["antialias"] = p.num("antialias", 0.3, lo=0.0, hi=3.0)
        raw = povraw.read_render(p, "scene", self.options.sandbox)
        if raw.span is not None:
            here = self.main.path
            base = os.getcwd() if here.startswith("<") else os.path.dirname(os.path.abspath(here))
            io = self.options.allow_pov_io
            out["pov_includes"] = povraw.include_files(raw, base, io, self.assets)
            out["pov"] = povraw.checked_texts(raw, io, frozenset(out["pov_includes"]))
            out["pov_origin"] = raw.span
        out["quality"] = self.options.quality or p.int("quality", 9, lo=0, hi=11)
        return out

    def camera_fit(self, c: Props, span: SourceSpan) -> framing.Fit:
        """``camera { fit NAME  view iso | from V  margin M  angle A }``."""
        got = c.first("fit", symbolic=True)
        assert got is not None
        v, it = got
        if isinstance(v, DeclRef):
            target = v.qualified
        elif isinstance(v, Symbol):
            target = v.name
        else:
            raise EvalError(f"fit takes the name of a placed object or the word scene, got "
                            f"{describe(v)}", it.args[0].value.span)
        if c.has("from") and c.has("view"):
            raise EvalError("give the camera a view or a from direction, not both",
                            c.item("from").span)
        if c.has("view"):
            direction = framing.VIEWS[c.sym("view", None, tuple(framing.VIEWS))]
        elif c.has("from"):
            direction = tuple(float(x) for x in c.vec("from"))
        elif c.has("at"):
            direction = tuple(float(x) for x in c.vec("at"))
        else:
            direction = framing.DEFAULT_DIRECTION
        if c.has("look_at"):
            raise EvalError("a fitted camera looks at the centre of what it fits: leave out "
                            "look_at", c.item("look_at").span)
        return framing.Fit(target, direction,  # type: ignore[arg-type]
                           c.num("margin", framing.DEFAULT_MARGIN, lo=0.0, hi=10.0),
                           c.num("angle", 40.0, lo=1e-3, hi=179.0),
                           c.boolean("orthographic", False), span)

    def default_ground(self) -> str:
        self.materials.setdefault("ground", ir.Material("ground", color=(0.55, 0.5, 0.42)))
        return "ground"

    # -- statements --
    def statements(self, stmts: tuple[ast.Stmt, ...], resolver: Any, at: tuple[str, ...] = (),
                   names: dict[int, str] | None = None) -> Iterator[ir.Placed]:
        """Evaluate statements of the main module; ``at`` names the iterations around them and
        ``names`` the statements (the whole top level's, counted through repeats, even when
        only some of its statements are evaluated)."""
        names = block_names(self.main.module.statements) if names is None else names
        for s in stmts:
            if isinstance(s, ast.Place):
                yield self.shape_item(s.item, resolver, (*at, names[id(s.item)]))
            elif isinstance(s, ast.Repeat):
                for inner, here in self._iterations(s, resolver, at, names):
                    yield from self.statements(s.body, inner, here, names)
            elif isinstance(s, (ast.Decl, ast.Param)) and resolver is not self.main:
                raise EvalError("declarations belong at the top level, not inside repeat",
                                s.span)

    def _iterations(self, node: ast.Repeat | ast.ShapeRepeat, resolver: Any,
                    at: tuple[str, ...], names: dict[int, str]
                    ) -> Iterator[tuple[ChainResolver, tuple[str, ...]]]:
        """The iterations of a repeat statement or CSG repeat, each as the resolver of its body
        and its structural name; the outermost repeat predicts the nested total first."""
        outermost = self.predict_repeats(node, resolver)
        try:
            for bound in self.loop(node.vars, node.where, resolver, node.span,
                                   (*at, names[id(node)])):
                yield ChainResolver(bound, resolver), (*at, iteration_name(bound))
        finally:
            self._predicted = self._predicted and not outermost

    def loop(self, vars: tuple[ast.LoopVar, ...], where: ast.Expr | None, resolver: Any,
             span: SourceSpan, at: tuple[str, ...] | None = None) -> Iterator[dict[str, Value]]:
        """Expand ``repeat i in a..b, j in c..d where cond`` (inclusive ranges, nested).  ``at``
        names the repeat; the ranges draw from its stream and ``where`` from each iteration's.
        A repeat in a declaration's body is named by its variables."""
        at = ("unplaced", "repeat " + ",".join(v.name for v in vars)) if at is None else at
        rng = self.rng_for("range", span, at)
        ranges = []
        total = 1
        for v in vars:
            lo = as_float(eval_in(v.start, resolver, rng), v.start.span, "range start")
            hi = as_float(eval_in(v.stop, resolver, rng), v.stop.span, "range end")
            if lo != round(lo) or hi != round(hi):
                raise EvalError("repeat ranges take whole numbers", v.span)
            count = max(int(hi) - int(lo) + 1, 0)
            total *= count
            if total > self.options.max_repeat:
                raise LimitExceeded(f"this repeat runs {total} times, more than the limit of "
                                    f"{self.options.max_repeat}", span,
                                    hint="raise it with --max-repeat N")
            ranges.append(range(int(lo), int(hi) + 1))
        names = [v.name for v in vars]
        for combo in itertools.product(*ranges):
            bound = {n: float(c) for n, c in zip(names, combo)}
            if where is not None:
                ok = eval_in(where, ChainResolver(bound, resolver),
                             self.rng_for("where", span, (*at, iteration_name(bound))))
                if not isinstance(ok, (bool, np.bool_, int, float)):
                    raise EvalError(f"'where' must be a condition (true or false), got "
                                    f"{describe(ok)}", where.span)
                if not ok:
                    continue
            self.repeat_count += 1
            if self.repeat_count > self.options.max_repeat:
                raise LimitExceeded(f"repeats placed more than {self.options.max_repeat} things",
                                    span, hint="raise it with --max-repeat N")
            yield bound

    def predict_repeats(self, rep: ast.Repeat | ast.ShapeRepeat, resolver: Any) -> bool:
        """Refuse at once a repeat whose nested repeats will pass ``--max-repeat``: the
        iterations its static structure is sure to run (ranges of constant expressions, loops
        without ``where``, multiplied through the nesting) are counted before the first one.
        Only the outermost repeat predicts; True when this is it."""
        if self._predicted:
            return False
        sure = _sure_iterations(rep, resolver, frozenset())
        total = self.repeat_count + sure
        if total > self.options.max_repeat and _has_nested_repeat(rep):
            raise LimitExceeded(f"these nested repeats run {sure:,} iterations (every level "
                                f"counted), more than the limit "
                                f"of {self.options.max_repeat:,}", rep.span,
                                hint="raise it with --max-repeat N")
        self._predicted = True
        return True

    # -- shapes --
    def shape_item(self, item: ast.ShapeItem, resolver: Any, at: tuple[str, ...]
                   ) -> ir.Placed:
        """One placed shape; ``at`` is its structural name (see ``rng_for``)."""
        placed = self.shape(item.shape, resolver, at)
        m = placed.transform
        material = placed.material
        rng = self.rng_for("place", item.span, at)
        scattering, modifiers = scatter.split(item.modifiers)
        for mod in modifiers:
            if mod.key in ("material", "texture"):
                v = eval_in(mod.value, resolver, rng, symbols_ok=True)
                material = self.material_name(v, mod.value.span)
                continue
            v = eval_in(mod.value, resolver, rng)
            if not self.options.check_only:
                m = transform_of(mod.key, v, mod.value.span) @ m
            elif mod.key in ("at", "translate"):  # check mode checks the modifiers and composes
                as_vec(v, mod.value.span, mod.key, 3)  # none (its scene is not the result)
            else:
                transform_of(mod.key, v, mod.value.span)
        if scattering:
            of = self.instances.get(placed.shape.name) if isinstance(placed.shape, ir.Ref) \
                else None
            return scatter.scatter(self, item, scattering, resolver,
                                   self.rng_for("scatter", item.span, at), placed, m, material, of)
        return ir.Placed(placed.shape, m, material, placed.name, item.span)

    def shape(self, shape: ast.Shape, resolver: Any, at: tuple[str, ...]) -> ir.Placed:
        if isinstance(shape, ast.CsgShape):
            kids = tuple(self.csg_children(shape.children, resolver, at))
            if not kids:
                raise EvalError(f"'{shape.op}' needs at least one shape", shape.span)
            if shape.op == "group":
                return ir.Placed(ir.Group(kids), origin=shape.span)
            return ir.Placed(ir.Csg(ir.CsgOp(shape.op), kids), origin=shape.span)
        if isinstance(shape, ast.ShapeRef):
            try:
                v = resolver.lookup(shape.name.parts, shape.name.span)
            except KeyError:
                hint = did_you_mean(shape.name.dotted, resolver.visible_names())
                if shape.name.dotted in PRIMITIVES:
                    hint = f"a primitive needs its size: {shape.name.dotted}(…)"
                raise EvalError(f"unknown shape '{shape.name.dotted}'", shape.span,
                                hint=hint) from None
            return self.place_value(v, shape.span)
        call = shape.call
        name = call.name.dotted
        if name in PRIMITIVES:
            return self.primitive(call, resolver, at)
        if name in SHAPE_FUNCS:
            self._here = at
            return SHAPE_FUNCS[name](self, call, resolver)
        try:
            target = resolver.lookup(call.name.parts, call.name.span)
        except KeyError:
            raise EvalError(f"unknown shape '{name}'", call.span,
                            hint=did_you_mean(name, list(PRIMITIVES) + list(SHAPE_FUNCS)
                                              + resolver.visible_names())) from None
        if not isinstance(target, DeclRef):
            raise EvalError(f"'{name}' is {describe(target)}, not a shape", call.span)
        _no_repeated_names(call)
        rng = self.rng_for("args", call.span, at)
        args = [eval_in(a, resolver, rng) for a in call.args]
        kwargs = {k: eval_in(v, resolver, rng) for k, v in call.kwargs}
        return self.place_value(target.call_value(args, kwargs, call.span), call.span)

    def csg_children(self, items: tuple[Any, ...], resolver: Any, at: tuple[str, ...],
                     names: dict[int, str] | None = None) -> Iterator[ir.Placed]:
        """The children of a CSG shape named ``at``: a block of their own, as in
        ``statements``."""
        names = block_names(items) if names is None else names
        for it in items:
            if isinstance(it, ast.ShapeRepeat):
                for inner, here in self._iterations(it, resolver, at, names):
                    yield from self.csg_children(it.children, inner, here, names)
            else:
                yield self.shape_item(it, resolver, (*at, names[id(it)]))

    def place_value(self, v: Value, span: SourceSpan) -> ir.Placed:
        if isinstance(v, DeclRef):
            v = v.call_value([], {}, span)
        if not isinstance(v, DeclInstance):
            raise EvalError(f"expected a shape, got {describe(v)}", span)
        kind = v.ref.decl.kind
        if kind == "material":
            raise EvalError(f"'{v.ref.decl.name}' is a material, not a shape", span,
                            hint="use it as: place <shape> material " + v.ref.decl.name)
        name = self.build(v, span)
        built = self.built[name]
        return ir.Placed(ir.Ref(name), material=built.placed.material, name=name, origin=span)

    def build(self, inst: DeclInstance, span: SourceSpan) -> str:
        """Build a generator instance once and declare it; return its declared name."""
        key = inst.key()
        if key in self.built:
            return key
        if key in self.building:
            raise EvalError(f"'{key}' is built from itself", span)
        decl = inst.ref.decl
        builder = GENERATORS.get(decl.kind)
        if builder is None:
            article = "an" if decl.kind[0] in "aeiou" else "a"
            raise EvalError(f"'{decl.name}' is {article} {decl.kind}, which cannot be placed", span)
        self.instances[key] = inst
        session = self.options.session
        digest = self.digest(inst) if session is not None else ""
        kept = self._kept(inst, key, digest)
        if kept is not None:
            return kept
        self.building.add(key)
        before = set(self.materials)
        assets_before = set(self.assets)
        declared_before, built_before = set(self.declarations), set(self.built)
        warned: list[Any] = []
        try:
            ctx = self.gen_context(inst)
            try:
                with collect_warnings() as warned:
                    built = builder(ctx)
            except Unbuilt:
                built = ctx.stand_in()
            except ProcError:
                raise
            except (ValueError, FloatingPointError, OverflowError, ZeroDivisionError) as err:
                raise EvalError(f"{decl.kind} '{decl.name}': {err}", decl.name_span) from None
            except MemoryError:
                raise out_of_memory(f"{decl.kind} '{decl.name}'", self.options.max_memory,
                                    decl.name_span) from None
        finally:
            self.building.discard(key)
            for w in warned:            # on to the build's own list (and kept with the build)
                warn(w.message, w.span, w.hint)
        for name in set(self.materials) - before:   # the generator's own materials point at it
            if self.materials[name].origin is None:
                self.materials[name] = dataclasses.replace(self.materials[name],
                                                           origin=decl.name_span)
        if self.options.check_only:     # nothing built in check mode is the real result
            built.stats.clear()
            built.extra["checked"] = True
        else:
            built.stats.setdefault("name", key)
            built.stats.setdefault("kind", decl.kind)
        self._declare(key, built)
        if session is not None and not self.options.check_only and not ctx.reads_clock \
                and not self.clock_use.declaration(decl, inst.ref.scope):
            session[("built", key)] = (
                digest, tuple(warned), built,
                {m: self.materials[m] for m in set(self.materials) - before},
                {a: self.assets[a] for a in set(self.assets) - assets_before},
                # what the builder declared and built on the way (surfaces, models)
                {d: self.declarations[d] for d in self.declarations if d not in declared_before
                 and d != key},
                {b: self.built[b] for b in self.built if b not in built_before and b != key})
        return key

    def _declare(self, key: str, built: Built) -> None:
        self.built[key] = built
        # The declaration is bare geometry; its default material travels with each placement,
        # so `place x material m` can repaint it.
        self.declarations[key] = ir.Placed(built.placed.shape, built.placed.transform, None,
                                           built.placed.name, built.placed.origin)

    def digest(self, inst: DeclInstance) -> str:
        """The content of an instance's declaration and of all it names (compiler/clock.py:
        fingerprint), with the options a build depends on (seed, ``-D`` values, limits): a
        kept build serves only an equal digest."""
        ref = inst.ref
        at = (ref.scope.path, ref.decl.name)
        if at not in self.digests:
            opts = dataclasses.replace(self.options, session=None, frame=0, progress=False)
            self.digests[at] = fingerprint(ref.decl, ref.scope, repr(opts))
        return self.digests[at]

    def _kept(self, inst: DeclInstance, key: str, digest: str) -> str | None:
        """The build of a declaration that does not depend on the clock (compiler/clock.py),
        with its materials, assets and warnings, kept from an earlier build of the same
        content: an animation's earlier frame, or an earlier build in ``procc watch``."""
        session = self.options.session
        kept = session.get(("built", key)) if session is not None else None
        if kept is None or self.options.check_only or kept[0] != digest:
            return None
        _, warned, built, materials, assets, declarations, inner = kept
        for w in warned:
            warn(w.message, w.span, w.hint)
        self.materials.update(materials)
        self.assets.update(assets)
        self.asset_names.update(assets)
        for name, placed in declarations.items():
            self.declarations.setdefault(name, placed)
        for name, b in inner.items():
            self.built.setdefault(name, b)
        self._declare(key, built)
        return key

    def gen_context(self, inst: DeclInstance) -> GenContext:
        decl = inst.ref.decl
        scope = inst.ref.scope
        bindings: dict[str, Value] = {}
        rng = decl_rng(self.options.seed, inst.ref.qualified)
        for f in decl.formals or ():
            given = dict(inst.args)
            if f.name in given:
                bindings[f.name] = given[f.name]
            elif f.default is not None:
                bindings[f.name] = eval_in(f.default, ChainResolver(bindings, scope), rng)
            else:
                raise EvalError(f"'{decl.name}' needs a value for '{f.name}'", decl.name_span)
        resolver = ChainResolver(bindings, scope)
        own = Props(decl.body, resolver, rng, decl.span)
        if inst.member is not None:    # a variant of a scattered object
            rng = decl_rng(self.options.seed, inst.ref.qualified, inst.member)
        elif own.has("seed"):      # `seed N` picks another member of a stochastic family
            rng = decl_rng(self.options.seed, inst.ref.qualified, own.int("seed"))
        return GenContext(self, inst, resolver, rng, Props(decl.body, resolver, rng, decl.span))

    # -- primitives --
    def primitive(self, call: ast.Call, resolver: Any, at: tuple[str, ...]) -> ir.Placed:
        name = call.name.dotted
        _no_repeated_names(call)
        rng = self.rng_for("primitive", call.span, at)
        args = [eval_in(a, resolver, rng) for a in call.args]
        kw = {k: eval_in(v, resolver, rng) for k, v in call.kwargs}
        spans = [a.span for a in call.args] + [v.span for _, v in call.kwargs]
        shape = make_primitive(name, args, kw, call.span, spans, self.program.main,
                               self.options.max_memory)
        return ir.Placed(shape, origin=call.span)

    # -- materials --
    def material_name(self, v: Value, span: SourceSpan) -> str:
        if isinstance(v, DeclRef) and v.decl.kind == "material":
            name = v.qualified
            if name not in self.materials:
                self.materials[name] = build_material(v, name, self.options.seed, self.assets)
            return name
        if isinstance(v, DeclRef) and v.decl.kind == "escape":
            return self.texture_material(v, span)
        if isinstance(v, Symbol):
            hint = did_you_mean(v.name, self.main.visible_names())
            if hint is None and _stdlib_has_material(v.name):
                hint = ("the ready-made materials are in the stdlib: import \"materials\" and "
                        f"write materials.{v.name}")
            raise EvalError(f"unknown material '{v.name}'", span, hint=hint)
        raise EvalError(f"expected a material, got {describe(v)}", span)

    def texture_material(self, ref: DeclRef, span: SourceSpan) -> str:
        name = self.build(ref.call_value([], {}, span), span)
        built = self.built[name]
        mat = built.extra.get("material")
        if not isinstance(mat, ir.Material):
            raise EvalError(f"'{ref.decl.name}' cannot be used as a texture", span)
        self.materials[mat.name] = mat
        return mat.name



# The parameters of each primitive, in positional order.
PRIMITIVE_PARAMS: dict[str, tuple[str, ...]] = {
    "sphere": ("radius",), "box": ("size",), "cylinder": ("height", "radius"),
    "cone": ("height", "r1", "r2"), "torus": ("major", "minor"), "plane": ("normal", "offset"),
    "mesh": ("file",),
}


def _no_repeated_names(call: ast.Call) -> None:
    seen: set[str] = set()
    for k, v in call.kwargs:
        if k in seen:
            raise EvalError(f"{call.name.dotted}() got '{k}' twice", v.span)
        seen.add(k)


def _stdlib_has_material(name: str) -> bool:
    from procc.dsl.imports import read_stdlib
    text = read_stdlib("materials") or ""
    return f"material {name} " in text or f"material {name}{{" in text


def _check_call(name: str, args: list[Value], kw: dict[str, Value], span: SourceSpan) -> None:
    """Too many arguments, or a named argument the primitive does not have."""
    params = PRIMITIVE_PARAMS[name]
    if len(args) > len(params):
        shown = ", ".join(params)
        raise EvalError(f"{name}() takes at most {len(params)} argument"
                        f"{'s' if len(params) > 1 else ''} ({shown}), got {len(args)}", span)
    for k in kw:
        if k not in params:
            raise EvalError(f"{name}() has no parameter '{k}'", span,
                            hint=did_you_mean(k, list(params)) or
                            f"its parameters are: {', '.join(params)}")
        if params.index(k) < len(args):
            raise EvalError(f"{name}() got '{k}' twice (by position and by name)", span)


def _num_arg(args: list[Value], kw: dict[str, Value], i: int, key: str, spans: list[SourceSpan],
             span: SourceSpan, name: str, default: float | None = None) -> float:
    if key in kw:
        v = kw[key]
    elif i < len(args):
        v = args[i]
    elif default is not None:
        return default
    else:
        raise EvalError(f"{name}() needs '{key}'", span)
    s = spans[i] if i < len(spans) else span
    return as_float(v, s, f"{name} {key}")


def make_primitive(name: str, args: list[Value], kw: dict[str, Value], span: SourceSpan,
                   spans: list[SourceSpan], main: str,
                   max_memory: int | None = LIMIT["memory"]) -> ir.Shape:
    """Build a primitive shape from call arguments, checking sizes (a mesh file's expected
    memory against ``max_memory`` MiB)."""
    _check_call(name, args, kw, span)
    def positive(key: str, i: int, default: float | None = None) -> float:
        v = _num_arg(args, kw, i, key, spans, span, name, default)
        if v <= 0:
            raise EvalError(f"{name}() {key} must be > 0, got {v:g}",
                            spans[i] if i < len(spans) else span)
        return v

    if name == "sphere":
        return ir.Sphere(positive("radius", 0, 1.0))
    if name == "box":
        v = kw.get("size", args[0] if args else 1.0)
        size = as_vec(v, spans[0] if spans else span, "box size", 3)
        if (size <= 0).any():
            raise EvalError("box() size must be > 0", spans[0] if spans else span)
        return ir.Box(tuple(float(c) for c in size))
    if name == "cylinder":
        return ir.Cylinder(positive("height", 0), positive("radius", 1, 1.0))
    if name == "cone":
        h = positive("height", 0)
        r1 = _num_arg(args, kw, 1, "r1", spans, span, name, 1.0)
        r2 = _num_arg(args, kw, 2, "r2", spans, span, name, 0.0)
        if r1 < 0 or r2 < 0 or (r1 == 0 and r2 == 0):
            raise EvalError("cone() radii must be ≥ 0 and not both 0", span)
        return ir.Cone(h, r1, r2)
    if name == "torus":
        major, minor = positive("major", 0), positive("minor", 1)
        return ir.Torus(major, minor)
    if name == "plane":
        v = kw.get("normal", args[0] if args else np.array([0.0, 1.0, 0.0]))
        n = as_vec(v, spans[0] if spans else span, "plane normal", 3)
        if np.linalg.norm(n) == 0:
            raise EvalError("plane() normal must not be zero", spans[0] if spans else span)
        off = _num_arg(args, kw, 1, "offset", spans, span, name, 0.0)
        return ir.Plane(tuple(float(c) for c in n / np.linalg.norm(n)), off)
    if name == "mesh":
        v = kw.get("file", args[0] if args else None)
        if not isinstance(v, str):
            raise EvalError("mesh() needs a file name: mesh(\"model.stl\")", span)
        from procc.compiler.meshio import estimate_bytes, read_mesh
        base = os.path.dirname(os.path.abspath(main)) if not main.startswith("<") else os.getcwd()
        path = v if os.path.isabs(v) else os.path.join(base, v)
        sandbox.check(path, sandbox.active(), spans[0] if spans else span, "mesh", written=v)
        check_memory(estimate_bytes(path), f"mesh {v!r}", max_memory,
                     spans[0] if spans else span, "the mesh's size (simplify it)")
        try:
            verts, faces = read_mesh(path)
        except OSError as err:
            raise EvalError(f"cannot read mesh {v!r}: {err.strerror or err}",
                            spans[0] if spans else span) from None
        except ValueError as err:
            raise EvalError(f"cannot read mesh {v!r}: {err}", spans[0] if spans else span) from None
        except MemoryError:
            raise out_of_memory(f"mesh {v!r}", max_memory, spans[0] if spans else span,
                                "the mesh's size") from None
        return ir.Mesh(verts, faces)
    raise EvalError(f"unknown primitive '{name}'", span)


def transform_of(key: str, v: Value, span: SourceSpan) -> np.ndarray:
    """The 4×4 matrix of one modifier (`at`, `rotate`, `scale`, `matrix`)."""
    if key in ("at", "translate"):
        return ir.translate(as_vec(v, span, key, 3))
    if key == "rotate":
        return ir.rotate(as_vec(v, span, key, 3))
    if key == "scale":
        s = as_vec(v, span, key, 3) if isinstance(v, np.ndarray) else np.full(3, as_float(v, span,
                                                                                      key))
        if (s == 0).any():
            raise EvalError("scale must not be zero", span)
        return ir.scale(s)
    if key == "matrix":
        a = np.asarray(v, dtype=float).ravel() if isinstance(v, np.ndarray) else None
        if a is None or a.size not in (12, 16) or not np.isfinite(a).all():
            raise EvalError("matrix takes 12 numbers (POV-Ray order) or 16 (a 4×4 matrix, rows)",
                            span)
        if a.size == 12:
            m = np.eye(4)
            m[:3, :3] = a[:9].reshape(3, 3).T
            m[:3, 3] = a[9:]
            return m
        return a.reshape(4, 4)
    raise EvalError(f"unknown transform '{key}'", span)


# the image formats POV-Ray reads as image maps (see backends/pov.py)
IMAGE_EXTENSIONS = ("png", "jpg", "jpeg", "tga", "gif", "tif", "tiff", "bmp", "ppm", "pgm", "exr",
                    "hdr")


def _image_asset(p: Props, ref: DeclRef, name: str, assets: dict[str, bytes]) -> str:
    """The asset name of a material's ``image "file"``: the file read beside the .proc that
    declares the material, stored in the scene's assets under a name distinct per content."""
    got = p.first("image")
    assert got is not None
    v, it = got
    span = it.args[0].value.span if it.args else it.span
    if not isinstance(v, str) or not v:
        raise EvalError('\'image\' takes a file name or an escape fractal: image "map.png"',
                        span)
    ext = v.rsplit(".", 1)[-1].lower() if "." in v else ""
    if ext not in IMAGE_EXTENSIONS:
        raise EvalError(f"'image' needs a {', '.join(IMAGE_EXTENSIONS)} file, got \"{v}\"", span)
    here = ref.scope.path
    base = os.getcwd() if here.startswith("<") else os.path.dirname(os.path.abspath(here))
    path = v if os.path.isabs(v) else os.path.join(base, v)
    sandbox.check(path, ref.scope.program.sandbox_root, span, "image", written=v)
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as err:
        raise EvalError(f"cannot read the image \"{v}\": {err.strerror or err}", span) from None
    stem = re.sub(r"[^A-Za-z0-9_]+", "_", name).strip("_") or "material"
    asset = f"{stem}_{hashlib.sha256(data).hexdigest()[:8]}.{ext}"
    assets[asset] = data
    return asset


def build_material(ref: DeclRef, name: str, seed: int, assets: dict[str, bytes]) -> ir.Material:
    """The material a ``material`` declaration describes; an image map's file goes into
    ``assets``."""
    rng = derive_rng(seed, "material", name)
    p = Props(ref.decl.body, ref.scope, rng, ref.decl.span)
    unit = dict(lo=0.0, hi=1.0)
    kwargs: dict[str, Any] = {}
    for key in ("transmit", "filter", "ambient", "diffuse", "specular", "phong", "reflection",
                "metallic", "translucency", "emission"):
        if p.has(key):
            kwargs[key] = p.num(key, **unit) if key != "emission" else p.num(key, lo=0.0)
    if p.has("roughness"):
        kwargs["roughness"] = p.num("roughness", lo=0.0, hi=1.0)
    if p.has("ior"):
        kwargs["ior"] = p.num("ior", lo=1.0, hi=5.0)
    if p.has("bumps"):
        kwargs["normal_bumps"] = p.num("bumps", lo=0.0, hi=10.0)
    color = p.color("color", (0.8, 0.8, 0.8))
    if any(not 0.0 <= c <= 1.0 for c in color):
        it = p.item("color")
        raise EvalError("colour components must be between 0 and 1", it.span if it else None)
    _image_mapping(p, ref, name, assets, kwargs)
    ev = EVALUATING.get()
    opts = ev.options if ev is not None else Options()
    raw = povraw.read_render(p, "material", opts.sandbox)
    if raw.texts:
        kwargs["pov"] = povraw.checked_texts(raw, opts.allow_pov_io)
    return ir.Material(name, color=color, origin=ref.decl.span, **kwargs)


# `on PLANE`: the plane the image lies in, and so the axis it is projected along (planes, not
# axes, because `x` separates values: `size 800 x 600`)
_PLANES = {"xy": "z", "xz": "y", "yz": "x"}
_REPEATS = ("tiled", "once", "mirror")


def _image_mapping(p: Props, ref: DeclRef, name: str, assets: dict[str, bytes],
                   kwargs: dict[str, Any]) -> None:
    """``scale``, and a material's image with its own mapping: ``image SRC [on xy|xz|yz]
    [tiled|once|mirror]``, ``rotate A`` (degrees, in the image's plane) and ``translate [u, v]``."""
    if p.has("scale"):
        v, it = p.first("scale")  # type: ignore[misc]
        span = it.args[0].value.span
        if isinstance(v, np.ndarray) and v.ndim == 1 and len(v) == 2 and p.has("image"):
            s2 = tuple(check_range(float(x), span, "scale", 1e-6, None) for x in v)
            kwargs["image_scale"] = (s2[0], s2[1])
        else:
            kwargs["normal_scale"] = p.num("scale", lo=1e-6)
            if p.has("image"):
                kwargs["image_scale"] = kwargs["normal_scale"]
    for key in ("rotate", "translate", "image"):
        it = p.item(key)
        if it is not None and key != "image" and not p.has("image"):
            raise EvalError(f"'{key}' moves the material's image: this material has none",
                            it.span, hint="give it an image \"file.png\" or an escape fractal")
    if not p.has("image"):
        return
    if p.has("rotate"):
        kwargs["image_rotate"] = p.num("rotate")
    if p.has("translate"):
        t = p.vec("translate", size=2)
        kwargs["image_translate"] = (float(t[0]), float(t[1]))
    it = p.item("image")
    assert it is not None
    src = p.value(it.args[0].value, symbols_ok=True) if it.args else None
    if isinstance(src, DeclRef) and src.decl.kind == "escape":
        ev = EVALUATING.get()
        assert ev is not None
        tex = ev.materials[ev.texture_material(src, it.args[0].value.span)]
        kwargs["image"] = tex.image
        kwargs.setdefault("diffuse", tex.diffuse)
        kwargs.setdefault("emission", tex.emission)
    else:
        kwargs["image"] = _image_asset(p, ref, name, assets)
    words = list(it.args[1:])
    while words:
        a = words.pop(0)
        w = a.value.parts[0] if isinstance(a.value, ast.Name) and len(a.value.parts) == 1 \
            else None
        if isinstance(a.value, ast.Bool) and a.value.value and words:
            axis = words.pop(0)
            plane = axis.value.parts[0] if isinstance(axis.value, ast.Name) else None
            if plane not in _PLANES or axis.sep is not None:
                raise EvalError("'on' takes the plane the image lies in: xy (the default), xz "
                                "(floors) or yz", axis.value.span)
            kwargs["image_axis"] = _PLANES[plane]
        elif w in _REPEATS:
            kwargs["image_repeat"] = w
        else:
            raise EvalError("after the image: on xy|xz|yz (the plane it lies in) and tiled, "
                            "once or mirror", a.value.span,
                            hint=did_you_mean(str(w), list(_REPEATS)) if w else None)


def evaluate(program: Program, options: Options,
             scopes: dict[str, ModuleScope] | None = None) -> ir.Scene:
    """Build the scene of a loaded program (``scopes``: its modules' scopes, when the checker
    has built them already)."""
    try:
        # every result is checked before it is written: numpy's own warnings would only leak
        with np.errstate(all="ignore"):
            return Evaluator(program, options, scopes).run()
    except RecursionError:
        raise LimitExceeded("the scene is nested too deeply to evaluate") from None


def _has_nested_repeat(rep: ast.Repeat | ast.ShapeRepeat) -> bool:
    body = rep.body if isinstance(rep, ast.Repeat) else rep.children
    return any(isinstance(x, (ast.Repeat, ast.ShapeRepeat)) or
               (isinstance(x, ast.Place) and _shape_repeats(x.item)) for x in body) or \
        any(_shape_repeats(x) for x in body if isinstance(x, ast.ShapeItem))


def _shape_repeats(item: ast.ShapeItem) -> bool:
    return isinstance(item.shape, ast.CsgShape) and any(
        isinstance(c, ast.ShapeRepeat) or _shape_repeats(c) for c in item.shape.children)


_STATIC_EXPR = (ast.Num, ast.Name, ast.BinOp, ast.Unary, ast.Cond)


def _is_static(e: Any, bound: frozenset[str]) -> bool:
    """An expression with the same value in every iteration: numbers, arithmetic and names
    of constants (no call, no ``±``, no loop variable)."""
    if isinstance(e, ast.Name):
        return e.parts[0] not in bound
    if not isinstance(e, _STATIC_EXPR):
        return False
    return all(_is_static(getattr(e, f), bound) for f in ("left", "right", "operand", "test",
                                                            "then", "other") if hasattr(e, f))


def _sure_iterations(rep: ast.Repeat | ast.ShapeRepeat, resolver: Any,
                     bound: frozenset[str]) -> int:
    """How many loop iterations (counted as ``Evaluator.loop`` counts them) running ``rep``
    once is sure to make: a lower bound, 0 for a loop with ``where`` or a range that is not
    the same in every iteration of the loops around it."""
    if rep.where is not None:
        return 0
    count = 1
    for v in rep.vars:
        if not (_is_static(v.start, bound) and _is_static(v.stop, bound)):
            return 0
        try:
            lo = eval_in(v.start, resolver, None)
            hi = eval_in(v.stop, resolver, None)
            lo, hi = float(lo), float(hi)
        except Exception:        # a prediction never fails: the loop reports it
            return 0
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo != round(lo) or hi != round(hi):
            return 0
        count *= max(int(hi) - int(lo) + 1, 0)
    inner = bound | {v.name for v in rep.vars}
    body = rep.body if isinstance(rep, ast.Repeat) else rep.children
    per = 1
    for x in body:
        if isinstance(x, (ast.Repeat, ast.ShapeRepeat)):
            per += _sure_iterations(x, resolver, inner)
        elif isinstance(x, ast.Place):
            per += _shape_iterations(x.item, resolver, inner)
        elif isinstance(x, ast.ShapeItem):
            per += _shape_iterations(x, resolver, inner)
    return count * per


def _shape_iterations(item: ast.ShapeItem, resolver: Any, bound: frozenset[str]) -> int:
    if not isinstance(item.shape, ast.CsgShape):
        return 0
    return sum(_sure_iterations(c, resolver, bound) if isinstance(c, ast.ShapeRepeat)
               else _shape_iterations(c, resolver, bound) for c in item.shape.children)


def finite_or_error(a: np.ndarray, what: str, span: SourceSpan | None) -> np.ndarray:
    if not np.isfinite(a).all():
        raise EvalError(f"{what} produced a non-finite value", span)
    return a


__all__ = ["Options", "Built", "GenContext", "generator", "evaluate", "Evaluator", "math",
           "CallValue"]
