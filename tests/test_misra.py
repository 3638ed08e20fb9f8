"""The MISRA C:2012 record of the generated C library is complete.

* cppcheck's MISRA addon, run on every source of ``generated/c`` (the
  double configuration: conftest's ``cppcheck_findings``), reports per
  rule exactly the number of findings the deviation record
  (:data:`derive.emit.misra.DEVIATIONS`) states: a rule it finds that the
  record lacks (the required Rule 10.8 and 5.9, the advisory 12.1 that the
  printer and templates now avoid) or a count that differs fails;
* the README of ``generated/c`` shows the record as it is;
* the sources build as one translation unit ("unity" build): no two files
  define a static helper of the same name (Rule 5.9).
"""
import collections
import re

import pytest

from derive.emit import misra
from support import cbuild as cb

pytestmark = pytest.mark.skipif(cb.CC is None, reason="no C compiler (gcc/cc) on PATH")


def _addon_counts(status, out):
    """``{rule id: findings}`` of cppcheck's MISRA addon on the library (the
    session's one cppcheck run, ``cppcheck_findings``)."""
    assert status == 0, out
    ids = re.findall(r"^FINDING .*\[(misra-[\w.-]+)\]$", out, re.M)
    return collections.Counter(ids)


@pytest.mark.slow
@pytest.mark.lint
def test_addon_findings_equal_the_record(cppcheck_findings):
    found = _addon_counts(*cppcheck_findings["double"])
    recorded = misra.addon_counts()
    diff = {rule: (found.get(rule, 0), recorded.get(rule, 0))
            for rule in set(found) | set(recorded) if found.get(rule, 0) != recorded.get(rule, 0)}
    assert not diff, "cppcheck's MISRA addon finds (found, recorded): " + ", ".join(
        f"{r}: {f}, {n}" for r, (f, n) in sorted(diff.items()))


def test_required_rules_not_deviated():
    """The record deviates from advisory rules only; every rule the addon
    checks has a count."""
    for d in misra.DEVIATIONS:
        assert d.category == "advisory", d.rule
        if d.rule.startswith("Rule "):
            assert isinstance(d.findings, int) and d.findings > 0, d.rule


def test_readme_shows_the_record():
    text = (cb.GEN_C / "README.md").read_text()
    for d in misra.DEVIATIONS:
        count = "-" if d.findings is None else str(d.findings)
        row = f"| {d.rule} | {d.category} | {d.where} | {d.reason} | {count} |"
        assert row in text, row


@pytest.mark.slow
@pytest.mark.parametrize("precision", sorted(cb.PRECISIONS))
def test_unity_build(tmp_path, precision):
    """Every source #included into one file passes the compiler's checks
    with the strict flags: no name is defined twice. Syntax and semantics
    only (``-fsyntax-only``): the warnings that need the optimiser are the
    per-file builds' (tests/test_c_hygiene.py)."""
    unity = tmp_path / "unity.c"
    unity.write_text("".join(f'#include "{p.name}"\n' for p in cb.sources()))
    cb.run(cb.compile_command(tmp_path / "unity.o", precision, [unity], link=False,
                              extra=("-fsyntax-only",)))
