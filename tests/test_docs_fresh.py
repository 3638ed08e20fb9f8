"""docs/ is exactly what `make docs` writes (timings aside), and the README
states only what the fresh transcripts and the report say.

Like tests/test_generated_fresh.py for generated/: the transcripts are
regenerated from real runs into a temporary folder and compared with the
committed files after replacing every run time by a placeholder; a stale file
fails with a unified diff.  The cheap documents are compared in the quick
suite, the ones that run `analyze`, `tune`, `figures` or the C compiler are
marked slow.
"""
import difflib
import importlib.util
import re
from pathlib import Path

import pytest

from support import approx

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
README = (ROOT / "README.md").read_text()

_spec = importlib.util.spec_from_file_location("make_docs", DOCS / "make_docs.py")
make_docs = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make_docs)

CHEAP = ("model",)
SLOW = tuple(n for n in make_docs.DOCUMENTS if n not in CHEAP)


def _stale_diff(name, fresh_dir):
    """The unified diff of the committed and the fresh transcript, empty when
    they agree but for run times, the search's work counters and numbers
    within :data:`support.approx.RTOL` (or one unit of the last printed
    place): digits a BLAS kernel or a processor decides are not compared."""
    rel = "README.md" if name == make_docs.README else f"docs/{name}.md"
    committed = make_docs.normalise((ROOT / rel).read_text())
    fresh = make_docs.normalise((fresh_dir / Path(rel).name).read_text())
    if not approx.text_differences(fresh, committed):
        return ""
    return "".join(difflib.unified_diff(committed.splitlines(keepends=True),
                                        fresh.splitlines(keepends=True),
                                        f"{rel} (committed)", f"{rel} (make docs now)"))


def _assert_fresh(name, fresh_dir):
    diff = _stale_diff(name, fresh_dir)
    assert not diff, f"{name} is stale: run `make docs` and commit\n{diff}"


@pytest.fixture(scope="module")
def fresh_slow(tmp_path_factory):
    """The expensive documents, regenerated once; the toolkit's commands run
    through its entry point in this process (``make docs`` starts an
    interpreter for each: the same output, the freshness test shows it)."""
    out = tmp_path_factory.mktemp("docs")
    make_docs.write([*SLOW, make_docs.README], out, in_process=True)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name", CHEAP)
def test_cheap_transcripts_are_fresh(name, tmp_path):
    make_docs.write([name], tmp_path)
    _assert_fresh(name, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("name", SLOW)
def test_transcripts_are_fresh(name, fresh_slow):
    _assert_fresh(name, fresh_slow)


@pytest.mark.slow
def test_make_c_example_builds_and_flies(fresh_slow):
    """``make c-example`` (run by docs/c.md): builds examples/ with the
    strict flags against generated/c in both precisions (a failed build or
    run fails the transcript) and flies the paper's designs, the nutation
    damped in each; no object file is left in generated/c."""
    text = (fresh_slow / "c.md").read_text()
    run = text[text.index("$ make c-example"):]
    run = run[:run.index("```")]
    double, single = run.split("example (single precision)")
    assert "example (double precision)" in double, run
    assert "nutation damped" in double and "nutation damped" in single, run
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


@pytest.mark.slow
def test_readme_findings_are_written_by_make_docs(fresh_slow):
    """The findings are what ``make docs`` writes from real runs (every
    number in them computed), between the README's two marks."""
    start, end = (README.index(m) for m in make_docs.README_MARKS)
    assert start < README.index("## What the toolkit found") < end
    assert len(re.findall(r"\d+\.\d+(?:e[-+]?\d+)?", _findings())) >= 8
    _assert_fresh(make_docs.README, fresh_slow)


def test_readme_splice_replaces_only_the_findings():
    a, b = make_docs.README_MARKS
    text = f"head\n{a}\nold\n{b}\ntail\n"
    assert make_docs.splice_readme("new\n", text) == f"head\n{a}\nnew\n{b}\ntail\n"
