"""The sampled form of any law of the registry: each driven input's
sections ``u_i = (r_i(s) . y) / den_i(s)`` (the realised law, derivative
filter ``tau_d`` kept) mapped by Tustin's rule ``s = (2 / dt)(z - 1)/(z + 1)``
to ``U_i(z) = (sum_k b_ik . y z^-k) / (1 + sum_k a_ik z^-k)``, and run as a
transposed direct form II of order ``n_i = deg den_i`` per input:

    u_i = b_i0 . y + m_i0,
    m_ik+ = b_i(k+1) . y - a_i(k+1) u_i + m_i(k+1)   (m_in = 0).

The coefficients are expressions of the gains, ``tau_d`` and ``dt``
(:meth:`Sampled.coefficient_exprs`, computed once at init in flight code);
the step is straight-line code in the coefficients, the memory and the
measurements (:meth:`Sampled.step_exprs`).
"""
from dataclasses import dataclass
from typing import Dict, Tuple

import sympy as sp

from derive.model.symbols import dt, s

_z = sp.Symbol("z")


@dataclass(frozen=True)
class Sampled:
    """The Tustin form of a law: per driven input (``drives``), its order
    ``orders[i]``, numerator coefficients ``b[d][k][j]`` (``k = 0..n``, over
    the signals ``measures``) and denominator ``a[d][k]`` (``k = 1..n``),
    normalised so that ``a_0 = 1``."""
    name: str
    drives: Tuple[str, ...]
    measures: Tuple[str, ...]
    orders: Tuple[int, ...]
    b: Dict[str, tuple]
    a: Dict[str, tuple]
    lead: Tuple[sp.Expr, ...]

    def coefficient_names(self):
        """Names of :meth:`coefficient_exprs`, in order: per input
        ``b_<input>_<k>_<signal>`` then ``a_<input>_<k>``."""
        out = []
        for d, n in zip(self.drives, self.orders):
            out += [f"b_{d}_{k}_{m}" for k in range(n + 1) for m in self.measures]
            out += [f"a_{d}_{k}" for k in range(1, n + 1)]
        return tuple(out)

    def coefficient_exprs(self):
        out = []
        for d in self.drives:
            out += [c for row in self.b[d] for c in row] + list(self.a[d])
        return tuple(out)

    @property
    def memory(self):
        """Length of the step's memory (the sum of the orders)."""
        return sum(self.orders)

    def step_exprs(self, coeffs, mem, y):
        """``(u, mem_next)`` of one step as expressions of the symbols
        ``coeffs`` (:meth:`coefficient_names` order), ``mem`` and ``y``
        (:attr:`measures` order)."""
        c, u_out, m_out, o, mo = list(coeffs), [], [], 0, 0
        nm = len(self.measures)
        for n in self.orders:
            b = [c[o + k * nm:o + (k + 1) * nm] for k in range(n + 1)]
            a = c[o + (n + 1) * nm:o + (n + 1) * nm + n]
            o += (n + 1) * nm + n
            dot = lambda row: sp.Add(*[x * v for x, v in zip(row, y)])
            m = list(mem[mo:mo + n]) + [sp.Integer(0)]
            mo += n
            u = dot(b[0]) + m[0]
            u_out.append(u)
            m_out += [dot(b[k + 1]) - a[k] * u + m[k + 1] for k in range(n)]
        return tuple(u_out), tuple(m_out)


def _tustin_poly(p, n):
    """``p(s) (z + 1)^n`` at ``s = (2/dt)(z - 1)/(z + 1)``, as coefficients
    of ``z`` (descending, ``n + 1`` of them)."""
    poly = sp.Poly(sp.expand(p), s)
    if poly.degree() > n:
        raise ValueError("not proper")
    out = sum((c * (2 / dt)**k * (_z - 1)**k * (_z + 1)**(n - k)
               for (k,), c in poly.terms()), sp.Integer(0))
    coeffs = sp.Poly(sp.expand(out), _z).all_coeffs() if out != 0 else [0]
    return [sp.Integer(0)] * (n + 1 - len(coeffs)) + coeffs


def tustin(law):
    """The :class:`Sampled` form of ``law`` (a :class:`derive.model.registry.Law`),
    its realised sections (``tau_d`` kept).

    Raises
    ------
    ValueError
        For a section that is not proper (an ideal derivative: give it the
        filter ``tau_d``).
    """
    rows = law.rows(ideal=False)
    measures = law.measures
    b, a, orders, leads = {}, {}, [], []
    for d in law.drives:
        row, den = rows[d]
        n = sp.degree(den, s) if den.has(s) else 0
        try:
            dz = _tustin_poly(den, n)
            nz = {m: _tustin_poly(row.get(m, 0), n) for m in measures}
        except ValueError:
            raise ValueError(f"law {law.name}: the sections driving {d} are not proper "
                             "(an ideal derivative has no sampled form: filter it with "
                             "tau_d)") from None
        lead = sp.factor(dz[0])
        b[d] = tuple(tuple(sp.factor(nz[m][k] / lead) for m in measures) for k in range(n + 1))
        a[d] = tuple(sp.factor(dz[k] / lead) for k in range(1, n + 1))
        orders.append(n)
        leads.append(lead)
    return Sampled(law.name, law.drives, measures, tuple(orders), b, a, tuple(leads))
