"""What both backends' views are made of: named, printed pieces without
the syntax that joins them (the templates write that).

The C views (:mod:`.c_backend`) and the CasADi views (:mod:`.casadi_backend`)
of the model functions ((3)-(6), (8)-(10), (19), (22), (31), (41)) and of the
flight law ((25)-(27), (32), (37)-(38)) share these records and the printing
helper.
"""
from dataclasses import dataclass
from functools import lru_cache

import sympy as sp
from sympy.core.basic import _args_sortkey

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


@lru_cache(maxsize=4096)
def ordered_terms(expr):
    """``expr.as_ordered_terms()``, once per sum: the C and the CasADi
    printers print the same CSE block, so they order the same sums."""
    return tuple(expr.as_ordered_terms())


#: Each renaming (``{symbol: Symbol}`` as a tuple of pairs) by a small number.
_NAMINGS = {}


class _Collision(Exception):
    """A renamed symbol meets a symbol of that name already in the expression."""


def _rename_tree(e, mapping, targets):
    """``e.xreplace(mapping)`` for a one-to-one renaming of symbols whose new
    symbols (``targets``) are not in ``e``: a sum or product keeps its terms,
    so it is rebuilt by sorting its renamed terms into SymPy's canonical
    order (the coefficient first, as ``flatten`` leaves it) instead of
    flattening them again; anything else by its constructor. Raises
    :class:`_Collision` when a target is in ``e``."""
    got = mapping.get(e)
    if got is not None:
        return got
    if not e.args:
        if e in targets:
            raise _Collision()
        return e
    args = [_rename_tree(a, mapping, targets) for a in e.args]
    if all(a is b for a, b in zip(args, e.args)):
        return e
    if (e.is_Add or e.is_Mul) and e.is_commutative:
        lead = [args.pop(0)] if args[0].is_Number else []
        args.sort(key=_args_sortkey)
        return e.func._from_args(lead + args, True)
    return e.func(*args)


@lru_cache(maxsize=8192)
def _renamed(e, naming):
    """``e`` with its symbols renamed by the renaming numbered ``naming``:
    the C and the CasADi views rename the same expressions the same way
    (:func:`_rename_tree`; ``xreplace`` for a renaming that is not one to one)."""
    mapping = dict(_RENAMINGS[naming])
    targets = set(mapping.values())
    if len(targets) == len(mapping):
        try:
            return _rename_tree(e, mapping, targets)
        except _Collision:
            pass
    return e.xreplace(mapping)


_RENAMINGS = []


def _naming(names):
    """The number of the renaming ``names`` (:data:`_NAMINGS`)."""
    key = tuple(names.items())
    if key not in _NAMINGS:
        _NAMINGS[key] = len(_RENAMINGS)
        _RENAMINGS.append(key)
    return _NAMINGS[key]


class NamedPrinting:
    """Mixin of the backends' printers: print with symbols renamed, each
    ``(expression, names)`` once per printer (a view prints some
    temporaries in more than one place)."""

    def expr(self, e, names=None):
        """Print ``e`` with its symbols renamed by ``names`` (``{symbol: Symbol}``)."""
        e = sp.sympify(e)
        seen = self.__dict__.setdefault("_namings", {})
        got = seen.get(id(names))
        if got is None or got[0] is not names:
            got = seen[id(names)] = (names, _naming(names or {}))
        key = (e, got[1], getattr(self, "_quiet", False))
        memo = self.__dict__.setdefault("_printed", {})
        if key not in memo:
            memo[key] = self.doprint(_renamed(e, got[1]))
        return memo[key]

    def _as_ordered_terms(self, expr, order=None):
        """The terms of a sum in the printer's order (:func:`ordered_terms`
        for SymPy's default order)."""
        if (order or self.order) is None:
            return list(ordered_terms(expr))
        return super()._as_ordered_terms(expr, order=order)


def stateful_names(spec, init_block):
    """``(names, used_init)`` of a StatefulSpec: the code name of each
    parameter and measurement symbol, and the symbols the init block (the
    coefficients and the selected value) reads."""
    names = cse.rename_map({p.symbol: p.name for p in spec.params + spec.measurements})
    sel = spec.select
    used = cse.used_symbols(init_block) | cse.free_symbols(
        [sel.condition, sel.then, sel.otherwise])
    return names, used
