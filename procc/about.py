"""``procc --version``: the versions of procc, Python, the libraries and the renderers found."""

from __future__ import annotations

import platform
import re
import subprocess
from importlib import metadata

LIBRARIES = ("lark", "numpy", "scipy", "manifold3d", "pillow")
POVRAY_VERSION = r"POV-Ray,? (?:[Vv]ersion )?(\d[\w.+-]*)"     # "POV-Ray 3.7.0.10.unofficial"
OPENSCAD_VERSION = r"OpenSCAD version (\S+)"                   # "OpenSCAD version 2021.01"


def library_version(name: str) -> str:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "not installed"


def tool_version(exe: str | None, pattern: str) -> str:
    """The first match of ``pattern`` in ``exe --version`` (stdout or stderr: OpenSCAD prints
    it on stderr), or why there is none."""
    if exe is None:
        return "not found"
    try:
        run = subprocess.run([exe, "--version"], capture_output=True, text=True, timeout=20,
                             errors="replace")
    except (OSError, subprocess.TimeoutExpired) as err:
        return f"found at {exe}, but '--version' failed ({type(err).__name__})"
    m = re.search(pattern, run.stdout + "\n" + run.stderr)
    return f"{m.group(1)} ({exe})" if m else f"found at {exe}, version unknown"


def version_report() -> str:
    """One line for procc, then one per dependency and renderer."""
    from procc import __version__
    from procc.renderers import find_openscad, find_povray
    width = max(len(n) for n in (*LIBRARIES, "POV-Ray", "OpenSCAD"))
    lines = [f"procc {__version__} (Python {platform.python_version()})"]
    lines += [f"  {n:<{width}}  {library_version(n)}" for n in LIBRARIES]
    pov = tool_version(find_povray(), POVRAY_VERSION)
    scad = tool_version(find_openscad(), OPENSCAD_VERSION)
    lines += [f"  {'POV-Ray':<{width}}  {pov}", f"  {'OpenSCAD':<{width}}  {scad}"]
    return "\n".join(lines)
