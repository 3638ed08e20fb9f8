"""Common-subexpression elimination, shared by every backend.

A :class:`Block` is straight-line code in SymPy: temporaries, the reduced
outputs and the reduced guard conditions. The backends
(:mod:`derive.codegen.c_backend`, :mod:`derive.codegen.casadi_backend`) print
the same block, so the C and the CasADi functions have the same operations
((3)-(6), (8)-(10), (19), (22), (31), (41) and the flight law (25)-(27),
(37)-(38) alike).
"""
from dataclasses import dataclass
from typing import Tuple

import sympy as sp


@dataclass(frozen=True)
class Block:
    """Straight-line code: temporaries ``(symbol, expr)``, then the reduced
    outputs, and the reduced conditions (guards) that share the temporaries."""
    temps: Tuple[Tuple[sp.Symbol, sp.Expr], ...]
    outputs: Tuple[sp.Expr, ...]
    conditions: Tuple[sp.Basic, ...] = ()

    def op_count(self):
        """Arithmetic operations and calls after CSE (SymPy's count_ops),
        guards included; counted once per block (both backends report it)."""
        if "_ops" not in self.__dict__:
            exprs = [e for _, e in self.temps] + list(self.outputs) + list(self.conditions)
            object.__setattr__(self, "_ops", int(sum(sp.count_ops(e) for e in exprs)))
        return self.__dict__["_ops"]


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


def spec_block(spec):
    """The CSE block of a :class:`~derive.codegen.spec.FunctionSpec`: its
    outputs and its guards' conditions together."""
    return cse_block(spec.all_exprs(), [g.condition for g in spec.guards])


def rename_map(symbols_to_names):
    """``{symbol: Symbol(name)}`` for printing under code names."""
    return {sym: sp.Symbol(n) for sym, n in symbols_to_names.items()}


def free_symbols(exprs):
    """The union of the free symbols of ``exprs``."""
    out = set()
    for e in exprs:
        out |= sp.sympify(e).free_symbols
    return out


def used_symbols(block):
    """Free symbols the block (outputs and conditions) reads, excluding its
    temporaries."""
    temps = {t for t, _ in block.temps}
    out = free_symbols([e for _, e in block.temps])
    return (out | free_symbols(tuple(block.outputs) + tuple(block.conditions))) - temps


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


def guard_temps(block, order=None):
    """The temporaries each condition needs that no condition before it
    needs: a tuple (one entry per condition of ``order``, default all in
    block order) of tuples of ``(symbol, expr)`` in block order. Emitted just
    before its condition, each is computed only after the guards before it
    have passed (so a range guard protects the products of the guards after
    it, not only the division they protect)."""
    deps = {}
    for t, e in block.temps:          # temporaries only refer to earlier ones
        deps[t] = {t}.union(*(deps[s_] for s_ in e.free_symbols if s_ in deps))
    done, out = set(), []
    for i in (range(len(block.conditions)) if order is None else order):
        c = block.conditions[i]
        need = set().union(*(deps[s_] for s_ in c.free_symbols if s_ in deps)) - done
        out.append(tuple((t, e) for t, e in block.temps if t in need))
        done |= need
    return tuple(out)


def element_names(spec):
    """``{symbol: code name}`` of a FunctionSpec's inputs: a scalar by its
    argument's name, a vector element by its ``element_names`` entry (or
    ``name<i>``)."""
    names = {}
    for a in spec.inputs:
        for i, sym in enumerate(a.symbols):
            names[sym] = a.name if a.scalar else (
                a.element_names[i] if a.element_names else f"{a.name}{i}")
    return names


def unpack(spec, used):
    """``(code name, argument name, index)`` of each vector-input element in
    ``used``, in argument order: what a backend unpacks before the block."""
    names = element_names(spec)
    return tuple((names[sym], a.name, i) for a in spec.inputs if not a.scalar
                 for i, sym in enumerate(a.symbols) if sym in used)
