"""Exact stability boundaries of the closed loops (31) and (41) in one gain.

The characteristic polynomial ``CL(s, g) = a0(g) s^n + a1(g) s^(n-1) + ... + an(g)``
of (31) (gain ``g = k``) or (41) (gain ``g = K_nut``) has, once the plant and
the other gains are numbers, coefficients that are polynomials in ``g`` with
rational coefficients. Its Hurwitz determinants ``H_1(g), ..., H_n(g)`` (the
leading principal minors of the Hurwitz matrix) are then polynomials in ``g``
too, computed here exactly in SymPy (fraction-free determinants over ``QQ[g]``).

Rule for "stable" (asymptotic stability, every root in the open left
half-plane), decided in exact rational arithmetic:

* ``CL`` is asymptotically stable at ``g`` if and only if, with ``a0 > 0``
  (the polynomial multiplied by ``sign a0``), every Hurwitz determinant is
  strictly positive (Routh-Hurwitz). Between two consecutive real roots of
  ``a0, an, H_1, ..., H_(n-1)`` no condition changes sign, so the stable set
  is a union of open intervals whose end points are those roots, known
  exactly (algebraic numbers, isolated by rational intervals and refined to
  any precision); each interval is classified by the exact test at one
  rational interior point.
* The end points themselves are never counted as stable: there
  ``H_(n-1) = 0`` (a pair of roots ``s, -s``, for a boundary a pair on the
  imaginary axis), ``an = 0`` (a root at ``s = 0``) or ``a0 = 0`` (a root
  through infinity).
* The orbit-rate pair. At ``k = 0`` in (31), and at ``K_nut = 0`` in (41),
  ``s^2 + omega_0^2`` divides the characteristic polynomial exactly (it
  divides both ``Gamma`` and ``Delta``), so the orbit-rate pair sits on the
  imaginary axis: the loop is then only marginally stable and ``g = 0`` is an
  exact root of ``H_(n-1)``. Away from zero the pair moves off the axis by
  about ``1e-9 1/s`` per unit ``k`` (``6e-17 1/s`` per unit ``K_nut``), far below
  what an eigenvalue sweep resolves near ``g = 0``; the exact test decides on
  which side of the axis it is, and :class:`GainStability` names every
  boundary with the frequency at which roots cross there.

Numbers enter exactly: a float is taken as the shortest decimal that rounds
back to it (``repr``), i.e. exactly the value the user wrote; ``sin``/``cos``
of a non-zero pivot angle are rounded to 40 significant digits (the only
inexact step).
"""
from dataclasses import dataclass, field
from typing import List, Optional, Tuple

import numpy as np
import sympy as sp

from derive.errors import NumericalError
from sympy.polys.matrices import DomainMatrix

from derive.model import numeric, polynomials
from derive.model.symbols import (k as K_SYM, knut as KNUT_SYM, ktd as KTD_SYM, ktp as KTP_SYM,
                                  s as S_SYM)

#: The one float-to-exact conversion (:func:`derive.model.numeric.rational`).
rational = numeric.rational

#: Significant digits of sin/cos of a non-zero pivot angle (the only rounding).
TRIG_DIGITS = 40
#: Width (absolute) to which boundary end points are refined before rounding.
REFINE_EPS = sp.Rational(1, 10**40)

#: The rule without the paper's orbit-rate finding at zero gain (``analyze``
#: adds what it found for the spacecraft at hand).
RULE_HURWITZ = ("asymptotically stable = every root in the open left half-plane, decided "
                "exactly by Routh-Hurwitz (a0 > 0 and all Hurwitz determinants > 0) in "
                "rational arithmetic; boundaries are the real roots of a0, an and the Hurwitz "
                "determinants and are themselves excluded (a root on the imaginary axis).")
RULE = (RULE_HURWITZ + " "
        "At k = 0 in (31) and K_nut = 0 in (41) s^2 + omega_0^2 divides the "
        "characteristic polynomial exactly (checked by exact division): the orbit-rate "
        "pair is on the imaginary axis (marginal, not asymptotically stable), so 0 is "
        "an open end of the range.")


# --------------------------------------------------------------------------
# Hurwitz matrix and determinants
# --------------------------------------------------------------------------

def hurwitz_matrix(coeffs):
    """Hurwitz matrix of ``a0 s^n + a1 s^(n-1) + ... + an`` (``coeffs`` descending).

    Entry ``(i, j)`` (0-based) is ``a_(2j - i + 1)``, zero outside ``0..n``.
    Returns an ``n x n`` SymPy matrix.
    """
    c = [sp.sympify(x) for x in coeffs]
    n = len(c) - 1
    if n < 1:
        raise ValueError("polynomial must have degree >= 1")
    return sp.Matrix(n, n, lambda i, j: c[2 * j - i + 1] if 0 <= 2 * j - i + 1 <= n else 0)


def _domain_rows(coeffs, dom):
    n = len(coeffs) - 1
    z = dom.zero
    return [[coeffs[2 * j - i + 1] if 0 <= 2 * j - i + 1 <= n else z for j in range(n)]
            for i in range(n)]


def _leading_minors(rows, dom):
    """All leading principal minors of a square matrix over an integral
    domain, from one fraction-free (Bareiss) elimination: the k-th pivot is
    the k-th leading principal minor. Falls back to separate determinants
    when a pivot vanishes identically."""
    n = len(rows)
    M = [list(r) for r in rows]
    minors, prev = [], dom.one
    for kk in range(n):
        piv = M[kk][kk]
        minors.append(piv)
        if kk == n - 1:
            break
        if piv == dom.zero:
            return [DomainMatrix([r[:m] for r in rows[:m]], (m, m), dom).det()
                    for m in range(1, n + 1)]
        for i in range(kk + 1, n):
            for j in range(kk + 1, n):
                M[i][j] = dom.exquo(M[i][j] * piv - M[i][kk] * M[kk][j], prev)
        prev = piv
    return minors


def hurwitz_determinants(coeffs, gain=None):
    """Hurwitz determinants ``H_1 .. H_n`` of the polynomial with descending
    coefficients ``coeffs`` (numbers, or polynomials in the symbol ``gain``).

    Computed exactly by fraction-free elimination over ``QQ`` or ``QQ[gain]``
    (no ``simplify``). Returns SymPy expressions; ``H_n = an H_(n-1)``.
    """
    if gain is None:
        dom = sp.QQ
        cs = [dom.from_sympy(rational(c)) for c in coeffs]
    else:
        dom = sp.QQ[gain]
        cs = [dom.from_sympy(sp.expand(sp.sympify(c))) for c in coeffs]
    if len(cs) < 2:
        raise ValueError("polynomial must have degree >= 1")
    return [dom.to_sympy(m) for m in _leading_minors(_domain_rows(cs, dom), dom)]


def routh_first_column(coeffs):
    """First column of the Routh array of a polynomial with rational
    coefficients (descending), exactly; stops at the first zero entry
    (the polynomial is then not asymptotically stable)."""
    c = [sp.Rational(x) for x in coeffs]
    r0, r1 = c[0::2], c[1::2]
    col = [r0[0]]
    while r1:
        col.append(r1[0])
        if r1[0] == 0:
            break
        nxt = [(r1[0] * (r0[i + 1] if i + 1 < len(r0) else 0) -
                r0[0] * (r1[i + 1] if i + 1 < len(r1) else 0)) / r1[0]
               for i in range(max(len(r0) - 1, 0))]
        r0, r1 = r1, nxt
    return col


def is_hurwitz(coeffs):
    """Exact Routh-Hurwitz test of a polynomial with rational coefficients
    (descending): True when every root is in the open left half-plane
    (every entry of the Routh array's first column of the same sign as a0)."""
    c = [rational(x) for x in coeffs]
    while c and c[0] == 0:
        c.pop(0)
    if len(c) < 2:
        raise ValueError("polynomial must have degree >= 1")
    if c[0] < 0:
        c = [-x for x in c]
    if any(x <= 0 for x in c):          # necessary condition, and a cheap exit
        return False
    col = routh_first_column(c)
    return len(col) == len(c) and all(x > 0 for x in col)


# --------------------------------------------------------------------------
# Stable set in one gain
# --------------------------------------------------------------------------

@dataclass
class Boundary:
    """A real root ``value`` of one of the stability conditions.

    ``conditions`` names the ones that vanish there (``"a0"``, ``"an"``,
    ``"H1"`` ...); ``kind`` says what happens to the roots: ``"pair"`` (a pair
    ``s, -s``; on the imaginary axis at ``+-i crossing_frequency`` when it
    bounds a stable interval), ``"zero root"`` (a root at ``s = 0``) or
    ``"degree drop"``; ``edge`` is True when it is an end of a stable interval.
    """
    value: float
    exact: sp.Expr
    enclosure: Tuple[sp.Rational, sp.Rational]
    conditions: List[str]
    kind: str
    crossing_frequency: Optional[float] = None
    edge: bool = False


@dataclass
class GainStability:
    """The set of gain values for which the characteristic polynomial is
    asymptotically stable: open ``intervals`` ``(lo, hi)`` (floats, ``+-inf``
    for unbounded ends; ``exact`` holds the SymPy end points), every candidate
    in ``boundaries``, the Hurwitz determinants and the ``rule`` used."""
    gain: str
    degree: int
    intervals: List[Tuple[float, float]]
    exact: List[Tuple[sp.Expr, sp.Expr]]
    boundaries: List[Boundary]
    determinants: List[sp.Expr] = field(repr=False, default_factory=list)
    rule: str = RULE
    coefficient_polys: List[sp.Poly] = field(repr=False, default_factory=list)

    def coefficients_at(self, value):
        """Exact coefficients (descending in s) at the gain ``value``."""
        v = rational(value)
        return [p.eval(v) if p.degree() > 0 else p.LC() for p in self.coefficient_polys]

    def contains(self, value):
        """Exact decision whether the loop is asymptotically stable at ``value``."""
        return is_hurwitz(self.coefficients_at(value))

    def interval_containing(self, value):
        """The stable interval containing ``value``, or None."""
        v = float(value)
        for lo, hi in self.intervals:
            if lo < v < hi:
                return (lo, hi)
        return None


def _rationalize_trig(expr):
    """sin/cos of numbers -> rationals at TRIG_DIGITS significant digits."""
    rep = {}
    for f in expr.atoms(sp.sin, sp.cos):
        if not f.free_symbols:
            rep[f] = sp.Rational(str(sp.N(f, TRIG_DIGITS)))
    return expr.xreplace(rep) if rep else expr


def _as_poly(charpoly, gain, s=S_SYM):
    e = _rationalize_trig(sp.expand(sp.sympify(charpoly)))
    left = e.free_symbols - {s, gain}
    if left:
        raise ValueError("characteristic polynomial still has symbols "
                         f"{', '.join(sorted(map(str, left)))}: give their values")
    e = e.xreplace({a: rational(a) for a in e.atoms(sp.Float)})
    return sp.Poly(e, s, domain=sp.QQ[gain])


def _crossing_frequency(coeffs):
    """|Im| of the root closest to the imaginary axis of the polynomial with
    (rational) ``coeffs``; 0.0 for a real root. Double precision: the
    frequency is well conditioned even though the real part is not."""
    big = max((abs(sp.Rational(c)) for c in coeffs), default=0)
    if big == 0:
        return 0.0
    cs = [float(sp.Rational(c) / big) for c in coeffs]    # scaled: no overflow to inf
    while cs and cs[-1] == 0.0:
        cs.pop()
    while cs and cs[0] == 0.0:
        cs.pop(0)
    if len(cs) < 2:
        return 0.0
    rs = np.roots(cs)
    r = rs[np.argmin(np.abs(rs.real))]
    return float(abs(r.imag))


def _isolate(factor):
    """Disjoint rational enclosures of the real roots of an irreducible
    ``factor``, each of width below ``REFINE_EPS`` times max(1, |root|)."""
    out = []
    for (a, b), _ in factor.intervals():
        a, b = sp.Rational(a), sp.Rational(b)
        scale = max(1, abs(a), abs(b))
        if b - a > REFINE_EPS * scale:
            a, b = factor.refine_root(a, b, eps=REFINE_EPS * scale)
            a, b = sp.Rational(a), sp.Rational(b)
        out.append((a, b))
    return out


def _conditions(coeffs, cpolys, gain):
    """The Routh-Hurwitz conditions of (31)/(41) with one free gain, as named
    polynomials in ``gain``: ``a0``, ``an`` and ``H1 .. H(n-1)``; also the
    Hurwitz determinants."""
    dets = hurwitz_determinants(coeffs, gain)
    conds = [("a0", cpolys[0]), ("an", cpolys[-1])] + [
        (f"H{i}", sp.Poly(d, gain, domain=sp.QQ)) for i, d in enumerate(dets[:-1], 1)]
    return conds, dets


def _separated_roots(conds, gain):
    """Real roots of the conditions' distinct irreducible factors (distinct
    factors share no root), as ``(enclosure, factor, index, condition names)``
    sorted by position, enclosures refined until no two overlap."""
    factors = {}
    for name, p in conds:
        if p.degree() < 1:
            continue
        for f, _ in p.factor_list()[1]:
            f = f.monic()
            key = tuple(f.all_coeffs())
            factors.setdefault(key, (f, []))[1].append(name)
    cands = []
    for f, names in factors.values():
        for idx, enc in enumerate(_isolate(f)):
            cands.append((enc, f, idx, names))
    cands.sort(key=lambda c: c[0][0])
    for _ in range(200):
        clash = [i for i in range(len(cands) - 1) if not cands[i][0][1] < cands[i + 1][0][0]]
        if not clash:
            return cands
        for i in clash:
            for j in (i, i + 1):
                (a, b), f, idx, names = cands[j]
                if a == b:                  # an exact rational root: nothing to refine
                    continue
                a, b = f.refine_root(a, b, eps=(b - a) / 1024)
                cands[j] = ((sp.Rational(a), sp.Rational(b)), f, idx, names)
        cands.sort(key=lambda c: c[0][0])
    raise NumericalError(f"the stability boundaries in {gain} could not be separated "
                         "(root isolation did not converge)")


def _boundary(enc, f, idx, names):
    """The :class:`Boundary` of one separated root (its kind from the
    conditions that vanish there; exact value rational, linear or CRootOf)."""
    lo, hi = enc
    kind = ("degree drop" if "a0" in names else "zero root" if "an" in names else "pair")
    exact = (sp.Rational(lo) if lo == hi else
             (-f.TC() / f.LC() if f.degree() == 1 else sp.CRootOf(f.as_expr(), idx)))
    return Boundary(value=float((lo + hi) / 2), exact=exact, enclosure=(lo, hi),
                    conditions=sorted(names, key=_cond_order), kind=kind)


def _stable_spans(boundaries, at):
    """The open intervals between consecutive boundaries on which the
    polynomial is Hurwitz (tested exactly at one rational interior point,
    ``at(t)`` its coefficients): ``(float intervals, exact intervals)``;
    marks the boundaries that end a stable interval (``edge``)."""
    isol = [b.enclosure for b in boundaries]
    m = len(boundaries)
    spans = [(None, 0 if m else None)] + [(i, i + 1) for i in range(m - 1)] + (
        [(m - 1, None)] if m else [])
    intervals, exact = [], []
    for lo_i, hi_i in spans:
        if lo_i is None and hi_i is None:
            t = sp.Integer(0)
        elif lo_i is None:
            t = isol[hi_i][0] - 1 - abs(isol[hi_i][0])
        elif hi_i is None:
            t = isol[lo_i][1] + 1 + abs(isol[lo_i][1])
        else:
            t = (isol[lo_i][1] + isol[hi_i][0]) / 2
        if not is_hurwitz(at(t)):
            continue
        lo_f = -float("inf") if lo_i is None else boundaries[lo_i].value
        hi_f = float("inf") if hi_i is None else boundaries[hi_i].value
        lo_e = -sp.oo if lo_i is None else boundaries[lo_i].exact
        hi_e = sp.oo if hi_i is None else boundaries[hi_i].exact
        for i in (lo_i, hi_i):
            if i is not None:
                boundaries[i].edge = True
        intervals.append((lo_f, hi_f))
        exact.append((lo_e, hi_e))
    return intervals, exact


def stable_gain_set(charpoly, gain, s=S_SYM):
    """Exact set of values of ``gain`` for which ``charpoly`` (a SymPy
    expression in ``s`` and ``gain`` only; (31) in ``k``, (41) in ``K_nut``)
    is asymptotically stable.

    The boundaries are the separated real roots of the Routh-Hurwitz
    conditions (:func:`_conditions`, :func:`_separated_roots`); each open
    interval between them is tested exactly at one interior point
    (:func:`_stable_spans`).

    Returns a :class:`GainStability`; see the module docstring for the rule.
    """
    poly = _as_poly(charpoly, gain, s)
    n = poly.degree()
    if n < 1:
        raise ValueError("characteristic polynomial has degree < 1 in s")
    coeffs = [poly.domain.to_sympy(c) for c in poly.rep.to_list()]
    cpolys = [sp.Poly(c, gain, domain=sp.QQ) for c in coeffs]
    conds, dets = _conditions(coeffs, cpolys, gain)
    boundaries = [_boundary(*c) for c in _separated_roots(conds, gain)]
    at = lambda t: [p.eval(t) if p.degree() > 0 else p.LC() for p in cpolys]
    intervals, exact = _stable_spans(boundaries, at)
    for b in boundaries:
        if b.kind == "pair":
            b.crossing_frequency = _crossing_frequency(at(sum(b.enclosure) / 2))
        elif b.kind == "zero root":
            b.crossing_frequency = 0.0
    return GainStability(gain=str(gain), degree=n, intervals=intervals, exact=exact,
                         boundaries=boundaries, determinants=dets, coefficient_polys=cpolys)


def _cond_order(name):
    return (0, 0) if name == "a0" else (2, 0) if name == "an" else (1, int(name[1:]))


# --------------------------------------------------------------------------
# (31) in k, (41) in K_nut
# --------------------------------------------------------------------------

def _substituted(charpoly, values, gain_name):
    """``charpoly`` with every value but the swept gain substituted exactly."""
    vals = {n: rational(v) for n, v in values.items() if n != gain_name}
    return polynomials.expand(charpoly, numeric.substitution(vals))


def k_stability(charpoly31, values):
    """Stable set in ``k`` of the PD-plus-roll loop (31).

    ``charpoly31`` is (31) as a SymPy expression (``Derivation.cl_pd``, or
    ``cl_pd_eta`` for a pivot angle); ``values`` maps ``"Ix", "Iy", "Iz",
    "Ixz", "omega_0", "h", "kp", "kd"`` (and ``"eta"``) to numbers.
    """
    return stable_gain_set(_substituted(charpoly31, values, "k"), K_SYM)


def knut_stability(charpoly41, values):
    """Stable set in ``K_nut`` of the nutation-network loop (41) at the given
    ``tau1, tau2, kp, kd`` and plant (``values`` as for :func:`k_stability`)."""
    return stable_gain_set(_substituted(charpoly41, values, "knut"), KNUT_SYM)


#: The wheel-tilt gains by name (:data:`derive.model.laws.TILT_GAIN_NAMES`).
TILT_GAIN_SYMBOLS = {"ktp": KTP_SYM, "ktd": KTD_SYM}


def tilt_gain_stability(charpoly_tilt, values, gain):
    """Stable set in one wheel-tilt gain (``gain``: ``"ktp"`` for ``K_tp`` at
    fixed ``K_td``, or ``"ktd"`` for ``K_td`` at fixed ``K_tp``) of the combined
    law plus the tilt loop (a design option beyond the paper), every other
    gain and the plant fixed (``values`` as for :func:`k_stability`, with
    ``"k", "knut", "tau1", "tau2"`` and the other tilt gain).

    ``charpoly_tilt`` is the degree-9 polynomial of :mod:`derive.model.tilt`
    (``Derivation.cl_tilt`` as an expression, or the exact replay of the
    emitted ``charpoly_tilt``). At ``K_tp = 0`` its constant coefficient
    vanishes (the uncontrolled tilt is an integrator: a root at ``s = 0``),
    so ``K_tp = 0`` is a boundary of kind ``"zero root"``.
    """
    if gain not in TILT_GAIN_SYMBOLS:
        raise ValueError(f"gain must be one of {', '.join(TILT_GAIN_SYMBOLS)}, got {gain!r}")
    return stable_gain_set(_substituted(charpoly_tilt, values, gain), TILT_GAIN_SYMBOLS[gain])


def k_stable_range(charpoly31, values):
    """``(lo, hi)`` of the stable interval of (31) in ``k`` containing
    ``values["k"]`` when given and stable, else the first stable interval;
    None when no ``k`` stabilizes."""
    res = k_stability(charpoly31, values)
    return pick_interval(res, values.get("k"))


def knut_critical(charpoly41, values):
    """Critical ``K_nut`` of (41): the upper end of the stable interval that
    starts at (or contains values just above) ``K_nut = 0``; None when small
    positive ``K_nut`` is not stable, ``inf`` when the interval is unbounded."""
    res = knut_stability(charpoly41, values)
    return critical_from(res)


def pick_interval(res, value=None):
    """The stable interval containing ``value`` (when given and stable),
    else the first one with a non-negative upper end, else the first; None
    when the stable set is empty."""
    if value is not None:
        iv = res.interval_containing(value)
        if iv is not None:
            return iv
    if not res.intervals:
        return None
    for iv in res.intervals:
        if iv[1] > 0:
            return iv
    return res.intervals[0]


def critical_from(res):
    """Upper end of the stable interval ``(lo, hi)`` with ``lo <= 0 < hi`` or
    ``lo = 0`` (the gain grown from zero); None if there is none."""
    for lo, hi in res.intervals:
        if lo <= 0.0 < hi:
            return hi
    return None
