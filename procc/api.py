"""The public Python API: load, check, build, emit, write and render a .proc scene.

The command line calls exactly these functions, so a script or a notebook can do everything
``procc`` does::

    import procc
    scene = procc.build("examples/primitives.proc", seed=3)
    procc.write(scene, "out/primitives.pov")
    procc.render(scene, "out/primitives.png", size=(320, 240))

load, check, diagnose, build, emit, write and render keep to a time budget
(``Options.max_seconds``; ``max_seconds=`` for those that take a scene) as ``procc
--max-seconds`` does, by the same mechanism (procc/errors.py: an alarm in the main thread,
checks in long work in any thread); a call that runs out raises LimitExceeded, ``the run took
longer than S s (--max-seconds)``, and writes nothing.
"""

from __future__ import annotations

import contextlib
import dataclasses
import gc
import os
import threading
from pathlib import Path
from typing import Any, Iterator

from procc import formats, sandbox
from procc.files import Staging, atomic_path, put, write_bytes  # noqa: F401  (public)
from procc.compiler import ir
from procc.compiler.check import check_module
from procc.compiler.evaluate import Evaluator, evaluate
from procc.settings import Options
from procc.compiler.scope import ModuleScope
from procc.dsl.imports import Program, load_program, read_source
from procc.errors import (BackendError, OutOfTime, ProcError, ProcErrors, ProcWarning,
                          RenderError, SourceSpan, check_time, collect_warnings, disarm,
                          out_of_time, sort_key, time_left, time_limit)

FORMATS = tuple(formats.FORMATS)                                   # ("pov", "png", …)
MESH_FORMATS = tuple(f.ext for f in formats.FORMATS.values() if f.mesh)


# A scene's syntax tree and IR are many small acyclic objects: with CPython's default
# thresholds (700, 10, 10) the cyclic collector ran ~half of the time of checking 40,000 place
# lines, to free nothing (reference counting frees them).  Inside an API call it runs less often.
_SPACED = (100_000, 50, 100)
_spacing = threading.Lock()
_spaced_calls = [0, (700, 10, 10)]            # calls inside, the thresholds before the first


@contextlib.contextmanager
def _fewer_collections() -> Iterator[None]:
    with _spacing:
        if _spaced_calls[0] == 0:
            _spaced_calls[1] = gc.get_threshold()
            gc.set_threshold(*_SPACED)
        _spaced_calls[0] += 1
    try:
        yield
    finally:
        with _spacing:
            _spaced_calls[0] -= 1
            if _spaced_calls[0] == 0:
                gc.set_threshold(*_spaced_calls[1])


@contextlib.contextmanager
def _budget(seconds: float | None) -> Iterator[None]:
    """The block under a time budget of ``seconds`` (None: none of its own; see
    ``procc.errors.time_limit``), with the cyclic garbage collector spaced out; running out
    raises LimitExceeded."""
    try:
        with time_limit(seconds), _fewer_collections():
            yield
    except OutOfTime as err:
        raise out_of_time(err.seconds) from None


def load(path: str, *, text: str | None = None, search: list[str] | None = None,
         options: Options | None = None) -> Program:
    """Parse a .proc file (or ``text`` under the name ``path``) and everything it imports.
    Raises ProcError on bad input."""
    opts = options or Options()
    with _budget(opts.max_seconds):
        return _load(path, text, search, opts)


def _load(path: str, text: str | None, search: list[str] | None, opts: Options) -> Program:
    if text is None:
        try:
            text = read_source(path)
        except FileNotFoundError:
            raise ProcError(f"no such file: {path}") from None
        except IsADirectoryError:
            raise ProcError(f"{path} is a folder, not a .proc file") from None
        except OSError as err:
            raise ProcError(f"cannot read {path}: {err.strerror or err}") from None
    root = sandbox.root_of(path) if opts.sandbox else None
    return load_program(path, text, opts.search if search is None else search,
                        max_depth=opts.max_imports, sandbox_root=root, **parse_limits(opts))


TEXT_PATH = "<string>"     # the name a scene given as text goes by in messages


def parse_limits(opts: Options) -> dict[str, int]:
    """The parser's limits from the options (the source limit is in MiB)."""
    return {"max_nesting": opts.max_nesting, "max_source": opts.max_source << 20}


def _is_text(source: str) -> bool:
    """Whether ``source`` is the text of a scene rather than the path of a .proc file: it has
    a line break, or it names no file and does not end in ``.proc``.  An existing file whose
    name ends in ``.proc`` is a path, even with a line break in its name."""
    if source.endswith(".proc") and os.path.isfile(source):
        return False
    if "\n" in source:
        return True
    return not source.endswith(".proc") and not os.path.exists(source)


def _program(source: str | os.PathLike[str] | Program, options: Options) -> Program:
    """The program of a Program, a path, or the text of a scene (see :func:`_is_text`)."""
    if isinstance(source, Program):
        return source
    source = os.fspath(source)
    if _is_text(source):
        return load(TEXT_PATH, text=source, options=options)
    return load(source, options=options)


def _options(options: Options | None, kw: dict[str, Any]) -> Options:
    opts = options or Options()
    for k, v in kw.items():
        if not hasattr(opts, k):
            raise TypeError(f"unknown option {k!r}")
        setattr(opts, k, v)
    return sandbox.effective(opts)


Scopes = dict[str, ModuleScope]


def _scoped(prog: Program, opts: Options) -> tuple[Scopes, list[ProcError]]:
    """The scope of every module (built once: evaluation uses them too) and the name and
    property checks of compiler/check.py."""
    scopes: Scopes = {}
    errors: list[ProcError] = []
    for path in prog.modules:
        scope = ModuleScope(prog, path, scopes, opts.seed)
        scopes[path] = scope
        errors += check_module(scope)
    return scopes, errors


def _named(source: str | Program, opts: Options) -> tuple[Program, Scopes]:
    """The program and its scopes, names and properties checked (evaluation checks the
    rest)."""
    prog = _program(source, opts)
    scopes, errors = _scoped(prog, opts)
    if errors:
        raise ProcErrors(errors)
    return prog, scopes


def _inside(span: SourceSpan, outer: SourceSpan) -> bool:
    return span.path == outer.path and (outer.line, outer.column) <= (span.line, span.column) \
        and (span.line, span.column) < (outer.end_line, outer.end_column)


def _static_errors(prog: Program, scopes: Scopes, opts: Options, known: list[ProcError]
                   ) -> list[ProcError]:
    """The errors of evaluating in check mode, except those inside a top-level statement that
    already has a name error (they are the same problem seen again)."""
    found: list[ProcError] = []
    try:
        evaluate(prog, dataclasses.replace(opts, check_only=True), scopes)
    except ProcErrors as err:
        found = list(err.errors)
    except ProcError as err:
        found = [err]
    spans = [e.span for e in known if e.span is not None]
    poisoned = [s.span for m in prog.modules.values() for s in m.statements
                if any(_inside(k, s.span) for k in spans)]
    return [e for e in found if e.span is None or not any(_inside(e.span, p) for p in poisoned)]


def _unique(diags: list[ProcError]) -> list[ProcError]:
    """Sorted by file, line and column; the same message at the same place once."""
    seen: set[tuple[str, str, SourceSpan | None]] = set()
    out = []
    for d in sorted(diags, key=sort_key):
        key = (d.kind, d.message, d.span)
        if key not in seen:
            seen.add(key)
            out.append(d)
    return out


MAX_SHOWN = 20


def capped(diags: list[ProcError], limit: int = MAX_SHOWN) -> list[ProcError]:
    """The first ``limit`` diagnostics and, if there were more, a last line counting them."""
    if len(diags) <= limit:
        return list(diags)
    rest = diags[limit:]
    n_err = sum(1 for d in rest if not isinstance(d, ProcWarning))
    parts = [f"{n} {w}{'s' if n > 1 else ''}" for n, w in
             ((n_err, "error"), (len(rest) - n_err, "warning")) if n]
    kind = ProcError if n_err else ProcWarning
    return list(diags[:limit]) + [kind(f"{' and '.join(parts)} more, not shown")]


def _diagnostics(source: str | Program, opts: Options) -> tuple[Program | None,
                                                                  list[ProcError]]:
    with collect_warnings() as warnings:
        try:
            prog = _program(source, opts)
        except ProcErrors as err:
            return None, _unique(list(err.errors) + warnings)
        except ProcError as err:
            return None, _unique([err, *warnings])
        scopes, errors = _scoped(prog, opts)
        errors += _static_errors(prog, scopes, opts, errors)
    return prog, _unique(errors + warnings)


def diagnose(source: str | Program, options: Options | None = None, **kw: Any
             ) -> list[ProcError]:
    """Every error and warning the full check finds (see :func:`check`), sorted by place.
    Never raises for bad input: a file that cannot be read or parsed gives that error."""
    opts = _options(options, kw)
    with _budget(opts.max_seconds):
        return _diagnostics(source, opts)[1]


def check(source: str | Program, options: Options | None = None, **kw: Any) -> Program:
    """Every static check compile runs, without running the generators' kernels: names,
    types, vector sizes, ranges, colliders, materials, imports.  Raises ProcErrors listing
    every error (at most 20 and a count of the rest); returns the program."""
    opts = _options(options, kw)
    with _budget(opts.max_seconds):
        prog = _program(source, opts)      # a file that cannot be read or parsed: that error
        errors = [d for d in _diagnostics(prog, opts)[1] if not isinstance(d, ProcWarning)]
    if errors:
        raise ProcErrors(capped(errors))
    return prog


def build(source: str | Program, options: Options | None = None, **kw: Any) -> ir.Scene:
    """Check names and evaluate a scene into the IR (geometry, materials, camera …).

    ``source`` is a path, a Program, or the text of a scene (a string with a line break, or
    one that names no file and does not end in ``.proc``); text goes by ``<string>`` in
    messages and imports from the current folder.  ``options`` (or keywords such as
    ``seed=3``, ``max_modules=...``) are the Options."""
    opts = _options(options, kw)
    with _budget(opts.max_seconds), collect_warnings() as found:
        prog, scopes = _named(source, opts)
        scene = evaluate(prog, opts, scopes)
    return dataclasses.replace(scene, warnings=tuple(sorted(found, key=sort_key)))


def evaluator(source: str | Program, options: Options | None = None, **kw: Any) -> Evaluator:
    """An evaluator that has built the scene, for tools that need the per-object extras."""
    opts = _options(options, kw)
    with _budget(opts.max_seconds):
        prog, scopes = _named(source, opts)
        ev = Evaluator(prog, opts, scopes)
        ev.scene = ev.run()  # type: ignore[attr-defined]
    return ev


def params(source: str | Program, options: Options | None = None, **kw: Any
           ) -> list[dict[str, Any]]:
    """The params of a scene's main file, as ``procc params`` lists them: one dict per
    ``param`` (not ``let``), in source order, with ``name``, ``value`` (the ``defines``
    override if there is one), ``range`` ([lo, hi] or None), ``step`` and ``description``
    (or None).  Values are checked against their annotations: an unknown ``-D`` name or a
    value outside its range or off its step grid raises ProcError."""
    from procc.compiler.plugin import EVALUATING
    from procc.compiler.scope import apply_overrides, param_listing
    opts = _options(options, kw)
    with _budget(opts.max_seconds):
        prog = _program(source, opts)
        ev = Evaluator(prog, opts)
        if ev.main.errors:
            raise ProcErrors(list(ev.main.errors))
        token = EVALUATING.set(ev)       # a param may ask a terrain for its height
        try:
            with sandbox.confined(prog.sandbox_root):
                ev.start_clock()
                apply_overrides(ev.main, opts.defines)
                return param_listing(ev.main)
        finally:
            EVALUATING.reset(token)


def emit(scene: ir.Scene, fmt: str, *, max_seconds: float | None = None, **kw: Any) -> bytes:
    """The bytes of ``scene`` in format ``fmt`` (pov, scad, svg, stl, obj, 3mf, glb, gltf, ply);
    ``max_seconds``: the time budget."""
    with _budget(max_seconds):
        return _emit(scene, fmt, kw)


def _emit(scene: ir.Scene, fmt: str, kw: dict[str, Any]) -> bytes:
    fmt = fmt.lower().lstrip(".")
    f = formats.FORMATS.get(fmt)
    if f is None or f.emit is None:
        raise BackendError(f"cannot emit '.{fmt}' as bytes" if f else f"unknown output format "
                           f"'.{fmt}'", hint="a .png is rendered: use procc.render" if f else
                           f"use one of: {formats.listing(', ')}")
    return f.emit(scene, **kw)


def pov_assets(scene: ir.Scene) -> dict[str, bytes]:
    """The files a .pov of ``scene`` refers to (see backends.pov.pov_assets)."""
    pov = formats.FORMATS["pov"].assets
    assert pov is not None
    return pov(scene)


@contextlib.contextmanager
def _staged(staging: Staging | None) -> Iterator[Staging]:
    """The caller's staging (committed by the caller), or a new one committed at the end."""
    if staging is not None:
        yield staging
        return
    with Staging() as st:
        yield st
        disarm()                  # installing: the time budget no longer applies
        st.commit()


def write_assets(scene: ir.Scene, folder: str, *, staging: Staging | None = None) -> list[str]:
    """Write the files a .pov of ``scene`` refers to into ``folder`` (all or none); their
    paths.  With ``staging`` they are staged there and installed by its commit."""
    out = []
    with _staged(staging) as st:
        for name, data in pov_assets(scene).items():
            p = os.path.join(folder, name)
            put(st.path(p), data)
            out.append(p)
    return out


def write(scene: ir.Scene, out: str, *, staging: Staging | None = None,
          max_seconds: float | None = None, **kw: Any) -> list[str]:
    """Write ``scene`` to ``out`` (format from the extension) plus its assets, all or none.

    With ``staging`` (a :class:`procc.files.Staging`) the files are staged there and installed
    by its ``commit()``, together with the other outputs of the run.  ``max_seconds``: the
    time budget (nothing is written when it runs out)."""
    with _budget(max_seconds):
        return _write(scene, out, staging, kw)


def _write(scene: ir.Scene, out: str, staging: Staging | None, kw: dict[str, Any]) -> list[str]:
    fmt = formats.extension(out)
    if fmt == "png":
        render(scene, out, staging=staging, **kw)
        return [out]
    data = _emit(scene, fmt, kw)
    with _staged(staging) as st:
        # The assets first: a commit installs them before the file that names them.
        written = write_assets(scene, os.path.dirname(os.path.abspath(out)), staging=st) \
            if formats.FORMATS[fmt].assets is not None else []
        put(st.path(out), data)
    return [out, *written]


def render(scene: ir.Scene, png: str, *, renderer: str = "povray", size: tuple[int, int] | None
           = None, quality: int | None = None, pov_path: str | None = None, quiet: bool = False,
           staging: Staging | None = None, max_seconds: float | None = None,
           finish_early: bool = False, **kw: Any) -> None:
    """Render a still with POV-Ray (default) or OpenSCAD; never leaves a partial PNG.

    ``pov_path``: render that .pov (POV-Ray only): the one staged in ``staging`` when it is
    there (its assets beside it), else the file on disk, whose assets are expected beside it.
    Otherwise the scene is emitted to a scratch file, with its assets, in a private folder
    that is removed afterwards.  With ``staging`` the still is installed by its commit.
    ``max_seconds``: the time budget (the renderer is stopped when it runs out).
    ``finish_early``: POV-Ray is stopped once its PNG is complete, not waited for (previews)."""
    with _budget(max_seconds):
        _render(scene, png, renderer, size, quality, pov_path, quiet, staging, kw, finish_early)


def _render(scene: ir.Scene, png: str, renderer: str, size: tuple[int, int] | None,
            quality: int | None, pov_path: str | None, quiet: bool, staging: Staging | None,
            kw: dict[str, Any], finish_early: bool = False) -> None:
    from procc import renderers as R
    width, height = size or scene.size
    if renderer not in ("povray", "openscad"):
        raise BackendError(f"unknown renderer '{renderer}'", hint="use povray or openscad")
    with _staged(staging) as st:
        out = st.path(png)
        if pov_path is not None and renderer == "povray":
            src = st.temporary(pov_path) or pov_path
        else:
            src = _scratch_scene(scene, png, renderer, st, kw)
        left = time_left()       # the renderer's timeout: the budget left
        try:
            if renderer == "povray":
                R.render_pov(src, out, size=(width, height), quality=quality or scene.quality,
                             antialias=scene.antialias, quiet=quiet, timeout=left,
                             finish_early=finish_early)
            else:
                R.render_scad(src, out, size=(width, height), camera=scene.camera, quiet=quiet,
                              timeout=left)
        except RenderError:
            check_time()         # stopped because the budget ran out: say so
            raise


def _scratch_scene(scene: ir.Scene, png: str, renderer: str, st: Staging,
                   kw: dict[str, Any]) -> str:
    """The scene emitted for a renderer beside the staged still (POV-Ray: with its textures
    and density files, which it reads from the scene's folder); never installed."""
    folder = os.path.dirname(os.path.abspath(png))
    ext = "pov" if renderer == "povray" else "scad"
    src = st.path(os.path.join(folder, f".{Path(png).stem}.still.{ext}"), scratch=True)
    put(src, _emit(scene, ext, kw))
    if renderer == "povray":
        for name, data in pov_assets(scene).items():
            tmp = st.path(os.path.join(folder, name), scratch=True)
            if not os.path.exists(tmp):           # already staged by a .pov of this run
                put(tmp, data)
    return src


__all__ = ["load", "check", "diagnose", "build", "emit", "write", "render", "Options", "ProcError",
           "ProcErrors", "SourceSpan", "evaluator", "params"]
