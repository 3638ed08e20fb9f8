"""generated/ is exactly what `make derive` writes: regenerate and compare.

A stale file fails with the first lines of its unified diff (computed here
with difflib, not by the code under test). ``python -m derive derive
--check`` reports the same without writing: exit status 1 and the stale
files, 0 when the folder is fresh.
"""
import difflib
import shutil

import pytest

from derive.__main__ import main
from derive.emit import build

from support.cbuild import ROOT

GEN = ROOT / "generated"
DIFF_LINES = 40


def _files(folder):
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*")
            if p.is_file() and "figures" not in p.relative_to(folder).parts
            and "__pycache__" not in p.parts}


def _diff(old, new, name, n=DIFF_LINES):
    """The first ``n`` lines of the unified diff from ``old`` to ``new``."""
    a = old.read_text().splitlines(keepends=True) if old.exists() else []
    b = new.read_text().splitlines(keepends=True) if new.exists() else []
    lines = list(difflib.unified_diff(a, b, f"committed/{name}", f"derived/{name}"))
    return "".join(lines[:n]) + (f"... ({len(lines) - n} more lines)\n" if len(lines) > n else "")


def assert_fresh(committed, fresh):
    """``committed`` holds the same files as ``fresh``, byte for byte; else
    fail naming the stale files, with a unified diff of each."""
    stale = [f for f in sorted(_files(fresh) | _files(committed))
             if not (committed / f).is_file() or not (fresh / f).is_file()
             or (committed / f).read_bytes() != (fresh / f).read_bytes()]
    diffs = "\n".join(_diff(committed / f, fresh / f, f) for f in stale)
    assert not stale, (f"generated/ is stale ({', '.join(stale)}): run `make derive` and "
                       f"commit\n{diffs}")


@pytest.fixture(scope="module")
def fresh(fresh_generated):
    """The session's fresh emission of ``generated/`` (conftest)."""
    return fresh_generated


@pytest.fixture
def emits_committed(monkeypatch):
    """``build.build`` as ``derive --check`` calls it, writing a copy of the
    committed ``generated/`` instead of emitting: what ``check`` does with
    an emission is under test here; that the emission is the committed
    folder, byte for byte, is :func:`test_byte_for_byte`."""
    def build_copy(out_dir, **_):
        shutil.copytree(GEN, out_dir, dirs_exist_ok=True,
                        ignore=shutil.ignore_patterns("figures", "__pycache__"))
    monkeypatch.setattr(build, "build", build_copy)


@pytest.mark.slow
def test_same_file_list(fresh):
    assert _files(fresh) == _files(GEN), "generated/ is stale: run `make derive` and commit"


@pytest.mark.slow
def test_byte_for_byte(fresh):
    assert_fresh(GEN, fresh)


@pytest.mark.slow
def test_headers_carry_command_and_model_hash(fresh):
    for f in sorted(_files(fresh)):
        text = (fresh / f).read_text()
        assert "make derive" in text[:600], f
        assert "hash" in text[:600].lower(), f


def _stale_copy(fresh, tmp_path, name="generated"):
    """A copy of a generated/ folder with one file edited, one removed and
    one added; returns (folder, {name: status})."""
    copy = tmp_path / name
    shutil.copytree(fresh, copy, ignore=shutil.ignore_patterns("figures", "__pycache__"))
    with open(copy / "c" / "bm_dynamics.c", "a") as f:
        f.write("/* edited by hand */\n")
    (copy / "DERIVATION.md").unlink()
    (copy / "c" / "notes.txt").write_text("not derived\n")
    return copy, {"c/bm_dynamics.c": "differs", "DERIVATION.md": "missing",
                  "c/notes.txt": "extra"}


def _snapshot(folder):
    return {f: (folder / f).read_bytes() for f in _files(folder)}


def test_stale_file_fails_with_its_unified_diff(tmp_path):
    """The freshness check's message: the stale files and the first lines of
    each one's unified diff (against the committed folder as reference)."""
    copy, _ = _stale_copy(GEN, tmp_path)
    with pytest.raises(AssertionError) as e:
        assert_fresh(copy, GEN)
    msg = str(e.value)
    assert "c/bm_dynamics.c" in msg and "DERIVATION.md" in msg and "c/notes.txt" in msg
    assert "--- committed/c/bm_dynamics.c" in msg and "+++ derived/c/bm_dynamics.c" in msg
    assert "-/* edited by hand */" in msg and "@@" in msg
    assert len(msg.splitlines()) < 4 * DIFF_LINES          # the first lines, not all


def test_stale_files_are_summarised_with_a_diff(tmp_path):
    """What ``derive --check`` reports, against a reference folder: each
    stale file with its status and line counts, then its diff."""
    copy, want = _stale_copy(GEN, tmp_path)
    stale = build.stale_files(copy, GEN)
    assert {f.name: f.status for f in stale} == want
    edited = [f for f in stale if f.name == "c/bm_dynamics.c"][0]
    assert (edited.added, edited.removed) == (0, 1)
    text = build.format_stale(stale, copy)
    assert "stale (3 files)" in text and "-/* edited by hand */" in text
    assert build.stale_files(GEN, GEN) == [] and "up to date" in build.format_stale([], GEN)


def test_derive_check_reports_stale_files_and_writes_nothing(tmp_path, emits_committed):
    import io
    copy, want = _stale_copy(GEN, tmp_path)
    before = _snapshot(copy)
    out = io.StringIO()
    assert build.check(copy, stream=out) == 1
    text = out.getvalue()
    assert "stale (3 files)" in text
    for name, status in want.items():
        assert any(ln.split()[:2] == [status, name] for ln in text.splitlines()), (name, text)
    assert "-/* edited by hand */" in text
    assert _snapshot(copy) == before                      # nothing written
    # fresh: exit status 0, nothing to report but that
    clean = tmp_path / "clean"
    shutil.copytree(GEN, clean, ignore=shutil.ignore_patterns("figures", "__pycache__"))
    out = io.StringIO()
    assert build.check(clean, stream=out) == 0
    assert "up to date" in out.getvalue() and "stale" not in out.getvalue()


def test_derive_check_command(tmp_path, emits_committed, capsys):
    """``python -m derive derive --check [--out DIR]``: exit status 1 with
    the stale files named when stale, 0 when fresh; the folder untouched."""
    copy, want = _stale_copy(GEN, tmp_path)
    before = _snapshot(copy)
    assert main(["derive", "--check", "--out", str(copy)]) == 1
    out = capsys.readouterr().out
    assert all(name in out for name in want) and _snapshot(copy) == before
    assert main(["derive", "--check", "--out", str(GEN)]) == 0
    assert "up to date" in capsys.readouterr().out
