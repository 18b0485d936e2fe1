"""Progress of long work (derivations, simulations, renders, whole stages).

Three modes, chosen once per run by :func:`set_enabled`:

- ``bar`` (stderr is a terminal): a one-line bar with the elapsed time and an ETA, redrawn at
  most ten times a second and wiped when the work ends;
- ``log`` (stderr is a file or a pipe): one line per stage when it ends, with its time
  (``procc: simulate fountain: done in 12.4 s``), and for work that runs longer than
  ``LOG_EVERY`` seconds a line that often with the share done and the time left, so a long
  render is never silent in a log.  Stages shorter than ``LOG_MIN`` seconds are not logged;
- ``off`` (``-q``): nothing.

The environment variable ``PROCC_PROGRESS`` (``bar``, ``log`` or ``off``) overrides the choice
made from the terminal; ``-q`` overrides both.

Every update is also a check of the run's time budget (``errors.check_time``): long work is
where a budget runs out, and in a thread other than the main one these checks are what stops
it.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from typing import Iterator, TextIO

from procc.errors import check_time

LOG_MIN = 0.5      # seconds: shorter stages are not logged
LOG_EVERY = 10.0   # seconds between the lines of a long stage in a log

_enabled: bool | None = None
_pieces = False         # inside a run of many pieces (frames): their stages log nothing


def set_enabled(flag: bool | None) -> None:
    """Force bars on (True) or everything off (False); None: bars on a terminal, log lines
    otherwise."""
    global _enabled
    _enabled = flag


def mode(stream: TextIO | None = None) -> str:
    """``bar``, ``log`` or ``off`` for ``stream`` (default stderr)."""
    if _enabled is not None:
        return "bar" if _enabled else "off"
    forced = os.environ.get("PROCC_PROGRESS", "")
    if forced in ("bar", "log", "off"):
        return forced
    stream = stream or sys.stderr
    return "bar" if getattr(stream, "isatty", lambda: False)() else "log"


def enabled(stream: TextIO | None = None) -> bool:
    """Whether bars are drawn on ``stream``."""
    return mode(stream) == "bar"


def _clock(seconds: float) -> str:
    """``4.2 s``, ``3 min 05 s``, ``1 h 02 min``."""
    if seconds < 60:
        return f"{seconds:.1f} s"
    m, s = divmod(int(round(seconds)), 60)
    if m < 60:
        return f"{m} min {s:02d} s"
    h, m = divmod(m, 60)
    return f"{h} h {m:02d} min"


class Progress:
    """Progress of one piece of work: ``update(done)`` sets the absolute amount done, of
    ``total``.  A context manager; the bar is wiped (or the log line written) on exit."""

    def __init__(self, label: str, total: float, stream: TextIO | None = None) -> None:
        self.label = label
        self.total = max(float(total), 1e-12)
        self.stream = stream or sys.stderr
        self.mode = mode(self.stream)
        if _pieces and self.mode == "log":
            self.mode = "off"
        self.active = self.mode == "bar"
        self.start = time.monotonic()
        self.done = 0.0
        self._last = 0.0          # last redraw (bar) or last line (log)
        self._width = 0

    def __enter__(self) -> "Progress":
        self._last = self.start
        return self

    def eta(self, now: float) -> float | None:
        """Seconds left at the rate so far, or None before there is a rate to go by."""
        frac = self.done / self.total
        spent = now - self.start
        if frac <= 0 or spent < 0.5:
            return None
        return spent * (1.0 - min(frac, 1.0)) / frac

    def update(self, done: float) -> None:
        check_time()
        self.done = float(done)
        if self.mode == "off":
            return
        now = time.monotonic()
        if self.mode == "log":
            if now - self._last >= LOG_EVERY and self.done < self.total:
                self._last = now
                left = self.eta(now)
                tail = f", about {_clock(left)} left" if left is not None else ""
                self._line(f"{self.label}: {self.done / self.total:.0%} after "
                           f"{_clock(now - self.start)}{tail}")
            return
        if now - self._last < 0.1 and self.done < self.total:
            return
        self._last = now
        frac = min(max(self.done / self.total, 0.0), 1.0)
        left = self.eta(now)
        tail = f" ETA {_clock(left)}" if left is not None and frac < 1 else ""
        text = (f"\r{self.label} [{'#' * int(frac * 30):<30}] {frac * 100:3.0f}% "
                f"{_clock(now - self.start)}{tail}")
        self._width = max(self._width, len(text))
        self.stream.write(text.ljust(self._width))
        self.stream.flush()

    def _line(self, text: str) -> None:
        self.stream.write(f"procc: {text}\n")
        self.stream.flush()

    def __exit__(self, kind: object, *exc: object) -> None:
        spent = time.monotonic() - self.start
        if self.mode == "bar" and self._width:
            self.stream.write("\r" + " " * self._width + "\r")
            self.stream.flush()
        elif self.mode == "log" and kind is None and spent >= LOG_MIN:
            self._line(f"{self.label}: done in {_clock(spent)}")


@contextlib.contextmanager
def pieces() -> Iterator[None]:
    """Work made of many like pieces (the frames of an animation), whose own progress is the
    outer bar: inside, the pieces' stages write no log lines (bars on a terminal still show,
    a simulation's among them)."""
    global _pieces
    old, _pieces = _pieces, True
    try:
        yield
    finally:
        _pieces = old


@contextlib.contextmanager
def stage(label: str, stream: TextIO | None = None) -> Iterator[Progress]:
    """A stage of the run without steps of its own (build, write): logged with its time."""
    with Progress(label, 1, stream) as bar:
        yield bar
        bar.done = 1.0
