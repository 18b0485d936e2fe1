"""L-systems typed in as ABOP and cpfg print them: `*` for any context and for no condition,
modules such as Fl and Fr without a `modules` line, and two rules on one line."""

from __future__ import annotations

from pathlib import Path

from conftest import ProcFile, run_procc


def _word(tmp_path: Path, name: str) -> str:
    done = run_procc("dump", "scene.proc", "--stage", "word", "--object", name, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_wildcard_contexts_and_conditions(proc_file: ProcFile, tmp_path: Path) -> None:
    # ABOP p. 30: a signal propagating along a string; `*` is any neighbour and no condition
    proc_file("""\
lsystem signal {
  axiom BAAAA
  iterations 3
  rules {
    B < A > * : * -> B
    * < B > * : * -> B
  }
}
place signal
""")
    assert _word(tmp_path, "signal") == "BBBBA"


def test_edge_rewriting_with_fl_and_fr(proc_file: ProcFile, tmp_path: Path) -> None:
    # ABOP Fig. 1.11a, the hexagonal Gosper curve, as printed: no `modules` line
    proc_file("""\
lsystem gosper {
  axiom Fl
  iterations 2
  angle 60
  rules {
    Fl -> Fl+Fr++Fr-Fl--FlFl-Fr+
    Fr -> -Fl+FrFr++Fr+Fl--Fl-Fr
  }
  interpret {
    Fl -> F
    Fr -> F
  }
}
place gosper
""")
    word = _word(tmp_path, "gosper")
    assert word.count("Fl") + word.count("Fr") == 49          # 7 edges per edge, twice
    done = run_procc("stats", "scene.proc", "-q", cwd=tmp_path)
    assert "segments 49" in done.stdout


def test_two_rules_on_one_line(proc_file: ProcFile, tmp_path: Path) -> None:
    proc_file("lsystem e {\n  axiom Fl\n  rules { Fl -> FlFr }\n  interpret { Fl -> F  Fr -> F }\n"
              "}\nplace e\n")
    done = run_procc("check", "scene.proc", cwd=tmp_path)
    assert done.returncode == 1
    assert "scene.proc:4:24: error: two rules on one line" in done.stderr
    assert "interpret { Fl -> F; Fr -> F }" in done.stderr
    proc_file("lsystem e {\n  axiom Fl\n  rules { Fl -> FlFr }\n  interpret { Fl -> F; Fr -> F }\n"
              "}\nplace e\n")
    assert run_procc("check", "scene.proc", cwd=tmp_path).returncode == 0


def test_a_two_letter_predecessor_hints_at_modules(proc_file: ProcFile, tmp_path: Path) -> None:
    proc_file("lsystem e {\n  axiom FF\n  rules { FF -> F }\n}\nplace e\n")
    done = run_procc("check", "scene.proc", cwd=tmp_path)
    assert done.returncode == 1 and "a predecessor is one module" in done.stderr
    assert "`modules Ab, Cd`" in done.stderr


def test_a_property_on_the_axiom_line_is_a_warning(proc_file: ProcFile, tmp_path: Path) -> None:
    proc_file("lsystem t {\n  axiom F  iterations 2  angle 25\n  rules { F -> F[+F]F }\n}\n"
              "place t\n")
    done = run_procc("check", "scene.proc", cwd=tmp_path)
    assert done.returncode == 0
    assert ("scene.proc:2:12: warning: 'iterations' is read as modules of this L-system word"
            in done.stderr)
    proc_file("lsystem t {\n  axiom F; iterations 2\n  rules { F -> F[+F]F }\n}\nplace t\n")
    assert "warning" not in run_procc("check", "scene.proc", cwd=tmp_path).stderr
