"""The generated CasADi functions, evaluated in exact rational arithmetic.

Each function in :mod:`generated.casadi_model` is an SX graph, i.e. a
straight-line program of ``+ - * sq sin cos ...`` instructions. This module
replays those instructions over SymPy's ring ``QQ[g1, g2, ...]`` instead of
doubles: the plant's numbers go in exactly (a float is the decimal it prints
as, as in :func:`derive.model.numeric.substitution`) and chosen gains stay symbols.
The result is the characteristic polynomial (31) or (41) with exact rational
coefficients, polynomial in the free gains -- what the Hurwitz analysis of
:mod:`derive.model.stability` needs -- in milliseconds instead of re-running the
symbolic derivation, and it is exactly the polynomial the derivation gives
(checked in ``tests/test_stability.py``).

``sin``/``cos`` of a pivot angle are exact at ``eta = 0``; otherwise they are
rounded to :data:`derive.model.stability.TRIG_DIGITS` significant digits.
"""
from fractions import Fraction

import casadi as ca
import sympy as sp

from derive.model import numeric, stability
from derive.model.symbols import k as K, knut as KNUT, s as S

#: Exact SymPy rational of a number: the model layer's one conversion
#: (:func:`derive.model.numeric.rational`; a float is the decimal it prints as).
exact_number = numeric.rational


_DUMMY = sp.Symbol("_no_free_gain")


def evaluate(function, args, gens=(), ring=False):
    """Run the CasADi ``function`` on ``args`` in exact arithmetic.

    Parameters
    ----------
    function : casadi.Function
        An SX function of :mod:`generated.casadi_model`.
    args : list
        One entry per input: a number, a SymPy symbol from ``gens``, or a
        sequence of those (vector inputs).
    gens : sequence of sympy.Symbol
        Symbols kept free; the outputs are polynomials in them.
    ring : bool
        Return the polynomials as elements of SymPy's sparse ring over QQ in
        ``gens`` (``.terms()``: exponent tuples in the order of ``gens`` and
        rational coefficients), not as expressions: what a caller that reads
        the terms needs, without building an expression per coefficient.

    Returns
    -------
    list of list of sympy.Expr (or ring elements)
        Each output's nonzeros (for the polynomial functions, coefficients in
        descending powers of s).

    Raises
    ------
    ValueError
        For a wrong number of input values, a free symbol inside sin/cos or
        a denominator, or an instruction without an exact meaning.
    """
    gens = tuple(gens)
    R = sp.ring(list(gens) if gens else [_DUMMY], sp.QQ)[0]

    def conv(v):
        if isinstance(v, sp.Symbol):
            if v not in gens:
                raise ValueError(f"symbol {v} not among the free gains {gens}")
            return R(v)
        return R(exact_number(v))

    def ground(x, what):
        if not x.is_ground:
            raise ValueError(f"{function.name()}: a free gain inside {what}")
        return R.domain.to_sympy(x.LC) if x else sp.Integer(0)

    def trig(fn, x):
        val = ground(x, fn.__name__)
        if val == 0:
            return R(1 if fn is sp.cos else 0)
        return R(sp.Rational(str(sp.N(fn(val), stability.TRIG_DIGITS))))

    inputs = []
    for i, a in enumerate(args):
        vec = list(a) if isinstance(a, (list, tuple)) else [a]
        if len(vec) != function.nnz_in(i):
            raise ValueError(f"input {function.name_in(i)} of {function.name()} needs "
                             f"{function.nnz_in(i)} values, got {len(vec)}")
        inputs.append([conv(v) for v in vec])
    outs = _replay(function, inputs, R, _operators(R, ground, trig))
    return outs if ring else [[x.as_expr() for x in out] for out in outs]


def _replay(function, inputs, R, ops):
    """Run the instructions of ``function`` over the ring ``R`` on the
    converted ``inputs`` (one list of ring elements per input), each
    arithmetic opcode by its entry in ``ops`` (:func:`_operators`)."""
    w = [None] * function.sz_w()
    outs = [[R(0)] * function.nnz_out(i) for i in range(function.n_out())]
    for i in range(function.n_instructions()):
        op = function.instruction_id(i)
        o = function.instruction_output(i)
        a = function.instruction_input(i)
        if op == ca.OP_INPUT:
            w[o[0]] = inputs[a[0]][a[1]]
        elif op == ca.OP_OUTPUT:
            outs[o[0]][o[1]] = w[a[0]]
        elif op == ca.OP_CONST:
            w[o[0]] = R(sp.Rational(Fraction(function.instruction_constant(i))))
        elif op in ops:
            w[o[0]] = ops[op](*(w[j] for j in a))
        else:
            raise ValueError(f"{function.name()}: instruction {op} has no exact evaluation here")
    return outs


def _operators(R, ground, trig):
    """The exact meaning of each CasADi arithmetic opcode over the ring ``R``:
    ``{opcode: function of the instruction's operands}`` (``ground`` checks an
    operand is free of the gains, ``trig`` rounds ``sin``/``cos``)."""
    inv = lambda x: R(1 / ground(x, "a denominator"))
    return {
        ca.OP_ADD: lambda x, y: x + y,
        ca.OP_SUB: lambda x, y: x - y,
        ca.OP_MUL: lambda x, y: x * y,
        ca.OP_NEG: lambda x: -x,
        ca.OP_SQ: lambda x: x * x,
        ca.OP_TWICE: lambda x: x + x,
        ca.OP_ASSIGN: lambda x: x,
        ca.OP_DIV: lambda x, y: x * inv(y),
        ca.OP_INV: inv,
        ca.OP_COS: lambda x: trig(sp.cos, x),
        ca.OP_SIN: lambda x: trig(sp.sin, x),
    }


def _poly(coeffs):
    n = len(coeffs) - 1
    return sp.Add(*[c * S**(n - i) for i, c in enumerate(coeffs)])


def params_vector(cfg):
    """``p = [Ix, Iy, Iz, Ixz, omega_0]`` of a config-like object."""
    return [cfg.Ix, cfg.Iy, cfg.Iz, cfg.Ixz, cfg.omega_0]


def charpoly_pd(p, h, eta, kp, kd, k=K):
    """Exact (31) (any ``eta``): SymPy polynomial in ``s`` (and ``k`` when left
    symbolic) from ``generated.casadi_model.charpoly_pd``."""
    from generated import casadi_model as cm
    gens = [g for g in (kp, kd, k) if isinstance(g, sp.Symbol)]
    (c,) = evaluate(cm.charpoly_pd, [list(p), h, eta, kp, kd, k], gens)
    return _poly(c)


def charpoly_nutation(p, h, eta, kp, kd, knut=KNUT, tau1=None, tau2=None):
    """Exact (41) (any ``eta``) from ``generated.casadi_model.charpoly_nutation``."""
    from generated import casadi_model as cm
    gens = [g for g in (kp, kd, knut, tau1, tau2) if isinstance(g, sp.Symbol)]
    (c,) = evaluate(cm.charpoly_nutation, [list(p), h, eta, kp, kd, knut, tau1, tau2], gens)
    return _poly(c)


def charpoly_combined(p, h, eta, kp, kd, k, knut, tau1, tau2):
    """Exact characteristic polynomial of the combined law
    ``h_dot = (KP + KD s)(theta + k phi) + G_nut(s) phi`` (25)-(27) with (37)-(38)
    (any ``eta``), from ``generated.casadi_model.charpoly_combined``."""
    from generated import casadi_model as cm
    args = (kp, kd, k, knut, tau1, tau2)
    gens = [g for g in args if isinstance(g, sp.Symbol)]
    (c,) = evaluate(cm.charpoly_combined, [list(p), h, eta, *args], gens)
    return _poly(c)


def charpoly_combined_full(pf, h, eta, kp, kd, k, knut, tau1, tau2):
    """Exact characteristic polynomial of the combined law (25)-(27) + (37)-(38)
    on the general model about the orbit frame (full inertia tensor, gravity
    gradient scaled by ``gg``; ``pf = [Ix, Iy, Iz, Ixy, Ixz, Iyz, omega_0, gg]``),
    from ``generated.casadi_model.charpoly_combined_full``; equals
    :func:`charpoly_combined` at ``Ixy = Iyz = gg = 0``."""
    from generated import casadi_model as cm
    args = (kp, kd, k, knut, tau1, tau2)
    gens = [g for g in args if isinstance(g, sp.Symbol)]
    (c,) = evaluate(cm.charpoly_combined_full, [list(pf), h, eta, *args], gens)
    return _poly(c)


def pd_full(pf, h, eta, kp, kd, k, tau1, tau2):
    """Exact (31) of the general model: :func:`charpoly_combined_full` at
    ``K_nut = 0`` divided exactly by the network's ``(1 + tau1 s)(1 + tau2 s)``
    (degree 6; ``ArithmeticError`` when the division leaves a remainder)."""
    cl = charpoly_combined_full(pf, h, eta, kp, kd, k, 0, tau1, tau2)
    t1, t2 = exact_number(tau1), exact_number(tau2)
    q, r = sp.div(sp.expand(cl), sp.expand((1 + t1 * S) * (1 + t2 * S)), S)
    if sp.expand(r) != 0:
        raise ArithmeticError("charpoly_combined_full at knut = 0 is not divisible by the "
                              "network denominator (generated functions changed?)")
    return sp.expand(q)


def coefficients(expr):
    """Descending coefficients in s of an exact polynomial."""
    return sp.Poly(expr, S).all_coeffs()
