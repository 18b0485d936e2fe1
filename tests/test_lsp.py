"""The language server (procc/lsp.py) in a real session: a client speaking JSON-RPC with
Content-Length framing to ``procc.lsp.main`` over stdio, as an editor does."""

from __future__ import annotations

import json
import os
import queue
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest

from pygls.uris import from_fs_path

from procc.lsp import Documents, Features, Outline

ROOT = Path(__file__).resolve().parent.parent


class Client:
    """A minimal LSP client: requests wait for their response; notifications are queued."""

    def __init__(self, cwd: Path) -> None:
        self.log = cwd / "server.log"
        with open(self.log, "wb") as log:             # a file: a full pipe would block it
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "procc", "lsp"],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=log, cwd=cwd,
                env={**os.environ, "PYTHONPATH": os.pathsep.join(
                    p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p)})
        self.next_id = 0
        self.responses: dict[int, Any] = {}
        self.notes: queue.Queue[dict[str, Any]] = queue.Queue()
        self.cond = threading.Condition()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self) -> None:
        out = self.proc.stdout
        assert out is not None
        while True:
            length = None
            while True:
                line = out.readline()
                if not line:
                    return
                if line in (b"\r\n", b"\n"):
                    break
                key, _, value = line.decode("ascii").partition(":")
                if key.lower() == "content-length":
                    length = int(value.strip())
            assert length is not None
            msg = json.loads(out.read(length))
            if "id" in msg and "method" not in msg:
                with self.cond:
                    self.responses[msg["id"]] = msg
                    self.cond.notify_all()
            elif "method" in msg and "id" in msg:          # a request from the server
                self._send({"jsonrpc": "2.0", "id": msg["id"], "result": None})
            else:
                self.notes.put(msg)

    def _send(self, *msgs: dict[str, Any]) -> None:
        data = b""
        for msg in msgs:                          # several at once: one write
            body = json.dumps(msg).encode("utf-8")
            data += b"Content-Length: %d\r\n\r\n" % len(body) + body
        assert self.proc.stdin is not None
        self.proc.stdin.write(data)
        self.proc.stdin.flush()

    def request(self, method: str, params: Any, timeout: float = 30) -> Any:
        self.next_id += 1
        rid = self.next_id
        self._send({"jsonrpc": "2.0", "id": rid, "method": method, "params": params})
        deadline = time.monotonic() + timeout
        with self.cond:
            while rid not in self.responses:
                left = deadline - time.monotonic()
                assert left > 0 and self.proc.poll() is None, (
                    f"no answer to {method} (server exit code {self.proc.poll()}):\n"
                    + self.log.read_text(errors="replace")[-3000:])
                self.cond.wait(min(left, 0.5))
            msg = self.responses.pop(rid)
        assert "error" not in msg, msg
        return msg["result"]

    def notify(self, method: str, *params: Any) -> None:
        """Send one notification per ``params``, all in one write."""
        self._send(*({"jsonrpc": "2.0", "method": method, "params": p} for p in params))

    def diagnostics(self, uri: str, version: int | None = None, timeout: float = 30
                    ) -> list[dict[str, Any]]:
        """The next publishDiagnostics for ``uri`` (of ``version`` if given)."""
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            assert left > 0, f"no diagnostics for {uri}"
            msg = self.notes.get(timeout=left)
            if msg.get("method") != "textDocument/publishDiagnostics":
                continue
            p = msg["params"]
            if p["uri"] == uri and (version is None or p.get("version") == version):
                return p["diagnostics"]

    def close(self) -> int:
        assert self.request("shutdown", None) is None
        self.notify("exit", None)
        try:
            return self.proc.wait(timeout=10)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()


BROKEN = "lsystem t { axiom F\n angel 40 }\nplace t\n"
FIXED = "lsystem t { axiom F\n angle 40 }\nplace t\n"


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> Any:
    folder = tmp_path_factory.mktemp("lsp")
    client = Client(folder)
    result = client.request("initialize", {
        "processId": os.getpid(), "rootUri": from_fs_path(str(folder)),
        "capabilities": {"textDocument": {"hover": {"contentFormat": ["markdown"]}}}})
    client.notify("initialized", {})
    yield client, folder, result
    if client.proc.poll() is None:
        client.proc.kill()


def _open(client: Client, path: Path, text: str, version: int = 1) -> str:
    uri = from_fs_path(str(path))
    path.write_text(text)
    client.notify("textDocument/didOpen", {"textDocument": {
        "uri": uri, "languageId": "proc", "version": version, "text": text}})
    return uri


def test_initialize_advertises_the_features(session: Any) -> None:
    _, _, result = session
    caps = result["capabilities"]
    assert caps["hoverProvider"] is True
    assert caps["definitionProvider"] is True
    assert caps["documentSymbolProvider"] is True
    assert "." in caps["completionProvider"]["triggerCharacters"]
    assert caps["textDocumentSync"]["change"] == 2           # incremental
    assert caps["textDocumentSync"]["openClose"] is True
    assert caps["textDocumentSync"]["save"] is True
    assert result["serverInfo"]["name"] == "procc"


def test_diagnostics_as_you_type(session: Any) -> None:
    client, folder, _ = session
    uri = _open(client, folder / "typo.proc", BROKEN)
    diags = client.diagnostics(uri, 1)
    assert len(diags) == 1
    d = diags[0]
    assert d["range"] == {"start": {"line": 1, "character": 1},
                          "end": {"line": 1, "character": 6}}
    assert d["message"] == "unknown property 'angel' in lsystem\nhint: did you mean 'angle'?"
    assert d["severity"] == 1 and d["source"] == "procc"
    # fix it with an incremental edit: "angel" -> "angle" (line 1, characters 1..6)
    t0 = time.monotonic()
    client.notify("textDocument/didChange", {
        "textDocument": {"uri": uri, "version": 2},
        "contentChanges": [{"range": {"start": {"line": 1, "character": 1},
                                      "end": {"line": 1, "character": 6}},
                            "text": "angle"}]})
    assert client.diagnostics(uri, 2) == []
    latency = time.monotonic() - t0
    assert 0.3 <= latency < 10, latency                    # the debounce, then the check
    # typing fast: three changes in a row give one check, of the last version
    client.notify("textDocument/didChange", *(
        {"textDocument": {"uri": uri, "version": v}, "contentChanges": [{"text": txt}]}
        for v, txt in ((3, FIXED + "x"), (4, FIXED + "xy"), (5, BROKEN))))
    msg = client.notes.get(timeout=30)
    assert msg["method"] == "textDocument/publishDiagnostics"
    assert msg["params"]["version"] == 5
    assert [g["message"].split("\n")[0] for g in msg["params"]["diagnostics"]] == [
        "unknown property 'angel' in lsystem"]


def test_warnings_and_syntax_errors(session: Any) -> None:
    client, folder, _ = session
    uri = _open(client, folder / "warn.proc",
                "lsystem t {\n  axiom F\n  tropism [0, -1, 0]\n}\nplace t\n")
    (d,) = client.diagnostics(uri, 1)
    assert d["severity"] == 2                              # a warning
    assert d["range"]["start"]["line"] == 2
    uri = _open(client, folder / "syntax.proc", "place sphere(1\n")
    (d,) = client.diagnostics(uri, 1)
    assert d["severity"] == 1 and d["code"] == "ProcSyntaxError"


def test_positions_count_utf16_code_units(session: Any) -> None:
    """LSP columns count UTF-16 code units (the default encoding): 🌲 is two of them."""
    client, folder, _ = session
    uri = _open(client, folder / "tree.proc", 'let s = "🌲🌲" + angel\n')
    (d,) = client.diagnostics(uri, 1)
    assert d["message"].startswith("unknown name 'angel'")
    assert d["range"] == {"start": {"line": 0, "character": 17},
                          "end": {"line": 0, "character": 22}}
    h = client.request("textDocument/hover", {"textDocument": {"uri": uri},
                                              "position": {"line": 0, "character": 4}})
    assert "**let** `s`" in h["contents"]["value"]


def test_imports_resolve_from_the_files_folder(session: Any) -> None:
    client, folder, _ = session
    (folder / "lib").mkdir()
    (folder / "lib" / "rocks.proc").write_text(
        "// a boulder\nrock boulder { size [1, 1, 1] }\n")
    text = ('import "lib/rocks" { boulder }\nimport "materials"\n'
            'place boulder material materials.stone\n')
    uri = _open(client, folder / "main.proc", text)
    assert client.diagnostics(uri, 1) == []
    loc = client.request("textDocument/definition", {
        "textDocument": {"uri": uri}, "position": {"line": 2, "character": 8}})
    assert loc["uri"] == from_fs_path(str(folder / "lib" / "rocks.proc"))
    assert loc["range"]["start"] == {"line": 1, "character": 5}
    hover = client.request("textDocument/hover", {
        "textDocument": {"uri": uri}, "position": {"line": 2, "character": 8}})
    assert "rock boulder { size [1, 1, 1] }" in hover["contents"]["value"]
    assert "a boulder" in hover["contents"]["value"]
    # the import string goes to the module's file
    loc = client.request("textDocument/definition", {
        "textDocument": {"uri": uri}, "position": {"line": 1, "character": 10}})
    assert loc["uri"].endswith("/procc/stdlib/materials.proc")
    # materials.stone: the stdlib declaration
    loc = client.request("textDocument/definition", {
        "textDocument": {"uri": uri}, "position": {"line": 2, "character": 35}})
    assert loc["uri"].endswith("/procc/stdlib/materials.proc")
    lines = (ROOT / "procc/stdlib/materials.proc").read_text().splitlines()
    assert lines[loc["range"]["start"]["line"]].startswith("material stone")


SCENE = """import "materials"
param n = 5
let k = 2 * n
scene {
  camera { at [0, 2, -5]  look_at [0, 1, 0] }
  light { at [3, 5, -4] }
}
material ink { color [0.1, 0.1, 0.1] }
lsystem weed(age = 4) {
  axiom F
  iterations age  angle 25
  rules { F -> F[+F]F[-F]F }
  material materials.bark
}
place weed(age: n) at [0, 0, 0] material ink
place sphere(sin(30)) at [0, 1, 0]
"""


def test_hover(session: Any) -> None:
    client, folder, _ = session
    uri = _open(client, folder / "hover.proc", SCENE)
    assert client.diagnostics(uri, 1) == []

    def hover(line: int, ch: int) -> str:
        h = client.request("textDocument/hover", {"textDocument": {"uri": uri},
                                                  "position": {"line": line, "character": ch}})
        return h["contents"]["value"] if h else ""

    text = hover(10, 18)                                  # angle in the lsystem
    assert "**angle** — property of `lsystem` · default `90`" in text
    assert "angle 90  step 1" in text                     # the docs' example line
    text = hover(4, 27)                                   # look_at in the camera
    assert "property of `scene › camera`" in text and "horizontal field of view" in text
    text = hover(8, 2)                                    # the kind keyword
    assert "*L-systems*" in text and "`angle` (90)" in text
    text = hover(14, 7)                                   # a placed declaration's name
    assert "**lsystem** `weed`" in text and "lsystem weed(age = 4) {" in text
    text = hover(14, 16)                                  # a param in an argument
    assert "param n = 5" in text
    text = hover(10, 14)                                  # a formal used as a value
    assert "**parameter** `age`" in text
    text = hover(15, 14)                                  # a built-in function
    assert "**sin** — built-in function" in text and "Maths: `sin cos tan" in text
    assert hover(0, 3).startswith("**import**")
    assert hover(11, 13) == ""                            # inside an L-system word: nothing


def test_completion(session: Any) -> None:
    client, folder, _ = session
    text = 'import "materials"\nscene {\n  camera {  }\n}\nplace sphere(1) material materials.\n'
    uri = _open(client, folder / "complete.proc", text)
    assert client.diagnostics(uri, 1) != []                  # `materials.` is unfinished

    def labels(line: int, ch: int) -> list[str]:
        res = client.request("textDocument/completion", {
            "textDocument": {"uri": uri}, "position": {"line": line, "character": ch}})
        return [i["label"] for i in res["items"]]

    cam = labels(2, 11)
    assert {"at", "look_at", "angle", "orthographic"} <= set(cam)
    assert "sky" not in cam                                   # that is the scene's
    scene = labels(2, 2)
    assert {"camera", "light", "sky", "ground", "size", "frames"} <= set(scene)
    mats = labels(4, 35)
    assert {"bark", "leaf", "stone", "gold", "chalk"} <= set(mats)
    top = labels(5, 0)
    assert {"lsystem", "terrain", "material", "place", "param", "import"} <= set(top)
    res = client.request("textDocument/completion", {
        "textDocument": {"uri": uri}, "position": {"line": 2, "character": 11}})
    angle = next(i for i in res["items"] if i["label"] == "angle")
    assert angle["kind"] == 10                                # Property
    assert "field of view" in angle["documentation"]["value"]


def test_definition_and_symbols(session: Any) -> None:
    client, folder, _ = session
    uri = _open(client, folder / "defs.proc", SCENE)
    assert client.diagnostics(uri, 1) == []

    def definition(line: int, ch: int) -> Any:
        return client.request("textDocument/definition", {
            "textDocument": {"uri": uri}, "position": {"line": line, "character": ch}})

    loc = definition(14, 8)                                   # place weed(...)
    assert loc["uri"] == uri
    assert loc["range"] == {"start": {"line": 8, "character": 8},
                            "end": {"line": 8, "character": 12}}
    assert definition(14, 44)["range"]["start"] == {"line": 7, "character": 9}   # ink
    assert definition(14, 16)["range"]["start"] == {"line": 1, "character": 6}   # n
    assert definition(2, 12)["range"]["start"] == {"line": 1, "character": 6}    # n in let
    assert definition(10, 14)["range"]["start"] == {"line": 8, "character": 13}  # formal age
    assert definition(14, 0) is None                                            # `place`
    syms = client.request("textDocument/documentSymbol", {"textDocument": {"uri": uri}})
    names = [(s["name"], s["detail"]) for s in syms]
    assert names == [('import "materials"', "import"), ("n", "param"), ("k", "let"),
                     ("scene", "scene"), ("ink", "material"), ("weed", "lsystem")]
    weed = syms[-1]
    assert weed["range"]["start"]["line"] == 8 and weed["range"]["end"]["line"] == 13
    assert [c["name"] for c in weed["children"]] == ["age"]


def test_shutdown_and_exit(session: Any) -> None:
    client, _, _ = session
    assert client.close() == 0
    assert "Traceback" not in client.log.read_text()


# ---- the outline without a server ------------------------------------------------------------


def test_outline_agrees_with_the_parser_on_every_example() -> None:
    """Every property the parser reads in the examples and the stdlib lies, for the outline,
    in a block whose schema has it; the outline finds the same declarations and params."""
    from procc.dsl import ast
    from procc.dsl.transform import parse_module

    def items(block: ast.Block, out: list[ast.Item]) -> None:
        for e in block.entries:
            if isinstance(e, ast.Item) and e.key:
                out.append(e)
                if e.block:
                    items(e.block, out)
            elif isinstance(e, ast.EntryRepeat):
                items(e.block, out)

    files = sorted(ROOT.glob("examples/*.proc")) + sorted(ROOT.glob("procc/stdlib/*.proc"))
    assert len(files) > 30
    checked = 0
    for f in files:
        text = f.read_text()
        ol = Outline(text)
        mod = parse_module(text, str(f))
        decls = [(s.kind, s.name) for s in mod.statements if isinstance(s, ast.Decl)]
        assert [(s.kind, s.name) for s in ol.symbols if s.kind not in
                ("import", "scene", "param", "let")] == decls, f
        params = [(s.name) for s in mod.statements if isinstance(s, ast.Param)]
        assert [s.name for s in ol.symbols if s.kind in ("param", "let")] == params, f
        found: list[ast.Item] = []
        for s in mod.statements:
            if isinstance(s, (ast.Decl, ast.SceneStmt)):
                items(s.body, found)
        for it in found:
            off = ol.offset(it.key_span.line - 1, it.key_span.column - 1)
            fr = ol.effective(ol.frame_at(off))
            assert fr.schema is not None and it.key in fr.schema, (f, it.key, it.key_span)
            checked += 1
    assert checked > 1000


def test_outline_of_a_half_typed_buffer() -> None:
    text = ("lsystem t(a = 1, b) {\n  axiom F{.-F.}\n  rules { F -> F[{+F}] : 0.5\n"
            "    A -> B }\n  material {\n")
    ol = Outline(text)
    assert [(s.kind, s.name) for s in ol.symbols] == [("lsystem", "t")]
    assert [c.name for c in ol.symbols[0].children] == ["a", "b"]
    fi = ol.frame_at(len(text))
    assert ol.frames[fi].kind == "prop" and ol.frames[fi].path == ("lsystem", "material")
    assert not ol.frames[fi].closed
    words = [t.text for t in ol.tokens if t.kind == "word"]
    assert words == ["F{.-F.}", "F[{+F}]", "B"]


def test_features_without_a_file() -> None:
    """An untitled buffer (no path) still gets hover and completion."""
    from lsprotocol import types as T
    feats = Features(Documents(lambda path: None))
    text = "terrain hills {\n  erosion { kind thermal  talus 30 }\n  \n}\nplace hills\n"
    uri = "untitled:Untitled-1"
    h = feats.hover(uri, text, T.Position(1, 27))
    assert "talus" in h.contents.value and "angle of repose" in h.contents.value
    labels = [i.label for i in feats.completion(uri, text, T.Position(2, 2))]
    assert {"size", "resolution", "height", "erosion", "water"} <= set(labels)
    loc = feats.definition(uri, text, T.Position(4, 8))
    assert loc.uri == uri and (loc.range.start.line, loc.range.start.character) == (0, 8)
    labels = [i.label for i in feats.completion(uri, text, T.Position(1, 12))]
    assert {"kind", "talus", "rain", "iterations"} <= set(labels) and "size" not in labels
