"""Writing files: the atomic-write helpers every output goes through.

A file is written to a temporary file in its own folder and renamed over the target only when
the writing succeeded, so a failed or interrupted run never leaves a half-written file;
:class:`Staging` does the same for several outputs and their assets at once (all or none).
The rules, the same for every format:

- missing folders of the target are created;
- a replaced file keeps its permission bits; a new file gets ``0666 & ~umask``;
- a file-system failure (read-only folder, disk full, the target is a folder) is a user error,
  ``cannot write PATH: reason``, not an internal one.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import stat
import tempfile
import threading
from dataclasses import dataclass
from typing import Iterator

from procc.errors import BackendError


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def cannot_write(path: str, err: OSError) -> BackendError:
    """The user-facing error for a failed write of ``path``."""
    reason = err.strerror or str(err)
    if isinstance(err, IsADirectoryError) or os.path.isdir(path):
        reason = "it is a folder"
    return BackendError(f"cannot write {path}: {reason}")


@contextlib.contextmanager
def atomic_path(path: str) -> Iterator[str]:
    """A temporary path beside ``path``; renamed to ``path`` only if the block succeeds."""
    target = os.path.abspath(path)
    if os.path.isdir(target):
        raise BackendError(f"cannot write {path}: it is a folder")
    folder = os.path.dirname(target)
    try:
        os.makedirs(folder, exist_ok=True)
        stem, ext = os.path.splitext(os.path.basename(target))
        fd, tmp = tempfile.mkstemp(prefix=f".{stem}.", suffix=f".tmp{ext}", dir=folder)
        os.close(fd)
    except OSError as err:
        raise cannot_write(path, err) from None
    try:
        yield tmp
        try:
            mode = stat.S_IMODE(os.stat(target).st_mode)
        except OSError:
            mode = 0o666 & ~_umask()
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except OSError as err:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise cannot_write(path, err) from None
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_bytes(path: str, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)


# ---------------------------------------------------------------------------------------------
# Several outputs as one transaction.


_DEFERRED = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGALRM", "SIGHUP")
                  if hasattr(signal, n))


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """Hold back interrupts (delivered when the block ends), so that a Ctrl-C cannot land
    between two renames of one commit."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _DEFERRED)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@dataclass
class _Staged:
    target: str          # absolute final path
    shown: str           # the path as the user gave it, for messages
    tmp: str             # where it is written until the commit
    keep: bool           # installed on commit (False: scratch, removed with the staging)


_PRIVATE = re.compile(r"^\.procc-(\d+)-\w+$")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:          # alive, but another user's
        return True
    return True


def sweep_stale(folder: str) -> list[str]:
    """Remove the private staging folders in ``folder`` that a killed run left behind (a
    SIGKILL leaves no chance to clean up): those named by a process that is gone.  Returns
    what was removed."""
    removed = []
    try:
        names = os.listdir(folder)
    except OSError:
        return removed
    for name in names:
        m = _PRIVATE.match(name)
        if m and int(m.group(1)) != os.getpid() and not _alive(int(m.group(1))):
            path = os.path.join(folder, name)
            shutil.rmtree(path, ignore_errors=True)
            removed.append(path)
    return removed


class Staging:
    """Outputs written together: every one is installed, or none is.

    ``path(target)`` gives the temporary path to write ``target`` to: ``NAME`` inside a
    private folder ``.procc-<pid>-<random>/`` of the target's folder, so the files of one folder keep
    their final names side by side while the run works on them (POV-Ray reads a scene's image
    maps and density files from the scene's folder).  ``commit()`` gives the files their modes,
    then renames them into place in the order they were staged (stage a file's assets before
    the file): a crash between two renames leaves complete new files beside complete old ones,
    never a partial file.  Leaving the block without a commit (an error, Ctrl-C, SIGTERM)
    removes every temporary file and folder, and the folders made for the outputs if they are
    still empty.  A commit holds interrupts back until its last rename."""

    def __init__(self) -> None:
        self._files: dict[str, _Staged] = {}
        self._private: dict[str, str] = {}      # target folder -> its private folder
        self._made: list[str] = []              # folders created for targets, outermost first
        self._done = False

    def __enter__(self) -> "Staging":
        return self

    def __exit__(self, kind: object, *exc: object) -> None:
        self.discard()

    def path(self, target: str, *, scratch: bool = False) -> str:
        """The temporary path for ``target`` (the same one if it was staged before).  A
        ``scratch`` file is needed only while the run works (a renderer's input) and is
        never installed, unless it is also staged as an output."""
        full = os.path.abspath(target)
        got = self._files.get(full)
        if got is not None:
            if not scratch and not got.keep:          # promoted from scratch to output:
                del self._files[full]                 # installed in the order asked for
                got.keep = True
                self._files[full] = got
            return got.tmp
        if os.path.isdir(full):
            raise BackendError(f"cannot write {target}: it is a folder")
        folder = os.path.dirname(full)
        try:
            private = self._private.get(folder) or self._make_private(folder)
        except OSError as err:
            raise cannot_write(target, err) from None
        tmp = os.path.join(private, os.path.basename(full))
        self._files[full] = _Staged(full, target, tmp, not scratch)
        return tmp

    def temporary(self, target: str) -> str | None:
        """The temporary path of an already staged ``target``, or None."""
        got = self._files.get(os.path.abspath(target))
        return None if got is None else got.tmp

    def _make_private(self, folder: str) -> str:
        missing = []
        probe = folder
        while not os.path.isdir(probe) and os.path.dirname(probe) != probe:
            missing.append(probe)
            probe = os.path.dirname(probe)
        os.makedirs(folder, exist_ok=True)
        self._made += [m for m in reversed(missing) if m not in self._made]
        sweep_stale(folder)
        with _signals_deferred():     # made and remembered together: a Ctrl-C cannot leak it
            private = tempfile.mkdtemp(prefix=f".procc-{os.getpid()}-", dir=folder)
            self._private[folder] = private
        return private

    def commit(self) -> None:
        """Install every staged output (see the class); ``cannot write PATH: reason`` if one
        cannot be installed, the rest then removed."""
        keep = [s for s in self._files.values() if s.keep]
        for s in keep:
            self._set_mode(s)
        with _signals_deferred():
            for s in keep:
                try:
                    os.replace(s.tmp, s.target)
                except OSError as err:
                    self.discard()
                    raise cannot_write(s.shown, err) from None
            self._done = True
            self.discard()

    def _set_mode(self, s: _Staged) -> None:
        try:
            mode = stat.S_IMODE(os.stat(s.target).st_mode)
        except OSError:
            mode = 0o666 & ~_umask()
        try:
            os.chmod(s.tmp, mode)
        except FileNotFoundError:
            raise BackendError(f"internal: {s.shown} was staged but never written") from None
        except OSError as err:
            raise cannot_write(s.shown, err) from None

    def discard(self) -> None:
        """Remove every temporary file and folder (and, unless committed, the folders made
        for the outputs that are still empty)."""
        with _signals_deferred():     # a second Ctrl-C cannot stop the clean-up half way
            for private in self._private.values():
                shutil.rmtree(private, ignore_errors=True)
            self._private.clear()
            self._files.clear()
            if not self._done:
                for folder in reversed(self._made):
                    with contextlib.suppress(OSError):
                        os.rmdir(folder)
            self._made.clear()


def put(path: str, data: bytes) -> None:
    """Write ``data`` to ``path`` (a temporary path from :class:`Staging` or ``atomic_path``)."""
    with open(path, "wb") as f:
        f.write(data)
