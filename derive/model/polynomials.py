"""Fast polynomial bookkeeping in the Laplace variable s.

Coefficients of big symbolic polynomials are read off their expanded terms,
or extracted in a sparse polynomial ring (trigonometric factors of eta
frozen as symbols), not by ``simplify``: SymPy's general simplification is
far too slow on sixth- and eighth-order polynomials with symbolic
coefficients. The same rings (symbols and sin/cos atoms as generators)
expand products and substitutions, giving the expressions ``sp.expand``
gives (:func:`expand`), and decide the identities the report checks for
(4)-(41) (:func:`is_identity`).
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


# --------------------------------------------------------------------------
# Exact identities in a sparse polynomial ring (sin/cos of an argument as
# generators): the report's checks of (4)-(41) without expanding Expr trees
# --------------------------------------------------------------------------

class NotPolynomial(ValueError):
    """An expression is not a polynomial in its symbols and sin/cos atoms."""


def _ring_atoms(exprs):
    """The symbols and sin/cos atoms of ``exprs``: the ring's generators."""
    out = set()
    for e in exprs:
        out |= sp.sympify(e).atoms(sp.Symbol, sp.sin, sp.cos)
    return out


class _Converter:
    """Expressions to elements of ``ring``, each atom mapped by ``env``
    (``{atom: element}``): a monomial over atoms that are generators goes
    straight to its exponent vector, the terms of a sum are accumulated in
    one dictionary."""

    def __init__(self, env, ring):
        self.env, self.ring, self.dom = env, ring, ring.domain
        gens = {g: i for i, g in enumerate(ring.gens)}
        self.index = {a: gens[el] for a, el in env.items() if el in gens}

    def monomial(self, expr):
        """``(exponents, coefficient)`` of a product of generators and a
        rational, or None."""
        exps = [0] * self.ring.ngens
        c = self.dom.one
        for f in (expr.args if expr.is_Mul else (expr,)):
            if f.is_Rational:
                c = c * self.dom.from_sympy(f)
                continue
            base, k = (f.base, f.exp) if f.is_Pow else (f, 1)
            i = self.index.get(base)
            if i is None or not (k == 1 or (k.is_Integer and k > 0)):
                return None
            exps[i] += int(k)
        return tuple(exps), c

    def __call__(self, expr):
        got = self.env.get(expr)
        if got is not None:
            return got
        if expr.is_Add:
            acc = {}
            for t in expr.args:
                mono = self.monomial(t)
                items = (mono,) if mono is not None else self(t).items()
                for m, c in items:
                    acc[m] = acc.get(m, self.dom.zero) + c
            return self.ring.from_dict({m: c for m, c in acc.items() if c})
        mono = self.monomial(expr)
        if mono is not None:
            return self.ring.from_dict({mono[0]: mono[1]} if mono[1] else {})
        if expr.is_Mul:
            out = self.ring.one
            for f in expr.args:
                out = out * self(f)
            return out
        if expr.is_Pow and expr.exp.is_Integer and expr.exp >= 0:
            return self(expr.base) ** int(expr.exp)
        raise NotPolynomial(f"not a polynomial: {expr}")


def _images(exprs, values):
    """``{atom: its value}`` of the symbols and sin/cos atoms of ``exprs``
    under the substitution ``values``."""
    out = {}
    for a in _ring_atoms(exprs):
        if a.is_Symbol:
            out[a] = values.get(a, a)
        else:
            out[a] = a.xreplace(values) if a.free_symbols & values.keys() else a
    return out


def ring_elements(pairs):
    """Each ``(expr, values)`` of ``pairs`` as an element of one sparse
    polynomial ring over QQ, ``values`` (``{symbol: expr}``, or None)
    substituted (sin/cos evaluated at the substituted argument): the
    polynomial ``expand(expr.subs(values))`` is. Raises
    :class:`NotPolynomial` for an expression that is not a polynomial in its
    symbols and sin/cos atoms (a division, a root)."""
    from sympy.polys.rings import PolyRing
    groups = {}         # one substitution, one map of atoms (pairs may share one)
    for expr, values in pairs:
        key = id(values)
        if key not in groups:
            groups[key] = ({sp.sympify(k): sp.sympify(v) for k, v in (values or {}).items()}, [])
        groups[key][1].append(sp.sympify(expr))
    images = {key: _images(exprs, vals) for key, (vals, exprs) in groups.items()}
    gens = sorted(set().union(*(_ring_atoms(im.values()) for im in images.values()))
                  | {sp.Dummy("one")}, key=sp.default_sort_key)
    ring = PolyRing(gens, sp.QQ)
    base = _Converter(dict(zip(gens, ring.gens)), ring)
    convert = {key: _Converter({a: base(img) for a, img in im.items()}, ring)
               for key, im in images.items()}
    return [convert[id(values)](sp.sympify(expr)) for expr, values in pairs]


def is_identity(a, b, values_a=None, values_b=None):
    """True when ``a`` with ``values_a`` substituted equals ``b`` with
    ``values_b`` substituted as polynomials (``expand(a.subs(values_a) -
    b.subs(values_b)) == 0``), False when not; None when either is not a
    polynomial (the caller decides by ``expand``)."""
    try:
        ra, rb = ring_elements([(a, values_a), (b, values_b)])
    except NotPolynomial:
        return None
    return ra == rb


def degree(expr, var=s):
    """Degree of the polynomial ``expr`` in ``var``, ``sp.degree``'s: read
    off the terms of an expanded ``expr`` (:func:`_split_term`), else by ``Poly``."""
    expr = sp.sympify(expr)
    if expr != 0:
        splits = [_split_term(t, var) for t in sp.Add.make_args(expr)]
        if all(x is not None for x in splits):
            return max(n for n, _ in splits)
    return sp.degree(expr, var)


def ring_expand(expr, values=None):
    """``sp.expand(expr.xreplace(values))`` (the same expression) computed
    in a sparse polynomial ring (:func:`ring_elements`), ``values`` keyed by
    symbols; None when ``expr`` or a value is not a polynomial in its
    symbols and sin/cos atoms (a division, a float)."""
    values = values or {}
    if not all(isinstance(k, sp.Symbol) for k in values):
        return None
    try:
        r, = ring_elements([(expr, values)])
    except NotPolynomial:
        return None
    return r.as_expr()


def expand_all(exprs, values=None):
    """``[expand(e, values) for e in exprs]`` in one sparse ring (one
    substitution of ``values`` for all)."""
    values = values or {}
    if all(isinstance(k, sp.Symbol) for k in values):
        try:
            return [r.as_expr() for r in ring_elements([(e, values) for e in exprs])]
        except NotPolynomial:
            pass
    return [expand(e, values) for e in exprs]


def expand(expr, values=None):
    """``sp.expand(expr.xreplace(values))``: by :func:`ring_expand` where it
    applies, by ``sp.expand`` otherwise."""
    out = ring_expand(expr, values)
    return sp.expand(sp.sympify(expr).xreplace(values or {})) if out is None else out
