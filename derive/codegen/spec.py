"""What a generated function is: named inputs, named outputs, guards.

Nothing here knows about spacecraft; the pipeline builds these from its
expressions, and every backend (C, CasADi) consumes the same objects: a
:class:`FunctionSpec` for the model functions ((3)-(6), (8)-(10), (19), (22),
(31), (41)), a :class:`StatefulSpec` for the flight law ((25)-(27), (32),
(37)-(38)).
"""
from dataclasses import dataclass, field
from typing import Tuple, Union

import sympy as sp

from derive.errors import ErrorCode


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
    """An output: a name, its shape (rows, cols), its expressions row-major.

    ``size_macro`` names its length in the target (``"BM_NX"``), or the
    factors of it (``("BM_NZ", "BM_NU")`` for a matrix); empty: the literal
    length."""
    name: str
    shape: Tuple[int, int]
    exprs: Tuple[sp.Expr, ...]
    doc: str
    size_macro: Union[str, Tuple[str, ...]] = ""

    @property
    def size(self):
        return self.shape[0] * self.shape[1]


@dataclass(frozen=True)
class Guard:
    """A condition the inputs must satisfy, checked before any output is
    written; when ``condition`` is false (or NaN), the function returns the
    error ``code`` (a :class:`derive.errors.ErrorCode` member)."""
    condition: sp.Basic
    code: ErrorCode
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


#: The math functions a spec may call: (SymPy name, the C99 / CasADi name).
#: Defined once for every backend: the C header's ``BM_SIN``-style macros
#: (double and ``f`` float variants), the C printer and the CasADi printer
#: (``ca.sin``) all read this table. ``Pow`` is printed as ``pow`` only for
#: exponents the printers do not expand.
MATH_FUNCTIONS = (("sin", "sin"), ("cos", "cos"), ("tan", "tan"), ("sqrt", "sqrt"),
                  ("Abs", "fabs"), ("exp", "exp"), ("log", "log"), ("Pow", "pow"),
                  ("atan2", "atan2"))


class Clip(sp.Function):
    """``Clip(x, lower, upper) = min(max(x, lower), upper)``: a saturation as
    an expression (the flight law's ``|hdot_cmd| <= hdot_max``). Each backend
    prints it in its own form (C: a clip of ``x`` in place; CasADi:
    ``fmin(fmax(..))``); SymPy evaluates it for numbers."""
    nargs = 3

    @classmethod
    def eval(cls, x, lower, upper):
        if x.is_number and lower.is_number and upper.is_number:
            return sp.Min(sp.Max(x, lower), upper)
        return None


@dataclass(frozen=True)
class Field:
    """A named scalar of a stateful function: a parameter or a measurement."""
    name: str
    symbol: sp.Symbol
    doc: str
    unit: str = ""


@dataclass(frozen=True)
class Select:
    """``symbol = then if condition else otherwise``, computed before a
    block that reads ``symbol`` (a value chosen once, at init).

    ``checks``: when ``condition`` holds, named parts of ``then`` computed
    and guarded before it, in order: ``(symbol, value, guard)``, ``value``
    in the parameters and the earlier symbols, ``guard`` a
    :class:`Guard` on ``symbol`` (a bound an analyser can read on the very
    value ``then`` uses); ``then`` itself stays in the parameters.
    """
    symbol: sp.Symbol
    condition: sp.Basic
    then: sp.Expr
    otherwise: sp.Expr
    doc: str
    checks: Tuple[Tuple[sp.Symbol, sp.Expr, Guard], ...] = ()


@dataclass(frozen=True)
class StatefulOutput:
    """A further result of a stateful step (beside the spec's first one).

    Attributes
    ----------
    field : Field
        The result's name, doc and unit; its symbol names the unsaturated value.
    value : sympy.Expr
        The unsaturated value, in the variables of the step.
    saturation : Clip
        The result from ``field.symbol`` (its limits are parameters).
    held : str
        The state's field holding the last good result (written again on a
        bad sample).
    """
    field: Field
    value: sp.Expr
    saturation: sp.Expr
    held: str


@dataclass(frozen=True)
class StatefulSpec:
    """A sampled function with parameters and memory: ``init`` validates
    the parameters and computes the coefficients once, ``step`` runs one
    sample.

    Attributes
    ----------
    name : str
        The name (``"ctrl"``: the C functions are ``bm_ctrl_init`` ...).
    params : tuple of Field
        The parameters, in storage order.
    param_guards : tuple of Guard
        Range checks of the parameters (after the finiteness check).
    select : Select
        A value of the parameters chosen before the init block.
    coefficients : tuple of (str, sympy.Expr)
        The init block: named coefficients of the parameters (and
        ``select.symbol``), in storage order.
    memory : tuple of (str, str)
        The step's memory: (name, meaning), in storage order.
    measurements : tuple of Field
        The samples, in argument order.
    measurement_guards : tuple of Guard
        Range checks of the samples (after the finiteness check).
    output : Field
        The step's result (its symbol names the unsaturated value).
    output_value : sympy.Expr
        The unsaturated result in the coefficient symbols (named as
        ``coefficients``), the memory symbols (named as ``memory``) and the
        measurements.
    memory_next : tuple of sympy.Expr
        The next memory, same variables.
    saturation : sympy.Expr
        The result from ``output.symbol``, e.g. a :class:`Clip` whose limits
        are parameters (read at every step).
    held : str
        The state's field holding the last good first result.
    extra_outputs : tuple of StatefulOutput
        Further results of the step, each with its own saturation; empty
        for a step with one result.
    step_all : str
        With ``extra_outputs``: the name (after the spec's prefix) of the
        step that returns every result; the plain step returns the first
        one and drops the others.
    coefficient_bounds : tuple of sympy.Expr
        Empty, or one bound per coefficient: ``init`` fails unless
        ``|coefficient| <=`` its bound.
    memory_bound : sympy.Expr or None
        The step fails (keeping the memory) unless every next memory
        element is at most this in magnitude.
    """
    name: str
    params: Tuple[Field, ...]
    param_guards: Tuple[Guard, ...]
    select: Select
    coefficients: Tuple[Tuple[str, sp.Expr], ...]
    memory: Tuple[Tuple[str, str], ...]
    measurements: Tuple[Field, ...]
    measurement_guards: Tuple[Guard, ...]
    output: Field
    output_value: sp.Expr
    memory_next: Tuple[sp.Expr, ...]
    saturation: sp.Expr
    held: str = ""
    extra_outputs: Tuple[StatefulOutput, ...] = ()
    step_all: str = ""
    coefficient_bounds: Tuple[sp.Expr, ...] = ()
    memory_bound: sp.Expr = None

    @property
    def outputs(self):
        """Every result: ``(field, value, saturation, held)``, the first one first."""
        return ((self.output, self.output_value, self.saturation, self.held),) + tuple(
            (o.field, o.value, o.saturation, o.held) for o in self.extra_outputs)

    @property
    def coefficient_symbols(self):
        return tuple(sp.Symbol(n, real=True) for n, _ in self.coefficients)

    @property
    def memory_symbols(self):
        return tuple(sp.Symbol(n, real=True) for n, _ in self.memory)
