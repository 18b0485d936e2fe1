"""``procc watch``: the authoring loop.  Rebuild a scene whenever one of its files changes, show
a fast preview still first, then write the full outputs.

:func:`watch` watches the scene file, every file it imports (read again after every build, as
imports can change) and the images and meshes it reads, with the ``watchfiles`` library (the
folders of those files, not the files themselves, so an editor that saves by renaming a new
file over the old one is seen too).  On each change:

1. the scene is built again; an error is printed with its caret display (as ``procc`` prints
   it) and the watcher goes on waiting: a user error never ends it;
2. a preview still is written over each ``.png`` output: a quarter of the image size (at
   least :data:`PREVIEW_MIN_WIDTH` pixels wide), POV-Ray quality :data:`PREVIEW_QUALITY`, no
   antialiasing (skipped when it would be as large as the full still);
3. the full outputs are written, all or nothing (``procc.files.Staging``), as ``procc FILE -o
   OUT`` writes them.

A change that comes while the preview or the full outputs are being made stops that work (the
renderer is killed, every temporary file removed, the old outputs left as they were) and
starts again with the new text.  A build itself is never stopped half-way (its caches must
stay whole): a change during a build starts the next build as soon as it ends, without
rendering the old one.  Stopping works by a signal (``SIGUSR1``) that the watching thread
sends to the main thread, where it raises :class:`Superseded`, a ``KeyboardInterrupt`` as
Ctrl-C is, so every clean-up Ctrl-C runs runs too; outside the main thread nothing is stopped
half-way and the next build waits for the outputs.

A caller that shows the builds elsewhere (``procc serve``, procc/serve.py) passes
:class:`Hooks`: it is told of each build, error and output, may set the options of the next
build and ask for one, and may do more work on each scene after its outputs (stopped by a
newer change as the outputs are).

Ctrl-C (SIGINT) or SIGTERM stops the watcher cleanly: the work under way is stopped the same
way, no partial file is left, and :func:`watch` returns 0.

The builds share one ``Options.session``: the evaluator keeps there the build of each
declaration that does not depend on the animation clock, under a digest of the declaration's
content and of everything it names (``procc.compiler.clock.fingerprint``), so a save rebuilds
only the declarations it changed (``procc.compiler.evaluate.SESSION_CHECKS_CONTENT``).  The
session is emptied when an image or mesh the scene reads changes (a declaration's text does
not show a file's content), and the state of simulations (kept per frame of an animation)
never outlives one build.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import queue
import shutil
import signal
import sys
import threading
import time
import traceback
from types import FrameType
from typing import Any, Callable, Iterator, TextIO

from procc import animation, api, formats, progress, sandbox
from procc.dsl.imports import Program
from procc.dsl.imports import read_source
from procc.errors import (OutOfTime, ProcError, ProcErrors, disarm, format_error,
                          out_of_memory, out_of_time, time_limit)
from procc.files import Staging
from procc.settings import Options

PREVIEW_SHARE = 0.25        # the preview's width (and height) as a share of the full still's
PREVIEW_MIN_WIDTH = 160     # pixels: a preview is never narrower (nor wider than the still)
PREVIEW_QUALITY = 4         # POV-Ray quality of a preview: shadows, no reflections or media
DEBOUNCE_MS = 1600          # watchfiles: the longest a burst of changes is gathered for
STEP_MS = 40                # watchfiles: a burst ends after this long without a change
RUST_TIMEOUT_MS = 250       # watchfiles: how often a watching thread looks up from waiting
CANCEL_SIGNAL = getattr(signal, "SIGUSR1", None)
REBUILD = "<rebuild>"       # the change that Hooks.started's rebuild() queues (not a file)


class Hooks:
    """What a watch tells and asks besides its messages and outputs (``procc serve`` shows
    its builds on a page).  Every method is called in the thread that runs :func:`watch`,
    except ``rebuild`` (given to :meth:`started`), which any thread may call; the defaults do
    nothing."""

    outputs: tuple[str, ...] = ()
    """The caller's own outputs: written with the others, not named in the messages."""

    def started(self, rebuild: Callable[[], None]) -> None:
        """The watching starts.  ``rebuild()`` asks for a build as a change of a file does
        (the preview or outputs under way are stopped)."""

    def options(self, options: Options) -> Options:
        """The Options of the next build, from those of the last (e.g. another frame)."""
        return options

    def building(self) -> None:
        """A build starts."""

    def problem(self, text: str, error: bool) -> None:
        """An error (the build made nothing) or a warning, as the watch prints it."""

    def built(self, scene: Any) -> None:
        """The build made ``scene`` (its warnings were told); its outputs come next."""

    def wrote(self, outputs: list[str], preview: bool) -> None:
        """The preview stills, or all the outputs, are written (installed)."""

    def finish(self, scene: Any) -> None:
        """After the outputs: more work on ``scene``.  A newer change stops it (by raising
        :class:`Superseded` in it, in the main thread); it should tell its own ProcErrors."""


class Superseded(KeyboardInterrupt):
    """A newer change stops the preview or the outputs under way.  A KeyboardInterrupt, as
    Ctrl-C is, so that no ``except Exception`` stops it and every renderer is stopped and
    every temporary file removed on the way out (procc/renderers.py, procc/files.py)."""


def watch(path: str, outputs: list[str], options: Options | None = None, *,
          renderer: str = "povray", scad_mode: str = "auto", preview: bool = True,
          once_after: int | None = None, quiet: bool = False, werror: bool = False,
          debug: bool = False, reuse_builds: bool | None = None,
          stop: threading.Event | None = None, stream: TextIO | None = None,
          hooks: Hooks | None = None) -> int:
    """Watch ``path`` and its files and write ``outputs`` again whenever one changes (see the
    module's text).  Returns 0 when stopped by Ctrl-C, SIGTERM or ``stop``.

    ``options``: the Options of every build (seed, ``-D`` values, size, quality, limits; its
    ``max_seconds`` is the budget of each rebuild, not of the watching); ``renderer`` and
    ``scad_mode`` as for ``procc -o``.  ``preview``: write the fast preview still first.
    ``once_after``: stop after that many rebuilds that followed a change (0: build once and
    stop), returning 0 if the last one wrote its outputs, else 1.  ``quiet``: only errors and
    warnings are printed.  ``werror``: warnings are errors (nothing written).  ``debug``: an
    internal error's traceback.  ``reuse_builds``: keep the builds of unchanged declarations
    from one rebuild to the next (default: when the evaluator's cache checks content).
    ``stop``: an event that ends the watching when set (from another thread).  ``stream``:
    where messages go (default ``sys.stderr``).  ``hooks``: see :class:`Hooks`.

    Raises ProcError before watching when an output cannot be written by a watch (a frame
    pattern or a video, an unknown format) or the scene file does not exist."""
    w = _Watcher(path, list(outputs), options or Options(), renderer=renderer,
                 scad_mode=scad_mode, preview=preview, once_after=once_after, quiet=quiet,
                 werror=werror, debug=debug, reuse_builds=reuse_builds, stop=stop,
                 stream=stream, hooks=hooks)
    return w.run()


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options ``procc watch`` has besides those of ``procc FILE -o OUT``."""
    p.add_argument("--no-preview", dest="preview", action="store_false",
                   help="no fast preview still before the full one")
    p.add_argument("--once-after", type=int, metavar="N", help=argparse.SUPPRESS)


def watch_args(args: argparse.Namespace, opts: Options) -> int:
    """``procc watch FILE -o OUT …``: :func:`watch` with the command line's arguments (the
    parser of ``procc FILE -o OUT`` plus :func:`add_arguments`) and its Options."""
    return watch(args.file, args.outputs, opts, renderer=args.renderer,
                 scad_mode=args.scad_mode, preview=getattr(args, "preview", True),
                 once_after=getattr(args, "once_after", None), quiet=args.quiet,
                 werror=args.werror, debug=args.debug)


def main(argv: list[str] | None = None) -> int:
    """``python -c "from procc.watch import main; main()" FILE -o OUT …``: the watch command
    on its own, with the options of ``procc FILE -o OUT``."""
    from procc import cli
    p = cli.build_parser(None)
    p.prog, p.usage = "procc watch", None
    add_arguments(p)
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    progress.set_enabled(False if args.quiet else None)
    sources: dict[str, str] = {}
    try:
        return watch_args(args, cli.options_from(args, sources))
    except ProcError as err:
        print(format_error(err, sources), file=sys.stderr)
        return 1
    except KeyboardInterrupt:           # before the watching started
        return 0


# ---------------------------------------------------------------------------------------------


@dataclasses.dataclass
class _Watched:
    """The files a build used: the scene, its imports and the files it reads (real paths)."""

    main: str
    imports: frozenset[str] = frozenset()
    reads: frozenset[str] = frozenset()

    def all(self) -> frozenset[str]:
        return frozenset({self.main}) | self.imports | self.reads

    def folders(self) -> set[str]:
        return {os.path.dirname(p) for p in self.all()}


def _real(path: str) -> str:
    return os.path.realpath(os.path.abspath(path))


def _signature(path: str) -> tuple[int, int, int] | None:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_mtime_ns, st.st_size, st.st_ino


@contextlib.contextmanager
def _recording_reads(found: set[str]) -> Iterator[None]:
    """Within the block, every file the scene reads (``import``, ``image()``, ``mesh()``, a
    material's ``image``) is added to ``found``: each of them is asked about through
    ``procc.sandbox.check`` before it is opened, sandbox or not, so that is where they are
    seen."""
    real_check = sandbox.check

    def check(path: str, root: str | None, *rest: Any, **kw: Any) -> None:
        found.add(_real(path))
        real_check(path, root, *rest, **kw)

    sandbox.check = check               # type: ignore[assignment]
    try:
        yield
    finally:
        sandbox.check = real_check      # type: ignore[assignment]


def _text_of(path: str) -> str | None:
    try:
        return read_source(path)
    except (OSError, ProcError):
        return None


def _content_checked() -> bool:
    from procc.compiler import evaluate
    return bool(getattr(evaluate, "SESSION_CHECKS_CONTENT", False))


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


class _Watcher:
    """One run of :func:`watch`: the main loop (building and writing, in the calling thread)
    and the watching threads (one per group of folders, started as builds find them), which
    queue the changed files and stop a render under way."""

    def __init__(self, path: str, outputs: list[str], options: Options, *, renderer: str,
                 scad_mode: str, preview: bool, once_after: int | None, quiet: bool,
                 werror: bool, debug: bool, reuse_builds: bool | None,
                 stop: threading.Event | None, stream: TextIO | None,
                 hooks: Hooks | None = None) -> None:
        self.path = path
        self.hooks = hooks or Hooks()
        self.named = list(outputs)                 # the outputs the messages name
        self.outputs = [*outputs, *self.hooks.outputs]
        self.session: dict[Any, Any] = {}
        self.options = dataclasses.replace(sandbox.effective(options), session=self.session)
        self.renderer = renderer
        self.scad_mode = scad_mode
        self.preview = preview
        self.once_after = once_after
        self.quiet = quiet
        self.werror = werror
        self.debug = debug
        self.reuse = _content_checked() if reuse_builds is None else reuse_builds
        self.stop = stop if stop is not None else threading.Event()
        self.stream = stream
        self.changes: queue.Queue[set[str]] = queue.Queue()
        self.watched = _Watched(_real(path))
        self.shown: tuple[frozenset[str], frozenset[str]] | None = None   # what was announced
        self.broken = False            # the last build failed: any .proc file may be the fix
        self.folders: set[str] = set()                # folders a watching thread watches
        self.threads: list[tuple[threading.Thread, threading.Event]] = []
        self.signatures: dict[str, tuple[int, int, int] | None] = {}
        self.main_thread = threading.current_thread() is threading.main_thread()
        self.cancellable = False       # the preview or outputs under way may be stopped
        self.cleaning = False          # a stop is being cleaned up: a signal waits for its end
        self.stopping = False          # Ctrl-C or SIGTERM came during a clean-up
        self.root = sandbox.root_of(path) if self.options.sandbox else None

    # -- messages --
    def _print(self, text: str) -> None:
        print(text, file=self.stream or sys.stderr, flush=True)

    def _say(self, text: str) -> None:
        if not self.quiet:
            self._print(text)

    def _show(self, err: ProcError, prog: Program | None) -> None:
        if isinstance(err, ProcErrors):
            err = ProcErrors(api.capped(list(err.errors)))
        boxed = self.options.sandbox
        texts = sandbox.excerpt_sources(err, boxed, self.root)
        if prog is not None:        # the texts this build read, not what is on disk by now
            texts.update({p: t for p, t in prog.sources.items()
                          if p in texts or sandbox.may_show(p, boxed, self.root)})
        self._problem(format_error(err, texts), getattr(err, "kind", "error") != "warning")

    def _problem(self, text: str, error: bool) -> None:
        self._print(text)
        self.hooks.problem(text, error)

    # -- the loop --
    def run(self) -> int:
        self._check_outputs()
        try:
            import watchfiles  # noqa: F401
        except ImportError:
            raise ProcError("procc watch needs the watchfiles library",
                            hint="install it: pip install watchfiles") from None
        if not os.path.isfile(self.path):
            raise ProcError(f"no such file: {self.path}")
        main = self.watched.main
        self.signatures = {main: _signature(main)}
        self._follow({os.path.dirname(main)})      # a change during the first build is seen
        self.hooks.started(lambda: self._changed({REBUILD}))
        with self._signals():
            try:
                return self._loop()
            except KeyboardInterrupt:
                self._say("procc: stopped watching")
                return 0
            finally:
                self._stop_threads()

    def _loop(self) -> int:
        """The first build, then one for each change; the result once ``once_after`` is
        reached."""
        ok = self._cycle(time.monotonic(), {self.watched.main})
        rebuilds = 0
        while self.once_after is None or rebuilds < self.once_after:
            changed = self._wait()
            if changed is None:
                self._say("procc: stopped watching")
                return 0
            rebuilds += 1
            ok = self._cycle(time.monotonic(), changed)
        return 0 if ok else 1

    def _wait(self) -> set[str] | None:
        """The files changed since the last build (waiting for one), or None when stopped."""
        while True:
            if self.stop.is_set() or self.stopping:
                return None
            try:
                changed = set(self.changes.get(timeout=0.2))
            except queue.Empty:
                continue
            return changed | self._drain()

    def _drain(self) -> set[str]:
        out: set[str] = set()
        with contextlib.suppress(queue.Empty):
            while True:
                out |= self.changes.get_nowait()
        return out

    def _cycle(self, t0: float, changed: set[str]) -> bool:
        """One build and its outputs; whether they were written."""
        try:
            with time_limit(self.options.max_seconds):
                scene = self._build(changed)
                if scene is None or not self.changes.empty():
                    return False                # failed, or already out of date
                pngs = [o for o in self.outputs if formats.extension(o) == "png"]
                if self.preview and pngs:
                    self._write_preview(scene, pngs, t0)
                self._write_outputs(scene, t0)
                with self._stoppable():
                    self.hooks.finish(scene)
                return True
        except Superseded:
            self.cleaning = False
            if self.stopping:
                raise KeyboardInterrupt from None
            return False
        except ProcError as err:
            self._show(err, None)
        except OutOfTime as err:
            self._show(out_of_time(err.seconds), None)
        except MemoryError:
            self._show(out_of_memory("this build", self.options.max_memory), None)
        except Exception as err:        # a bug in procc: said so, and the watching goes on
            if self.debug:
                traceback.print_exc(file=self.stream or sys.stderr)
            self._problem(f"procc: internal error: {type(err).__name__}: {err}\n"
                          f"  this is a bug in procc; run again with --debug for the "
                          f"traceback", True)
        finally:
            self.cancellable = False
        return False

    # -- building --
    def _build(self, changed: set[str]) -> Any:
        """The scene, or None after printing why there is none."""
        self.options = self.hooks.options(self.options)
        self.hooks.building()
        if not self.reuse or changed & self.watched.reads:
            self.session.clear()
        else:                   # only declarations' builds outlive a build (no simulations)
            for key in [k for k in self.session if not (isinstance(k, tuple) and k
                                                        and k[0] == "built")]:
                del self.session[key]
        reads: set[str] = set()
        prog: Program | None = None
        try:
            with _recording_reads(reads):
                prog = api.load(self.path, options=self.options)
                scene = api.build(prog, self.options)
        except ProcError as err:
            self.broken = True
            self._track(prog, reads)
            self._show(err, prog)
            return None
        except BaseException:
            self._track(prog, reads)
            raise
        self._track(prog, reads)
        self.broken = False
        for w in api.capped(list(scene.warnings)):
            self._show(w, prog)
        if scene.warnings and self.werror:
            n = len(scene.warnings)
            self._show(ProcError(f"{_plural(n, 'warning')} treated as errors (-Werror)"),
                       prog)
            self.broken = True
            return None
        self.hooks.built(scene)
        return scene

    def _track(self, prog: Program | None, reads: set[str]) -> None:
        """Watch what the build used: the modules it loaded (those it had before when it
        could not load them) and the files it read; announce a new set."""
        main = self.watched.main
        if prog is not None:
            imports = frozenset(_real(p) for p in prog.sources if not p.startswith("<")) - {main}
        else:
            imports = self.watched.imports
        outs = {_real(o) for o in self.outputs}
        reads = {r for r in reads if r not in imports and r != main and r not in outs}
        self.watched = _Watched(main, imports, frozenset(reads))
        self.signatures = {p: _signature(p) for p in self.watched.all()}
        self._follow(self.watched.folders() - self.folders)
        if prog is not None:        # saved again while it was read: build again
            stale = {_real(p) for p, text in prog.sources.items()
                     if not p.startswith("<") and _text_of(p) != text}
            if stale:
                self.changes.put(stale)
        now = (self.watched.imports, self.watched.reads)
        if now != self.shown:
            self.shown = now
            parts = [_plural(len(now[0]), "import")] if now[0] else []
            parts += [_plural(len(now[1]), "file") + " it reads"] if now[1] else []
            more = f" (and {', '.join(parts)})" if parts else ""
            stop = "; Ctrl-C to stop" if self.main_thread else ""
            self._say(f"procc: watching {self.path}{more}{stop}")

    # -- the files: watching threads --
    def _follow(self, folders: set[str]) -> None:
        """Start a watching thread for ``folders`` (not watched yet)."""
        folders = {f for f in folders if os.path.isdir(f)}
        if not folders:
            return
        self.folders |= folders
        done = threading.Event()
        t = threading.Thread(target=self._watch_folders, args=(sorted(folders), done),
                             name="procc-watch", daemon=True)
        self.threads.append((t, done))
        t.start()

    def _accept(self, change: Any, path: str) -> bool:
        """watchfiles' filter: the files the last build used, and while it failed any .proc
        file (an import that was missing may have been made)."""
        return path in self.signatures or (self.broken and path.endswith(".proc"))

    def _watch_folders(self, folders: list[str], done: threading.Event) -> None:
        import watchfiles
        armed = False
        try:
            for found in watchfiles.watch(*folders, watch_filter=self._accept,
                                          debounce=DEBOUNCE_MS, step=STEP_MS,
                                          stop_event=_Either(done, self.stop),
                                          rust_timeout=RUST_TIMEOUT_MS, yield_on_timeout=True,
                                          raise_interrupt=False, recursive=False):
                paths = {p for _, p in found}
                if not armed:      # the first answer: changes made before the watch began
                    armed = True
                    paths |= {p for p, sig in list(self.signatures.items())
                              if os.path.dirname(p) in folders and _signature(p) != sig}
                if paths:
                    self._changed(paths)
        except Exception as err:  # the folder went away, or the system's watches ran out
            self._print(f"procc: cannot watch {', '.join(folders)}: {err}")

    def _changed(self, paths: set[str]) -> None:
        """(A watching thread.)  Queue the change; stop the preview or outputs under way."""
        self.changes.put(paths)
        if self.cancellable and self.main_thread and CANCEL_SIGNAL is not None:
            with contextlib.suppress(OSError, ValueError):
                signal.pthread_kill(threading.main_thread().ident or 0, CANCEL_SIGNAL)

    def _stop_threads(self) -> None:
        for _, done in self.threads:
            done.set()
        for t, _ in self.threads:
            t.join(timeout=2.0)

    # -- signals --
    @contextlib.contextmanager
    def _signals(self) -> Iterator[None]:
        """In the main thread: CANCEL_SIGNAL raises Superseded while the preview or outputs
        may be stopped; SIGINT and SIGTERM raise KeyboardInterrupt (one that comes while an
        earlier stop is cleaned up waits for its end)."""
        if not self.main_thread:
            yield
            return

        def cancel(signum: int, frame: FrameType | None) -> None:
            if self.cancellable and not self.cleaning:
                self.cancellable = False
                self.cleaning = True
                raise Superseded()

        def interrupt(signum: int, frame: FrameType | None) -> None:
            self.stopping = True
            if self.cleaning:
                return
            self.cleaning = True
            raise KeyboardInterrupt()

        wanted: dict[int, Callable[[int, FrameType | None], None]] = {signal.SIGTERM: interrupt}
        if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
            wanted[signal.SIGINT] = interrupt
        if CANCEL_SIGNAL is not None:
            wanted[CANCEL_SIGNAL] = cancel
        old = {sig: signal.signal(sig, fn) for sig, fn in wanted.items()}
        try:
            yield
        finally:
            for sig, fn in old.items():
                signal.signal(sig, fn)

    @contextlib.contextmanager
    def _stoppable(self) -> Iterator[None]:
        """The block may be stopped by a newer change (unless one is queued already)."""
        self.cancellable = True
        try:
            if not self.changes.empty():
                self.cancellable = False
                self.cleaning = True
                raise Superseded()
            yield
        finally:
            self.cancellable = False

    def _commit(self, st: Any) -> None:
        """Install the staged files: never stopped half-way (see files.Staging.commit)."""
        self.cancellable = False
        disarm()                       # the time budget no longer applies
        st.commit()

    # -- writing --
    def _check_outputs(self) -> None:
        check_outputs(self.outputs)

    def _names(self, paths: list[str]) -> str:
        """``a.png, b.pov `` (the named ones of ``paths``), or ``the still ``."""
        named = [p for p in paths if p in self.named]
        return f"{', '.join(named)} " if named else "the still "

    def _full_size(self, scene: Any) -> tuple[int, int]:
        return tuple(self.options.size or scene.size)   # type: ignore[return-value]

    def _write_preview(self, scene: Any, pngs: list[str], t0: float) -> None:
        size = preview_size(self._full_size(scene))
        if size is None:
            return
        fast = dataclasses.replace(scene, antialias=0)
        with Staging() as st, self._stoppable():
            api.render(fast, pngs[0], renderer=self.renderer, size=size,
                       quality=PREVIEW_QUALITY, quiet=True, scad_mode=self.scad_mode,
                       staging=st, finish_early=True)
            first = st.temporary(pngs[0])
            assert first is not None
            for other in pngs[1:]:
                shutil.copyfile(first, st.path(other))
            self._commit(st)
        self._say(f"preview {self._names(pngs)}in {time.monotonic() - t0:.1f} s")
        self.hooks.wrote(pngs, True)

    def _write_outputs(self, scene: Any, t0: float) -> None:
        """Every output, all or nothing, as ``procc FILE -o OUT`` writes them: the files
        first, the stills last (from the .pov this run wrote, if it writes one)."""
        from procc.cli import still_order
        targets = still_order(self.outputs)
        povs = [t for t in targets if t.lower().endswith(".pov")]
        quiet = self.quiet or progress.mode() != "bar"
        with Staging() as st, self._stoppable():
            for out in targets:
                if formats.extension(out) == "png":
                    pov = povs[0] if povs and self.renderer == "povray" else None
                    api.render(scene, out, renderer=self.renderer, size=self.options.size,
                               quality=self.options.quality, pov_path=pov, quiet=quiet,
                               scad_mode=self.scad_mode, staging=st)
                else:
                    api.write(scene, out, scad_mode=self.scad_mode, staging=st)
            self._commit(st)
        self._say(f"wrote {self._names(self.outputs)}in {time.monotonic() - t0:.1f} s")
        self.hooks.wrote(list(self.outputs), False)


def check_outputs(outputs: list[str], command: str = "procc watch") -> None:
    """Raise ProcError unless a watch can write every one of ``outputs`` (stills and files,
    not frame patterns or videos, in a known format)."""
    for out in outputs:
        if animation.is_pattern(out) or animation.is_video(out):
            raise ProcError(f"{command} writes stills and files, not {out!r}",
                            hint="watch one frame of an animation with --frame K")
        if formats.extension(out) not in formats.FORMATS:
            raise ProcError(f"cannot tell the output format of {out!r}",
                            hint=f"use one of: {formats.listing(', ')}")


def preview_size(full: tuple[int, int]) -> tuple[int, int] | None:
    """The preview's size for a still of ``full`` pixels: :data:`PREVIEW_SHARE` of it, at
    least :data:`PREVIEW_MIN_WIDTH` wide, the same shape; None when that is the full size."""
    w, h = full
    pw = max(round(w * PREVIEW_SHARE), PREVIEW_MIN_WIDTH)
    if pw >= w:
        return None
    return pw, max(1, round(h * pw / w))


class _Either:
    """Set when either event is (watchfiles' ``stop_event`` needs only ``is_set``)."""

    def __init__(self, *events: threading.Event) -> None:
        self.events = events

    def is_set(self) -> bool:
        return any(e.is_set() for e in self.events)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
