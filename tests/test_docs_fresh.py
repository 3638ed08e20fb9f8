"""docs/ is exactly what `make docs` writes (timings aside), and the README
states only what the fresh transcripts and the report say.

The transcripts are regenerated from real runs and compared with the
committed files after replacing every run time by a placeholder, numbers
within ``freshness.RTOL`` (docs/freshness.py): ``make docs DOCS_ARGS=--check``
does it for every document and the README's findings (CI runs it; a stale
file fails with a unified diff). Here: the cheap document, the comparison
itself, ``make c-example`` (what docs/c.md shows), the README's form.
"""
import importlib.util
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
README = (ROOT / "README.md").read_text()

_spec = importlib.util.spec_from_file_location("make_docs", DOCS / "make_docs.py")
make_docs = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make_docs)

CHEAP = ("model",)


def _stale_diff(name, fresh_dir):
    return make_docs.stale_diff(name, fresh_dir)


def _assert_fresh(name, fresh_dir):
    diff = _stale_diff(name, fresh_dir)
    assert not diff, f"{name} is stale: run `make docs` and commit\n{diff}"


@pytest.mark.slow
@pytest.mark.parametrize("name", CHEAP)
def test_cheap_transcripts_are_fresh(name, tmp_path):
    make_docs.write([name], tmp_path)
    _assert_fresh(name, tmp_path)


def test_check_names_the_stale_documents(tmp_path, monkeypatch, capsys):
    """``make docs DOCS_ARGS=--check`` (:func:`make_docs.check`): 0 when the
    regenerated documents agree, 1 naming each stale one with its diff."""
    def copy(names, out, in_process=False):
        for n in names:
            rel = "README.md" if n == make_docs.README else f"docs/{n}.md"
            text = (ROOT / rel).read_text()
            if n == "tune":
                text = re.sub(r"worst-case damping ratio (\d\.\d+)",
                              "worst-case damping ratio 0.0001", text, count=1)
            (out / Path(rel).name).write_text(text)
    monkeypatch.setattr(make_docs, "write", copy)
    assert make_docs.check(["model", make_docs.README]) == 0
    assert make_docs.check(["model", "tune"]) == 1
    err = capsys.readouterr().err
    assert "docs: stale: tune: run `make docs`" in err and "worst-case damping ratio 0.0001" in err


@pytest.mark.slow
def test_make_c_example_builds_and_flies():
    """``make c-example`` (what docs/c.md shows): builds examples/ with the
    strict flags against generated/c in both precisions and flies the
    paper's designs, the nutation damped in each; no object file is left in
    generated/c."""
    r = subprocess.run(["make", "-s", "c-example"], cwd=ROOT, capture_output=True, text=True,
                       env=make_docs._environment())
    assert r.returncode == 0, r.stdout + r.stderr
    double, single = r.stdout.split("example (single precision)")
    assert "example (double precision)" in double, r.stdout
    assert "nutation damped" in double and "nutation damped" in single, r.stdout
    assert not list((ROOT / "generated" / "c").glob("*.o"))


def test_every_document_is_committed_and_every_committed_one_is_written():
    committed = {p.stem for p in DOCS.glob("*.md")}
    assert committed == set(make_docs.DOCUMENTS) | set(make_docs.WRITTEN_ELSEWHERE)
    assert not set(make_docs.DOCUMENTS) & set(make_docs.WRITTEN_ELSEWHERE)
    assert {p.name for p in (DOCS / "templates").glob("*.md.j2")} == \
        {f"{n}.md.j2" for n in make_docs.DOCUMENTS} | {"README_findings.md.j2"}


def test_a_changed_number_is_stale_and_a_changed_timing_is_not(tmp_path):
    """The comparison itself: a timing may differ, a result may not."""
    text = (DOCS / "tune.md").read_text()
    timing = re.search(r"in (\d+\.\d) s \(", text)
    assert timing, "tune.md shows no run time of the form 'in 12.3 s ('"
    (tmp_path / "tune.md").write_text(text.replace(timing.group(0), "in 999.9 s (", 1))
    assert _stale_diff("tune", tmp_path) == ""
    result = re.search(r"worst-case damping ratio (\d\.\d+)", text)
    assert result
    (tmp_path / "tune.md").write_text(text.replace(result.group(0),
                                                   "worst-case damping ratio 0.0001", 1))
    diff = _stale_diff("tune", tmp_path)
    assert diff.startswith("--- docs/tune.md (committed)") and "+  worst-case damping ratio 0.0001" in diff


def test_no_machine_paths_in_docs_or_readme():
    home = str(Path.home())
    for path in [ROOT / "README.md", *DOCS.glob("*.md")]:
        text = path.read_text()
        assert str(ROOT) not in text, path.name
        assert home == "/" or home not in text, path.name
        assert not re.search(r"(?<![\w.])/(?:work|root|home|tmp)/", text), path.name


# ----------------------------------------------------------------------------
# The README
# ----------------------------------------------------------------------------

def test_readme_is_short():
    assert len(README.splitlines()) < 225        # "well under 250"


def _local_links(text):
    links = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text)
    return [link for link in links if not re.match(r"[a-z]+:", link)]


def test_readme_links_resolve():
    local = _local_links(README)
    assert local, "the README links to nothing in the repository"
    for link in local:
        assert (ROOT / link).exists(), link
    for name in make_docs.DOCUMENTS:
        assert f"docs/{name}.md" in local, name


def test_links_of_the_transcripts_resolve():
    for path in DOCS.glob("*.md"):
        for link in _local_links(path.read_text()):
            assert (DOCS / link).exists(), (path.name, link)


def _findings():
    start = README.index("## What the toolkit found")
    end = README.index("\n## ", start + 1)
    return README[start:end]


def test_readme_findings_are_written_by_make_docs():
    """The findings sit between the README's two marks, where ``make docs``
    writes them from real runs (``--check`` compares them in CI)."""
    start, end = (README.index(m) for m in make_docs.README_MARKS)
    assert start < README.index("## What the toolkit found") < end
    assert len(re.findall(r"\d+\.\d+(?:e[-+]?\d+)?", _findings())) >= 8


def test_readme_splice_replaces_only_the_findings():
    a, b = make_docs.README_MARKS
    text = f"head\n{a}\nold\n{b}\ntail\n"
    assert make_docs.splice_readme("new\n", text) == f"head\n{a}\nnew\n{b}\ntail\n"
