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


def coefficients(expr, degree, var=s):
    """Coefficients of ``expr`` in ``var``, descending, padded to ``degree + 1``.

    Raises ValueError when the degree is higher than ``degree`` or ``expr`` is
    not polynomial in ``var``.

    Used for (19), (22), (31), (41) and the any-eta loops.
    """
    frozen, back = _freeze(sp.sympify(expr))
    others = sorted(frozen.free_symbols - {var}, key=sp.default_sort_key)
    dom = sp.QQ[tuple(others)] if others else sp.QQ
    poly = sp.Poly(frozen, var, domain=dom)
    c = [poly.domain.to_sympy(x).xreplace(back) for x in poly.rep.to_list()]
    if len(c) > degree + 1:
        raise ValueError(f"polynomial has degree {len(c) - 1} > {degree}")
    return [sp.Integer(0)] * (degree + 1 - len(c)) + c
