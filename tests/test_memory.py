"""Memory and time to refusal: work that would need more than --max-memory (or would pass
--max-repeat / --max-modules) is refused before it starts, with the limit named at the right
line and column.

Every case runs the real command line in its own process under an address-space limit
(``RLIMIT_AS``), so a regression that allocates fails here instead of swapping the machine.
"""

from __future__ import annotations

import os
import re
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
ADDRESS_SPACE = 3 << 30          # 3 GiB: far below what any of these inputs used to take
QUICK = 30.0                     # seconds: "at once", with room for a loaded machine


def _limited() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))


def _run(tmp_path: Path, src: str | bytes, *args: str, name: str = "big.proc",
         command: tuple[str, ...] = (), timeout: float = 120.0
         ) -> tuple[subprocess.CompletedProcess[str], float]:
    path = tmp_path / name
    path.write_bytes(src if isinstance(src, bytes) else src.encode())
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env.pop("PROCC_PATH", None)
    start = time.monotonic()
    done = subprocess.run([sys.executable, "-m", "procc", *command, name, *args], cwd=tmp_path,
                          env=env, capture_output=True, text=True, timeout=timeout,
                          preexec_fn=_limited)
    return done, time.monotonic() - start


def _refused(tmp_path: Path, src: str, where: str, *words: str, args: tuple[str, ...] = (),
             out: str = "out.pov") -> str:
    """Assert ``src`` is refused quickly with one clean error at ``where`` (line:col) naming
    every one of ``words``; returns stderr."""
    done, took = _run(tmp_path, src, "-o", out, *args)
    err = done.stderr
    assert done.returncode == 1, err
    assert "Traceback" not in err and "internal error" not in err, err
    assert err.count(": error: ") == 1, err
    assert f"big.proc:{where}: error: " in err, err
    for w in words:
        assert w in err, (w, err)
    assert took < QUICK, f"refused after {took:.1f} s"
    assert not (tmp_path / out).exists()
    return err


def _mib(err: str) -> int:
    m = re.search(r"would need about ([\d,]+) MiB, more than the limit of ([\d,]+) MiB", err)
    assert m, err
    need, limit = (int(g.replace(",", "")) for g in m.groups())
    assert need > limit
    return need


# ---- generators: refused by bytes -------------------------------------------------------------

def test_terrain_resolution_is_refused_by_bytes(tmp_path: Path) -> None:
    err = _refused(tmp_path, "terrain t { resolution 5000 }\nplace t\n", "1:13",
                   "terrain 't'", "--max-memory", "resolution",
                   args=("--max-triangles", "1000000000"))
    assert 5000 ** 2 * 200 / 2**20 < _mib(err) < 5000 ** 2 * 400 / 2**20


def test_terrain_triangle_levels_are_refused_by_bytes(tmp_path: Path) -> None:
    err = _refused(tmp_path, "terrain t { method triangles levels 12 }\nplace t\n", "1:30",
                   "terrain 't'", "--max-memory", "levels",
                   args=("--max-triangles", "1000000000"))
    assert _mib(err) > 4096


def test_escape_image_is_refused_by_bytes(tmp_path: Path) -> None:
    src = ("escape m { resolution 8192 x 8192 iterations 1 }\n"
           "place plane([0, 0, -1], 0) texture m\n")
    err = _refused(tmp_path, src, "1:12", "escape 'm'", "--max-memory")
    assert _mib(err) > 6000


def test_cloth_grid_is_refused_by_bytes(tmp_path: Path) -> None:
    src = "cloth c { grid 2000 x 2000  spacing 0.01  duration 0.1  dt 0.01 }\nplace c\n"
    _refused(tmp_path, src, "1:11", "cloth 'c'", "--max-memory", "grid")


def test_a_lower_memory_limit_is_obeyed(tmp_path: Path) -> None:
    err = _refused(tmp_path, "terrain t { resolution 700 }\nplace t\n", "1:13",
                   "terrain 't'", "more than the limit of 64 MiB", args=("--max-memory", "64"))
    assert _mib(err) > 64
    done, _ = _run(tmp_path, "terrain t { resolution 700 }\nplace t\n", "-o", "ok.pov",
                   "--max-memory", "4096")
    assert done.returncode == 0, done.stderr


def test_mesh_file_is_refused_from_its_size(tmp_path: Path) -> None:
    n = 120
    lines = [f"v {i % n} {(i // n) % 3} {i // n}" for i in range(n * n)]
    lines += [f"f {i + 1} {i + 2} {i + n + 1}" for i in range(n * (n - 1) - 1)]
    (tmp_path / "big.obj").write_text("\n".join(lines) + "\n")
    assert (tmp_path / "big.obj").stat().st_size > 300_000
    err = _refused(tmp_path, 'place mesh("big.obj")\n', "1:12", "mesh 'big.obj'",
                   "--max-memory", args=("--max-memory", "1"))
    assert _mib(err) >= 2
    done, _ = _run(tmp_path, 'place mesh("big.obj")\n', "-o", "ok.pov")
    assert done.returncode == 0, done.stderr
    assert "mesh2" in (tmp_path / "ok.pov").read_text()


def test_long_axiom_to_openscad_is_refused_before_manifold(tmp_path: Path) -> None:
    src = "lsystem t {\n  axiom " + "F" * 100_000 + "\n  iterations 0\n}\nplace t\n"
    err = _refused(tmp_path, src, "1:1", "meshing a batch of 100000 cones", "--max-memory",
                   out="out.scad")
    assert _mib(err) > 4096


def test_meshing_refused_under_a_time_budget_leaves_no_leak_report(tmp_path: Path) -> None:
    """Found by the fuzz: a meadow whose daisies are dense everywhere, written to .scad under
    --max-seconds and a lower --max-memory, is refused at the species with nothing after the
    error (manifold3d objects kept in the error's reference cycles were reported as leaked by
    nanobind when Python exited)."""
    src = (ROOT / "examples" / "meadow.proc").read_text()
    src = src.replace("sin(x * 40) * sin(z * 40) * 3", "sin(x * 40) * sin(z * 40) * 1e6")
    err = _refused(tmp_path, src, "26:11", "meshing 343 instances of 'plants.grass'",
                   args=("--max-memory", "1500", "--max-seconds", "60", "-q"), out="out.scad")
    assert "nanobind" not in err and "leaked" not in err, err
    assert err.rstrip().endswith("(in MiB)"), err


# ---- the lexer: no state per character --------------------------------------------------------

@pytest.mark.parametrize("text", ['let a = "' + "x" * 10_000_000 + '"\nplace sphere(1)\n',
                                  "/* " + "x" * 10_000_000 + " */\nplace sphere(1)\n"],
                         ids=["string", "block comment"])
def test_ten_megabyte_literal_is_lexed_in_its_own_size(tmp_path: Path, text: str) -> None:
    # before: about 4.9 GB for the string (480 bytes a character), 1.7 GB for the comment
    done, took = _run(tmp_path, text, "--max-memory", "4096", "-o", "out.pov")
    assert done.returncode == 0, done.stderr
    assert took < QUICK


# ---- time to refusal --------------------------------------------------------------------------

def test_nested_repeats_are_refused_before_running(tmp_path: Path) -> None:
    src = ("repeat i in 1..100 {\n  repeat j in 1..100 {\n    repeat k in 1..100 {\n"
           "      place sphere(1) at [i, j, k]\n    }\n  }\n}\n")
    err = _refused(tmp_path, src, "1:1", "1,010,100 iterations", "--max-repeat")
    assert "more than the limit of 1,000,000" in err


def test_nested_repeat_prediction_is_a_lower_bound(tmp_path: Path) -> None:
    # a `where` and ranges that depend on the outer loop are not predicted: this runs
    src = ("repeat i in 1..3000 where i < 3 {\n  repeat j in 1..1000 {\n"
           "    place sphere(1) at [i, j, 5]\n  }\n}\n"
           "repeat i in 1..10 {\n  repeat j in 1..i {\n    place box(1) at [i, j, 0]\n  }\n}\n")
    done, _ = _run(tmp_path, src, "-o", "out.pov")
    assert done.returncode == 0, done.stderr
    pov = (tmp_path / "out.pov").read_text()
    assert len(re.findall(r"^sphere \{.*translate <[12],\d+,5>", pov, re.M)) == 2 * 1000
    assert len(re.findall(r"^box \{", pov, re.M)) == 55


def test_stochastic_growth_is_refused_from_the_expected_size(tmp_path: Path) -> None:
    src = ("lsystem s {\n  axiom A\n  iterations 25\n  rules {\n    A -> AA : 0.5\n"
           "    A -> AAA : 0.5\n  }\n}\nplace s\n")
    err = _refused(tmp_path, src, "1:9", "step 19 would produce about", "--max-modules")
    expected = 2.5 ** 19
    got = int(re.search(r"about ([\d,]+) modules", err).group(1).replace(",", ""))
    assert abs(got - expected) < 1e-6 * expected
    done, took = _run(tmp_path, src, command=("check",))
    assert done.returncode == 1 and "step 19" in done.stderr and took < QUICK


def test_expected_lengths_are_exact_for_deterministic_rules() -> None:
    from procc.compiler.kernels import lsystem
    alphabet = lsystem.Alphabet(("F", "+", "[", "]"), push=2, pop=3)
    grammar = lsystem.Grammar(alphabet, (lsystem.Production(
        0, successor=(lsystem.SuccModule(0), lsystem.SuccModule(1), lsystem.SuccModule(0))),))
    word = lsystem.Word(np.array([0], np.int32), np.zeros((1, 0)), np.zeros(1, np.int8))
    sizes = lsystem.expected_lengths(word, grammar, 6)
    real = [len(lsystem.derive(word, grammar, k, np.random.default_rng(0))) for k in range(7)]
    assert sizes.tolist() == real

