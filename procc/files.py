"""Writing files: the one atomic-write helper every output goes through.

A file is written to a temporary file in its own folder and renamed over the target only when
the writing succeeded, so a failed or interrupted run never leaves a half-written file.  The
rules, the same for every format:

- missing folders of the target are created;
- a replaced file keeps its permission bits; a new file gets ``0666 & ~umask``;
- a file-system failure (read-only folder, disk full, the target is a folder) is a user error,
  ``cannot write PATH: reason``, not an internal one.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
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
