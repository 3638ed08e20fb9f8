"""The examples keep the library's error codes whole (beyond the paper).

The codes are distinct negative numbers, not bit flags: a bitwise or of
two of them names a third (BM_ERR_NONFINITE | BM_ERR_INERTIA, -2 | -3,
reads as -1, BM_ERR_NULL). The examples (what users copy) must keep the
first failing code, never combine codes with ``|``.
"""
import re

from support import cbuild as cb

#: A bitwise or applied to the result of a library call, or to a variable
#: that holds one (``rc |= bm_dynamics(..)``, ``rc = a | bm_ctrl_step(..)``).
_OR_OF_CODES = re.compile(r"(\|=?\s*bm_\w+\s*\()|(\b(rc|ret|err|status)\s*\|=)")


def test_codes_are_distinct_negative_numbers_whose_or_names_another():
    codes = cb.header_error_codes()
    errors = {v: k for k, v in codes.items() if v < 0}
    assert errors[codes["BM_ERR_NONFINITE"] | codes["BM_ERR_INERTIA"]] == "BM_ERR_NULL"


def test_examples_never_or_error_codes():
    found = []
    for src in sorted(cb.EXAMPLES.glob("*.c")):
        for n, line in enumerate(src.read_text().splitlines(), 1):
            if _OR_OF_CODES.search(line):
                found.append(f"{src.name}:{n}: {line.strip()}")
    assert not found, "error codes combined with |:\n" + "\n".join(found)


def test_documented_snippets_keep_the_step_code():
    """The C library's README shows the controller step with its return code
    checked, not discarded with a ``(void)`` cast."""
    from pathlib import Path
    text = (Path(__file__).resolve().parents[1] / "generated" / "c" / "README.md").read_text()
    snippets = "\n".join(re.findall(r"```c\n(.*?)```", text, re.S))
    assert "bm_ctrl_step(" in snippets
    assert not re.search(r"\(void\)\s*bm_\w+\s*\(", snippets), "a library call's code discarded"
    assert re.search(r"\brc\s*=\s*bm_ctrl_step\(", snippets) and "rc != BM_OK" in snippets
