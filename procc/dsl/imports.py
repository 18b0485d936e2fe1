"""Imports stage: resolve `import` statements to files and load the module graph.

Search order for ``import "name"``: the importing file's folder, each ``-L DIR``, the folders of
``PROCC_PATH`` (``:``-separated), then the built-in stdlib.  A name without ``.proc`` also tries
``name.proc``.  Cycles and chains deeper than ``MAX_DEPTH`` are errors.  A sandboxed program
(``sandbox_root``, see procc/sandbox.py) searches only the importing file's folder and the stdlib,
and refuses a name that leads outside its root before looking at the file.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from procc import sandbox
from procc.dsl import ast
from procc.dsl.transform import parse_module
from procc.errors import ProcImportError

MAX_DEPTH = 10
STDLIB_PREFIX = "<stdlib>/"


def stdlib_names() -> list[str]:
    root = resources.files("procc.stdlib")
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".proc"))


def read_stdlib(name: str) -> str | None:
    """The text of stdlib module ``name``, or None when there is none by that name."""
    if not name or "/" in name or os.sep in name or name.startswith(".") or len(name) > 200:
        return None
    f = resources.files("procc.stdlib").joinpath(f"{name}.proc")
    try:
        return f.read_text(encoding="utf-8") if f.is_file() else None
    except OSError:
        return None


@dataclass
class Program:
    """The main module and every module it imports, keyed by path."""

    main: str
    modules: dict[str, ast.Module] = field(default_factory=dict)
    sources: dict[str, str] = field(default_factory=dict)
    # (importing path, import statement index) -> resolved path
    links: dict[tuple[str, int], str] = field(default_factory=dict)
    # the folder a sandboxed program may read (procc/sandbox.py); None: not sandboxed
    sandbox_root: str | None = None


def _candidates(spec: str, importer: str, search: list[str],
                sandbox_root: str | None = None) -> list[str]:
    names = [spec] if spec.endswith(".proc") else [spec + ".proc", spec]
    dirs: list[str] = []
    if not importer.startswith(STDLIB_PREFIX) and not importer.startswith("<"):
        dirs.append(str(Path(importer).resolve().parent))
    elif importer == "<string>":          # a scene given as text imports from the current folder
        dirs.append(os.getcwd() if sandbox_root is None else sandbox_root)
    if sandbox_root is None:              # -L and PROCC_PATH are the operator's, not the scene's
        dirs += search
        dirs += [d for d in os.environ.get("PROCC_PATH", "").split(os.pathsep) if d]
    return [os.path.join(d, n) for d in dirs for n in names]


def resolve(spec: str, importer: str, search: list[str], span: ast.SourceSpan,
            sandbox_root: str | None = None) -> str:
    """The path of the module ``import "spec"`` in ``importer`` names (``<stdlib>/name.proc``
    for a stdlib module).  In a sandbox a candidate outside ``sandbox_root`` is never looked
    at, and a name whose only candidates are outside it is refused, found or not."""
    me = os.path.realpath(importer) if not importer.startswith("<") else None
    if "\0" in spec:
        raise ProcImportError("an import name cannot contain a NUL character", span)
    refused: str | None = None
    for cand in _candidates(spec, importer, search, sandbox_root):
        if sandbox_root is not None and not sandbox.allowed(cand, sandbox_root):
            refused = refused or cand
            continue
        # a file never imports itself: examples/materials.proc can import "materials"
        if os.path.isfile(cand) and os.path.realpath(cand) != me:
            return os.path.normpath(cand)
    base = spec[:-5] if spec.endswith(".proc") else spec
    if read_stdlib(base) is not None:
        return STDLIB_PREFIX + base + ".proc"
    if refused is not None:
        sandbox.check(refused, sandbox_root, span, "import", written=spec)
    from procc.errors import did_you_mean
    searched = ("the file's folder and the stdlib (--sandbox: -L and PROCC_PATH are not used)"
                if sandbox_root is not None else
                "the file's folder, -L folders, PROCC_PATH and the stdlib")
    raise ProcImportError(f"cannot find the module \"{spec}\"", span,
                          hint=did_you_mean(base, stdlib_names())
                          or f"searched {searched} ({', '.join(stdlib_names())})")


def read_source(path: str) -> str:
    if path.startswith(STDLIB_PREFIX):
        text = read_stdlib(path[len(STDLIB_PREFIX):-5])
        assert text is not None
        return text
    with open(path, "rb") as f:
        data = f.read()
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        from procc.errors import ProcSyntaxError, SourceSpan
        line = data.count(b"\n", 0, err.start) + 1
        start = data.rfind(b"\n", 0, err.start) + 1
        column = len(data[start:err.start].decode("utf-8", "replace")) + 1
        raise ProcSyntaxError(f"this is not a UTF-8 text file (byte 0x{data[err.start]:02x})",
                              SourceSpan.point(path, line, column),
                              hint="save the file as UTF-8") from None


def _read_import(path: str, stmt: ast.Import) -> str:
    """The text of an imported file; a file that cannot be read is an error at the import."""
    try:
        return read_source(path)
    except OSError as err:
        reason = err.strerror or type(err).__name__
        raise ProcImportError(f"cannot read the module \"{stmt.path}\": {reason}",
                              stmt.span) from None


def load_program(path: str, text: str, search: list[str] | None = None,
                 max_depth: int = MAX_DEPTH, sandbox_root: str | None = None,
                 **limits: int) -> Program:
    """Parse ``text`` (the file at ``path``) and every module it imports, recursively; chains
    of imports deeper than ``max_depth`` are refused; ``limits`` (``max_nesting``,
    ``max_source``) go to the parser for every file.  With ``sandbox_root`` (see
    procc/sandbox.py: ``root_of(path)``) imports are confined to that folder and the stdlib,
    ``search`` and ``PROCC_PATH`` are not used, and the program remembers the root for the
    files evaluation reads."""
    search = [str(Path(d).resolve()) for d in (search or [])]
    root = None if sandbox_root is None else os.path.realpath(sandbox_root)
    prog = Program(main=path, sandbox_root=root)
    prog.sources[path] = text
    _load(prog, path, text, search, [], max_depth, limits)
    return prog


def _canon(path: str) -> str:
    """One spelling per file, so `main.proc` and `/abs/main.proc` are the same module."""
    return path if path.startswith("<") else os.path.realpath(path)


def _shown(path: str) -> str:
    if path.startswith("<"):
        return path
    rel = os.path.relpath(path)
    return path if rel.startswith("..") else rel


def _load(prog: Program, path: str, text: str, search: list[str], chain: list[str],
          max_depth: int, limits: dict[str, int]) -> None:
    mod = parse_module(text, path, **limits)
    prog.modules[path] = mod
    prog.sources[path] = text
    here = [*chain, path]
    for i, stmt in enumerate(_imports(mod.statements)):
        target = resolve(stmt.path, path, search, stmt.span, prog.sandbox_root)
        canon = [_canon(p) for p in here]
        if _canon(target) in canon:
            start = canon.index(_canon(target))
            cycle = " -> ".join(_shown(p) for p in [*here[start:], target])
            raise ProcImportError(f"import cycle: {cycle}", stmt.span)
        known = {_canon(p): p for p in prog.modules}
        target = known.get(_canon(target), target)
        prog.links[(path, id(stmt))] = target
        if len(here) > max_depth:
            raise ProcImportError(f"imports nested more than {max_depth} deep: "
                                  f"{' -> '.join(_shown(p) for p in [*here, target])}",
                                  stmt.span, hint="raise the limit with --max-imports N")
        if target not in prog.modules:
            _load(prog, target, _read_import(target, stmt), search, here, max_depth, limits)


def _imports(stmts: tuple[ast.Stmt, ...]) -> list[ast.Import]:
    out: list[ast.Import] = []
    for s in stmts:
        if isinstance(s, ast.Import):
            out.append(s)
        elif isinstance(s, ast.Repeat):
            out.extend(_imports(s.body))
    return out


def module_name(spec: str) -> str:
    """The namespace an import binds: ``"plants"`` -> ``plants``, ``"lib/x.proc"`` -> ``x``."""
    base = os.path.basename(spec)
    return base[:-5] if base.endswith(".proc") else base
