"""Expression printing: common-subexpression elimination, a C99 printer for
``bm_real`` (double or float chosen at compile time) and a CasADi printer.

The C printer writes every literal through ``BM_R(..)`` and every math call
through ``BM_SIN``-style macros, so one source compiles to double, or to float
with ``F`` literals and ``sinf`` calls (no silent promotion to double).
"""
from dataclasses import dataclass
from typing import Tuple

import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.str import StrPrinter


@dataclass(frozen=True)
class Block:
    """Straight-line code: temporaries ``(symbol, expr)``, then the reduced
    outputs, and the reduced conditions (guards) that share the temporaries."""
    temps: Tuple[Tuple[sp.Symbol, sp.Expr], ...]
    outputs: Tuple[sp.Expr, ...]
    conditions: Tuple[sp.Basic, ...] = ()

    def op_count(self):
        """Arithmetic operations and calls after CSE (SymPy's count_ops),
        guards included."""
        exprs = [e for _, e in self.temps] + list(self.outputs) + list(self.conditions)
        return int(sum(sp.count_ops(e) for e in exprs))


def cse_block(exprs, conditions=(), prefix="t"):
    """CSE over all outputs and guard conditions of one function at once
    (deterministic order), so a guard and the outputs share their
    subexpressions (e.g. cos(phi) is computed once)."""
    exprs = [sp.sympify(e) for e in exprs]
    conds = list(conditions)
    temps, reduced = sp.cse(exprs + conds, symbols=sp.numbered_symbols(prefix),
                            order="canonical")
    n = len(exprs)
    return Block(tuple(temps), tuple(reduced[:n]), tuple(reduced[n:]))


def _c_literal(value):
    r = repr(float(value))
    if "e" not in r and "." not in r:
        r += ".0"
    if r.startswith("-"):
        return f"(-BM_R({r[1:]}))"
    return f"BM_R({r})"


class CPrinter(C99CodePrinter):
    """C99 printer writing through the ``BM_*`` macros of the header."""

    _macros = {"sin": "BM_SIN", "cos": "BM_COS", "tan": "BM_TAN",
               "sqrt": "BM_SQRT", "Abs": "BM_FABS", "exp": "BM_EXP",
               "atan2": "BM_ATAN2", "log": "BM_LOG"}

    def __init__(self):
        super().__init__({"user_functions": self._macros})

    def _print_Integer(self, expr):
        return _c_literal(int(expr))

    def _print_Rational(self, expr):
        return f"({_c_literal(expr.p)}/{_c_literal(expr.q)})"

    def _print_Float(self, expr):
        return _c_literal(float(expr))

    def _print_Pow(self, expr):
        base, ex = expr.base, expr.exp
        b = self.parenthesize(base, sp.printing.precedence.PRECEDENCE["Mul"] + 1)
        if ex == sp.Rational(1, 2):
            return f"BM_SQRT({self._print(base)})"
        if ex == -sp.Rational(1, 2):
            return f"({_c_literal(1)}/BM_SQRT({self._print(base)}))"
        if ex.is_Integer and 1 <= int(ex) <= 8:
            return "(" + "*".join([b] * int(ex)) + ")"
        if ex.is_Integer and -8 <= int(ex) <= -1:
            return f"({_c_literal(1)}/(" + "*".join([b] * -int(ex)) + "))"
        return f"BM_POW({self._print(base)}, {self._print(ex)})"

    def _print_Relational(self, expr):
        return f"({self._print(expr.lhs)} {expr.rel_op} {self._print(expr.rhs)})"

    def _print_And(self, expr):
        return "(" + " && ".join(self._print(a) for a in expr.args) + ")"

    def _print_Or(self, expr):
        return "(" + " || ".join(self._print(a) for a in expr.args) + ")"


class CasadiPrinter(StrPrinter):
    """Prints SymPy expressions as CasADi SX arithmetic (module alias ``ca``)."""

    _funcs = {"sin": "ca.sin", "cos": "ca.cos", "tan": "ca.tan", "sqrt": "ca.sqrt",
              "Abs": "ca.fabs", "exp": "ca.exp", "log": "ca.log", "atan2": "ca.atan2"}

    def _print_Function(self, expr):
        name = self._funcs.get(expr.func.__name__)
        if name is None:
            raise NotImplementedError(f"no CasADi form for {expr.func.__name__}")
        return f"{name}({', '.join(self._print(a) for a in expr.args)})"

    def _print_Pow(self, expr, rational=False):
        if expr.exp == sp.Rational(1, 2):
            return f"ca.sqrt({self._print(expr.base)})"
        b = self.parenthesize(expr.base, sp.printing.precedence.PRECEDENCE["Pow"] + 1)
        e = self.parenthesize(expr.exp, sp.printing.precedence.PRECEDENCE["Pow"])
        return f"{b}**{e}"

    def _print_Rational(self, expr):
        return f"({expr.p}/{expr.q})"

    def _print_Float(self, expr):
        return repr(float(expr))


def print_c(expr, names):
    """Print ``expr`` as C with symbols renamed by the mapping ``names``."""
    return CPrinter().doprint(sp.sympify(expr).xreplace(names))


def print_casadi(expr, names):
    """Print ``expr`` as CasADi Python with symbols renamed by ``names``."""
    return CasadiPrinter().doprint(sp.sympify(expr).xreplace(names))


def rename_map(symbols_to_names):
    """``{symbol: Symbol(name)}`` for printing under code names."""
    return {sym: sp.Symbol(n) for sym, n in symbols_to_names.items()}


def used_symbols(block):
    """Free symbols the block (outputs and conditions) reads, excluding its
    temporaries."""
    temps = {t for t, _ in block.temps}
    out = set()
    for _, e in block.temps:
        out |= e.free_symbols
    for e in tuple(block.outputs) + tuple(block.conditions):
        out |= sp.sympify(e).free_symbols
    return out - temps


def split_temps(block):
    """Split the temporaries into those the conditions need (in order) and
    the rest, so guards run before any division they protect."""
    need = set()
    for c in block.conditions:
        need |= c.free_symbols
    for t, e in reversed(block.temps):     # temporaries only refer to earlier ones
        if t in need:
            need |= e.free_symbols
    first = [(t, e) for t, e in block.temps if t in need]
    rest = [(t, e) for t, e in block.temps if t not in need]
    return tuple(first), tuple(rest)
