"""The command line: argument parsing and printing only; the work is done by procc.api."""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import os
import signal
import sys
import threading
import traceback
from typing import Any, Callable, Iterator, Sequence

import numpy as np

from procc import animation, files, formats, progress, sandbox
from procc.settings import Options
from procc.errors import (OutOfTime, ProcError, SourceSpan, claim_stop, disarm, format_error,
                          out_of_memory, out_of_time, reset_stop, time_limit)
from procc.limits import LIMITS

COMMANDS = ("check", "dump", "stats", "eval", "watch", "params", "serve")
STAGES = ("tokens", "tree", "ast", "ir", "word", "segments", "state")

USAGE = """procc FILE -o OUT [-o OUT ...] [options]     compile (and render) a scene
       procc check FILE [options]                   every check compile runs, all errors at once
       procc dump FILE --stage STAGE [options]      show a stage (tokens, tree, ast, ir, ...)
       procc stats FILE [--json] [options]          what the scene's generators made
       procc params FILE [--json] [-D N=V ...]      the params: value, range, step, description
       procc eval EXPR [--seed N]                   evaluate one expression
       procc watch FILE -o OUT [options]            rebuild and re-render on every save
       procc serve FILE [--port N] [options]        a live preview page on 127.0.0.1
       procc lsp                                    the language server, over stdio
       procc --version"""


class _Version(argparse.Action):
    """``--version``: procc's version and those of Python, the libraries and the renderers
    (the renderers are asked only when this flag is given)."""

    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS,
                 default: Any = argparse.SUPPRESS, help: str | None = None) -> None:
        super().__init__(option_strings, dest, nargs=0, default=default, help=help)

    def __call__(self, parser: argparse.ArgumentParser, *_: Any) -> None:
        from procc.about import version_report
        print(version_report())
        parser.exit()


def _count(text: str) -> int:
    """A limit's value: a whole number >= 1 (``1e6`` and ``1_000_000`` are accepted)."""
    try:
        v = float(text.replace("_", ""))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not (v >= 1 and v == int(v)):
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return int(v)


def _seconds(text: str) -> float:
    """A time budget in seconds: a positive number."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not (v > 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return v


def _frame_number(text: str) -> int:
    try:
        k = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a frame number, got {text!r}") from None
    if k < 0:
        raise argparse.ArgumentTypeError(f"frames count from 0, got {k}")
    return k


def _fps(text: str) -> float:
    v = _seconds(text)
    if v > 1000:
        raise argparse.ArgumentTypeError(f"at most 1000 frames per second, got {text!r}")
    return v


def _scene_options(p: argparse.ArgumentParser) -> None:
    """What every command reading a scene takes: params, seed, search path, limits."""
    p.add_argument("-D", dest="defines", action="append", default=[], metavar="NAME=VALUE",
                   help="override a param (repeatable)")
    p.add_argument("--seed", type=int, default=0, help="the seed every random choice flows from")
    p.add_argument("-L", dest="search", action="append", default=[], metavar="DIR",
                   help="add a folder to the import search path")
    p.add_argument("-Werror", "--werror", dest="werror", action="store_true",
                   help="treat warnings as errors")
    lim = p.add_argument_group("limits", "each protects a run against runaway input; raise one "
                                         "when a scene really needs more")
    for limit in LIMITS:
        lim.add_argument(limit.flag, dest=limit.field, type=_count, default=limit.default,
                         metavar="N", help=f"{limit.counts} (default {limit.default:,})")
    lim.add_argument("--max-seconds", type=_seconds, metavar="S",
                     help="stop a run that takes longer than S seconds (default: no limit)")
    p.add_argument("--sandbox", action="store_true",
                   help="for untrusted scenes: files confined to the scene's folder and the "
                        "stdlib, no excerpts of other files, limits on")
    p.add_argument("--allow-pov-io", action="store_true",
                   help="let raw POV-Ray SDL (render pov) use #fopen/#read/#write and #include "
                        "any file (refused with --sandbox)")
    anim = p.add_argument_group("animation", "a scene with `frames N` in its scene block is an "
                                             "animation; these choose its frames")
    anim.add_argument("--frame", type=_frame_number, metavar="K",
                      help="build only frame K (0 .. N-1): a still of that moment")
    anim.add_argument("--frames", dest="frames_arg", metavar="N|A..B",
                      help="the number of frames (overrides the scene's), or which of them "
                           "to make (A..B, both included)")
    anim.add_argument("--fps", type=_fps, metavar="F", help="frames per second (overrides the "
                                                              "scene's)")
    _run_options(p)


def _run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    p.add_argument("--debug", action="store_true", help="show Python tracebacks")


def build_parser(command: str | None) -> argparse.ArgumentParser:
    if command is None:
        p = argparse.ArgumentParser(
            prog="procc", usage=USAGE,
            description="Compile a .proc procedural scene to POV-Ray, OpenSCAD, meshes or a "
                        "rendered still.  'procc COMMAND --help' shows a command's options.")
        p.add_argument("--version", action=_Version,
                       help="show the versions of procc, its libraries and renderers")
        p.add_argument("file", help="the .proc scene")
        p.add_argument("-o", dest="outputs", action="append", required=True, metavar="OUT",
                       help=f"output file: {formats.listing()} (repeatable)")
        out = p.add_argument_group("rendering")
        out.add_argument("--renderer", choices=("povray", "openscad"), default="povray",
                         help="renderer for .png outputs")
        out.add_argument("--size", metavar="WxH",
                         help="image size of rendered stills, e.g. 320x240")
        out.add_argument("--quality", type=int, help="POV-Ray quality 0..11")
        out.add_argument("--scad-mode", choices=("auto", "csg", "mesh"), default="auto",
                         help="OpenSCAD output: readable CSG, one polyhedron, or chosen by size")
        farm = p.add_argument_group("rendering on a Dask cluster (docs/cluster.md)")
        farm.add_argument("--tiles", metavar="N|auto",
                          help="render each still as N row bands, in parallel, and stitch them")
        farm.add_argument("--workers", type=_count, metavar="N",
                          help="worker processes of the embedded cluster (default: one per core)")
        farm.add_argument("--scheduler", metavar="tcp://HOST:8786",
                          help="send the renders to this dask.distributed scheduler")
        _scene_options(p)
        return p
    if command == "watch":              # the compile command's options, and watch's own
        p = build_parser(None)
        p.prog, p.usage = "procc watch", None
        from procc.watch import add_arguments
        add_arguments(p)
        return p
    if command == "serve":              # as watch, with outputs optional (the page has its own)
        p = build_parser(None)
        p.prog, p.usage = "procc serve", None
        p._option_string_actions["-o"].required = False
        from procc.serve import add_arguments as serve_arguments
        serve_arguments(p)
        return p
    p = argparse.ArgumentParser(prog=f"procc {command}")
    if command == "eval":
        p.add_argument("expr", help="an expression, e.g. 'perlin(3.14, 42, 7)'")
        p.add_argument("--seed", type=int, default=0, help="the seed of random draws (1 +- 0.5)")
        _run_options(p)
        return p
    p.add_argument("file")
    if command == "dump":
        p.add_argument("--stage", choices=STAGES, required=True)
        p.add_argument("--object", help="the generator to dump (word, segments, state)")
        p.add_argument("--step", type=int, help="derivation step (word)")
    if command == "stats":
        p.add_argument("--json", action="store_true", help="one JSON object")
    if command == "params":
        p.add_argument("--json", action="store_true", help="a JSON list, one object a param")
    _scene_options(p)
    return p


def _parse_defines(items: list[str], sources: dict[str, str] | None = None) -> dict[str, Any]:
    from procc.compiler.expr import evaluate_const, Resolver
    from procc.dsl.transform import parse_expression
    out: dict[str, Any] = {}
    for raw in items:
        if "=" not in raw:
            raise ProcError(f"-D takes NAME=VALUE, got {raw!r}")
        name, text = raw.split("=", 1)
        name = name.strip()
        if not _is_name(name):
            raise ProcError(f"-D {raw}: {name!r} is not a name")
        if sources is not None:
            sources[f"<-D {name}>"] = text
        expr = parse_expression(text, f"<-D {name}>")
        out[name] = evaluate_const(expr, Resolver())
    return out


def _is_name(text: str) -> bool:
    return text.isidentifier() and text.isascii()


def _size(text: str | None, largest: int) -> tuple[int, int] | None:
    if text is None:
        return None
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ProcError(f"--size takes WxH like 320x240, got {text!r}") from None
    if not (1 <= w <= largest and 1 <= h <= largest):
        raise ProcError(f"--size {text}: width and height must be 1..{largest}",
                        hint="raise the limit with --max-image N" if max(w, h) > largest else None)
    return w, h


def options_from(args: argparse.Namespace, sources: dict[str, str] | None = None) -> Options:
    quality = getattr(args, "quality", None)
    if quality is not None and not 0 <= quality <= 11:
        raise ProcError("--quality must be 0..11")
    limits = {lim.field: getattr(args, lim.field) for lim in LIMITS}
    for lim in LIMITS:
        if lim.ceiling is not None and limits[lim.field] > lim.ceiling:
            raise ProcError(f"{lim.flag} can be at most {lim.ceiling:,}, got "
                            f"{limits[lim.field]:,}")
    count = None
    if args.frames_arg is not None:
        try:
            count, _, _ = animation.parse_range(args.frames_arg)
        except ValueError as err:
            raise ProcError(str(err)) from None
    opts = Options(seed=args.seed, defines=_parse_defines(args.defines, sources),
                   search=args.search, size=_size(getattr(args, "size", None), limits["max_image"]),
                   quality=quality, progress=not args.quiet, max_seconds=args.max_seconds,
                   sandbox=args.sandbox, allow_pov_io=getattr(args, "allow_pov_io", False),
                   frame=args.frame or 0, frames=count, fps=args.fps,
                   **limits)
    return sandbox.effective(opts)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C would be so that the same clean-up runs."""


@contextlib.contextmanager
def _stop_signals(max_seconds: float | None) -> Iterator[None]:
    """SIGINT and SIGTERM raise KeyboardInterrupt (Terminated for the second) in the main
    thread, wherever the run is, and so does the ``--max-seconds`` budget (OutOfTime, by
    ``errors.time_limit``, the mechanism the API uses too), so every temporary file is
    removed and every renderer stopped on the way out.  A signal that comes while that
    clean-up runs is ignored (it must finish).  SIGINT stays ignored if it was ignored when
    procc started (a background job).  Outside the main thread no handler is installed and
    the budget is checked where long work checks it."""
    if threading.current_thread() is not threading.main_thread():
        with time_limit(max_seconds):
            yield
        return
    reset_stop()

    def raiser(kind: type[KeyboardInterrupt]) -> Callable[[int, Any], None]:
        def handler(signum: int, frame: Any) -> None:
            if claim_stop():
                raise kind()
        return handler

    wanted = {signal.SIGTERM: raiser(Terminated)}
    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        wanted[signal.SIGINT] = raiser(KeyboardInterrupt)
    old = {sig: signal.signal(sig, fn) for sig, fn in wanted.items()}
    try:
        with time_limit(max_seconds):
            yield
    finally:
        for sig, fn in old.items():
            signal.signal(sig, fn)


def disarm_deadline() -> None:
    """Cancel the ``--max-seconds`` budget: the outputs are about to be installed."""
    disarm()


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["lsp"]:             # the language server speaks JSON-RPC on stdio
        if argv[1:] in ([], ["--stdio"]):
            from procc.lsp import main as serve_lsp
            return serve_lsp()
        print("procc lsp takes no arguments (it speaks the Language Server Protocol on "
              "stdin and stdout)", file=sys.stderr)
        return 2
    command = argv[0] if argv and argv[0] in COMMANDS else None
    rest = argv[1:] if command else argv
    if command == "eval":
        rest = _expression_first(rest)
    args = build_parser(command).parse_args(rest)
    progress.set_enabled(False if args.quiet else None)
    sources: dict[str, str] = {}
    budget = getattr(args, "max_seconds", None)
    if command in ("watch", "serve"):
        budget = None                   # watch keeps the budget per rebuild, not for itself
    elif budget is None and getattr(args, "sandbox", False):
        budget = sandbox.DEFAULT_SECONDS          # untrusted input: the time limit is on
    rc = _guarded(command, args, sources, budget)
    if rc:
        # an error's traceback keeps the meshing's manifold3d objects alive in reference
        # cycles: free them now, or nanobind reports them as leaked when Python exits
        gc.collect()
    return rc


def _guarded(command: str | None, args: argparse.Namespace, sources: dict[str, str],
             budget: float | None) -> int:
    """``run``, with every way it can fail turned into a message and an exit status."""
    try:
        with _stop_signals(budget):
            return run(command, args, sources)
    except ProcError as err:
        print(format_error(err, {**_sources_of(err, args), **sources}), file=sys.stderr)
        if args.debug:
            traceback.print_exc()
        return 1
    except OutOfTime as err:          # between the API's calls (which raise LimitExceeded)
        print(format_error(out_of_time(err.seconds), {}), file=sys.stderr)
        return 1
    except Terminated:
        print("procc: terminated", file=sys.stderr)
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        print("procc: interrupted", file=sys.stderr)
        return 128 + signal.SIGINT
    except BrokenPipeError:           # `procc dump … | head`: the reader has gone; not an error
        with contextlib.suppress(OSError):
            sys.stdout = open(os.devnull, "w")
        return 0
    except MemoryError:                # outside a generator (which reports its own)
        print(format_error(out_of_memory("this run", getattr(args, "max_memory", None)), {}),
              file=sys.stderr)
        return 1
    except Exception as err:  # an internal error: a bug in procc, reported as such
        if args.debug:
            traceback.print_exc()
        print(f"procc: internal error: {type(err).__name__}: {err}\n"
              f"  this is a bug in procc; run again with --debug for the traceback",
              file=sys.stderr)
        return 2


def _expression_first(argv: list[str]) -> list[str]:
    """Let `procc eval -2^2` mean the expression: an argument starting with '-' that is not an
    option (a digit, a bracket, a point after the dash) is passed after '--'."""
    takes_value = {"--seed"}
    skip = False
    for i, a in enumerate(argv):
        if skip:
            skip = False
            continue
        if a == "--":
            return argv
        if a in takes_value:
            skip = True
        elif len(a) > 1 and a[0] == "-" and a[1] != "-" and a[1] not in "qh":
            return argv[:i] + argv[i + 1:] + ["--", a]
    return argv


def _sources_of(err: ProcError, args: argparse.Namespace | None = None) -> dict[str, str]:
    """The files an error points into that may be shown in its caret display (see
    procc/sandbox.py: procc sources only; under --sandbox only those of the scene's folder)."""
    boxed = bool(getattr(args, "sandbox", False))
    root = sandbox.root_of(args.file) if boxed and args is not None else None
    return sandbox.excerpt_sources(err, boxed, root)


def run(command: str | None, args: argparse.Namespace, sources: dict[str, str]) -> int:
    if command == "eval":
        return cmd_eval(args, sources)
    opts = options_from(args, sources)
    if command == "watch":
        from procc.watch import watch_args
        return watch_args(args, opts)
    if command == "serve":
        from procc.serve import serve_args
        return serve_args(args, opts)
    if command is None:
        return cmd_compile(args, opts, sources)
    if command == "check":
        from procc import api
        diags = api.diagnose(args.file, opts)
        for d in api.capped(diags):
            print(format_error(d, {**_sources_of(d, args), **sources}), file=sys.stderr)
        if any(d.kind == "error" or args.werror for d in diags):
            return 1
        if not args.quiet:
            print(f"{args.file}: ok")
        return 0
    if command == "dump":
        return cmd_dump(args, opts)
    if command == "params":
        return cmd_params(args, opts)
    return cmd_stats(args, opts, sources)


def _build(args: argparse.Namespace, opts: Options, sources: dict[str, str]) -> Any:
    from procc import api
    """The scene; its warnings printed (``-Werror``: an error, exit 1, nothing written)."""
    with progress.stage(f"build {args.file}"):
        scene = api.build(args.file, opts)
    shown = api.capped(list(scene.warnings))
    for w in shown:
        print(format_error(w, {**_sources_of(w, args), **sources}), file=sys.stderr)
    if scene.warnings and args.werror:
        n = len(scene.warnings)
        raise ProcError(f"{n} warning{'s' if n > 1 else ''} treated as errors (-Werror)")
    return scene


def cmd_compile(args: argparse.Namespace, opts: Options, sources: dict[str, str]) -> int:
    for out in args.outputs:
        if formats.extension(out) not in formats.FORMATS and not animation.is_video(out):
            raise ProcError(f"cannot tell the output format of {out!r}",
                            hint=f"use one of: {formats.listing(', ')} "
                                 f"{' '.join(animation.VIDEO_EXTENSIONS)}")
    moving = [o for o in args.outputs if animation.is_pattern(o) or animation.is_video(o)]
    if args.frame is not None and moving:
        raise ProcError(f"--frame {args.frame} makes one still: write it to a plain file name, "
                        f"not {moving[0]!r}")
    if not moving and args.frames_arg is None:
        scene = _build(args, opts, sources)
        if scene.frames > 1 and args.frame is None:
            raise ProcError(f"{args.file} is an animation of {scene.frames} frames: write it to "
                            f"a frame pattern (frames/f%04d.png) or a video (.gif, .mp4, .webm)",
                            hint="or make one still of it with --frame K")
        if args.frame is not None and args.frame >= scene.frames:
            raise ProcError(f"--frame {args.frame}: the animation has frames 0 to "
                            f"{scene.frames - 1}")
        _write_outputs(args, scene, {o: o for o in args.outputs}, opts)
        if not args.quiet:
            for out in still_order(args.outputs):
                print(f"wrote {out}", file=sys.stderr)
        return 0
    return _animate(args, opts, sources, moving)


def still_order(outputs: list[str]) -> list[str]:
    """Files first, stills last: a still renders from the .pov this run wrote, never a stale
    one."""
    return sorted(outputs, key=lambda o: o.lower().endswith(".png"))


def _write_outputs(args: argparse.Namespace, scene: Any, paths: dict[str, str],
                   opts: Options) -> None:
    """Write ``scene`` to ``paths`` (requested output -> file), all or nothing: every output
    and asset is staged, and installed only when all succeeded."""
    from procc import api
    targets = still_order(list(paths.values()))
    povs = [t for t in targets if t.lower().endswith(".pov")]
    farm = getattr(args, "tiles", None) is not None or getattr(args, "scheduler", None)
    from procc.errors import collect_warnings
    with files.Staging() as st, collect_warnings() as found:
        for out in targets:
            if out.lower().endswith(".png") and farm and args.renderer == "povray":
                _render_on_cluster(args, scene, opts, st.path(out))
            elif out.lower().endswith(".png"):
                pov = povs[0] if povs and args.renderer == "povray" else None
                api.render(scene, out, renderer=args.renderer, size=opts.size,
                           quality=opts.quality, pov_path=pov, quiet=args.quiet,
                           scad_mode=args.scad_mode, staging=st)
            else:
                with progress.stage(f"write {out}"):
                    api.write(scene, out, scad_mode=args.scad_mode, staging=st)
        # what a backend leaves out (raw POV-Ray SDL in an .scad or .stl), before anything is
        # installed: -Werror writes nothing
        for w in found:
            print(format_error(w, _sources_of(w, args)), file=sys.stderr)
        if found and args.werror:
            raise ProcError(f"{len(found)} warning{'s' if len(found) > 1 else ''} treated as "
                            "errors (-Werror)")
        disarm_deadline()
        st.commit()


def _render_on_cluster(args: argparse.Namespace, scene: Any, opts: Options, target: str) -> None:
    """One still as row bands on a Dask cluster (embedded, or --scheduler), stitched."""
    from procc import api, cluster
    tiles: int | str = "auto"
    if args.tiles not in (None, "auto"):
        try:
            tiles = int(args.tiles)
        except ValueError:
            raise ProcError(f"--tiles takes a number or auto, not {args.tiles!r}") from None
        if tiles < 1:
            raise ProcError("--tiles takes at least 1")
    size = opts.size or scene.size
    job = cluster.Job(api.emit(scene, "pov"), api.pov_assets(scene), tuple(size),
                      opts.quality or scene.quality, scene.antialias,
                      name=os.path.basename(target).rsplit(".", 1)[0] + ".pov")
    with progress.Progress("render tiles", 1) as bar, \
            cluster.cluster(args.scheduler, args.workers) as client:
        def tick(done: int, total: int) -> None:
            bar.total = float(total)
            bar.update(done)
        png = cluster.render_still(client, job, tiles, tick)
    files.put(target, png)


def _animate(args: argparse.Namespace, opts: Options, sources: dict[str, str],
             outputs: list[str]) -> int:
    """Frame patterns and videos: every frame of the selection, then the videos.  With
    --workers, --scheduler or --tiles the frames' stills are rendered on a Dask cluster
    while the next frames are built (the simulation stays in this process)."""
    from procc import api
    import dataclasses
    plain = [o for o in args.outputs if o not in outputs]
    if plain:
        raise ProcError(f"an animation writes frame patterns (frames/f%04d.png) and videos; "
                        f"{plain[0]!r} is neither", hint="make one still with --frame K")
    program = api.check(args.file, opts)
    first = api.build(program, dataclasses.replace(opts, check_only=True))
    count, start, stop = (animation.parse_range(args.frames_arg) if args.frames_arg
                          else (None, 0, None))
    if start >= first.frames:
        raise ProcError(f"--frames {args.frames_arg}: the animation has frames 0 to "
                        f"{first.frames - 1}")
    frames = animation.Frames(first.frames, first.fps, start, stop)

    farm = bool(args.tiles or args.scheduler or args.workers) and args.renderer == "povray"
    if farm:
        from procc import cluster
    submitted: list[tuple[Any, str]] = []            # (future, png path) on the cluster

    def write_frame(fopts: Options, paths: dict[str, str]) -> set[str] | None:
        scene = api.build(program, fopts)
        for w in api.capped(list(scene.warnings)):
            if fopts.frame == frames.first:          # a warning once, not once per frame
                print(format_error(w, {**_sources_of(w, args), **sources}), file=sys.stderr)
        if scene.warnings and args.werror:
            raise ProcError(f"frame {fopts.frame}: warnings treated as errors (-Werror)")
        stills = {k: v for k, v in paths.items() if v.lower().endswith(".png")} if farm else {}
        rest = {k: v for k, v in paths.items() if k not in stills}
        if rest:
            _write_outputs(args, scene, rest, fopts)
        for png in stills.values():                  # rendered on the cluster, written later
            job = cluster.Job(api.emit(scene, "pov"), api.pov_assets(scene),
                              tuple(fopts.size or scene.size), fopts.quality or scene.quality,
                              scene.antialias, name=os.path.basename(png)[:-4] + ".pov")
            submitted.append((client.submit(cluster.render_job, job, pure=False,
                                            retries=cluster.RETRIES), png))
        return set(stills.values()) or None

    def finish() -> Any:
        futures = [f for f, _ in submitted]
        where = {f.key: png for f, png in submitted}
        with progress.Progress("render frames", max(len(futures), 1)) as bar:
            for fut, png in cluster.completed(client, futures, lambda d, t: bar.update(d)):
                files.write_bytes(where[fut.key], png)
                fut.release()
                yield where[fut.key]

    with (cluster.cluster(args.scheduler, args.workers) if farm
          else contextlib.nullcontext()) as client:
        written = animation.run(outputs, opts, frames, program.sources, write_frame,
                                extra=[args.renderer, args.scad_mode], finish=finish)
    if not args.quiet:
        n = len(frames.numbers)
        for out in outputs:
            what = out if animation.is_video(out) else f"{n} frame{'s' if n != 1 else ''} " \
                f"{animation.frame_path(out, frames.numbers[0])} .. " \
                f"{animation.frame_path(out, frames.numbers[-1])}"
            print(f"wrote {what}", file=sys.stderr)
    del written
    return 0


def cmd_eval(args: argparse.Namespace, sources: dict[str, str] | None = None) -> int:
    from procc.compiler.expr import Resolver, evaluate_const
    from procc.dsl.transform import parse_expression
    if sources is not None:
        sources["<eval>"] = args.expr
    expr = parse_expression(args.expr, "<eval>")
    from procc.settings import derive_rng
    v = evaluate_const(expr, Resolver(), derive_rng(args.seed, "<eval>"))
    print(format_value(v))
    return 0


def format_value(v: Any) -> str:
    from procc.compiler.expr import CallValue, Symbol
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (int, float, np.floating)):
        return f"{float(v):.17g}"
    if isinstance(v, np.ndarray):
        if v.ndim == 0:
            return f"{float(v):.17g}"
        if v.ndim == 1:
            return "[" + ", ".join(f"{float(c):.17g}" for c in v) + "]"
        return "[" + ", ".join(format_value(r) for r in v) + "]"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, Symbol):
        return v.name
    if isinstance(v, CallValue):
        return f"{v.name}(…)"
    return str(v)


def cmd_stats(args: argparse.Namespace, opts: Options, sources: dict[str, str]) -> int:
    from procc.stats import scene_stats
    scene = _build(args, opts, sources)
    report = scene_stats(scene)
    if args.json:
        print(json.dumps(report, indent=None, sort_keys=True))
        return 0
    for obj in report["objects"]:
        head = f"{obj['name']} ({obj['kind']})"
        rest = ", ".join(f"{k} {_short(v)}" for k, v in obj.items() if k not in ("name", "kind"))
        print(f"{head}: {rest}")
    for sol in report["solids"]:
        if sol.get("meshed"):
            rest = ", ".join(f"{k} {_short(v)}" for k, v in sol.items()
                             if k not in ("name", "meshed"))
            print(f"{sol['name']} (solid): {rest}")
    if not report["objects"] and not report["solids"]:
        print("nothing placed in this scene")
    elif report["bbox"] is not None:
        print(f"scene: {len(report['placements'])} placed, world bbox {_short(report['bbox'])}")
    return 0


def _short(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        return "[" + ", ".join(_short(x) for x in v) + "]"
    return str(v)


def cmd_params(args: argparse.Namespace, opts: Options) -> int:
    """The params of FILE (with -D values) as an aligned table, or as JSON with --json."""
    from procc import api
    from procc.compiler.scope import show_value
    rows = api.params(args.file, opts)
    if args.json:
        print(json.dumps(rows))
        return 0
    if not rows:
        print(f"{args.file} declares no params")
        return 0
    table = [("name", "value", "range", "step", "description")]
    for r in rows:
        rng = r["range"]
        table.append((r["name"], show_value(r["value"]),
                      "-" if rng is None else f"{show_value(rng[0])}..{show_value(rng[1])}",
                      "-" if r["step"] is None else show_value(r["step"]),
                      r["description"] or "-"))
    widths = [max(len(row[i]) for row in table) for i in range(4)]
    for row in table:
        print("  ".join(c.ljust(w) for c, w in zip(row, widths)) + "  " + row[4])
    return 0


def cmd_dump(args: argparse.Namespace, opts: Options) -> int:
    from procc import dump
    print(dump.dump(args.file, args.stage, opts, obj=args.object, step=args.step), end="")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
