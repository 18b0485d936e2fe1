"""Settings: the table of every limit that protects a run against runaway input.

One place for each limit: its name (the command line's ``--max-NAME``), its default, what it
counts and where it bites.  ``Options`` holds the values in force; the CLI, the docs' limits
table (checked by a test) and the error hints are all made from this table.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Limit:
    """One limit: ``--max-NAME N`` raises it (or lowers it) to ``N``."""

    name: str
    default: int
    counts: str
    ceiling: int | None = None     # a hard ceiling past which the tool itself would fail

    @property
    def flag(self) -> str:
        return f"--max-{self.name.replace('_', '-')}"

    @property
    def field(self) -> str:
        return f"max_{self.name}"

    def hint(self) -> str:
        return f"raise it with {self.flag} N"


LIMITS: tuple[Limit, ...] = (
    Limit("modules", 20_000_000, "modules in one L-system word"),
    Limit("repeat", 1_000_000, "`repeat` iterations, nested loops multiplied"),
    Limit("particles", 5_000_000, "particles of one system (also cloth vertices and plants)"),
    Limit("steps", 10_000_000, "time steps of one simulation (duration / dt, sub-steps included)"),
    Limit("work", 20_000_000_000, "escape-time work of one image: pixels × iterations"),
    Limit("cells", 1 << 24, "cells of one cloud's density grid"),
    Limit("triangles", 20_000_000, "triangles of one meshed solid (CSG, OpenSCAD and mesh output)"),
    Limit("image", 16384, "width or height of a rendered still, in pixels"),
    Limit("nesting", 256, "bracket and block nesting in one file", ceiling=2000),
    Limit("source", 64, "size of one .proc file, in MiB", ceiling=2047),
    Limit("imports", 10, "depth of nested imports", ceiling=100),
    Limit("memory", 4096, "memory one generator or backend may allocate, in MiB"),
)

BY_NAME: dict[str, Limit] = {lim.name: lim for lim in LIMITS}
LIMIT: dict[str, int] = {lim.name: lim.default for lim in LIMITS}   # name -> default


def markdown_table() -> str:
    """The limits table of docs/language.md, made from :data:`LIMITS`."""
    rows = ["| limit | default | how to change it |", "|---|---|---|"]
    for lim in LIMITS:
        rows.append(f"| {lim.counts} | {_spaced(lim.default)} | `{lim.flag} N` |")
    return "\n".join(rows)


def _spaced(n: int) -> str:
    return f"{n:,}".replace(",", " ")
