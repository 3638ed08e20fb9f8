"""What both backends' views are made of: named, printed pieces without
the syntax that joins them (the templates write that).

The C views (:mod:`.c_backend`) and the CasADi views (:mod:`.casadi_backend`)
of the model functions ((3)-(6), (8)-(10), (19), (22), (31), (41)) and of the
flight law ((25)-(27), (32), (37)-(38)) share these records and the printing
helper.
"""
from dataclasses import dataclass

import sympy as sp

from derive.codegen import cse


@dataclass(frozen=True)
class Let:
    """A local value: ``name = value`` (a printed expression)."""
    name: str
    value: str


@dataclass(frozen=True)
class Load:
    """A local copy of an input: ``name = source[index]`` (``index`` -1:
    ``name = source``, e.g. a field of a structure)."""
    name: str
    source: str
    index: int = -1


class NamedPrinting:
    """Mixin of the backends' printers: print with symbols renamed."""

    def expr(self, e, names=None):
        """Print ``e`` with its symbols renamed by ``names`` (``{symbol: Symbol}``)."""
        return self.doprint(sp.sympify(e).xreplace(names or {}))


def stateful_names(spec, init_block):
    """``(names, used_init)`` of a StatefulSpec: the code name of each
    parameter and measurement symbol, and the symbols the init block (the
    coefficients and the selected value) reads."""
    names = cse.rename_map({p.symbol: p.name for p in spec.params + spec.measurements})
    sel = spec.select
    used = cse.used_symbols(init_block) | cse.free_symbols(
        [sel.condition, sel.then, sel.otherwise])
    return names, used
