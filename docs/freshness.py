"""Freshness of the transcripts: a regenerated document and the committed
one agree when their text agrees with every number masked and the numbers
are close (within :data:`RTOL`, or one unit of the last printed place) and
the search's work counters aside. A search, a fit or a BLAS call decides
the last digits of what it prints by the order of its floating-point
operations, which the processor and the BLAS kernel choose; a check that
compared those digits would fail on another machine.

Used by ``make docs DOCS_ARGS=--check`` (docs/make_docs.py) and by the
tests' comparisons of printed results (tests/support/approx.py).
"""
import math
import re

#: Relative tolerance of a result computed in floating point (a damping
#: ratio, a gain, a pole): the digits beyond the sixth vary with the BLAS
#: kernel on an ill-conditioned value.
RTOL = 1e-6

#: A number as the tools print it: sign, digits, optional fraction and exponent.
NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?(?![\w.])")


def _places(token):
    """One unit in the last printed place of a rounded value with three or
    more significant digits (``0.2941`` -> ``1e-4``, ``2.68e-09`` ->
    ``1e-11``); 0 for an integer (``512``) or a shorter value (``0.4``),
    which are compared by the relative tolerance alone."""
    mant, _, exp = token.lower().lstrip("+-").partition("e")
    whole, dot, frac = mant.partition(".")
    digits = (whole + frac).lstrip("0")
    if not (dot or exp) or len(digits) < 3:
        return 0.0
    return 10.0 ** (int(exp or 0) - len(frac))


def close(a, b, rtol=RTOL, unit=0.0):
    """``a`` and ``b`` agree within ``rtol`` relative or ``unit`` absolute
    (for printed values: one unit in the last printed place, a rounding
    that falls the other way)."""
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= max(rtol * max(abs(a), abs(b)), unit * (1 + 1e-9))


def split_numbers(text):
    """``(text with each number replaced by '#', [number tokens])``."""
    return NUMBER.sub("#", text), NUMBER.findall(text)


#: A search's work counters as the tools print them: how many designs and
#: corner evaluations a pruned search made follows comparisons decided by
#: the last bits of its arithmetic, so they vary from machine to machine.
WORK_COUNTS = (re.compile(r"\b\d+ (designs|corner evaluations)\b"),
               re.compile(r'"(corner_evaluations|evaluations|designs)": \d+'))


def mask_work_counts(text):
    """``text`` with the search's work counters (:data:`WORK_COUNTS`) masked."""
    text = WORK_COUNTS[0].sub(r"<n> \1", text)
    return WORK_COUNTS[1].sub(r'"\1": <n>', text)


def text_differences(got, want, rtol=RTOL):
    """The lines where ``got`` and ``want`` differ other than by numbers
    within ``rtol`` (or one unit of the last printed place) and by the
    search's work counters: ``[(line number, want line, got line)]``;
    empty when they agree."""
    a, b = mask_work_counts(got).splitlines(), mask_work_counts(want).splitlines()
    out = []
    for i in range(max(len(a), len(b))):
        ga = a[i] if i < len(a) else ""
        wa = b[i] if i < len(b) else ""
        if ga == wa:
            continue
        (ma, na), (mb, nb) = split_numbers(ga), split_numbers(wa)
        same = ma == mb and len(na) == len(nb) and all(
            close(float(x), float(y), rtol, max(_places(x), _places(y))) for x, y in zip(na, nb))
        if not same:
            out.append((i + 1, wa, ga))
    return out
