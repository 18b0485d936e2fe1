"""A procc command in a process of its own, for the tests of long-running commands (procc
watch, procc serve): its merged stdout and stderr read line by line as they come, and an
editor's save."""

from __future__ import annotations

import os
import queue
import re
import signal
import subprocess
import threading
import time
from pathlib import Path

WAIT = 60.0     # seconds a test waits for a line at most (a busy machine is slow, not broken)


class LineProcess:
    """``argv`` running in ``cwd`` with ``env``; :meth:`expect` waits for its lines."""

    def __init__(self, argv: list[str], cwd: Path, env: dict[str, str]) -> None:
        self.proc = subprocess.Popen(argv, cwd=cwd, env=env, stdin=subprocess.DEVNULL,
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lines: queue.Queue[str] = queue.Queue()
        self.seen: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.put(line.rstrip("\n"))

    def expect(self, pattern: str, timeout: float = WAIT) -> list[str]:
        """The lines up to and including the first that matches ``pattern`` (a regex); an
        AssertionError with the output so far when none comes in ``timeout`` seconds or the
        process has ended."""
        got: list[str] = []
        end = time.monotonic() + timeout
        while True:
            left = end - time.monotonic()
            if left <= 0 or (self.proc.poll() is not None and self.lines.empty()):
                raise AssertionError(f"no line matching {pattern!r} in {timeout} s; "
                                     "output so far:\n" + "\n".join(self.seen))
            try:
                line = self.lines.get(timeout=min(left, 0.5))
            except queue.Empty:
                continue
            self.seen.append(line)
            got.append(line)
            if re.search(pattern, line):
                return got

    def interrupt(self) -> int:
        self.proc.send_signal(signal.SIGINT)
        return self.proc.wait(timeout=WAIT)

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


def edit(path: Path, old: str, new: str) -> None:
    """Save ``path`` with ``old`` replaced by ``new``, as an editor does: a new file renamed
    over the old one."""
    text = path.read_text()
    assert old in text
    tmp = path.with_name(path.name + ".new~")
    tmp.write_text(text.replace(old, new, 1))
    os.replace(tmp, path)
