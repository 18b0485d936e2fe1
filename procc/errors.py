"""Errors for every stage: source spans, the ProcError family, the diagnostic formatter, and
the checks of the limits every stage keeps to (memory estimates, the time budget)."""

from __future__ import annotations

import contextlib
import math
import signal
import threading
import time
from contextvars import ContextVar
from dataclasses import dataclass
from typing import Any, Iterator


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
    plain arguments; generators use ``GenContext.budget``.  Also a check of the time budget
    (:func:`check_time`): work that estimates its memory is work that can take long."""
    check_time()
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


def out_of_time(seconds: float) -> "LimitExceeded":
    """The clean error for a run that passed its time budget (``--max-seconds``,
    ``Options.max_seconds``)."""
    return LimitExceeded(f"the run took longer than {seconds:g} s (--max-seconds)")


# ---- the time budget of a run -------------------------------------------------------------------
#
# ``--max-seconds`` and ``Options.max_seconds``: :func:`time_limit` sets the budget, in the main
# thread also as an alarm (SIGALRM) that interrupts Python code anywhere; :func:`check_time` is
# the cooperative check of long work (every progress update, every memory estimate, the
# meshing; manifold3d's booleans are cancelled through an ExecutionContext), the only check in
# other threads, where no alarm can be delivered.  Running out raises OutOfTime, which the API
# and the command line report as :func:`out_of_time`.


class OutOfTime(KeyboardInterrupt):
    """The time budget ran out.  A KeyboardInterrupt, as Ctrl-C is, so that no ``except
    Exception`` (nor a check-mode collector of errors) stops it and every temporary file is
    removed and every renderer stopped on the way out; the API turns it into the
    LimitExceeded of :func:`out_of_time`."""

    def __init__(self, seconds: float) -> None:
        super().__init__(seconds)
        self.seconds = seconds


@dataclass
class _Deadline:
    end: float              # time.monotonic() when the budget runs out
    seconds: float          # the budget, for the message
    over: bool = False      # raised (or disarmed): never raised again


_DEADLINE: ContextVar[_Deadline | None] = ContextVar("procc_deadline", default=None)
_stopping = [False]         # the main thread is stopping (a signal or the alarm was handled)


def claim_stop() -> bool:
    """True the first time: the caller handles the stop (a signal, the alarm); False when a
    stop is already under way, whose clean-up must not be interrupted by another."""
    if _stopping[0]:
        return False
    _stopping[0] = True
    return True


def reset_stop() -> None:
    """A new run of the main thread begins: no stop is under way."""
    _stopping[0] = False


def _is_main() -> bool:
    return threading.current_thread() is threading.main_thread()


def _arm(seconds: float) -> None:
    signal.setitimer(signal.ITIMER_REAL, max(seconds, 1e-6))


@contextlib.contextmanager
def time_limit(seconds: float | None) -> Iterator[None]:
    """Run the block under a budget of ``seconds`` (None: no budget of its own), after which
    :class:`OutOfTime` is raised.  In the main thread an alarm (SIGALRM) raises it wherever
    Python code runs; in any thread :func:`check_time` raises it where long work checks.
    Budgets nest: an inner one that would end later than the one around it changes nothing,
    and the outer alarm is set again when an inner one ends."""
    if seconds is None:
        yield
        return
    now = time.monotonic()
    outer = _DEADLINE.get()
    if outer is not None and not outer.over and outer.end <= now + seconds:
        yield                              # the budget around is the tighter one
        return
    dl = _Deadline(now + seconds, seconds)
    token = _DEADLINE.set(dl)
    alarm = _is_main() and hasattr(signal, "setitimer")
    old: Any = None
    before = 0.0                 # an alarm someone else had set, given back at the end
    if alarm:
        if outer is None:
            reset_stop()

        def ring(signum: int, frame: Any) -> None:
            if not dl.over and claim_stop():
                dl.over = True
                raise OutOfTime(dl.seconds)

        old = signal.signal(signal.SIGALRM, ring)
        before = signal.setitimer(signal.ITIMER_REAL, max(dl.end - time.monotonic(), 1e-6))[0]
    try:
        yield
    finally:
        _DEADLINE.reset(token)
        if alarm:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, old)
            if outer is not None and not outer.over:
                _arm(outer.end - time.monotonic())
            elif outer is None and before > 0:
                _arm(before - (time.monotonic() - now))


def check_time() -> None:
    """Raise :class:`OutOfTime` if the budget of the innermost :func:`time_limit` has run out
    (cheap: a clock read)."""
    dl = _DEADLINE.get()
    if dl is None or dl.over or time.monotonic() < dl.end:
        return
    if _is_main() and not claim_stop():
        return                             # a stop is being handled: let it finish
    dl.over = True
    raise OutOfTime(dl.seconds)


def time_left() -> float | None:
    """Seconds left of the innermost budget (0 when over), or None without a budget."""
    dl = _DEADLINE.get()
    if dl is None or dl.over:
        return None
    return max(dl.end - time.monotonic(), 0.0)


def disarm() -> None:
    """The outputs are about to be installed: the innermost budget can no longer stop the run
    (its alarm is cancelled), so a run never reports running out of time after its files were
    written."""
    dl = _DEADLINE.get()
    if dl is None:
        return
    dl.over = True
    if _is_main() and hasattr(signal, "setitimer"):
        signal.setitimer(signal.ITIMER_REAL, 0)
