"""Evaluate stage: `lsystem` declarations -> derived words -> turtle geometry in the IR.

Translates the AST of an L-system into the kernels' data model (module ids, productions with
compiled guard/argument closures), derives, interprets with the turtle, and builds branch cones,
leaf polygons, instanced surfaces and spheres.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from procc.compiler.generators import declare
from procc.compiler import ir
from procc.compiler.plugin import Built, GenContext, generator
from procc.compiler.expr import Ctx, ExprCompiler, Symbol, Value
from procc.compiler.kernels import lsystem
from procc.compiler.kernels import turtle
from procc.compiler.props import Props, as_float, as_vec
from procc.compiler.scope import ChainResolver, DeclRef, eval_in
from procc.dsl import ast
from procc.errors import EvalError, LimitExceeded, SourceSpan, did_you_mean, warn
from procc import progress


LSYSTEM = declare("lsystem", {
    "axiom": None, "iterations": 0, "angle": 90.0, "step": 1.0, "width": 0.1,
    "width_decay": 0.7, "length_scale": 1.0, "tropism": None, "elasticity": 0.0,
    "palette": None, "modules": None, "branches": None, "ignore": None, "consider": None,
    "rules": None, "interpret": None, "decompose": None, "homomorphism": None, "define": None,
    "seed": None, "material": None, "surface": None,
}, blocks={"material": {}}, symbolic={"branches", "palette", "material", "modules"})

SURFACE = declare("surface", {
    "points": None, "material": None, "color": (0.2, 0.5, 0.12), "scale": 1.0, "shape": None,
}, symbolic={"material", "shape"})

_TURTLE_OPS = {
    "f": turtle.Op.MOVE, "+": turtle.Op.TURN_LEFT, "-": turtle.Op.TURN_RIGHT,
    "&": turtle.Op.PITCH_DOWN, "^": turtle.Op.PITCH_UP, "\\": turtle.Op.ROLL_LEFT,
    "/": turtle.Op.ROLL_RIGHT, "|": turtle.Op.TURN_AROUND, "$": turtle.Op.ROLL_HORIZONTAL,
    "[": turtle.Op.PUSH, "]": turtle.Op.POP, "!": turtle.Op.WIDTH, "'": turtle.Op.COLOR,
    "{": turtle.Op.POLY_START, ".": turtle.Op.POLY_VERTEX, "}": turtle.Op.POLY_END,
    "@O": turtle.Op.SPHERE, "?P": turtle.Op.QUERY_POS, "?H": turtle.Op.QUERY_HEAD,
}


_NAMED = re.compile(r"[A-Z][a-z0-9]+")


def _named_predecessors(p: Props) -> list[str]:
    """Predecessors written as one capital and small letters or digits (ABOP's Fl and Fr,
    Apex): each is one module, as ABOP and cpfg print them, without a `modules` line."""
    out = []
    for rb in p.of_type(ast.RulesBlock):
        for prod in rb.productions:
            items = [i for i in prod.pred.items if i.kind == "module"]
            if len(items) == 1 and len(prod.pred.items) == 1 and _NAMED.fullmatch(items[0].text):
                out.append(items[0].text)
    return out


@dataclass
class Modules:
    """The alphabet being collected: names -> ids, declared multi-character modules."""

    declared: list[str]
    names: list[str] = field(default_factory=lambda: ["[", "]"])
    index: dict[str, int] = field(default_factory=lambda: {"[": 0, "]": 1})

    def id(self, name: str) -> int:
        if name not in self.index:
            self.index[name] = len(self.names)
            self.names.append(name)
        return self.index[name]

    def split(self, m: ast.WModule) -> list[tuple[str, tuple[ast.Expr, ...] | None]]:
        """Split one written item into modules; arguments belong to the last one."""
        if m.kind == "push":
            return [("[", None)]
        if m.kind == "pop":
            return [("]", None)]
        if m.kind == "poly_start":
            return [("{", m.args)]
        if m.kind == "poly_end":
            return [("}", m.args)]
        if m.kind == "surface":
            return [("~" + m.text, m.args)]
        if m.kind == "query":
            if m.text not in ("P", "H"):
                raise EvalError(f"unknown query module '?{m.text}' (use ?P or ?H)", m.span)
            return [("?" + m.text, m.args)]
        if m.kind == "at":
            if m.text != "O":
                raise EvalError(f"unknown module '@{m.text}' (use @O(r) for a sphere)", m.span)
            return [("@O", m.args)]
        if m.kind == "symbol":
            return [(m.text, m.args)]
        out: list[tuple[str, tuple[ast.Expr, ...] | None]] = []
        text, i = m.text, 0
        order = sorted(self.declared, key=len, reverse=True)
        while i < len(text):
            for d in order:
                if text.startswith(d, i):
                    out.append((d, None))
                    i += len(d)
                    break
            else:
                out.append((text[i], None))
                i += 1
        name, _ = out[-1]
        out[-1] = (name, m.args)
        return out


@dataclass
class LSpec:
    """Everything read from one lsystem declaration."""

    name: str
    modules: Modules
    axiom: lsystem.Word
    grammar: lsystem.Grammar
    interpret: lsystem.Grammar | None
    decompose: lsystem.Grammar | None
    iterations: int
    turtle: turtle.TurtleSpec
    palette: np.ndarray
    materials: dict[int, str]
    default_material: str | None
    surfaces: list[str]
    span: SourceSpan
    unit: float = 1.0          # length_scale: the drawing's unit, scaling everything uniformly
    lecture: bool = False      # `branches left_right`: [w] = [+w], (w) = [-w]


def _word(w: ast.Word, mods: Modules, resolver: Any, rng: np.random.Generator
          ) -> tuple[list[int], list[tuple[float, ...]]]:
    ids, params = [], []
    for item in w.items:
        for name, args in mods.split(item):
            ids.append(mods.id(name))
            vals: tuple[float, ...] = ()
            if args:
                vals = tuple(as_float(eval_in(a, resolver, rng), a.span, f"parameter of {name}")
                             for a in args)
            params.append(vals)
    return ids, params


def _formals(item: ast.WModule, what: str) -> tuple[str, ...]:
    out = []
    for a in item.args or ():
        if not (isinstance(a, ast.Name) and len(a.parts) == 1):
            raise EvalError(f"the parameters of a {what} must be names, like A(x, y)", a.span)
        out.append(a.parts[0])
    return tuple(out)


class _Builder:
    """Turns RulesBlocks into kernel Grammars."""

    def __init__(self, mods: Modules, resolver: Any, rng: np.random.Generator) -> None:
        self.mods = mods
        self.resolver = resolver
        self.rng = rng
        self.arity: dict[str, tuple[int, SourceSpan]] = {}

    def closure(self, e: ast.Expr, names: frozenset[str]) -> lsystem.Expr:
        fn = ExprCompiler(self.resolver, runtime=names).compile(e)
        rng = self.rng

        def run(env: Any, n: int) -> Any:
            return fn(Ctx(env=env, n=n, rng=rng))
        return run

    def context(self, w: ast.Word | None, allow_brackets: bool, names: set[str]
                ) -> tuple[Any, ...] | None:
        if w is None:
            return None
        out: list[Any] = []
        for item in w.items:
            for name, args in self.mods.split(item):
                if name in ("[", "]"):
                    if not allow_brackets:
                        raise EvalError("a left context cannot contain brackets", item.span)
                    out.append(name)
                    continue
                f = _formals(ast.WModule(item.text, args, item.span, item.kind),
                             "context module") if args else ()
                names.update(f)
                out.append(lsystem.CtxModule(self.mods.id(name), f))
        return tuple(out)

    def production(self, p: ast.Production, kind: str) -> lsystem.Production:
        pieces = [x for item in p.pred.items for x in self.mods.split(item)]
        if len(pieces) != 1:
            raise EvalError("a predecessor is one module (put neighbours in a context: "
                            "left < pred > right)", p.pred.span,
                            hint="a module of several letters is declared, like "
                                 "`modules Ab, Cd`; one written Fl or Apex (a capital, then "
                                 "small letters or digits) needs no declaration")
        pname, pargs = pieces[0]
        item = p.pred.items[-1]
        formals = _formals(ast.WModule(item.text, pargs, item.span, item.kind), "predecessor") \
            if pargs else ()
        if len(set(formals)) != len(formals):
            raise EvalError("a predecessor's parameter names must differ", p.pred.span)
        prev = self.arity.get(pname)
        if prev is not None and pargs is not None and prev[0] != len(formals):
            raise EvalError(f"module '{pname}' takes {prev[0]} parameters (line {prev[1].line}), "
                            f"got {len(formals)}", p.pred.span)
        if pargs is not None:
            self.arity[pname] = (len(formals), p.pred.span)
        names: set[str] = set(formals)
        left = self.context(p.left, False, names)
        right = self.context(p.right, True, names)
        fn_names = frozenset(names)
        guard = self.closure(p.guard, fn_names) if p.guard is not None else None
        prob = None
        if p.prob is not None:
            prob = as_float(eval_in(p.prob, self.resolver, self.rng), p.prob.span, "probability")
            if prob < 0:
                raise EvalError("a probability must be ≥ 0", p.prob.span)
        succ = []
        for it in p.successor.items:
            for name, args in self.mods.split(it):
                mid = self.mods.id(name)
                if name in ("?P", "?H"):
                    # the turtle fills queries; written values are placeholders
                    n = len(args or ())
                    succ.append(lsystem.SuccModule(mid, tuple(_const(0.0) for _ in range(n))))
                    continue
                succ.append(lsystem.SuccModule(mid, tuple(self.closure(a, fn_names)
                                                          for a in args or ())))
        return lsystem.Production(self.mods.id(pname), formals, left, right, guard, tuple(succ),
                                  prob)

    def check_arity(self, where: list[tuple[str, int, SourceSpan]]) -> None:
        for name, n, span in where:
            prev = self.arity.get(name)
            if prev is not None and prev[0] != n and name not in _TURTLE_OPS:
                raise EvalError(f"module '{name}' takes {prev[0]} parameters, got {n}", span)


def _const(v: float) -> lsystem.Expr:
    return lambda env, n: v


def _arity_uses(w: ast.Word, mods: Modules) -> list[tuple[str, int, SourceSpan]]:
    out = []
    for item in w.items:
        for name, args in mods.split(item):
            if not name.startswith("?"):
                out.append((name, len(args or ()), item.span))
    return out


def read_spec(ctx: GenContext) -> LSpec:
    """Read an lsystem declaration into kernel structures."""
    decl = ctx.decl
    p0 = ctx.props
    # define { … } constants, visible to everything in the declaration
    bindings: dict[str, Value] = {}
    resolver: Any = ChainResolver(bindings, ctx.resolver)
    for d in p0.of_type(ast.DefineItem):
        for name, e, span in d.bindings:
            bindings[name] = eval_in(e, resolver, ctx.rng)
    p = Props(decl.body, resolver, ctx.rng, decl.span, ctx.props.symbolic, ctx.props.defaults)
    declared = []
    for it in p.items("modules"):
        for a in it.args:
            if not isinstance(a.value, ast.Name) or len(a.value.parts) != 1:
                raise EvalError("modules takes names: modules Apex, Bud", a.value.span)
            declared.append(a.value.parts[0])
    lecture = any(isinstance(a.value, ast.Name) and a.value.dotted == "left_right"
                  for it in p.items("branches") for a in it.args)
    for it in p.items("branches"):
        for a in it.args:
            if not (isinstance(a.value, ast.Name) and a.value.dotted in ("left_right", "brackets")):
                raise EvalError("branches takes left_right (the lecture's notation) or brackets",
                                a.value.span)
    declared += [n for n in _named_predecessors(p) if n not in declared]
    mods = Modules(declared)
    chunks = {c.key: c for c in p.of_type(ast.ChunkItem)}
    if "axiom" not in chunks:
        raise EvalError(f"lsystem '{decl.name}' has no axiom", decl.name_span,
                        hint="add a line like: axiom F")
    axiom_ast = chunks["axiom"].word
    if lecture:
        for it in axiom_ast.items:
            if it.args:
                raise EvalError("in the left_right notation modules take no parameters",
                                it.span)
    ids, params = _word(axiom_ast, mods, resolver, ctx.rng)
    builder = _Builder(mods, resolver, ctx.rng)
    grammars: dict[str, list[lsystem.Production]] = {"rules": [], "interpret": [], "decompose": []}
    uses = _arity_uses(axiom_ast, mods)
    for rb in p.of_type(ast.RulesBlock):
        kind = "interpret" if rb.kind == "homomorphism" else rb.kind
        for prod in rb.productions:
            grammars[kind].append(builder.production(prod, kind))
            uses += _arity_uses(prod.successor, mods)
    builder.check_arity(uses)
    ignore: set[int] = set()
    if "ignore" in chunks and "consider" in chunks:
        raise EvalError("use either ignore: or consider:, not both", chunks["consider"].span)
    if "ignore" in chunks:
        ignore = {mods.id(n) for it in chunks["ignore"].word.items for n, _ in mods.split(it)}
    alphabet = lsystem.Alphabet(tuple(mods.names), 0, 1)
    if "consider" in chunks:
        keep = {mods.id(n) for it in chunks["consider"].word.items for n, _ in mods.split(it)}
        ignore = set(range(len(mods.names))) - keep - {0, 1}
    alphabet = lsystem.Alphabet(tuple(mods.names), 0, 1)
    grammar = lsystem.Grammar(alphabet, tuple(grammars["rules"]), frozenset(ignore))
    interp = lsystem.Grammar(alphabet, tuple(grammars["interpret"]), frozenset(ignore)) \
        if grammars["interpret"] else None
    decomp = lsystem.Grammar(alphabet, tuple(grammars["decompose"]), frozenset(ignore)) \
        if grammars["decompose"] else None
    iterations = p.int("iterations", lo=0, hi=10_000)
    palette = _palette(p)
    surfaces = sorted({n[1:] for n in mods.names if n.startswith("~")})
    turtle_spec = _turtle_spec(p, mods, palette, surfaces)
    materials, default = _materials(ctx, p)
    return LSpec(decl.name, mods, lsystem.make_word(ids, params), grammar, interp, decomp,
                 iterations, turtle_spec, palette, materials, default, surfaces, decl.name_span,
                 p.num("length_scale", lo=0, lo_open=True), lecture)


def _palette(p: Props) -> np.ndarray:
    got = p.first("palette")
    if got is None:
        return np.array([[0.36, 0.24, 0.14], [0.2, 0.5, 0.12], [0.85, 0.3, 0.45],
                         [0.95, 0.85, 0.3]])
    v, it = got
    arr = np.asarray(v, dtype=float) if isinstance(v, np.ndarray) else None
    if arr is None or arr.ndim != 2 or arr.shape[1] != 3 or ((arr < 0) | (arr > 1)).any():
        raise EvalError("palette takes a list of colours: palette [[r, g, b], …] in 0..1",
                        it.span)
    return arr


def _turtle_spec(p: Props, mods: Modules, palette: np.ndarray, surfaces: list[str]
                 ) -> turtle.TurtleSpec:
    ops = np.zeros(len(mods.names), dtype=np.int8)
    surf = np.full(len(mods.names), -1, dtype=np.int32)
    for i, name in enumerate(mods.names):
        if name in _TURTLE_OPS:
            ops[i] = _TURTLE_OPS[name]
        elif name.startswith("F"):
            ops[i] = turtle.Op.DRAW
        elif name.startswith("~"):
            ops[i] = turtle.Op.SURFACE
            surf[i] = surfaces.index(name[1:])
    tropism = None
    e = p.num("elasticity")
    it = p.item("tropism")
    if it is not None:
        vals = p.args(it)
        tropism = tuple(float(c) for c in as_vec(vals[0], it.args[0].value.span, "tropism", 3))
        if len(vals) > 1:
            e = as_float(vals[1], it.args[1].value.span, "tropism elasticity")
        _check_tropism(tropism, e, it)
    elif e != 0.0:
        el = p.item("elasticity")
        warn(f"elasticity {e:g} bends nothing: there is no tropism direction",
             el.span if el else None, hint="add the direction, e.g. `tropism [0, -1, 0]`")
    return turtle.TurtleSpec(
        ops=ops, surface_index=surf, angle=p.num("angle"), step=p.num("step", lo=0),
        width=p.num("width", lo=0), width_decay=p.num("width_decay", lo=0),
        length_scale=1.0, tropism=tropism, elasticity=e, n_colors=len(palette))


def _check_tropism(t: tuple[float, ...], e: float, it: ast.Item) -> None:
    """A tropism that cannot bend anything (ABOP eq. 2.1 turns by e * |H x T|) is a warning."""
    if e == 0.0:
        warn("tropism bends nothing: its elasticity is 0", it.span,
             hint=f"give the elasticity after the direction, e.g. `tropism {_vec_text(t)} 0.2`, "
                  "or as `elasticity 0.2`")
    elif not any(t):
        warn("tropism bends nothing: its direction is [0, 0, 0]", it.span,
             hint="give the direction to bend toward, e.g. `tropism [0, -1, 0]` for gravity")


def _vec_text(t: tuple[float, ...]) -> str:
    return "[" + ", ".join(f"{v:g}" for v in t) + "]"


def _materials(ctx: GenContext, p: Props) -> tuple[dict[int, str], str | None]:
    out: dict[int, str] = {}
    default = None
    for it in p.items("material"):
        if it.args:
            v = p.value(it.args[0].value, symbols_ok=True)
            default = ctx.material(v, it.args[0].value.span)
        if it.block is not None:
            pairs = [a for b in p.sub(it.block).bare() for a in b.args]
            if len(pairs) % 2:
                raise EvalError("material { … } takes pairs: colour-index material", it.span)
            for k in range(0, len(pairs), 2):
                idx = as_float(p.value(pairs[k].value), pairs[k].value.span, "colour index")
                m = p.value(pairs[k + 1].value, symbols_ok=True)
                out[int(idx)] = ctx.material(m, pairs[k + 1].value.span)
    return out, default


# ---- derivation -------------------------------------------------------------------------------


def derive(spec: LSpec, steps: int, rng: np.random.Generator, max_modules: int,
           label: str) -> lsystem.Word:
    """Derive ``steps`` steps, filling query modules after each, with a progress bar."""
    qp = spec.modules.index.get("?P")
    qh = spec.modules.index.get("?H")
    queries: Callable[[lsystem.Word], lsystem.Word] | None = None
    if qp is not None or qh is not None:
        def queries(w: lsystem.Word) -> lsystem.Word:
            return turtle.fill_queries(w, spec.turtle, qp, qh)
    with progress.Progress(f"derive {label}", max(steps, 1)) as bar:
        try:
            word = lsystem.derive(spec.axiom, spec.grammar, steps, rng, max_modules=max_modules,
                                  progress=bar.update, decompose=spec.decompose,
                                  queries=queries)
        except lsystem.GrowthLimit as err:
            step = f"step {err.step}" if err.step is not None else "a step"
            raise LimitExceeded(f"lsystem '{spec.name}': {step} would produce "
                                f"{err.predicted:,} modules, more than the limit of "
                                f"{max_modules:,}", spec.span,
                                hint="lower iterations, or raise the limit with "
                                     "--max-modules N") from None
    return word


def _homomorphism(spec: LSpec, word: lsystem.Word, rng: np.random.Generator, max_modules: int
                  ) -> lsystem.Word:
    if spec.interpret is None:
        return word
    try:
        return lsystem.derive_step(word, spec.interpret, rng, max_modules=max_modules)
    except lsystem.GrowthLimit as err:
        raise LimitExceeded(f"lsystem '{spec.name}': interpretation would produce "
                            f"{err.predicted:,} modules", spec.span) from None


# ---- geometry ---------------------------------------------------------------------------------


def _taper(starts: np.ndarray, ends: np.ndarray, widths: np.ndarray) -> np.ndarray:
    """End radius of each segment: the radius of the segment that continues from its end."""
    r = widths / 2.0
    if len(starts) == 0:
        return r
    key_s = np.round(starts, 9)
    key_e = np.round(ends, 9)
    both = np.concatenate([key_s, key_e])
    _, inv = np.unique(both, axis=0, return_inverse=True)
    inv = inv.ravel()
    s_id, e_id = inv[: len(starts)], inv[len(starts):]
    first_start = np.full(inv.max() + 1, -1, dtype=np.int64)
    order = np.arange(len(starts))[::-1]
    first_start[s_id[order]] = order          # first segment starting at each point
    nxt = first_start[e_id]
    r_end = r.copy()
    ok = nxt > np.arange(len(starts))
    r_end[ok] = r[nxt[ok]]
    return r_end


def _fan(polys: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    verts, faces, base = [], [], 0
    for poly in polys:
        k = len(poly)
        if k < 3:
            continue
        verts.append(poly)
        i = np.arange(1, k - 1)
        faces.append(np.stack([np.zeros(k - 2, dtype=np.int64), i, i + 1], axis=1) + base)
        base += k
    if not verts:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int32)
    return np.concatenate(verts), np.concatenate(faces).astype(np.int32)


def _material_for(spec: LSpec, ctx: GenContext, idx: int, *, polygon: bool = False) -> str:
    if idx in spec.materials:
        return spec.materials[idx]
    if spec.default_material is not None and not polygon:
        return spec.default_material
    name = f"{ctx.name}.c{idx}"
    c = spec.palette[idx % len(spec.palette)]
    ctx.ev.materials.setdefault(name, ir.Material(
        name, color=(float(c[0]), float(c[1]), float(c[2])), diffuse=0.75,
        specular=0.05 if not polygon else 0.1, roughness=0.4,
        translucency=0.25 if polygon else 0.0))
    return name


def build_geometry(spec: LSpec, res: turtle.TurtleResult, ctx: GenContext) -> list[ir.Placed]:
    parts: list[ir.Placed] = []
    colors = res.colors if len(res.colors) else np.zeros(0, dtype=np.int32)
    used = sorted(set(colors.tolist()))
    # One colour and no per-colour material: the branches take the object's material, so a
    # placement can repaint them; otherwise every colour index gets its own.
    single = len(used) <= 1 and not spec.materials
    mats = (None,) if single else tuple(_material_for(spec, ctx, int(c)) for c in used)
    if len(res.starts):
        lut = {c: i for i, c in enumerate(used)}
        midx = np.array([lut[c] for c in colors.tolist()], dtype=np.int32) if len(used) > 1 \
            else np.zeros(len(colors), dtype=np.int32)
        r0 = res.widths / 2.0
        parts.append(ir.Placed(ir.ConeBatch(res.starts, res.ends, r0,
                                            _taper(res.starts, res.ends, res.widths), midx, mats)))
    if res.polygons:
        for c in sorted(set(res.polygon_colors.tolist())):
            sel = [pl for pl, pc in zip(res.polygons, res.polygon_colors.tolist()) if pc == c]
            v, f = _fan(sel)
            if len(f):
                parts.append(ir.Placed(ir.Mesh(v, f, None, solid=False),
                                       material=_material_for(spec, ctx, int(c), polygon=True)))
    if len(res.surfaces):
        # a surface drawn at size 0 (a leaf not grown yet: ~leaf(0)) is not drawn at all
        sized = np.abs(np.linalg.det(res.surfaces[:, :3, :3])) > 1e-300
        for k, sname in enumerate(spec.surfaces):
            sel = (res.surface_ids == k) & sized
            if not sel.any():
                continue
            ref = _surface(ctx, sname, spec.span)
            parts.append(ir.Placed(ir.InstanceBatch(ref, res.surfaces[sel])))
    if len(res.spheres):
        cols = res.sphere_colors
        used_s = sorted(set(cols.tolist()))
        lut = {c: i for i, c in enumerate(used_s)}
        parts.append(ir.Placed(ir.SphereBatch(
            res.spheres[:, :3], res.spheres[:, 3],
            np.array([lut[c] for c in cols.tolist()], dtype=np.int32),
            tuple(_material_for(spec, ctx, int(c), polygon=True) for c in used_s))))
    return parts


def _surface(ctx: GenContext, name: str, span: SourceSpan) -> str:
    """Declare the surface `name` (a `surface` declaration or a stdlib one) once."""
    try:
        v = ctx.resolver.lookup((name,), span)
    except KeyError:
        v = None
    if not (isinstance(v, DeclRef) and v.decl.kind == "surface"):
        from procc.compiler.surfaces import stdlib_surface
        ref = stdlib_surface(ctx.ev, name)
        if ref is None:
            raise EvalError(f"unknown surface '~{name}'", span,
                            hint=did_you_mean(name, ctx.resolver.visible_names()) or
                            "declare it: surface name { points [[x, y], …] }, or use a stdlib "
                            "surface: leaf, petal, needle")
        return ref
    return ctx.ev.build(v.call_value([], {}, span), span)


# Peak bytes per module of the word that is drawn: the word (ids, counts, parameters) and its
# rewriting temporaries, then the turtle's segments, widths and colours (measured: about 165
# for F -> F+F, 55 for a word of mostly brackets and undrawn modules); 16 more per parameter.
LSYSTEM_BYTES_PER_MODULE = 176


def predict_growth(spec: LSpec, ctx: GenContext) -> None:
    """Refuse at once, before deriving anything, an L-system whose predicted word passes the
    ``--max-modules`` limit (exact for deterministic rules, the expected length for
    stochastic ones) or whose word would need more than ``--max-memory``."""
    if spec.decompose is not None:
        return
    limit = ctx.options.max_modules
    sizes = lsystem.expected_lengths(spec.axiom, spec.grammar, spec.iterations,
                                     stop_above=limit)
    if sizes is None:
        return
    if sizes[-1] > limit:
        step = len(sizes) - 1
        stochastic = any(p.prob is not None for p in spec.grammar.productions)
        about = "about " if stochastic else ""
        raise LimitExceeded(f"lsystem '{spec.name}': step {step} would produce {about}"
                            f"{sizes[-1]:,.0f} modules{' (expected)' if stochastic else ''}, "
                            f"more than the limit of {limit:,}", spec.span,
                            hint="lower iterations, or raise the limit with --max-modules N")
    width = max([int(spec.axiom.params.shape[1])]
                + [len(sm.args) for p in spec.grammar.productions for sm in p.successor])
    ctx.budget(sizes[-1] * (LSYSTEM_BYTES_PER_MODULE + 16 * width), spec.span,
               "its iterations")


@generator("lsystem")
def build_lsystem(ctx: GenContext) -> Built:
    spec = read_spec(ctx)
    predict_growth(spec, ctx)
    if ctx.checking:                   # no derivation: every ~surface the rules name is checked
        for sname in spec.surfaces:
            _surface(ctx, sname, spec.span)
        return ctx.stand_in(spec.default_material)
    opts = ctx.options
    word = derive(spec, spec.iterations, ctx.rng, opts.max_modules, spec.name)
    drawn = _homomorphism(spec, word, ctx.rng, opts.max_modules)
    ctx.budget(len(drawn) * (LSYSTEM_BYTES_PER_MODULE + 16 * int(drawn.params.shape[1])),
               spec.span, "its iterations")
    with progress.Progress(f"turtle {spec.name}", 1) as bar:
        res = _scaled(turtle.interpret(drawn, spec.turtle), spec.unit)
        bar.update(1)
    parts = build_geometry(spec, res, ctx)
    alphabet = spec.grammar.alphabet
    pts = [res.starts, res.ends] + ([np.concatenate(res.polygons)] if res.polygons else [])
    allp = np.concatenate([a for a in pts if len(a)]) if any(len(a) for a in pts) else \
        np.zeros((1, 3))
    n_modules = int(len(word))
    if spec.lecture:       # count in the file's own notation: no turn after each bracket
        n_modules -= int(np.count_nonzero(word.ids == alphabet.push))
    stats = {
        "name": ctx.name, "kind": "lsystem", "modules": n_modules,
        "segments": int(len(res.starts)), "polygons": len(res.polygons),
        "surfaces": int(len(res.surfaces)), "spheres": int(len(res.spheres)),
        "end": [float(c) for c in res.end],
        "bbox": [allp.min(axis=0).tolist(), allp.max(axis=0).tolist()],
        "iterations": spec.iterations,
    }
    def dump_word(step: int | None) -> str:
        n = spec.iterations if step is None else step
        if n < 0:
            raise EvalError("--step must be ≥ 0")
        w = word if n == spec.iterations else derive(spec, n, _fresh_rng(ctx), opts.max_modules,
                                                     spec.name)
        text = lsystem.word_to_text(w, alphabet)
        return (lecture_text(w, alphabet) if spec.lecture else text) + "\n"

    def dump_segments(step: int | None) -> tuple[tuple[str, ...], np.ndarray]:
        rows = np.column_stack([res.starts, res.ends, res.widths]) if len(res.starts) else \
            np.zeros((0, 7))
        return SEGMENT_COLUMNS, rows       # `procc dump` prints it under a header line

    used = sorted(set(res.colors.tolist())) or [0]
    placed = ir.Placed(ir.Group(tuple(parts)), name=ctx.name, origin=ctx.decl.span,
                       material=_material_for(spec, ctx, int(used[0])))
    return Built(placed, stats, {"dump_word": dump_word, "dump_segments": dump_segments,
                                 "word": word, "turtle": res, "spec": spec})


SEGMENT_COLUMNS = ("x0", "y0", "z0", "x1", "y1", "z1", "width")   # `dump --stage segments`


def lecture_text(word: lsystem.Word, alphabet: lsystem.Alphabet) -> str:
    """Print a word in the lecture's notation: `[+w]` as `[w]` and `[-w]` as `(w)`."""
    names = alphabet.names
    ids = word.ids.tolist()
    out: list[str] = []
    stack: list[str] = []
    skip = False
    for k, i in enumerate(ids):
        if skip:
            skip = False
            continue
        if i == alphabet.push:
            nxt = names[ids[k + 1]] if k + 1 < len(ids) else ""
            close = ")" if nxt == "-" else "]"
            out.append("(" if close == ")" else "[")
            stack.append(close)
            skip = nxt in ("+", "-")
        elif i == alphabet.pop:
            out.append(stack.pop() if stack else "]")
        else:
            out.append(names[i])
    return "".join(out)


def _scaled(res: turtle.TurtleResult, s: float) -> turtle.TurtleResult:
    """Scale a drawing uniformly (the L-system's `length_scale`): positions, widths, sizes."""
    if s == 1.0:
        return res
    surf = res.surfaces.copy()
    surf[:, :3, :] *= s
    return dataclasses.replace(
        res, starts=res.starts * s, ends=res.ends * s, widths=res.widths * s,
        polygons=[p * s for p in res.polygons], surfaces=surf, spheres=res.spheres * s,
        end=res.end * s)


def _fresh_rng(ctx: GenContext) -> np.random.Generator:
    return ctx.fresh_rng()


@generator("surface")
def build_surface(ctx: GenContext) -> Built:
    """A polygon in the turtle's frame: x along L (left), y along H (forward), z along U."""
    p = ctx.props
    got = p.first("points")
    if got is None:
        raise EvalError(f"surface '{ctx.decl.name}' needs points [[x, y], …]", ctx.decl.name_span)
    v, it = got
    pts = np.asarray(v, dtype=float) if isinstance(v, np.ndarray) else None
    if pts is None or pts.ndim != 2 or pts.shape[1] not in (2, 3) or len(pts) < 3:
        raise EvalError("points takes at least three [x, y] or [x, y, z] points", it.span)
    if pts.shape[1] == 2:
        pts = np.column_stack([pts, np.zeros(len(pts))])
    s = p.num("scale", lo=0, lo_open=True)
    verts, faces = _fan([pts * s])
    mat = None
    m = p.first("material", symbolic=True)
    if m is not None:
        mat = ctx.material(m[0], m[1].args[0].value.span)
    else:
        col = p.color("color")
        mat = f"{ctx.name}.color"
        ctx.ev.materials.setdefault(mat, ir.Material(mat, color=col, translucency=0.3,
                                                     specular=0.1))
    return Built(ir.Placed(ir.Mesh(verts, faces, None, solid=False), material=mat,
                           name=ctx.name), {})


__all__ = ["build_lsystem", "build_surface", "read_spec", "derive", "Symbol"]
