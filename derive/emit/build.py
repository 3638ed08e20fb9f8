"""``make derive``: run the pipeline and write everything under ``generated/``."""
import os
import sys
import tempfile
from pathlib import Path

from derive.emit import files as emit, report
from derive.model import pipeline
from derive.codegen import render
from derive.errors import OutputError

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


def build(out_dir=GENERATED, stream=None, quiet=False):
    """Derive, emit C and CasADi, and write the report into ``out_dir``.

    Checks ``out_dir`` first (:func:`check_out_dir`, raising
    :class:`derive.errors.OutputError`), then derives. Prints each stage
    with its wall time (to ``stream``, default stderr).
    Returns ``(derivation, written_paths, op_counts, stage_times)``.

    Writes everything derived from (1)-(41).
    """
    check_out_dir(out_dir)
    stream = stream or sys.stderr
    st = pipeline.Stages(stream=stream, quiet=quiet)
    if not quiet:
        shown = Path(out_dir).resolve()
        try:
            shown = shown.relative_to(Path.cwd())
        except ValueError:
            pass
        print(f"derive: writing {shown}/", file=stream)
    d = pipeline.run(st)
    env = render.environment()
    try:
        with st("emit"):
            written, ops = emit.emit(d, out_dir)
            written.append(render.write(Path(out_dir) / "__init__.py",
                                        env.get_template("casadi/__init__.py.j2").render(
                                            command=emit.COMMAND, model_hash=d.model_hash())))
        with st("report"):
            written.append(render.write(Path(out_dir) / "DERIVATION.md", report.render(d, env)))
    except OutputError:         # a full disk, a folder made read-only meanwhile
        if not quiet:
            print(file=stream)  # end the stage's line before the error is shown
        raise
    if not quiet:
        total = sum(st.times.values())
        print(f"  {'total':<18}{total:7.2f} s", file=stream)
        print(f"derive: {len(written)} files, model hash {d.model_hash()}", file=stream)
        for name, (c_ops, _) in ops.items():
            print(f"  ops after CSE  {name:<22}{c_ops:6d}", file=stream)
    return d, written, ops, dict(st.times)
