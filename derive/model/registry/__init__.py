"""The registry of control laws: a law is one :class:`Law` descriptor in one
file of this package (:mod:`.pd` (31), :mod:`.nutation` (41),
:mod:`.combined`, :mod:`.tilt`; every module with a ``LAW`` is registered
when the registry is first read, the paper's sections they share are
:mod:`.sections`), and the generic stages take any descriptor:

* :mod:`derive.model.registry.closed_loop`: its closed-loop characteristic polynomial
  on the general linear model (8)-(10) (``pf``, gravity gradient, any pivot
  angle), symbolic;
* :mod:`derive.model.registry.sampled`: its Tustin sections (the sampled law, the
  derivative filter ``tau_d`` kept), the coefficients as expressions of the
  gains and ``dt``, and the step as straight-line code;
* :mod:`derive.emit.laws`: both as emitted C and CasADi functions (``make
  derive`` writes them for every registered law that is :attr:`Law.generic`).

A descriptor defined anywhere (a test, a user's script) is a law as good
as a registered one: :func:`register` only makes it known by name.

The law's sign convention is the model's: ``P(s) q + G u = 0`` ((8)-(10) in
Laplace form, ``u = [h_dot, eta_dot, Tx, Ty, Tz]``), and a law adds to each
input it drives ``u_i = sum_j (num_ij(s) / den_i(s)) y_j`` over the angles
``y`` it measures.
"""
from dataclasses import dataclass
from typing import Tuple

import sympy as sp

from derive.model.symbols import U_NAMES, phi, psi, s, tau_d, theta, theta_ref

#: The signals a law may measure: the attitude angles (yaw, roll, pitch) and
#: the pitch reference (32), by name.
SIGNALS = {"psi": psi, "phi": phi, "theta": theta, "theta_ref": theta_ref}
#: The inputs of ``u`` a law may drive (the model's order).
DRIVES = U_NAMES


@dataclass(frozen=True)
class Gain:
    """A gain of a law: its name (the config key and the C parameter), its
    SymPy symbol, unit, validity range ``[lo, hi]``, default and a doc line."""
    name: str
    symbol: sp.Symbol
    unit: str
    lo: float
    hi: float
    default: float
    doc: str


@dataclass(frozen=True)
class Section:
    """One transfer section: the input ``drives`` gets ``num(s) / den(s)``
    times the signal ``measures``. The realised (flight) form may hold the
    derivative filter ``tau_d``; the ideal law of the analysis is its
    ``tau_d = 0`` limit (:meth:`Law.ideal`)."""
    drives: str
    measures: str
    num: sp.Expr
    den: sp.Expr = sp.Integer(1)


@dataclass(frozen=True)
class Law:
    """A control law: a name, the paper's equation (or "beyond the paper"),
    its gains and its transfer sections.

    Raises
    ------
    ValueError
        On construction, for an unknown drive or signal, a section with a
        symbol that is neither ``s``, ``tau_d`` nor a gain, or a zero
        denominator.
    """
    name: str
    title: str
    equation: str
    gains: Tuple[Gain, ...]
    sections: Tuple[Section, ...]
    #: Emitted by the registry's generic functions (``charpoly_<law>_full``,
    #: ``law_<law>_coefficients``, ``law_<law>_step``) into ``generated/``;
    #: False for the bundled laws, whose emitted functions are the C API's
    #: named ones (``charpoly_pd`` ... ``bm_ctrl_step_tilt``).
    generic: bool = True

    def __post_init__(self):
        known = {g.symbol for g in self.gains} | {s, tau_d}
        for sec in self.sections:
            if sec.drives not in DRIVES:
                raise ValueError(f"law {self.name}: drives {sec.drives!r} is not one of "
                                 f"{', '.join(DRIVES)}")
            if sec.measures not in SIGNALS:
                raise ValueError(f"law {self.name}: measures {sec.measures!r} is not one of "
                                 f"{', '.join(SIGNALS)}")
            extra = (sp.sympify(sec.num).free_symbols
                     | sp.sympify(sec.den).free_symbols) - known
            if extra:
                raise ValueError(f"law {self.name}: section {sec.drives} <- {sec.measures} "
                                 f"uses {', '.join(sorted(map(str, extra)))}, not a gain")
            if sp.expand(sec.den) == 0:
                raise ValueError(f"law {self.name}: a section has a zero denominator")

    @property
    def drives(self):
        """The inputs it drives, in the model's order of ``u``."""
        return tuple(d for d in DRIVES if any(x.drives == d for x in self.sections))

    @property
    def measures(self):
        """The signals it measures, in the order of :data:`SIGNALS`."""
        return tuple(m for m in SIGNALS if any(x.measures == m for x in self.sections))

    @property
    def gain_symbols(self):
        return tuple(g.symbol for g in self.gains)

    @property
    def gain_names(self):
        return tuple(g.name for g in self.gains)

    def defaults(self):
        """``{gain name: default}``."""
        return {g.name: g.default for g in self.gains}

    def rows(self, ideal=True):
        """Per driven input, ``(row, den)``: ``u_i = (row . y) / den`` with one
        denominator per input (the least common multiple of its sections')
        and ``row`` the numerators over :meth:`measures` (a dict by signal
        name). ``ideal``: at ``tau_d = 0``."""
        out = {}
        for d in self.drives:
            secs = [x for x in self.sections if x.drives == d]
            sub = {tau_d: 0} if ideal else {}
            dens = [sp.Poly(sp.sympify(x.den).subs(sub), s) for x in secs]
            den = dens[0]
            for p in dens[1:]:
                den = den.lcm(p)
            row = {}
            for x, p in zip(secs, dens):
                q = den.quo(p).as_expr()
                row[x.measures] = sp.expand(row.get(x.measures, 0)
                                            + sp.sympify(x.num).subs(sub) * q)
            out[d] = (row, den.as_expr())
        return out


_REGISTRY = {}


def register(law):
    """Make ``law`` known by its name; returns it.

    Raises
    ------
    ValueError
        When another law of that name is registered.
    """
    if law.name in _REGISTRY and _REGISTRY[law.name] is not law:
        raise ValueError(f"a law named {law.name!r} is registered already")
    _REGISTRY[law.name] = law
    return law


def get(name):
    """The registered law ``name``.

    Raises
    ------
    KeyError
        Naming the registered laws.
    """
    _load()
    if name not in _REGISTRY:
        raise KeyError(f"unknown law {name!r}: one of {', '.join(names())}")
    return _REGISTRY[name]


def names():
    """The registered laws' names, in registration order."""
    _load()
    return tuple(_REGISTRY)


_LOADED = []

#: The modules of this package that are not laws.
_NOT_LAWS = {"closed_loop", "gains", "sampled", "sections"}


def _load():
    """Register the laws of this package: every module with a ``LAW`` (one
    file per law), in the order of its ``ORDER`` (the bundled: (31), (41),
    the combined law, the tilt loop), then by name. Adding a law is adding
    its file."""
    if _LOADED:
        return
    _LOADED.append(True)
    import importlib
    import pkgutil
    found = []
    for m in pkgutil.iter_modules(__path__):
        if m.name not in _NOT_LAWS and not m.name.startswith("_"):
            mod = importlib.import_module(f"{__name__}.{m.name}")
            if hasattr(mod, "LAW"):
                found.append((getattr(mod, "ORDER", 100), m.name, mod.LAW))
    for _, _, law in sorted(found, key=lambda f: f[:2]):
        register(law)


def generic():
    """The registered laws the registry's generic functions emit (:attr:`Law.generic`)."""
    return tuple(law for law in (get(n) for n in names()) if law.generic)
