"""What a generated function is: named inputs, named outputs, guards.

Nothing here knows about spacecraft; the pipeline builds these from its
expressions, and every emitter (C, CasADi) consumes the same objects.
"""
from dataclasses import dataclass, field
from typing import Tuple

import sympy as sp


@dataclass(frozen=True)
class Arg:
    """An input: a name, the symbols it carries (one for a scalar), a doc line.

    ``scalar`` inputs are passed by value in C; vector inputs as arrays whose
    size is ``size_macro`` (or the literal length when that is empty).
    """
    name: str
    symbols: Tuple[sp.Symbol, ...]
    doc: str
    scalar: bool = False
    size_macro: str = ""
    element_names: Tuple[str, ...] = ()

    @property
    def size(self):
        return len(self.symbols)


@dataclass(frozen=True)
class Out:
    """An output: a name, its shape (rows, cols), its expressions row-major."""
    name: str
    shape: Tuple[int, int]
    exprs: Tuple[sp.Expr, ...]
    doc: str
    size_macro: str = ""

    @property
    def size(self):
        return self.shape[0] * self.shape[1]


@dataclass(frozen=True)
class Guard:
    """A condition the inputs must satisfy, checked before any output is
    written; when ``condition`` is false (or NaN), the function returns the
    error ``code`` (a name the target defines)."""
    condition: sp.Basic
    code: str
    doc: str


@dataclass(frozen=True)
class FunctionSpec:
    """A function to emit: ``name(inputs) -> outputs``, with guards."""
    name: str
    doc: str
    inputs: Tuple[Arg, ...]
    outputs: Tuple[Out, ...]
    guards: Tuple[Guard, ...] = field(default_factory=tuple)

    def all_exprs(self):
        return [e for o in self.outputs for e in o.exprs]
