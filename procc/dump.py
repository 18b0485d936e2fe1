"""`procc dump`: show one pipeline stage (tokens, tree, ast, ir, word, segments, state).

Every number is printed in its shortest round-trip form (``float(text)`` gives back the same
float64), so a dump can be read back exactly.  A generator's dump function returns text, or a
table ``(column names, rows)`` that is printed under a ``# name name …`` header line (which
``numpy.loadtxt`` skips as a comment).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from procc import api
from procc.compiler import ir
from procc.settings import Options
from procc.errors import ProcError


def dump(path: str, stage: str, opts: Options, obj: str | None = None,
         step: int | None = None) -> str:
    if stage in ("tokens", "tree", "ast"):
        from procc.dsl import parser as P
        from procc.dsl.imports import read_source
        try:
            text = read_source(path)
        except OSError as err:
            raise ProcError(f"cannot read {path}: {err.strerror or err}") from None
        if stage == "tokens":
            return "".join(f"{t.line}:{t.column}\t{t.type}\t{str(t)!r}\n"
                           for t in P.tokens(text, path, **api.parse_limits(opts)))
        tree = P.parse(text, path, **api.parse_limits(opts))
        if stage == "tree":
            return tree.pretty()
        from procc.dsl.transform import to_ast
        return "\n".join(_pretty(s) for s in to_ast(tree, path, text).statements) + "\n"
    if stage == "ir":
        return ir_text(api.build(path, opts))
    ev = api.evaluator(path, opts)
    names = list(ev.built)
    if obj is None:
        if len(names) != 1:
            raise ProcError(f"--stage {stage} needs --object NAME (one of: {', '.join(names)})")
        obj = names[0]
    if obj not in ev.built:
        from procc.errors import did_you_mean
        raise ProcError(f"no generator named '{obj}' is placed in the scene",
                        hint=did_you_mean(obj, names) or f"placed: {', '.join(names) or 'none'}")
    extra = ev.built[obj].extra
    fn = extra.get(f"dump_{stage}")
    if fn is None:
        raise ProcError(f"'{obj}' has no {stage} to dump")
    got = fn(step)
    return table_text(*got) if isinstance(got, tuple) else got


def number(x: Any) -> str:
    """The shortest text that reads back as the same float64 (``repr`` of a Python float)."""
    return repr(float(x))


def vector(v: Any) -> str:
    return "[" + ", ".join(number(x) for x in np.asarray(v, dtype=float).ravel()) + "]"


def table_text(columns: tuple[str, ...], rows: Any) -> str:
    """A header line ``# c1 c2 …`` and one line of round-trip numbers per row of ``rows``
    (shape ``(n, len(columns))``)."""
    arr = np.asarray(rows, dtype=float).reshape(-1, len(columns))
    out = ["# " + " ".join(columns) + "\n"]
    out += [" ".join(map(repr, row)) + "\n" for row in arr.tolist()]
    return "".join(out)


def _pretty(node: Any, indent: int = 0) -> str:
    pad = "  " * indent
    if dataclasses.is_dataclass(node):
        fields = [f for f in dataclasses.fields(node) if f.name not in ("span", "source")]
        span = getattr(node, "span", None)
        where = f" @{span.line}:{span.column}" if span is not None and span.line else ""
        simple = [f"{f.name}={getattr(node, f.name)!r}" for f in fields
                  if not _complex(getattr(node, f.name))]
        head = f"{pad}{type(node).__name__}{where}" + (f" {' '.join(simple)}" if simple else "")
        lines = [head]
        for f in fields:
            v = getattr(node, f.name)
            if _complex(v):
                lines.append(f"{pad}  {f.name}:")
                items = v if isinstance(v, tuple) else (v,)
                lines.extend(_pretty(x, indent + 2) for x in items)
        return "\n".join(lines)
    if isinstance(node, tuple):
        return "\n".join(_pretty(x, indent) for x in node)
    return f"{pad}{node!r}"


def _complex(v: Any) -> bool:
    if dataclasses.is_dataclass(v):
        return True
    return isinstance(v, tuple) and any(dataclasses.is_dataclass(x) or isinstance(x, tuple)
                                        for x in v)


def ir_text(scene: ir.Scene) -> str:
    """A readable outline of the IR scene graph."""
    cam = scene.camera
    out = [f"scene size {scene.size[0]}x{scene.size[1]} quality {scene.quality}",
           f"camera {vector(cam.location)} -> {vector(cam.look_at)} angle {number(cam.angle)}"]
    out += [f"light {vector(li.location)} color {vector(li.color)}" for li in scene.lights]
    out += [f"material {m.name} color {vector(m.color)}" for m in scene.materials.values()]
    for name, p in scene.declarations.items():
        out.append(f"declare {name}:")
        out.append(_placed(p, 1))
    for p in scene.objects:
        out.append(_placed(p, 0))
    return "\n".join(out) + "\n"


def _fields_text(node: Any) -> str:
    """``Name(field=value, …)`` with every number in round-trip form."""
    def text(v: Any) -> str:
        if isinstance(v, (bool, str, np.bool_)) or v is None:
            return repr(v) if not isinstance(v, np.bool_) else repr(bool(v))
        if isinstance(v, (int, np.integer)):
            return str(int(v))
        if isinstance(v, (float, np.floating)):
            return number(v)
        if isinstance(v, (tuple, list, np.ndarray)):
            return "(" + ", ".join(text(x) for x in v) + ("," if len(v) == 1 else "") + ")"
        return repr(v)
    fields = ", ".join(f"{f.name}={text(getattr(node, f.name))}"
                       for f in dataclasses.fields(node) if f.repr)
    return f"{type(node).__name__}({fields})"


def _placed(p: ir.Placed, depth: int) -> str:
    pad = "  " * depth
    sh = p.shape
    desc = type(sh).__name__
    if isinstance(sh, (ir.Sphere, ir.Box, ir.Cylinder, ir.Cone, ir.Torus, ir.Plane, ir.Ref,
                       ir.JuliaFractal)):
        desc = _fields_text(sh)
    elif isinstance(sh, ir.Mesh):
        desc = f"Mesh({len(sh.vertices)} vertices, {len(sh.faces)} triangles)"
    elif isinstance(sh, (ir.SphereBatch, ir.ConeBatch)):
        n = len(sh.centers) if isinstance(sh, ir.SphereBatch) else len(sh.starts)
        desc = f"{type(sh).__name__}({n})"
    elif isinstance(sh, ir.InstanceBatch):
        desc = f"InstanceBatch({sh.ref} x {len(sh.transforms)})"
    t = "" if ir.is_identity(p.transform) else " transform [" + ", ".join(
        vector(row) for row in np.asarray(p.transform)[:3]) + "]"
    m = f" material {p.material}" if p.material else ""
    lines = [f"{pad}{desc}{m}{t}"]
    if isinstance(sh, (ir.Csg, ir.Group)):
        lines[0] = f"{pad}{sh.op.value if isinstance(sh, ir.Csg) else 'group'}{m}{t}"
        lines += [_placed(c, depth + 1) for c in sh.children]
    return "\n".join(lines)
