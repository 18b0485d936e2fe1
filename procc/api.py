"""The public Python API: load, check, build, emit, write and render a .proc scene.

The command line calls exactly these functions, so a script or a notebook can do everything
``procc`` does::

    import procc
    scene = procc.build("examples/primitives.proc", seed=3)
    procc.write(scene, "out/primitives.pov")
    procc.render(scene, "out/primitives.png", size=(320, 240))
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import tempfile
from pathlib import Path
from typing import Any, Iterator

from procc.compiler import ir
from procc.compiler.check import check_module
from procc.compiler.evaluate import Evaluator, Options, evaluate
from procc.compiler.scope import ModuleScope
from procc.dsl.imports import Program, load_program, read_source
from procc.errors import (BackendError, ProcError, ProcErrors, SourceSpan, collect_warnings,
                          sort_key)

MESH_FORMATS = ("stl", "obj", "3mf", "glb", "gltf", "ply")
FORMATS = ("pov", "png", "scad", "svg") + MESH_FORMATS


def load(path: str, *, text: str | None = None, search: list[str] | None = None) -> Program:
    """Parse a .proc file and everything it imports.  Raises ProcError on bad input."""
    if text is None:
        try:
            text = read_source(path)
        except FileNotFoundError:
            raise ProcError(f"no such file: {path}") from None
        except IsADirectoryError:
            raise ProcError(f"{path} is a folder, not a .proc file") from None
        except OSError as err:
            raise ProcError(f"cannot read {path}: {err.strerror or err}") from None
    return load_program(path, text, search)


def _program(source: str | Program, options: Options) -> Program:
    return source if isinstance(source, Program) else load(source, search=options.search)


def _options(options: Options | None, kw: dict[str, Any]) -> Options:
    opts = options or Options()
    for k, v in kw.items():
        if not hasattr(opts, k):
            raise TypeError(f"unknown option {k!r}")
        setattr(opts, k, v)
    return opts


def check(source: str | Program, options: Options | None = None, **kw: Any) -> Program:
    """Parse and check; raise ProcErrors listing every problem found.  Returns the program."""
    opts = _options(options, kw)
    prog = _program(source, opts)
    scopes: dict[str, ModuleScope] = {}
    errors: list[ProcError] = []
    for path in prog.modules:
        scope = ModuleScope(prog, path, scopes, opts.seed)
        scopes[path] = scope
        errors += check_module(scope)
    if errors:
        raise ProcErrors(errors)
    return prog


def build(source: str | Program, options: Options | None = None, **kw: Any) -> ir.Scene:
    """Check and evaluate a scene into the IR (geometry, materials, camera …)."""
    opts = _options(options, kw)
    with collect_warnings() as found:
        prog = check(source, opts)
        scene = evaluate(prog, opts)
    return dataclasses.replace(scene, warnings=tuple(sorted(found, key=sort_key)))


def evaluator(source: str | Program, options: Options | None = None, **kw: Any) -> Evaluator:
    """An evaluator that has built the scene, for tools that need the per-object extras."""
    opts = _options(options, kw)
    prog = check(source, opts)
    from procc.compiler import generators  # noqa: F401  (registers builders)
    ev = Evaluator(prog, opts)
    ev.scene = ev.run()  # type: ignore[attr-defined]
    return ev


def emit(scene: ir.Scene, fmt: str, **kw: Any) -> bytes:
    """The bytes of ``scene`` in format ``fmt`` (pov, scad, svg, stl, obj, 3mf, glb, gltf, ply)."""
    fmt = fmt.lower().lstrip(".")
    if fmt == "pov":
        from procc.backends.pov import emit_pov
        return emit_pov(scene).encode("utf-8")
    if fmt == "scad":
        from procc.backends.scad import emit_scad
        return emit_scad(scene, mode=kw.get("scad_mode", "auto")).encode("utf-8")
    if fmt == "svg":
        from procc.backends.svg import emit_svg
        return emit_svg(scene).encode("utf-8")
    if fmt in MESH_FORMATS:
        from procc.backends.mesh import export_mesh
        return export_mesh(scene, fmt)
    raise BackendError(f"unknown output format '.{fmt}'",
                       hint=f"use one of: {', '.join('.' + f for f in FORMATS)}")


@contextlib.contextmanager
def atomic_path(path: str) -> Iterator[str]:
    """A temporary path in the same folder, renamed to ``path`` only if the block succeeds."""
    folder = os.path.dirname(os.path.abspath(path))
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as err:
        raise BackendError(f"cannot create the folder {folder}: {err.strerror}") from None
    stem, ext = os.path.splitext(os.path.basename(path))
    fd, tmp = tempfile.mkstemp(prefix=f".{stem}.", suffix=f".tmp{ext}", dir=folder)
    os.close(fd)
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(tmp, 0o666 & ~mask)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_bytes(path: str, data: bytes) -> None:
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)


def write_assets(scene: ir.Scene, folder: str) -> list[str]:
    out = []
    for name, data in scene.assets.items():
        p = os.path.join(folder, name)
        write_bytes(p, data)
        out.append(p)
    return out


def write(scene: ir.Scene, out: str, **kw: Any) -> list[str]:
    """Write ``scene`` to ``out`` (format from the extension) plus its assets; atomic."""
    fmt = Path(out).suffix.lower().lstrip(".")
    if fmt == "png":
        render(scene, out, **kw)
        return [out]
    data = emit(scene, fmt, **kw)
    written = write_assets(scene, os.path.dirname(os.path.abspath(out))) if fmt == "pov" else []
    write_bytes(out, data)
    return [out, *written]


def render(scene: ir.Scene, png: str, *, renderer: str = "povray", size: tuple[int, int] | None
           = None, quality: int | None = None, pov_path: str | None = None, quiet: bool = False,
           **kw: Any) -> None:
    """Render a still with POV-Ray (default) or OpenSCAD; never leaves a partial PNG."""
    import sys
    R = sys.modules["procc.render"]
    width, height = size or scene.size
    folder = os.path.dirname(os.path.abspath(png))
    if renderer not in ("povray", "openscad"):
        raise BackendError(f"unknown renderer '{renderer}'", hint="use povray or openscad")
    if pov_path is not None and renderer == "povray":
        write_assets(scene, folder)       # they belong to the written .pov: keep them
        R.render_pov(pov_path, png, size=(width, height), quality=quality or scene.quality,
                     antialias=scene.antialias, quiet=quiet)
        return
    # A still alone: textures and densities are needed beside the temporary scene (POV-Ray
    # reads files from its own folder only) and are removed again unless they were there.
    fresh = [n for n in scene.assets if not os.path.exists(os.path.join(folder, n))]
    if renderer == "povray":
        write_assets(scene, folder)
    try:
        _render_temp(scene, png, renderer, folder, (width, height), quality, quiet, R, kw)
    finally:
        for name in fresh:
            with contextlib.suppress(OSError):
                os.unlink(os.path.join(folder, name))


def _render_temp(scene: ir.Scene, png: str, renderer: str, folder: str, size: tuple[int, int],
                 quality: int | None, quiet: bool, R: Any, kw: dict[str, Any]) -> None:
    width, height = size
    ext = ".pov" if renderer == "povray" else ".scad"
    fd, tmp = tempfile.mkstemp(prefix=f".{Path(png).stem}.", suffix=ext, dir=folder)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(emit(scene, ext[1:], **kw))
        if renderer == "povray":
            R.render_pov(tmp, png, size=(width, height), quality=quality or scene.quality,
                         antialias=scene.antialias, quiet=quiet)
        else:
            R.render_scad(tmp, png, size=(width, height), camera=scene.camera, quiet=quiet)
    finally:
        with contextlib.suppress(OSError):
            os.unlink(tmp)


__all__ = ["load", "check", "build", "emit", "write", "render", "Options", "ProcError",
           "ProcErrors", "SourceSpan", "evaluator"]
