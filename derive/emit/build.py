"""``make derive``: run the pipeline and write everything under ``generated/``."""
import difflib
import os
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from derive.emit import files as emit, report
from derive.model import pipeline
from derive.codegen import render
from derive.errors import OutputError, ToolkitError

ROOT = Path(__file__).resolve().parents[2]
GENERATED = ROOT / "generated"

#: The sub-folders ``build`` writes into (besides ``out_dir`` itself).
SUBFOLDERS = ("c",)


def _in_repository():
    """True when this ``derive`` is the repository's (editable or source tree),
    False when it is an installed copy (then ``GENERATED`` is the installed
    package, not a folder to write)."""
    return (ROOT / "pyproject.toml").is_file() and (ROOT / "templates").is_dir()


def _probe_writable(folder, shown):
    """Create and remove a file in ``folder``: the one test of writability that
    holds for every user (root included) and every file system (read-only
    mounts included)."""
    try:
        with tempfile.TemporaryFile(dir=folder, prefix=".derive-probe-"):
            pass
    except OSError as e:
        raise OutputError(f"derive --out {shown}: folder {folder} is not writable "
                          f"({e.strerror or e})") from None


def check_out_dir(out_dir):
    """Check, before any derivation, that ``build`` can write into ``out_dir``.

    Creates nothing (a probe file is created and removed). Raises
    :class:`derive.errors.OutputError`, naming the path, when ``out_dir`` or
    one of its sub-folders (``c/``) exists and is not a folder, when the
    nearest existing ancestor of a folder still to be created is a file or is
    not writable, when an existing folder is not writable, or when
    ``out_dir`` is the ``generated`` package of an installed copy (give
    ``--out``). Returns the path as a :class:`pathlib.Path`.

    The derivation of (1)-(41) takes seconds; this check takes microseconds,
    so a bad ``--out`` fails first.
    """
    out = Path(out_dir)
    shown = os.fspath(out_dir)
    if not _in_repository():
        try:
            same = out.resolve() == GENERATED.resolve()
        except OSError:
            same = False
        if same:
            raise OutputError(f"derive: {shown} is the installed package 'generated', not a "
                              "repository's generated/ folder: give --out DIR")
    for folder in (out, *(out / s for s in SUBFOLDERS)):
        if folder.exists():
            if not folder.is_dir():
                raise OutputError(f"derive --out {shown}: {folder} exists and is not a folder")
            _probe_writable(folder, shown)
            continue
        parent = folder.parent
        while not parent.exists() and parent != parent.parent:
            parent = parent.parent
        if not parent.is_dir():
            raise OutputError(f"derive --out {shown}: {parent} is not a folder, "
                              f"so {folder} cannot be created")
        _probe_writable(parent, shown)
        break               # what is below a folder still to be made is made by build
    return out


def _shown(folder):
    """``folder`` relative to the working directory where it is below it."""
    shown = Path(folder).resolve()
    try:
        return shown.relative_to(Path.cwd())
    except ValueError:
        return shown


class _Beside:
    """``make()`` computed in a second process, forked now, while this one goes
    on (on a machine with more than one core and ``fork``; else computed
    here, at once). :meth:`result` gives ``(value, seconds)``, raising what
    ``make`` raised. The report reads the finished derivation and writes
    nothing, so it runs beside the emitters: the same text either way."""

    def __init__(self, make):
        import multiprocessing as mp
        self.forked = ((os.cpu_count() or 1) > 1
                       and "fork" in mp.get_all_start_methods())
        if not self.forked:
            t0 = time.perf_counter()
            try:
                self._value = (True, make())
            except Exception as e:          # raised by result(), as the forked path does
                self._value = (False, e)
            self._seconds = time.perf_counter() - t0
            return
        ctx = mp.get_context("fork")
        self._recv, send = ctx.Pipe(duplex=False)

        def child():
            import signal
            signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C is the parent's to report
            t0 = time.perf_counter()
            try:
                out = (True, make())
            except Exception as e:
                out = (False, e)
            try:
                send.send((out, time.perf_counter() - t0))
            except Exception as e:          # an exception that does not pickle
                send.send(((False, ToolkitError(f"derive: report: {type(e).__name__}: {e}")), 0.0))
            send.close()

        self._proc = ctx.Process(target=child, daemon=True)
        self._proc.start()
        send.close()

    def result(self):
        if self.forked:
            try:
                self._value, self._seconds = self._recv.recv()
            except EOFError:
                self._proc.join()
                raise ToolkitError("derive: the report process ended with status "
                                   f"{self._proc.exitcode} before it sent the report") from None
            self._proc.join()
        ok, value = self._value
        if not ok:
            raise value
        return value, self._seconds

    def close(self):
        if self.forked and self._proc.is_alive():
            self._proc.terminate()
            self._proc.join()


#: The report's parts rendered in the second process (:class:`_Beside`),
#: the others after the emitters: the two processes take about as long.
BESIDE_PARTS = ("main", "tilt")


def build(out_dir=GENERATED, stream=None, quiet=False, derivation=None):
    """Derive, emit C and CasADi, and write the report into ``out_dir``.

    Checks ``out_dir`` first (:func:`check_out_dir`, raising
    :class:`derive.errors.OutputError`), then derives (unless ``derivation``,
    a :func:`derive.model.pipeline.run` result, is given: then it emits
    that). Prints each stage with its wall time (to ``stream``, default
    stderr). Returns ``(derivation, written_paths, op_counts, stage_times)``.

    Writes everything derived from (1)-(41).
    """
    check_out_dir(out_dir)
    stream = stream or sys.stderr
    st = pipeline.Stages(stream=stream, quiet=quiet)
    if not quiet:
        print(f"derive: writing {_shown(out_dir)}/", file=stream)
    d = pipeline.run(st) if derivation is None else derivation
    env = render.environment()
    # the report's longest parts beside the emitters, the rest here after them
    beside = _Beside(lambda: report.render_parts(d, render.environment(), BESIDE_PARTS))
    try:
        with st("emit, report"):
            t0 = time.perf_counter()
            written, ops = emit.emit(d, out_dir)
            written.append(render.write(Path(out_dir) / "__init__.py",
                                        env.get_template("casadi/__init__.py.j2").render(
                                            command=emit.COMMAND, model_hash=d.model_hash())))
            t_emit = time.perf_counter() - t0
            here = report.render_parts(d, env, [p for p in report.PARTS
                                                if p not in BESIDE_PARTS])
            t_here = time.perf_counter() - t0 - t_emit
            parts, t_report = beside.result()
            text = "".join({**parts, **here}[p] for p in report.PARTS)
            written.append(render.write(Path(out_dir) / "DERIVATION.md", text))
    except OutputError:         # a full disk, a folder made read-only meanwhile
        if not quiet:
            print(file=stream)  # end the stage's line before the error is shown
        raise
    finally:
        beside.close()
    if not quiet:
        how = "beside each other" if beside.forked else "one after the other"
        print(f"    (emit {t_emit:.2f} s, then report {t_here:.2f} s; the rest of the report "
              f"{t_report:.2f} s, {how})", file=stream)
        total = sum(st.times.values())
        print(f"  {'total':<18}{total:7.2f} s", file=stream)
        print(f"derive: {len(written)} files, model hash {d.model_hash()}", file=stream)
        for name, (c_ops, _) in ops.items():
            print(f"  ops after CSE  {name:<28}{c_ops:6d}", file=stream)
    return d, written, ops, dict(st.times)


# --------------------------------------------------------------------------
# derive --check: is a generated/ folder what build would write?

def generated_files(folder):
    """Relative POSIX names of the files ``build`` owns below ``folder``
    (figures, written by ``make figures``, and ``__pycache__`` left out)."""
    folder = Path(folder)
    if not folder.is_dir():
        return set()
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*")
            if p.is_file() and "figures" not in p.relative_to(folder).parts
            and "__pycache__" not in p.parts}


@dataclass(frozen=True)
class StaleFile:
    """One file where ``folder`` and a fresh build disagree: ``status`` is
    "differs", "missing" (build writes it, the folder lacks it) or "extra"
    (the folder has it, build does not write it); ``added``/``removed``
    count the lines a unified diff adds to / removes from the folder's
    copy."""
    name: str
    status: str
    added: int = 0
    removed: int = 0
    diff: tuple = ()


def _lines(path):
    try:
        return Path(path).read_text(encoding="utf-8").splitlines(keepends=True)
    except (OSError, UnicodeDecodeError):
        return []


def unified_diff(old, new, name):
    """Lines of the unified diff from the file ``old`` to ``new`` (either
    may be absent), labelled with ``name``."""
    return tuple(difflib.unified_diff(_lines(old), _lines(new), fromfile=f"a/{name}",
                                      tofile=f"b/{name}"))


def stale_files(folder, fresh):
    """The files of ``folder`` that differ from the fresh build in
    ``fresh``, sorted by name (:class:`StaleFile`); empty when fresh."""
    folder, fresh = Path(folder), Path(fresh)
    have, want = generated_files(folder), generated_files(fresh)
    out = []
    for name in sorted(have | want):
        a, b = folder / name, fresh / name
        if name not in have:
            status = "missing"
        elif name not in want:
            status = "extra"
        elif a.read_bytes() != b.read_bytes():
            status = "differs"
        else:
            continue
        diff = unified_diff(a, b, name)
        added = sum(1 for ln in diff[2:] if ln.startswith("+"))
        removed = sum(1 for ln in diff[2:] if ln.startswith("-"))
        out.append(StaleFile(name, status, added, removed, diff))
    return out


def format_stale(stale, folder, max_diff_lines=40):
    """The report of :func:`check`: one summary line per stale file, then
    the first ``max_diff_lines`` lines of each file's unified diff."""
    shown = _shown(folder)
    if not stale:
        return f"derive --check: {shown}/ is up to date\n"
    lines = [f"derive --check: {shown}/ is stale ({len(stale)} file"
             f"{'s' if len(stale) != 1 else ''}): run `make derive` and commit"]
    for f in stale:
        lines.append(f"  {f.status:<8} {f.name}  (+{f.added} -{f.removed} lines)")
    for f in stale:
        if f.diff:
            lines.append("")
            lines.extend(ln.rstrip("\n") for ln in f.diff[:max_diff_lines])
            if len(f.diff) > max_diff_lines:
                lines.append(f"... ({len(f.diff) - max_diff_lines} more diff lines)")
    return "\n".join(lines) + "\n"


def check(out_dir=GENERATED, stream=None, derivation=None, max_diff_lines=40):
    """``python -m derive derive --check``: regenerate into a temporary
    folder and compare it with ``out_dir`` byte for byte, writing nothing
    into ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
        The folder to check (default: the repository's ``generated/``).
    stream : file-like, optional
        Where the report (:func:`format_stale`) goes; default stdout.
    derivation : optional
        A :func:`derive.model.pipeline.run` result to emit instead of
        deriving (1)-(41) again, as in :func:`build`.
    max_diff_lines : int
        How many lines of each stale file's unified diff are shown.

    Returns
    -------
    int
        The exit status: 0 when ``out_dir`` is what :func:`build` writes
        (the derivation of (1)-(41) and its emission), 1 when some file
        differs, is missing or is extra.
    """
    stream = stream or sys.stdout
    with tempfile.TemporaryDirectory(prefix="derive-check-") as tmp:
        build(tmp, quiet=True, derivation=derivation)
        stale = stale_files(out_dir, tmp)
    print(format_stale(stale, out_dir, max_diff_lines), end="", file=stream)
    return 1 if stale else 0
