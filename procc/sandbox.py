"""Settings: the ``--sandbox`` policy for untrusted scenes, in one place.

A sandboxed scene reads files only inside its *root* (the main file's folder; the current folder
for a scene given as text) and the stdlib: ``import``, ``image()``, ``mesh()`` and a material's
``image``.  Devices, FIFOs, sockets and anything under ``/proc``, ``/sys`` or ``/dev`` are never
read.  A refused path gets the same message whether it exists or not, and a path outside the
root is refused before anything touches it, so a scene cannot probe the file system.  Error
excerpts (the source line under a message) come only from procc sources (see
:func:`may_show`), sandbox or not: an error in ``/etc/passwd`` never prints its first line.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import stat
from contextvars import ContextVar
from importlib import resources
from typing import TYPE_CHECKING, Iterator

from procc.errors import EvalError, ProcError, ProcImportError, SourceSpan

if TYPE_CHECKING:
    from procc.settings import Options

DEFAULT_SECONDS = 60.0          # the time budget of a sandboxed run without --max-seconds
SYSTEM = ("/proc", "/sys", "/dev")

_ROOT: ContextVar[str | None] = ContextVar("procc_sandbox_root", default=None)


def effective(options: Options) -> Options:
    """The options a run really uses: under ``sandbox`` the time limit is always on
    (:data:`DEFAULT_SECONDS` unless ``max_seconds`` is given); the memory limit always is."""
    if options.sandbox and options.max_seconds is None:
        return dataclasses.replace(options, max_seconds=DEFAULT_SECONDS)
    return options


def root_of(main: str) -> str:
    """The folder a sandboxed scene may read: its main file's folder, or the current folder
    for a scene given as text (``<string>``)."""
    if main.startswith("<"):
        return os.path.realpath(os.getcwd())
    return os.path.dirname(os.path.realpath(main))


@contextlib.contextmanager
def confined(root: str | None) -> Iterator[None]:
    """Within the block, :func:`active` is ``root`` (None: no sandbox)."""
    token = _ROOT.set(root)
    try:
        yield
    finally:
        _ROOT.reset(token)


def active() -> str | None:
    """The root of the sandboxed evaluation in progress, or None when there is none."""
    return _ROOT.get()


def _stdlib_folder() -> str | None:
    try:
        return os.path.realpath(str(resources.files("procc.stdlib")))
    except (TypeError, ValueError, OSError):     # not a plain folder (a zip): nothing to read
        return None


def _within(path: str, folder: str) -> bool:
    return path == folder or path.startswith(folder.rstrip(os.sep) + os.sep)


def _system(path: str) -> bool:
    return any(_within(path, s) for s in SYSTEM)


def refusal(path: str, root: str) -> str | None:
    """Why a sandboxed scene may not read ``path`` (absolute, or relative to the current
    folder), or None when it may.

    The lexical path (``..`` folded, no file system access) must lie inside ``root`` or the
    stdlib, and so must the real path (symlinks resolved).  The reason never depends on
    whether the file exists; only a file that does exist inside the root can be refused for
    what it is (a device, FIFO or socket)."""
    folders = [os.path.normpath(os.path.abspath(root)), os.path.realpath(root)]
    lib = _stdlib_folder()
    if lib is not None:
        folders.append(lib)
    lexical = os.path.normpath(os.path.abspath(path))
    if _system(lexical) or not any(_within(lexical, f) for f in folders):
        return "outside"
    real = os.path.realpath(lexical)
    if _system(real) or not any(_within(real, f) for f in folders[1:]):
        return "outside"
    try:
        mode = os.stat(real).st_mode
    except OSError:
        return None                    # missing inside the root: the caller says so
    return None if stat.S_ISREG(mode) or stat.S_ISDIR(mode) else "special"


def allowed(path: str, root: str) -> bool:
    """Whether a sandboxed scene whose root is ``root`` may read ``path`` (see
    :func:`refusal`)."""
    return refusal(path, root) is None


def check(path: str, root: str | None, span: SourceSpan | None, what: str,
          written: str | None = None) -> None:
    """Raise if a scene sandboxed in ``root`` may not read ``path`` (``root`` None: no
    sandbox, nothing to check).  ``what`` names the reader (``import`` raises
    ProcImportError, anything else EvalError); ``written`` is the name as the scene spells
    it, for the message."""
    if root is None:
        return
    why = refusal(path, root)
    if why is None:
        return
    name = path if written is None else written
    message = (f"'{name}' is outside the scene's folder (--sandbox)" if why == "outside" else
               f"'{name}' is not a regular file (--sandbox)")
    hint = ("a sandboxed scene reads files only in its own folder (and below) and the stdlib"
            if why == "outside" else None)
    raise (ProcImportError if what == "import" else EvalError)(message, span, hint=hint)


def may_show(path: str, sandbox: bool, root: str | None = None) -> bool:
    """Whether an error excerpt may show lines of ``path``.

    Texts held in memory (``<string>``, ``<-D NAME>``, ``<eval>``, the stdlib) always may;
    a file only when it is named ``.proc``; in sandbox mode also only inside ``root`` (the
    current folder when None)."""
    if path.startswith("<"):
        return True
    if not path.endswith(".proc"):
        return False
    if not sandbox:
        return True
    return allowed(path, root if root is not None else os.getcwd())


def excerpt_sources(err: ProcError, sandbox: bool = False, root: str | None = None
                    ) -> dict[str, str]:
    """The texts of the files ``err`` (or each of its errors) points into that
    :func:`may_show` allows, for the caret display of ``procc.errors.format_error``."""
    from procc.dsl.imports import STDLIB_PREFIX, read_source
    out: dict[str, str] = {}
    for e in getattr(err, "errors", [err]):
        path = e.span.path if e.span is not None else None
        if path is None or path in out or not may_show(path, sandbox, root):
            continue
        if path.startswith(STDLIB_PREFIX):
            with contextlib.suppress(AssertionError, OSError):
                out[path] = read_source(path)
            continue
        if path.startswith("<") or not _regular(path):
            continue
        with contextlib.suppress(OSError), open(path, "rb") as f:
            # not UTF-8: the line is shown with the bad bytes marked
            out[path] = f.read().decode("utf-8", errors="replace")
    return out


def _regular(path: str) -> bool:
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except OSError:
        return False
