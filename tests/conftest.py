"""Shared test support: the `--update-golden` option, a .proc file factory and `needs_povray`."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Callable

import pytest

ROOT = Path(__file__).resolve().parent.parent
PYTHON = sys.executable

# Progress lines carry timings; tests that check progress set PROCC_PROGRESS themselves.
os.environ["PROCC_PROGRESS"] = "off"

#: Skip a test when POV-Ray is not installed.
needs_povray = pytest.mark.skipif(shutil.which("povray") is None, reason="povray not installed")


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--update-golden", action="store_true", default=False,
                     help="rewrite golden files (x.pov, x.err, x.png …) from the current output")


@pytest.fixture
def update_golden(request: pytest.FixtureRequest) -> bool:
    """True when the run was started with ``--update-golden``."""
    return bool(request.config.getoption("--update-golden"))


ProcFile = Callable[..., Path]


@pytest.fixture
def proc_file(tmp_path: Path) -> ProcFile:
    """A factory: ``proc_file(text, name="scene.proc")`` writes ``text`` into ``tmp_path``
    (creating sub-folders of ``name``) and returns the file's path."""
    def make(text: str, name: str = "scene.proc") -> Path:
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        return path
    return make


def run_procc(*args: str, cwd: str | Path | None = None, env: dict[str, str] | None = None,
              timeout: float = 60.0, stdin: bytes | None = None
              ) -> subprocess.CompletedProcess[str]:
    """Run ``python -m procc ARGS`` in a fresh process and capture its text output."""
    full_env = dict(os.environ)
    full_env["PYTHONPATH"] = str(ROOT) + os.pathsep + full_env.get("PYTHONPATH", "")
    full_env.pop("PROCC_PATH", None)
    if env:
        full_env.update(env)
    return subprocess.run([PYTHON, "-m", "procc", *args], cwd=cwd, env=full_env,
                          capture_output=True, text=True, timeout=timeout,
                          input=None if stdin is None else stdin.decode())
