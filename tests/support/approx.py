"""Comparisons of computed results with a stated tolerance.

A search, a fit or a BLAS call decides the last digits of what it returns
by the order of its floating-point operations, which the processor and the
BLAS kernel choose; a test that compares those digits fails on another
machine. The helpers here compare numbers with a stated relative
tolerance and text with its numbers masked, the masked text equal and the
numbers close.
"""

import importlib.util
from pathlib import Path

_spec = importlib.util.spec_from_file_location(
    "freshness", Path(__file__).resolve().parents[2] / "docs" / "freshness.py")
_freshness = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_freshness)

#: The text comparison of docs/freshness.py (the one of ``make docs --check``).
RTOL, NUMBER, close, split_numbers = (_freshness.RTOL, _freshness.NUMBER, _freshness.close,
                                      _freshness.split_numbers)
WORK_COUNTS, mask_work_counts, text_differences = (_freshness.WORK_COUNTS,
                                                   _freshness.mask_work_counts,
                                                   _freshness.text_differences)


def json_differences(got, want, rtol=RTOL, rtol_of=None, path="$"):
    """Where the JSON values ``got`` and ``want`` differ: ``[(path, want,
    got)]``; floats are compared with ``rtol`` (``rtol_of``: ``{key:
    rtol}`` for keys that take another, such as a search's work counters),
    everything else exactly (keys, lengths, strings, booleans)."""
    rtol_of = rtol_of or {}
    if isinstance(want, dict) and isinstance(got, dict):
        if set(want) != set(got):
            return [(path + " keys", sorted(want), sorted(got))]
        out = []
        for k in want:
            out += json_differences(got[k], want[k], rtol_of.get(k, rtol), rtol_of,
                                    f"{path}.{k}")
        return out
    if isinstance(want, list) and isinstance(got, list):
        if len(want) != len(got):
            return [(path + " length", len(want), len(got))]
        out = []
        for i, (g, w) in enumerate(zip(got, want)):
            out += json_differences(g, w, rtol, rtol_of, f"{path}[{i}]")
        return out
    if isinstance(want, bool) or isinstance(got, bool):
        return [] if got is want else [(path, want, got)]
    if isinstance(want, (int, float)) and isinstance(got, (int, float)):
        return [] if close(float(got), float(want), rtol) else [(path, want, got)]
    return [] if got == want else [(path, want, got)]
