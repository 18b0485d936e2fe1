"""Errors for every stage: source spans, the ProcError family and the diagnostic formatter."""

from __future__ import annotations

import contextlib
import math
from contextvars import ContextVar
from dataclasses import dataclass
from typing import Iterator


@dataclass(frozen=True, slots=True)
class SourceSpan:
    """A 1-based, inclusive-start / exclusive-end region of one source file."""

    path: str
    line: int
    column: int
    end_line: int
    end_column: int

    @staticmethod
    def point(path: str, line: int, column: int, width: int = 1) -> "SourceSpan":
        """A span of ``width`` characters on one line."""
        return SourceSpan(path, line, column, line, column + max(width, 1))


class ProcError(Exception):
    """A user-facing error: printed as ``path:line:col: error: message`` with a caret span."""

    kind = "error"

    def __init__(self, message: str, span: SourceSpan | None = None, hint: str | None = None,
                 notes: tuple["ProcError", ...] = ()) -> None:
        super().__init__(message)
        self.message = message
        self.span = span
        self.hint = hint
        self.notes = notes

    def __str__(self) -> str:
        if self.span is None:
            return self.message
        s = self.span
        return f"{s.path}:{s.line}:{s.column}: {self.message}"

    def with_span(self, span: SourceSpan | None) -> "ProcError":
        """Attach a span if this error has none yet (kernel errors get their source here)."""
        if self.span is None and span is not None:
            self.span = span
        return self


class ProcSyntaxError(ProcError):
    """The text does not follow the grammar."""


class ProcImportError(ProcError):
    """An import cannot be found, is cyclic or too deep."""


class CheckError(ProcError):
    """A name, arity, type or range problem found before evaluation."""


class EvalError(ProcError):
    """A problem found while evaluating: a NaN, a failing kernel, a bad value."""


class LimitExceeded(EvalError):
    """A size limit that the user can raise was exceeded (modules, repeats, particles…)."""


class BackendError(ProcError):
    """The scene cannot be written in the requested format."""


class RenderError(ProcError):
    """POV-Ray or OpenSCAD failed, or is not installed."""


class ProcErrors(ProcError):
    """Several errors at once (the checker collects all of them)."""

    def __init__(self, errors: list[ProcError]) -> None:
        first = errors[0]
        super().__init__(first.message, first.span, first.hint)
        self.errors = errors

    def __str__(self) -> str:
        return "\n".join(str(e) for e in self.errors)


class ProcWarning(ProcError):
    """A result that may be wrong: printed as ``path:line:col: warning: ...`` (``-Werror``
    turns warnings into errors).  Not raised: handed to :func:`warn`."""

    kind = "warning"


_SINK: ContextVar[list[ProcWarning] | None] = ContextVar("procc_warnings", default=None)


def warn(message: str, span: SourceSpan | None = None, hint: str | None = None) -> None:
    """Report a warning to the innermost :func:`collect_warnings` block (the same message at
    the same place is reported once).  Outside any block the warning is dropped: the API's
    ``build`` and ``diagnose`` always collect."""
    sink = _SINK.get()
    if sink is None:
        return
    w = ProcWarning(message, span, hint)
    if not any(o.message == message and o.span == span for o in sink):
        sink.append(w)


@contextlib.contextmanager
def collect_warnings() -> Iterator[list[ProcWarning]]:
    """Collect the warnings raised inside the block into the list it yields."""
    found: list[ProcWarning] = []
    token = _SINK.set(found)
    try:
        yield found
    finally:
        _SINK.reset(token)


def sort_key(err: ProcError) -> tuple[str, int, int]:
    """Diagnostics in file order: path, line, column (errors without a place first)."""
    s = err.span
    return ("", 0, 0) if s is None else (s.path, s.line, s.column)


def _source_line(text: str | None, line: int) -> str | None:
    if text is None:
        return None
    lines = text.splitlines()
    if 1 <= line <= len(lines):
        return lines[line - 1]
    return None


def format_one(err: ProcError, sources: dict[str, str]) -> str:
    """Format one error in gcc style with the source line and a caret underline of the span."""
    span = err.span
    kind = err.kind
    if span is None:
        out = [f"procc: {kind}: {err.message}"]
    else:
        out = [f"{span.path}:{span.line}:{span.column}: {kind}: {err.message}"]
        src = _source_line(sources.get(span.path), span.line)
        if src is not None:
            start = max(span.column - 80, 0) if len(src) > 200 else 0
            src = src[start:start + 160] if len(src) > 200 else src
            col = min(span.column - start, len(src) + 1)
            end = span.end_column - start if span.end_line == span.line else len(src) + 1
            width = max(1, min(end, len(src) + 1) - col)
            gutter = f"{span.line:>6} | "
            out.append(gutter + src)
            # the underline copies the line's tabs, so it stays aligned at any tab width
            pad = "".join("\t" if c == "\t" else " " for c in src[:col - 1])
            out.append(" " * (len(gutter) - 2) + "| " + pad + "^" * width)
    if err.hint:
        out.append(f"  hint: {err.hint}")
    return "\n".join(out)


def format_error(err: ProcError, sources: dict[str, str]) -> str:
    """Format an error (or every error of a ProcErrors) for the terminal."""
    errors = err.errors if isinstance(err, ProcErrors) else [err]
    return "\n".join(format_one(e, sources) for e in errors)


# ---- hints ------------------------------------------------------------------------------------


def did_you_mean(name: str, candidates: list[str]) -> str | None:
    """``did you mean 'X'?`` for the candidate closest to ``name``, or None if none is close."""
    import difflib
    close = difflib.get_close_matches(name, candidates, n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else None


MIB = 1 << 20


def check_memory(nbytes: float, what: str, limit_mib: int | None,
                 span: SourceSpan | None = None, lower: str | None = None) -> None:
    """Refuse, before allocating, work whose estimate ``nbytes`` passes ``limit_mib`` MiB (the
    ``--max-memory`` limit; None: no limit).  ``what`` names the object ("terrain 't'"),
    ``lower`` what to lower ("its resolution").  Backends and kernels' callers use this with
    plain arguments; generators use ``GenContext.budget``."""
    if limit_mib is None or nbytes <= limit_mib * MIB:
        return
    need = max(1, math.ceil(nbytes / MIB)) if math.isfinite(nbytes) else math.inf
    hint = (f"lower {lower}, or raise" if lower else "raise") + \
        " the limit with --max-memory N (in MiB)"
    shown = f"{need:,}" if math.isfinite(need) else "unbounded"
    raise LimitExceeded(f"{what} would need about {shown} MiB, more than the limit of "
                        f"{limit_mib:,} MiB", span, hint=hint)


def out_of_memory(what: str, limit_mib: int | None, span: SourceSpan | None = None,
                  lower: str | None = None) -> "LimitExceeded":
    """The clean error for a MemoryError caught while building or writing ``what``: the
    machine gave out below the ``--max-memory`` limit's estimate."""
    limit = f" (the --max-memory limit is {limit_mib:,} MiB)" if limit_mib else ""
    return LimitExceeded(f"{what} ran out of memory{limit}", span,
                         hint=f"lower {lower or 'its sizes'}, or lower --max-memory N so that "
                              f"such work is refused before it starts")
