"""The certificate of a ``tune`` design: the exact Routh-Hurwitz test at
every corner on the exactly evaluated polynomial (:class:`ExactCorners`,
:func:`exact_check`) and the check at random interior points of the box
(:func:`interior_check`)."""

import numpy as np

from derive.model import stability
from derive.errors import InputError
from derive.analysis.loops import exact
from derive.analysis.loops import loops
from derive.analysis.design.tune_box import BOX, _plants, box_names, corners, evaluate
from derive.analysis.plant.types import designs_of
from derive.analysis.design.records import InteriorCheck


class ExactCorners:
    """The closed loops at every corner in exact rational arithmetic, with
    the gains left symbolic: the generated CasADi functions ``charpoly_pd``
    (free ``kp, kd, k``) and ``charpoly_combined`` (free ``kp, kd, k, K_nut,
    tau1, tau2``) replayed once per corner (:func:`derive.analysis.loops.exact.evaluate`);
    a design is then checked by substituting its (exact) gains and running
    the exact Routh-Hurwitz test, in milliseconds per corner.

    ``tilt=True`` (the wheel-tilt loop, beyond the paper): the one loop is the
    generated ``charpoly_tilt`` (``charpoly_tilt_full`` on the general
    model) with free ``kp, kd, k, K_nut, tau1, tau2, K_tp, K_td``, and a
    design is a row of 8 (the six gains, then ``K_tp, K_td``)."""

    def __init__(self, sc, box, tilt=False):
        import sympy as sp
        from fractions import Fraction
        from generated import casadi_model as cm
        P, H, _ = box
        self.eta = sc.eta
        self.tilt = bool(tilt)
        g31 = sp.symbols("kp kd k")
        gcomb = sp.symbols("kp kd k knut tau1 tau2" + (" ktp ktd" if tilt else ""))

        def terms(polys, gens):
            # each output, a ring element in gens over QQ: (exponents, Fraction) pairs
            QQ = sp.QQ
            return [[(tuple(int(e) for e in m), Fraction(int(QQ.numer(c)), int(QQ.denom(c))))
                     for m, c in poly.terms()] for poly in polys]
        self.c31, self.ccomb = [], []
        full = loops.is_full(P)
        for p, h in zip(P, H):
            p, h = [float(v) for v in p], float(h)
            if tilt:
                fn = cm.charpoly_tilt_full if full else cm.charpoly_tilt
                (b,) = exact.evaluate(fn, [p, h, sc.eta, *gcomb], gcomb, ring=True)
                self.c31.append(None)
                self.ccomb.append(terms(b, gcomb))
                continue
            if full:
                # (31) of the general model: its combined law at K_nut = tau1 = tau2 = 0
                a = exact.evaluate(cm.charpoly_combined_full, [p, h, sc.eta, *g31, 0, 0, 0],
                                   g31, ring=True)[0]
                if any(e != 0 for e in a[:2]):
                    raise ArithmeticError("charpoly_combined_full at tau1 = tau2 = 0 is not of "
                                          "degree 6 (generated functions changed?)")
                a = a[2:]
                (b,) = exact.evaluate(cm.charpoly_combined_full, [p, h, sc.eta, *gcomb], gcomb,
                                      ring=True)
            else:
                (a,) = exact.evaluate(cm.charpoly_pd, [p, h, sc.eta, *g31], g31, ring=True)
                (b,) = exact.evaluate(cm.charpoly_combined, [p, h, sc.eta, *gcomb], gcomb,
                                      ring=True)
            self.c31.append(terms(a, g31))
            self.ccomb.append(terms(b, gcomb))

    @staticmethod
    def _at(poly, vals):
        out = []
        for tl in poly:
            acc = 0
            for m, c in tl:
                t = c
                for v, e in zip(vals, m):
                    if e:
                        t = t * v ** e
                acc += t
            out.append(acc)
        return out

    def hurwitz(self, design):
        """Exact Routh-Hurwitz verdict at every corner (list of bool)."""
        import sympy as sp
        from fractions import Fraction
        q = []
        row = (np.asarray(design, float).ravel() if self.tilt else designs_of(design)[0])
        if row.size != (8 if self.tilt else 6):
            raise InputError(f"a design of the {'tilt ' if self.tilt else ''}loop has "
                             f"{8 if self.tilt else 6} gains, got {row.size}")
        for v in row:
            r = exact.exact_number(float(v))
            q.append(Fraction(int(r.p), int(r.q)))
        kp, kd, k, knut, t1, t2 = q[:6]
        out = []
        for c31, ccomb in zip(self.c31, self.ccomb):
            cl = (self._at(ccomb, q) if self.tilt else
                  self._at(c31, (kp, kd, k)) if knut == 0 else
                  self._at(ccomb, (kp, kd, k, knut, t1, t2)))
            out.append(stability.is_hurwitz([sp.Rational(x.numerator, x.denominator)
                                             for x in cl]))
        return out


def exact_check(sc, design, box=None, exact_corners=None):
    """Exact Routh-Hurwitz test of the loop of ``design`` at every corner.

    Parameters
    ----------
    sc : Spacecraft
    design : sequence
        ``[kp, kd, k, knut, tau1, tau2]``.
    box : tuple or None
        Corners as :func:`corners` returns them (default: ``corners(sc)``).
    exact_corners : ExactCorners or None
        The exact loops of ``box``, when already built.

    Returns
    -------
    bool
        True when the characteristic polynomial -- (31) for ``knut = 0``,
        else the generated ``charpoly_combined`` -- is Hurwitz at every corner, decided in
        exact rational arithmetic (:class:`ExactCorners`).
    """
    ec = exact_corners or ExactCorners(sc, corners(sc) if box is None else box)
    return all(ec.hurwitz(design))


def interior_check(sc, design, n=512, seed=1, tilt=None):
    """Worst damping and stability of ``design`` at ``n`` random points
    inside the box (an :class:`InteriorCheck`); ``tilt``: ``(1, 2)`` gains
    ``K_tp, K_td`` of the wheel-tilt loop closed too (None: no tilt loop)."""
    rng = np.random.default_rng(seed)
    if getattr(sc, "general", False):
        P, H = _plants(sc, box_names(sc), rng.uniform(-1, 1, size=(n, len(box_names(sc)))))
    else:
        u = rng.uniform(-1, 1, size=(n, len(BOX)))
        base = np.array([getattr(sc, nm) for nm in BOX])
        V = base * (1 + u * sc.uncertainty.widths())
        P, H = np.column_stack([V[:, :4], np.full(n, sc.omega_0)]), V[:, 4]
    z, ok, _ = evaluate(sc, designs_of(design), box=(P, H, None), tilt=tilt)
    # evaluate() reduces over the "corners" it is given: here the random points
    return InteriorCheck(n, float(z[0]), bool(ok[0]))
