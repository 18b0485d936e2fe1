"""--sandbox: files confined to the scene's folder and the stdlib, the same refusal whether a file
exists or not, no devices, no excerpts of files that are not procc sources, the time limit on."""

from __future__ import annotations

import os
import re
import struct
from pathlib import Path

import pytest

import procc
import procc.api
from procc import cli, sandbox
from procc.dsl.imports import load_program
from procc.errors import EvalError, ProcError, ProcImportError, SourceSpan
from procc.settings import Options

Cap = pytest.CaptureFixture[str]
UP = "../" * 40                  # from any test folder: the file system's root
SECRET = "top secret line, never to be shown"
ECO = """import "plants"
ecosystem eco {{
  area [-3, -3] to [3, 3]
  species grass {{ model plants.grass  seedlings 40  radius 0.1  growth 0.02  max_radius 0.3
                   density {density} }}
  steps 2
}}
place eco
"""


def _png(path: Path) -> None:
    from PIL import Image
    Image.new("L", (8, 8), 200).save(path)


def _stl(path: Path) -> None:
    o, x, y, z = (0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)
    tris = [(o, y, x), (o, x, z), (o, z, y), (x, y, z)]
    data = bytearray(80) + struct.pack("<I", len(tris))
    for tri in tris:
        data += struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *v) for v in tri)
        data += b"\0\0"
    path.write_bytes(bytes(data))


@pytest.fixture
def site(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """``tmp_path/scene`` (the current folder, the scene's root) beside ``tmp_path/outside``
    holding a secret text, an image, a mesh and a valid procc module; ``scene/link`` is a
    symlink to ``outside`` and ``scene/evil.proc`` one to ``outside/lib.proc``."""
    out, scene = tmp_path / "outside", tmp_path / "scene"
    out.mkdir()
    (scene / "sub").mkdir(parents=True)
    (out / "secret.txt").write_text(SECRET + "\n")
    (out / "lib.proc").write_text("let size = 2\n")
    _png(out / "map.png")
    _stl(out / "tet.stl")
    (scene / "link").symlink_to(out, target_is_directory=True)
    (scene / "evil.proc").symlink_to(out / "lib.proc")
    monkeypatch.chdir(scene)
    monkeypatch.delenv("PROCC_PATH", raising=False)
    return scene


def _run(capsys: Cap, text: str, *flags: str, name: str = "main.proc") -> tuple[int, str]:
    Path(name).write_text(text)
    status = cli.main([name, "-o", "out.pov", "-q", *flags])
    return status, capsys.readouterr().err


def _uncareted(err: str, name: str) -> str:
    """``err`` with ``name`` replaced and the caret lines (as wide as the name) left out."""
    keep = [ln for ln in err.splitlines() if not re.fullmatch(r"\s*\| [\s^]*", ln)]
    return "\n".join(keep).replace(name, "NAME")


def _refused(capsys: Cap, template: str, existing: str, missing: str) -> str:
    """Compile ``template`` with its ``@`` as ``existing`` and as ``missing`` under --sandbox:
    both fail
    with the same message (but for the name); that message."""
    assert not Path(missing).exists() and Path(existing).exists()
    status_a, err_a = _run(capsys, template.replace("@", existing), "--sandbox")
    status_b, err_b = _run(capsys, template.replace("@", missing), "--sandbox")
    assert status_a == status_b == 1
    assert _uncareted(err_a, existing) == _uncareted(err_b, missing)
    assert f"'{existing}' is outside the scene's folder (--sandbox)" in err_a
    assert not Path("out.pov").exists()
    return err_a


# ---- the reproducers of the issue (CLI; need api.load to pass the root) -----------------------


def test_import_of_etc_passwd_is_refused_without_an_excerpt(site: Path, capsys: Cap) -> None:
    err = _refused(capsys, 'import "@"\nplace sphere(1)\n', UP + "etc/passwd",
                   UP + "etc/no-such-passwd")
    assert err.startswith("main.proc:1:1: error: ")
    first = Path("/etc/passwd").read_text().splitlines()[0]
    assert first not in err and "root:" not in err


def test_import_of_proc_self_environ_is_refused(site: Path, capsys: Cap) -> None:
    err = _refused(capsys, 'import "@"\n', "/proc/self/environ", "/proc/self/no-such-file")
    assert os.environ["PATH"] not in err and "PATH=" not in err


def test_import_outside_the_folder_same_message_found_or_not(site: Path, capsys: Cap) -> None:
    _refused(capsys, 'import "@"\n', "../outside/secret.txt", "../outside/missing.txt")
    _refused(capsys, 'import "@"\n', "../outside/lib.proc", "../outside/nolib.proc")


def test_density_image_outside_the_folder_is_refused(site: Path, capsys: Cap) -> None:
    err = _refused(capsys, ECO.format(density='image("@")'),
                   "../outside/map.png", "../outside/missing.png")
    assert "main.proc:5:" in err
    # the reproducer: whether /etc/shadow exists or not, the same refusal
    _refused(capsys, ECO.format(density='image("@")'),
             UP + "etc/passwd", UP + "etc/no-such-shadow")


def test_devices_are_refused(site: Path, capsys: Cap) -> None:
    status, err = _run(capsys, ECO.format(density='image("/dev/zero")'), "--sandbox")
    assert status == 1 and "'/dev/zero' is outside the scene's folder (--sandbox)" in err
    status, err = _run(capsys, 'import "/dev/stdin"\n', "--sandbox")
    assert status == 1 and "'/dev/stdin' is outside the scene's folder (--sandbox)" in err


def test_symlink_escapes_are_refused(site: Path, capsys: Cap) -> None:
    for spec in ("link/lib", "link/lib.proc", "evil", "evil.proc", "link/../link/secret.txt"):
        status, err = _run(capsys, f'import "{spec}"\n', "--sandbox")
        assert status == 1 and f"'{spec}' is outside the scene's folder (--sandbox)" in err, err
    status, err = _run(capsys, ECO.format(density='image("link/map.png")'), "--sandbox")
    assert status == 1 and "'link/map.png' is outside the scene's folder" in err
    # without --sandbox the same links are followed: the scene is trusted
    status, err = _run(capsys, 'import "evil"\nplace sphere(evil.size)\n')
    assert status == 0, err


def test_stdlib_and_local_imports_still_work(site: Path, capsys: Cap) -> None:
    (site / "sub" / "mod.proc").write_text('import "../common"\nlet r = common.r\n')
    (site / "common.proc").write_text("let r = 0.5\n")
    status, err = _run(capsys, 'import "plants"\nimport "sub/mod"\n'
                               "place plants.bush(n: 2) at [0, 0, 0]\nplace sphere(mod.r)\n",
                       "--sandbox")
    assert status == 0, err
    assert "sphere { <0,0,0>, 0.5 texture" in Path("out.pov").read_text()


def test_an_import_in_a_subfolder_cannot_climb_out(site: Path, capsys: Cap) -> None:
    (site / "sub" / "mod.proc").write_text('import "../../outside/lib"\n')
    status, err = _run(capsys, 'import "sub/mod"\n', "--sandbox")
    assert status == 1
    assert err.startswith(f"{site.resolve()}/sub/mod.proc:1:1: error: '../../outside/lib' is "
                          "outside the scene's folder (--sandbox)")


def test_search_path_and_procc_path_are_not_used(site: Path, capsys: Cap,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    text = 'import "lib"\nplace sphere(lib.size)\n'
    assert _run(capsys, text, "-L", "../outside")[0] == 0
    status, err = _run(capsys, text, "-L", "../outside", "--sandbox")
    assert status == 1 and 'cannot find the module "lib"' in err
    assert "-L and PROCC_PATH are not used" in err
    monkeypatch.setenv("PROCC_PATH", str(site.parent / "outside"))
    assert _run(capsys, text)[0] == 0
    assert _run(capsys, text, "--sandbox")[0] == 1


def test_a_normal_scene_compiles_identically(site: Path, capsys: Cap) -> None:
    (site / "maps").mkdir()
    _png(site / "maps" / "grey.png")
    (site / "sub" / "mod.proc").write_text("let r = 0.25\n")
    text = ('import "sub/mod"\nimport "materials"\n' + ECO.format(density='image("maps/grey.png")')
            + "place sphere(mod.r) at [0, 1, 0]\n")
    status, err = _run(capsys, text)
    assert status == 0, err
    plain = Path("out.pov").read_bytes()
    Path("out.pov").unlink()
    status, err = _run(capsys, text, "--sandbox")
    assert status == 0, err
    assert Path("out.pov").read_bytes() == plain and b"sphere" in plain


# ---- error excerpts (CLI; need cli._sources_of to follow sandbox.may_show) ---------------------


def test_no_excerpt_of_a_file_that_is_not_a_procc_source(site: Path, capsys: Cap) -> None:
    status, err = _run(capsys, 'import "../outside/secret.txt"\n')
    assert status == 1 and "outside/secret.txt:1:1: error: " in err
    assert SECRET not in err and " | " not in err
    # a .proc file's line is shown as before
    status, err = _run(capsys, "place spher(1)\n")
    assert status == 1 and "     1 | place spher(1)" in err


def test_sandbox_excerpts_only_from_the_folder(site: Path) -> None:
    inside, outside = str(site / "a.proc"), str(site.parent / "outside" / "lib.proc")
    assert sandbox.may_show(inside, True, str(site)) and sandbox.may_show(outside, False)
    assert not sandbox.may_show(outside, True, str(site))
    assert not sandbox.may_show(str(site / "evil.proc"), True, str(site))      # a link out
    assert not sandbox.may_show("/etc/passwd", False)
    assert sandbox.may_show("<stdlib>/plants.proc", True, str(site))
    assert sandbox.may_show("<string>", True, str(site))
    err = ProcError("boom", SourceSpan.point(outside, 1, 1))
    assert sandbox.excerpt_sources(err, False) == {outside: "let size = 2\n"}
    assert sandbox.excerpt_sources(err, True, str(site)) == {}


# ---- the API (needs api.load to pass the root, api._options to apply sandbox.effective) -------


def test_the_api_refuses_the_same(site: Path) -> None:
    Path("main.proc").write_text('import "../outside/lib"\nplace sphere(1)\n')
    assert procc.build("main.proc").objects            # trusted: the import is read
    with pytest.raises(ProcImportError) as err:
        procc.build("main.proc", sandbox=True)
    assert err.value.message == "'../outside/lib' is outside the scene's folder (--sandbox)"
    assert err.value.span is not None and err.value.span.line == 1
    with pytest.raises(ProcImportError, match="outside the scene's folder"):
        procc.build("main.proc", Options(sandbox=True))
    diags = procc.api.diagnose("main.proc", sandbox=True)
    assert [d.message for d in diags] == ["'../outside/lib' is outside the scene's folder "
                                          "(--sandbox)"]


def test_a_scene_given_as_text_is_confined_to_the_current_folder(site: Path) -> None:
    (site / "near.proc").write_text("let r = 0.75\n")
    scene = procc.build('import "near"\nplace sphere(near.r)\n', sandbox=True)
    assert scene.objects[0].shape.radius == 0.75
    with pytest.raises(ProcImportError, match="'../outside/lib' is outside"):
        procc.build('import "../outside/lib"\nplace sphere(1)\n', sandbox=True)


def test_mesh_and_material_image_are_confined(site: Path) -> None:
    """Needs the reported one-line checks in evaluate.py (mesh, _image_asset)."""
    for spec in ("../outside/tet.stl", "link/tet.stl"):
        Path("m.proc").write_text(f'place mesh("{spec}")\n')
        assert procc.build("m.proc").objects
        with pytest.raises(EvalError, match=f"'{spec}' is outside the scene's folder"):
            procc.build("m.proc", sandbox=True)
    Path("m.proc").write_text('place mesh("../outside/none.stl")\n')
    with pytest.raises(EvalError, match="'../outside/none.stl' is outside the scene's folder"):
        procc.build("m.proc", sandbox=True)
    for spec in ("../outside/map.png", "../outside/none.png"):
        Path("t.proc").write_text(f'material wood {{ image "{spec}" }}\n'
                                  "place box(1) material wood\n")
        with pytest.raises(EvalError, match=f"'{spec}' is outside the scene's folder"):
            procc.build("t.proc", sandbox=True)


# ---- the policy itself (procc/sandbox.py; pass without any wiring) ---------------------------


def test_allowed(site: Path) -> None:
    root = str(site)
    assert sandbox.allowed(str(site / "a.proc"), root)               # missing, inside: allowed
    assert sandbox.allowed("sub/../a.proc", root)                    # relative to the cwd
    assert not sandbox.allowed("../outside/lib.proc", root)
    assert not sandbox.allowed(str(site / "link" / "lib.proc"), root)
    assert not sandbox.allowed(str(site / "evil.proc"), root)
    assert not sandbox.allowed(str(site) + "-sibling/a.proc", root)  # a prefix is not inside
    os.mkfifo(site / "pipe.proc")
    assert not sandbox.allowed(str(site / "pipe.proc"), root)
    for system in ("/proc/self/environ", "/dev/null", "/sys/kernel", "/proc/nothing"):
        assert not sandbox.allowed(system, "/")                      # even with the root at /
    assert sandbox.allowed("/etc/hostname", "/")
    lib = Path(procc.__file__).parent / "stdlib" / "plants.proc"
    assert sandbox.allowed(str(lib), root)


def test_check_raises_the_right_kind(site: Path) -> None:
    span = SourceSpan.point("main.proc", 3, 5)
    sandbox.check("../outside/x", None, span, "image")               # no sandbox: nothing
    sandbox.check("a.png", str(site), span, "image")
    with pytest.raises(ProcImportError) as imp:
        sandbox.check("../outside/x", str(site), span, "import", written="x")
    assert imp.value.message == "'x' is outside the scene's folder (--sandbox)"
    assert imp.value.span == span
    with pytest.raises(EvalError) as ev:
        sandbox.check("../outside/x", str(site), span, "mesh")
    assert ev.value.message == "'../outside/x' is outside the scene's folder (--sandbox)"
    assert not isinstance(ev.value, ProcImportError)
    os.mkfifo(site / "pipe.png")
    with pytest.raises(EvalError) as ev:
        sandbox.check("pipe.png", str(site), span, "image")
    assert ev.value.message == "'pipe.png' is not a regular file (--sandbox)"


def test_load_program_confines_imports(site: Path) -> None:
    text = 'import "../outside/lib"\n'
    assert len(load_program("main.proc", text).modules) == 2
    root = sandbox.root_of("main.proc")
    assert root == str(site.resolve())
    with pytest.raises(ProcImportError, match="'../outside/lib' is outside"):
        load_program("main.proc", text, sandbox_root=root)
    prog = load_program("main.proc", 'import "plants"\n', sandbox_root=root)
    assert prog.sandbox_root == root and "<stdlib>/plants.proc" in prog.modules
    assert sandbox.root_of("<string>") == str(site.resolve())


def test_density_image_reads_the_programs_root(site: Path) -> None:
    """The ecosystem generator finds the root through the program itself, whatever api.load does."""
    from procc.api import _options, parse_limits
    from procc.compiler.evaluate import evaluate
    Path("main.proc").write_text(ECO.format(density='image("../outside/map.png")'))
    text = Path("main.proc").read_text()
    opts = _options(None, {})
    free = load_program("main.proc", text, **parse_limits(opts))
    assert evaluate(free, opts).objects
    boxed = load_program("main.proc", text, sandbox_root=sandbox.root_of("main.proc"),
                         **parse_limits(opts))
    with pytest.raises(EvalError, match="'../outside/map.png' is outside the scene's folder"):
        evaluate(boxed, opts)


def test_effective_turns_the_time_limit_on() -> None:
    assert sandbox.effective(Options(sandbox=True)).max_seconds == sandbox.DEFAULT_SECONDS == 60
    assert sandbox.effective(Options(sandbox=True, max_seconds=5.0)).max_seconds == 5.0
    assert sandbox.effective(Options()).max_seconds is None
    boxed = sandbox.effective(Options(sandbox=True, max_memory=512))
    assert boxed.max_memory == 512 and boxed.sandbox
