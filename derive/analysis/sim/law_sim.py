"""Any law of the registry (:mod:`derive.model.registry`) flown on the nonlinear
general model: the emitted ``dynamics_full`` integrated by RK4 at a fixed
internal step (:func:`derive.analysis.sim.rk4.rk4`, as ``make validate``'s),
the law's sampled form (:func:`derive.model.registry.sampled.tustin`) run
every ``dt`` on the measured angles and its commands held over the sample
(zero-order hold).

The sampled law is evaluated from its descriptor (the same expressions
the emitted ``law_<name>_coefficients`` and ``law_<name>_step`` print).
"""
from dataclasses import dataclass

import casadi as ca
import numpy as np
import sympy as sp

from derive.analysis.sim.rk4 import rk4
from derive.errors import InputError, NumericalError
from derive.model.registry import sampled
from derive.model.symbols import U_NAMES, dt as dt_sym, tau_d as tau_d_sym

#: Which element of the state ``x = [psi, phi, theta, wx, wy, wz, h, eta]``
#: each measured angle is (the pitch reference is 0 here).
MEASURED = {"psi": 0, "phi": 1, "theta": 2}


@dataclass(frozen=True)
class SampledLaw:
    """A law's Tustin form at given gains: ``coef``, the memory length and
    the drives it commands; :meth:`step` is one sample."""
    form: sampled.Sampled
    coef: np.ndarray
    _step: object

    def step(self, mem, y):
        """``(u, mem_next)`` (arrays) from the memory and the measurements
        (:attr:`derive.model.registry.sampled.Sampled.measures` order)."""
        u, m = self._step(self.coef, mem, y)
        return np.atleast_1d(np.asarray(u, float)), np.atleast_1d(np.asarray(m, float))


def sampled_law(law, gains, tau_d, dt):
    """The :class:`SampledLaw` of ``law`` at ``gains`` (``{name: value}``,
    missing ones at their defaults), ``tau_d`` and ``dt`` [s].

    Raises
    ------
    InputError
        For an unknown gain, or a gain outside its range.
    """
    unknown = set(gains) - set(law.gain_names)
    if unknown:
        raise InputError(f"law {law.name}: unknown gain(s) {', '.join(sorted(unknown))}; "
                         f"expected {', '.join(law.gain_names)}")
    vals = {**law.defaults(), **gains}
    for g in law.gains:
        if not g.lo <= vals[g.name] <= g.hi:
            raise InputError(f"law {law.name}: {g.name} = {vals[g.name]:g} outside "
                             f"[{g.lo:g}, {g.hi:g}] {g.unit}")
    form = sampled.tustin(law)
    coef_fn = sp.lambdify([law.gain_symbols + (tau_d_sym, dt_sym)],
                          list(form.coefficient_exprs()), "math")
    coef = np.array(coef_fn([vals[n] for n in law.gain_names] + [tau_d, dt]), float)
    c = sp.symbols(f"c0:{len(coef)}")
    m = sp.symbols(f"m0:{form.memory}") if form.memory else ()
    y = sp.symbols(f"y0:{len(form.measures)}")
    u, m_next = form.step_exprs(c, m, y)
    fn = sp.lambdify([c, m, y], [list(u), list(m_next)], "numpy")
    return SampledLaw(form, coef, fn)


def _rk4(substeps):
    """``x+ = F(pf, x, u, dt)``: ``substeps`` RK4 steps of ``dynamics_full``."""
    from generated import casadi_model as cm
    pf, x, u, T = ca.SX.sym("pf", 8), ca.SX.sym("x", 8), ca.SX.sym("u", 5), ca.SX.sym("T")
    xi = rk4(lambda y: cm.dynamics_full(pf, y, u), x, T / substeps, substeps)
    return ca.Function("rk4", [pf, x, u, T], [xi])


@dataclass(frozen=True)
class Flight:
    """A simulated run: the sample instants ``t`` [s], the state ``x`` at
    each (rows) and the command ``u`` held after it (5 per row)."""
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray


def simulate(law, gains, pf, x0, dt, duration, tau_d=0.0, torque=(0.0, 0.0, 0.0),
             substeps=8):
    """Fly ``law`` at ``gains`` on the general model ``pf`` from ``x0`` for
    ``duration`` [s], sampled every ``dt``; ``torque`` is a constant external
    torque ``(Tx, Ty, Tz)`` the law's commands add to.

    Raises
    ------
    NumericalError
        When the state stops being finite (the run diverged).
    """
    law_dt = sampled_law(law, gains, tau_d, dt)
    form = law_dt.form
    step = _rk4(substeps)
    n = int(round(duration / dt))
    x = np.asarray(x0, float).copy()
    mem = np.zeros(form.memory)
    base = np.r_[0.0, 0.0, np.asarray(torque, float)]
    idx = [U_NAMES.index(d) for d in form.drives]
    ts, xs, us = [], [], []
    for i in range(n + 1):
        y = np.array([x[MEASURED[m]] if m in MEASURED else 0.0 for m in form.measures])
        cmd, mem = law_dt.step(mem, y)
        u = base.copy()
        u[idx] += cmd
        ts.append(i * dt)
        xs.append(x.copy())
        us.append(u)
        if i == n:
            break
        x = np.asarray(step(pf, x, u, dt)).ravel()
        if not np.all(np.isfinite(x)):
            raise NumericalError(f"law {law.name}: the run diverged at t = {(i + 1) * dt:g} s")
    return Flight(np.array(ts), np.array(xs), np.array(us))

