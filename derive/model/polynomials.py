"""Fast polynomial bookkeeping in the Laplace variable s.

Coefficients of big symbolic polynomials are extracted in a sparse polynomial
ring (trigonometric factors of eta frozen as symbols), not by ``simplify``:
SymPy's general simplification is far too slow on sixth- and eighth-order
polynomials with symbolic coefficients.
"""
import sympy as sp

from derive.model.symbols import s


def _freeze(expr):
    """Replace each sin(a)/cos(a) by a plain symbol; return expr and the map back."""
    back = {}
    rep = {}
    for f in sorted(expr.atoms(sp.sin, sp.cos), key=sp.default_sort_key):
        sym = sp.Symbol(f"_{f.func.__name__}_{sp.srepr(f.args[0])}_")
        rep[f] = sym
        back[sym] = f
    return expr.xreplace(rep), back


def _ring_coefficients(expr, var):
    """Descending coefficients of ``expr`` in ``var`` through ``Poly`` over
    ``QQ[other symbols]`` (trigonometric factors frozen)."""
    frozen, back = _freeze(expr)
    others = sorted(frozen.free_symbols - {var}, key=sp.default_sort_key)
    dom = sp.QQ[tuple(others)] if others else sp.QQ
    poly = sp.Poly(frozen, var, domain=dom)
    return [poly.domain.to_sympy(x).xreplace(back) for x in poly.rep.to_list()]


def _frozen_atom(f, var):
    """True for a factor the sparse ring of :func:`coefficients` takes as one
    generator: a symbol other than ``var``, or sin/cos of an argument free of ``var``."""
    return (f.is_Symbol and f != var) or (
        isinstance(f, (sp.sin, sp.cos)) and not f.args[0].has(var))


def _split_term(term, var):
    """``(power of var, rest)`` of a monomial ``c var**n prod(g**e)`` (``c``
    rational, ``g`` a :func:`_frozen_atom`, ``n, e`` non-negative integers),
    or None for any other term."""
    n, rest = 0, []
    for f in (term.args if term.is_Mul else (term,)):
        base, e = (f.base, f.exp) if f.is_Pow else (f, sp.Integer(1))
        if f.is_Rational:
            rest.append(f)
        elif not (e.is_Integer and e > 0):
            return None
        elif base == var:
            n = int(e)
        elif _frozen_atom(base, var):
            rest.append(f)
        else:
            return None
    return n, rest


def _expanded_coefficients(expr, var):
    """Ascending coefficients of ``expr`` in ``var`` by grouping its terms,
    or None unless every term is a monomial (:func:`_split_term`): then the
    expression is the sparse polynomial itself (like monomials are one term
    of a SymPy ``Add``), and the groups are the ring's coefficients."""
    groups = {}
    for term in sp.Add.make_args(expr):
        split = _split_term(term, var)
        if split is None:
            return None
        groups.setdefault(split[0], []).append(sp.Mul(*split[1]))
    top = max(groups) if groups else 0
    return [sp.Add(*groups.get(n, ())) for n in range(top + 1)]


def coefficients(expr, degree, var=s):
    """Coefficients of ``expr`` in ``var``, descending, padded to ``degree + 1``.

    Raises ValueError when the degree is higher than ``degree`` or ``expr`` is
    not polynomial in ``var``.

    Used for (19), (22), (31), (41) and the any-eta loops. An expanded
    ``expr`` (what the pipeline derives) is split term by term; any other is
    expanded in the sparse ring (:func:`_ring_coefficients`).
    """
    expr = sp.sympify(expr)
    c = _expanded_coefficients(expr, var)
    c = _ring_coefficients(expr, var) if c is None else c[::-1]
    if len(c) > degree + 1:
        raise ValueError(f"polynomial has degree {len(c) - 1} > {degree}")
    return [sp.Integer(0)] * (degree + 1 - len(c)) + c
