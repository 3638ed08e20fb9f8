"""A search over the gains of any law of the registry (:mod:`derive.model.registry`):
the worst damping ratio, over the corners of an uncertainty box on ``pf``,
of the closed-loop roots the law moves, maximised by Nelder-Mead in the
logarithms of the gains' magnitudes (each keeps the sign of its start).
A root slower than the orbit rate counts with its damping ratio scaled by
``|s| / omega_0``, so that a real root creeping towards 0 does not pass for
a damped mode.

The roots come from the law's characteristic polynomial on the general
model (:func:`derive.model.registry.closed_loop.charpoly_coefficients`); a root that
the law does not move (one of the polynomial's roots with every gain at 0,
e.g. an undamped pitch libration a roll law cannot reach) is not the law's
to damp and is left out.
"""
import itertools
from dataclasses import dataclass
from typing import Dict, Tuple

import numpy as np
import sympy as sp
from scipy.optimize import minimize

from derive.errors import InputError
from derive.model.registry import closed_loop
from derive.model.symbols import PF, PF_NAMES, eta, h


@dataclass(frozen=True)
class LawTune:
    """The result: the gains found, the objective (worst damping ratio) at
    the start and at the end, and the number of box corners."""
    gains: Dict[str, float]
    start: float
    objective: float
    corners: int
    evaluations: int


class Objective:
    """The worst damping ratio of the moved roots over the box corners (a
    root slower than the orbit rate scaled by ``|s| / omega_0``)."""

    def __init__(self, law, lin, pf, h_value, eta_value, box):
        self.law = law
        coeffs = closed_loop.charpoly_coefficients(law, lin)
        self._fn = sp.lambdify([PF, h, eta, law.gain_symbols], coeffs, "numpy")
        self.corners = _corners(pf, box)
        self.h, self.eta = float(h_value), float(eta_value)
        off = [0.0] * len(law.gains)
        self._fixed = [self._roots(c, off) for c in self.corners]

    def _roots(self, pf, gains):
        c = np.array(self._fn(pf, self.h, self.eta, gains), float)
        return np.roots(np.trim_zeros(c, "f"))

    def __call__(self, gains):
        worst = np.inf
        for pf, fixed in zip(self.corners, self._fixed):
            r = self._roots(pf, gains)
            scale = max(np.max(np.abs(r)), 1e-300)
            moved = [z for z in r if np.min(np.abs(fixed - z)) > 1e-7 * scale]
            if not moved:
                return -np.inf
            w0 = pf[PF_NAMES.index("omega_0")]
            worst = min(worst, min(-z.real / max(abs(z), 1e-300) * min(1.0, abs(z) / w0)
                                   for z in moved))
        return float(worst)


def _corners(pf, box):
    """Every corner of ``box`` (``{pf name: relative half width}``) about ``pf``."""
    unknown = set(box) - set(PF_NAMES)
    if unknown:
        raise InputError(f"box: unknown parameter(s) {', '.join(sorted(unknown))}; "
                         f"expected some of {', '.join(PF_NAMES)}")
    names = list(box)
    out = []
    for signs in itertools.product((-1.0, 1.0), repeat=len(names)):
        p = np.array(pf, float)
        for n, sg in zip(names, signs):
            p[PF_NAMES.index(n)] *= 1.0 + sg * box[n]
        out.append(p)
    return out


def tune(law, lin, pf, h_value, eta_value=0.0, start=None, box=None, max_evaluations=400):
    """Search the gains of ``law`` on the linear model ``lin`` (normally the
    general one) at ``pf``, ``h``, ``eta``, from ``start`` (``{name: value}``,
    default the law's defaults; no gain may start at 0), over the corners of
    ``box``. Returns a :class:`LawTune`; the gains stay within their ranges.

    Raises
    ------
    InputError
        For a start gain of 0 or outside its range, or an unknown box name.
    """
    start = {**law.defaults(), **(start or {})}
    g0 = np.array([start[n] for n in law.gain_names], float)
    for g, v in zip(law.gains, g0):
        if v == 0 or not g.lo <= v <= g.hi:
            raise InputError(f"law {law.name}: start {g.name} = {v:g} must be nonzero and in "
                             f"[{g.lo:g}, {g.hi:g}]")
    obj = Objective(law, lin, pf, h_value, eta_value, box or {})
    lo = np.array([g.lo for g in law.gains])
    hi = np.array([g.hi for g in law.gains])
    count = [0]

    def gains_of(v):
        return np.clip(g0 * np.exp(v), lo, hi)

    def cost(v):
        count[0] += 1
        return -obj(gains_of(v))
    res = minimize(cost, np.zeros(len(g0)), method="Nelder-Mead",
                   options=dict(maxfev=max_evaluations, xatol=1e-4, fatol=1e-9))
    best = gains_of(res.x)
    return LawTune(dict(zip(law.gain_names, map(float, best))), obj(g0), obj(best),
                   len(obj.corners), count[0])
