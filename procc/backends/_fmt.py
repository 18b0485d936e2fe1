"""The one deterministic number formatter every backend writes numbers with."""

from __future__ import annotations

import math
import re
from typing import Iterable

import numpy as np

_IDENT_BAD = re.compile(r"[^A-Za-z0-9_]")

# The largest magnitude a backend writes: far past any scene (POV-Ray already treats bounds
# past 2e10 as infinite), and small enough that the squares and cubes the backends form
# (extents, lengths, determinants) stay finite.
MAX_COORD = 1e30


def check_finite(a: np.ndarray | float, what: str = "coordinates") -> None:
    """Raise ValueError unless every number of ``a`` is finite and within ±``MAX_COORD``."""
    arr = np.asarray(a, dtype=float)
    if arr.size == 0:
        return
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"non-finite {what} (NaN or infinity)")
    big = float(np.abs(arr).max())
    if big > MAX_COORD:
        raise ValueError(f"{what} as large as {big:.3g} (the limit is ±{MAX_COORD:g})")


def num(x: float, digits: int = 10) -> str:
    """Format a float with up to ``digits`` significant digits; no ``-0``, no exponent surprises."""
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"cannot write a non-finite number ({x})")
    if abs(x) > MAX_COORD:
        raise ValueError(f"a number as large as {x:.3g} (the limit is ±{MAX_COORD:g})")
    if x == 0.0:
        return "0"
    s = f"{x:.{digits}g}"
    if "e" in s:
        mant, exp = s.split("e")
        s = f"{mant}e{int(exp)}"
    return s


def vec(v: Iterable[float], digits: int = 10, brackets: str = "<>") -> str:
    """Format a vector as ``<a, b, c>`` (POV-Ray) or with other brackets (``[]`` for OpenSCAD)."""
    return brackets[0] + ", ".join(num(c, digits) for c in v) + brackets[1]


_CHUNK_ROWS = 1 << 16     # rows formatted at once: bounds the temporary string arrays


def array_rows(a: np.ndarray, digits: int = 8, brackets: str = "<>", per_line: int = 4) -> str:
    """Format an (N, k) array as comma-separated vectors, a few per line: every number as
    ``%.{digits}g`` (no ``-0``), by one C-level ``%`` per chunk of rows (a chunk's template
    holds one ``%`` field per number), so the temporary strings stay small."""
    a = np.asarray(a, dtype=float)
    check_finite(a)
    return _rows(np.where(a == 0, 0.0, a), f"%.{digits}g", brackets, per_line)


def int_rows(a: np.ndarray, brackets: str = "<>", per_line: int = 6) -> str:
    """Format an (N, k) integer array as vectors."""
    return _rows(np.asarray(a, dtype=np.int64), "%d", brackets, per_line)


def _rows(a: np.ndarray, field: str, brackets: str, per_line: int) -> str:
    a = a[:, None] if a.ndim == 1 else a
    item = brackets[0] + ",".join([field] * a.shape[1]) + brackets[1]
    line = ",".join([item] * per_line)
    step = max(per_line, _CHUNK_ROWS - _CHUNK_ROWS % per_line)   # whole lines per chunk
    chunks: list[str] = []
    for start in range(0, len(a), step):
        part = a[start:start + step]
        full, rest = divmod(len(part), per_line)
        lines = [line] * full + ([",".join([item] * rest)] if rest else [])
        chunks.append(",\n".join(lines) % tuple(part.ravel().tolist()))
    return ",\n".join(chunks)


def ident(name: str, prefix: str = "P_") -> str:
    """Sanitise a source name into an identifier valid in POV-Ray SDL and OpenSCAD."""
    clean = _IDENT_BAD.sub("_", name)
    return prefix + clean


def unique_idents(names: Iterable[str], prefix: str, taken: set[str]) -> dict[str, str]:
    """Sanitise source names into distinct identifiers: ``nsx.tree`` and ``nsx_tree`` both
    sanitise to ``P_nsx_tree``, so the later one (in ``names`` order) becomes ``P_nsx_tree_2``
    (``_3`` … while taken).  ``taken`` gains every identifier chosen."""
    out: dict[str, str] = {}
    for name in names:
        base = ident(name, prefix)
        cand, k = base, 2
        while cand in taken:
            cand, k = f"{base}_{k}", k + 1
        taken.add(cand)
        out[name] = cand
    return out


def header_text(text: str | None) -> str:
    """``text`` (a scene's path) fit for a file header: one line of printable ASCII, every
    other character written as its Python escape (``é`` as ``\\xe9``, a line break as
    ``\\n``), so a file name can neither break an ASCII format nor add lines to a header;
    ``-`` for none."""
    if not text:
        return "-"
    return "".join(c if " " <= c <= "~" else c.encode("unicode_escape").decode("ascii")
                   for c in text)
