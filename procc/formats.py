"""The output formats: one table, ``{extension: Format}``, that the API's ``emit`` and ``write``,
the command line's help and its checks all read.  Each format's writer imports its backend only
when it is used (the mesh backend loads manifold3d)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from procc.compiler import ir


def _pov(scene: ir.Scene, **kw: Any) -> bytes:
    from procc.backends.pov import emit_pov
    return emit_pov(scene).encode("utf-8")


def _pov_assets(scene: ir.Scene) -> dict[str, bytes]:
    from procc.backends.pov import pov_assets
    return pov_assets(scene)


def _scad(scene: ir.Scene, **kw: Any) -> bytes:
    from procc.backends.scad import emit_scad
    return emit_scad(scene, mode=kw.get("scad_mode", "auto")).encode("utf-8")


def _svg(scene: ir.Scene, **kw: Any) -> bytes:
    from procc.backends.svg import emit_svg
    return emit_svg(scene).encode("utf-8")


def _mesh(fmt: str) -> Callable[..., bytes]:
    def emit(scene: ir.Scene, **kw: Any) -> bytes:
        from procc.backends.mesh import export_mesh
        return export_mesh(scene, fmt)
    return emit


@dataclass(frozen=True)
class Format:
    """One output format: ``emit(scene, **options)`` gives its bytes (None for a rendered
    still, which a renderer writes); ``assets(scene)`` the files the output refers to
    (image maps, density files) by name, written beside it."""

    ext: str
    what: str
    emit: Callable[..., bytes] | None
    mesh: bool = False
    assets: Callable[[ir.Scene], dict[str, bytes]] | None = None


FORMATS: dict[str, Format] = {f.ext: f for f in (
    Format("pov", "POV-Ray scene", _pov, assets=_pov_assets),
    Format("png", "rendered still (POV-Ray, or OpenSCAD with --renderer openscad)", None),
    Format("scad", "OpenSCAD model", _scad),
    Format("svg", "2D drawing of an L-system or IFS", _svg),
    Format("stl", "binary STL mesh", _mesh("stl"), mesh=True),
    Format("obj", "Wavefront OBJ mesh", _mesh("obj"), mesh=True),
    Format("3mf", "3MF mesh", _mesh("3mf"), mesh=True),
    Format("glb", "binary glTF 2.0", _mesh("glb"), mesh=True),
    Format("gltf", "glTF 2.0 (JSON, buffer embedded)", _mesh("gltf"), mesh=True),
    Format("ply", "binary PLY mesh", _mesh("ply"), mesh=True),
)}


def extension(path: str) -> str:
    """The lower-case extension of ``path`` without its dot (``x.PoV`` -> ``pov``)."""
    import os
    return os.path.splitext(path)[1].lower().lstrip(".")


def listing(sep: str = " ") -> str:
    """``.pov .png .scad …`` (or joined by ``sep``) for help texts and hints."""
    return sep.join("." + ext for ext in FORMATS)
