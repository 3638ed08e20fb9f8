"""The C benchmark of ``make bench`` (bench/run.py): what it measures, not
how fast anything is (no timed test).

* its callgrind parser finds every implementation, the generated
  ``bm_dynamics`` under the link name the header gives it;
* callgrind's count of the generated ``bm_dynamics`` (deterministic: the
  instructions executed, libm included) against the same arithmetic without
  checks and against CasADi's unchecked C of the same expressions, in one
  build.
"""
import importlib.util
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _bench():
    spec = importlib.util.spec_from_file_location("bench_run", ROOT / "bench" / "run.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _annotate_line(count, fn):
    """One line of ``callgrind_annotate --inclusive=yes`` output for ``fn``."""
    return f"{count:>12,} (10.00%)  src/impl.c:{fn} [bench_dynamics]"


def test_callgrind_parser_finds_every_implementation_by_its_link_name():
    """Each implementation's inclusive count, per call, is read from the
    line that names its symbol; the generated function is found under its
    precision-suffixed link name, not a prefix of another name."""
    mod = _bench()
    symbols = dict(mod.C_IMPLEMENTATIONS)
    assert symbols["generated"] != "bm_dynamics", symbols   # the header's link name
    calls = 10
    text = "\n".join(_annotate_line(1000 * (i + 1) * calls, fn)
                     for i, (_, fn) in enumerate(mod.C_IMPLEMENTATIONS))
    counts = mod.callgrind_counts(text, calls)
    assert set(counts) == set(symbols), counts
    for i, (key, fn) in enumerate(mod.C_IMPLEMENTATIONS):
        per_call = 1000 * (i + 1) / (2 if fn == "cas_raw" else 1)
        assert counts[key] == per_call, (key, counts[key])


def test_callgrind_parser_ignores_a_longer_symbol():
    """``kernel_dynamics_x`` is not ``kernel_dynamics``."""
    mod = _bench()
    counts = mod.callgrind_counts(_annotate_line(5000, "kernel_dynamics_x"), 1)
    assert "kernel" not in counts, counts


@pytest.mark.slow
def test_callgrind_counts_the_generated_function(tmp_path, monkeypatch):
    """A real callgrind run of the benchmark counts every implementation,
    the generated bm_dynamics included, and the checks cost instructions
    over the same arithmetic without them (so the count is of the checked
    function)."""
    if shutil.which("valgrind") is None or shutil.which("callgrind_annotate") is None:
        pytest.skip("valgrind (callgrind) is not installed: no instruction counts")
    mod = _bench()
    monkeypatch.chdir(tmp_path)     # CasADi writes its C into the working folder
    counts = mod.count_c(tmp_path, calls=200)
    assert set(counts) == {k for k, _ in mod.C_IMPLEMENTATIONS}, counts
    assert counts["generated"] > counts["kernel"], counts
