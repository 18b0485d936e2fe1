"""Settings: the options of a run and the one factory of its random streams.

The command line and the API make an :class:`Options` without importing the evaluator; every
random choice of a run draws from a stream named here by :func:`derive_rng` (the seed and
structural names, never a file's path, line or column).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from procc.limits import LIMIT


@dataclass
class Options:
    """Everything besides the source that changes the output."""

    seed: int = 0
    defines: dict[str, Any] = field(default_factory=dict)
    search: list[str] = field(default_factory=list)
    # the limits (procc/limits.py is the table: defaults, what each counts, its flag)
    max_modules: int = LIMIT["modules"]
    max_repeat: int = LIMIT["repeat"]
    max_particles: int = LIMIT["particles"]
    max_steps: int = LIMIT["steps"]
    max_work: int = LIMIT["work"]
    max_cells: int = LIMIT["cells"]
    max_triangles: int = LIMIT["triangles"]
    max_image: int = LIMIT["image"]
    max_nesting: int = LIMIT["nesting"]
    max_source: int = LIMIT["source"]
    max_imports: int = LIMIT["imports"]
    max_memory: int = LIMIT["memory"]              # MiB
    max_seconds: float | None = None               # wall-clock budget of a run (None: none)
    sandbox: bool = False                          # untrusted input: files confined, see docs
    # raw POV-Ray SDL (`render pov`) may use file I/O (#fopen, #read, #write) and #include any
    # file (--allow-pov-io); refused together with sandbox
    allow_pov_io: bool = False
    size: tuple[int, int] | None = None
    quality: int | None = None
    progress: bool = False
    # check mode: evaluate and validate everything, run no generator kernel, collect errors
    check_only: bool = False
    # animation: the frame to build (the names `frame` and `time`), and the command line's
    # overrides of the scene's `frames` and `fps`
    frame: int = 0
    frames: int | None = None
    fps: float | None = None
    # what the frames of one animation run share (simulation state): procc/animation.py
    session: dict[str, Any] | None = field(default=None, compare=False, repr=False)



def derive_rng(seed: int, *names: str) -> np.random.Generator:
    """A generator from the file seed and structural names (never a file's path, line or
    column): adding an unrelated object never changes another object's random stream."""
    h = hashlib.sha256(("\x1f".join([str(seed), *names])).encode()).digest()
    return np.random.default_rng(int.from_bytes(h[:16], "little"))


class LazyRng:
    """A ``derive_rng`` stream made on its first draw: most statements never draw, and making
    a generator costs far more than naming one."""

    __slots__ = ("_key", "_rng")

    def __init__(self, seed: int, *names: str) -> None:
        self._key = (seed, names)
        self._rng: np.random.Generator | None = None

    def __getattr__(self, attr: str) -> Any:
        if self._rng is None:
            self._rng = derive_rng(self._key[0], *self._key[1])
        return getattr(self._rng, attr)


def lazy_rng(seed: int, *names: str) -> np.random.Generator:
    """``derive_rng(seed, *names)``, made only when something draws from it."""
    return LazyRng(seed, *names)  # type: ignore[return-value]


def decl_rng(seed: int, qualified: str, member: int | None = None) -> np.random.Generator:
    """The stream of a declaration, named by its qualified name (``tree``, ``plants.bush``);
    ``member`` is its ``seed N`` property, which picks another member of the family."""
    return derive_rng(seed, qualified) if member is None else \
        derive_rng(seed, qualified, str(member))
