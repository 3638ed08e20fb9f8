"""Gain, phase and delay margins of the loop broken at the wheel command
``h_dot`` (and, for a tilt design, at the pivot command ``eta_dot``), on the
plant ``analyze`` uses (the linear model (8)-(10), the general model's when
the plant needs it; the tilt-state model for a tilt design). Beyond the paper.

Sign convention. The law commands ``u = C(s) y`` from the measured ``y``
(``theta, phi``; for the tilt loop ``phi``) and the plant gives ``y = P(s) u``,
so the loop closes with a positive sign. The loop transfer function is
``L(s) = -C(s) P(s)``: the closed loop's poles are the roots of
``1 + L(s) = 0`` (the textbook negative-feedback form), and ``L`` is
realised as ``-K (sI - A_ol)^-1 b`` (:class:`LoopTransfer`) from the one
realisation of the law (:func:`derive.model.laws.realisation`,
:func:`derive.model.laws.close_loop`, :func:`~derive.model.laws.close_loop_tilt`).
The other loop of a tilt design stays closed while one is broken.

* Gain margin: a factor ``g`` on the whole law (``g C(s)``) moves the
  closed loop's poles; they cross the imaginary axis where ``L(j w)`` is
  real, at ``g = -1 / L(j w)`` (the phase crossovers). The loop is
  conditionally stable (``L`` has the plant's poles on the axis: the rigid
  pitch pair at 0, the orbit-rate and nutation pairs), so the margin is a
  range ``g_lo < g < g_hi`` of factors: the stable interval of ``g`` that
  holds 1, its ends among the crossovers' factors, each interval between
  them tested on the generated characteristic polynomial at ``g`` (roots
  certified, :func:`derive.analysis.loops.locus.certified_stable`).
* Phase margin: at each gain crossover ``|L(j w_c)| = 1``,
  ``PM = 180 deg + arg L(j w_c)`` (wrapped to ``(-180, 180]``); the smallest
  ``|PM|`` is reported.
* Delay margin: a delay ``tau`` turns ``L`` by ``-w tau``; the loop first
  has a pole on the axis at ``tau = (PM mod 360 deg) / w_c`` (rad over
  rad/s); the smallest over the crossovers is reported.

The crossovers are found on a frequency grid that resolves every pole and
zero of ``L`` near the axis (points at ``|Im z| (1 +- 10^-12 .. 0.5)``
around each, and finer where the curve grazes a crossing) and refined by the
Illinois method; all are kept.
"""
from dataclasses import dataclass
from typing import Optional

import numpy as np

from derive.analysis.loops import locus, loops
from derive.analysis.plant.types import Design, Record
from derive.errors import InputError
from derive.model import laws

#: The loops: ``(31)`` (``"pd"``), ``(41)`` (``"nutation"``, ``k = 0``), the
#: combined law the flight code flies (``"combined"``, the design; with the
#: tilt loop closed for a tilt design), all broken at ``h_dot``; the tilt loop
#: broken at ``eta_dot`` (``"tilt"``, a tilt design only).
LOOPS = ("pd", "nutation", "combined", "tilt")

#: Where each loop is broken.
BROKEN_AT = {"pd": "h_dot", "nutation": "h_dot", "combined": "h_dot", "tilt": "eta_dot"}

#: Points per decade of the grid, and per side of each lightly damped pole or zero.
PER_DECADE, PER_FEATURE = 40, 40

#: Frequencies per linear solve (memory: 16 n^2 bytes each).
CHUNK = 4096

#: Poles and zeros smaller than ``ORIGIN`` times the largest pole are at
#: ``s = 0`` for the grid (a computed zero of ``1e-20`` rad/s is rounding).
ORIGIN = 1e-9

#: Poles and zeros with ``|Re z| < LIGHT |z|`` get points of their own.
LIGHT = 0.2

#: Steps of the refinement of a crossover, and the size of ``|f|`` that ends
#: it (``f = sin arg L`` or ``log |L|``, both of order 1 away from a root).
ITERATIONS, TOL = 60, 1e-13

#: A phase crossover is kept when ``|sin arg L| < JUMP`` there at the end;
#: a sign change of ``Im L`` across a pole or zero on the axis (``arg L``
#: jumps by 180 deg) does not get below it.
JUMP = 1e-3

#: A local minimum of ``|sin arg L|`` or ``|log |L||`` below ``GRAZE``
#: without a sign change is resampled with ``GRAZE_POINTS`` points, and the
#: small minima found there again, ``GRAZE_LEVELS`` times.
GRAZE, GRAZE_POINTS, GRAZE_LEVELS = 0.05, 33, 3

#: Factors ``|g|`` below this are the open loop, not a margin: a phase
#: crossover with ``|L| > 1 / MIN_FACTOR`` is a pole on the axis.
MIN_FACTOR = 1e-12


@dataclass(frozen=True)
class LoopTransfer:
    """``L(s) = -K (sI - A)^-1 b`` of one loop on one plant.

    Attributes
    ----------
    A : (n, n) ndarray
        The loop opened at its input: plant (and law states) with that
        input's feedback removed (the closed loop is ``A + b K``).
    b : (n,) ndarray
        The input's column (``h_dot`` or ``eta_dot``).
    K : (n,) ndarray
        The law's output row (``u = K x``).
    loop : str
        One of :data:`LOOPS`.
    """
    A: np.ndarray
    b: np.ndarray
    K: np.ndarray
    loop: str

    @property
    def broken_at(self):
        return BROKEN_AT[self.loop]

    def at(self, w):
        """``L(j w)`` (complex, the shape of ``w``; rad/s)."""
        return response(self.A[None], self.b[None], self.K[None], np.atleast_1d(w)[None])[0] \
            .reshape(np.shape(w))

    def poles(self):
        """The open loop's poles (eigenvalues of ``A``)."""
        return np.linalg.eigvals(self.A)

    def zeros(self):
        """The finite zeros of ``L`` (generalised eigenvalues of the system pencil)."""
        import scipy.linalg as sl
        n = self.A.shape[0]
        M = np.block([[self.A, self.b[:, None]], [self.K[None, :], np.zeros((1, 1))]])
        N = np.zeros((n + 1, n + 1))
        N[:n, :n] = np.eye(n)
        z = sl.eigvals(M, N)
        return z[np.isfinite(z)]


def response(A, b, K, w):
    """``L(j w)`` for stacks: ``A (m, n, n)``, ``b, K (m, n)``, ``w (m, f)``
    -> ``(m, f)`` complex (LU with pivoting on ``j w I - A`` itself, which
    keeps ``L`` accurate beside a pole on the axis), in chunks of loops."""
    w = np.asarray(w, float)
    m, f = w.shape
    n = A.shape[-1]
    out = np.empty((m, f), complex)
    step = max(1, CHUNK // f)
    i = np.arange(n)
    for o in range(0, m, step):
        sl = slice(o, o + step)
        M = np.repeat(-A[sl, None].astype(complex), f, axis=1)
        M[..., i, i] += 1j * w[sl, :, None]
        rhs = np.repeat(b[sl, None, :, None].astype(complex), f, axis=1)
        x = np.linalg.solve(M, rhs)[..., 0]
        out[sl] = -np.matmul(x, K[sl][:, :, None])[..., 0]
    return out


def _tilt_model(plant):
    from generated import casadi_model as cm
    fn, p = ((cm.linear_model_tilt_full, plant.pf) if plant.general
             else (cm.linear_model_tilt, plant.p))
    A, B, _ = fn([float(v) for v in p], float(plant.h), float(plant.eta))
    return np.asarray(A, float), np.asarray(B, float)


def law(design, loop):
    """The realisation of the ``h_dot`` law of ``loop`` at ``design``."""
    g = {n: float(design[n]) for n in laws.GAIN_NAMES}
    if loop == "pd" or (loop != "nutation" and g["knut"] == 0):
        return laws.realisation("pd", **{**g, "knut": 0.0})
    if loop == "nutation":
        return laws.realisation("nutation", **{**g, "k": 0.0})
    return laws.realisation("combined", **g)


def loop_transfer(plant, design, loop="combined", real=None):
    """The :class:`LoopTransfer` of ``loop`` (:data:`LOOPS`) for ``plant`` (a
    :class:`~derive.analysis.plant.types.Plant`) under ``design``. The
    ``"combined"`` loop of a tilt design (tilt gains set) has the tilt loop
    closed; ``"tilt"`` is broken at ``eta_dot`` with the ``h_dot`` law closed;
    ``"pd"`` and ``"nutation"`` are the paper's loops (31), (41), tilt off.
    ``real``: the law's realisation when known (:func:`law`)."""
    if loop not in LOOPS:
        raise InputError(f"loop must be one of {', '.join(LOOPS)}, got {loop!r}")
    d = Design.of(design)
    if loop == "tilt" and not d.tilt:
        raise InputError("the tilt loop's margins need tilt gains (ktp, ktd not both 0)")
    real = law(d, loop) if real is None else real
    tilted = d.tilt and loop in ("combined", "tilt")
    if tilted:
        A, B = _tilt_model(plant)
    else:
        A, B, _ = loops.plant_model(plant)
    eye = np.eye(A.shape[0])
    Cy, Cyd = eye[[2, 1]], eye[[5, 4]]            # (theta, phi) and their rates in z
    if tilted:
        tl = laws.tilt_realisation(d.ktp, d.ktd)
        Acl = laws.close_loop_tilt(A, B, real, tl, Cy, Cyd)[0]
    else:
        Acl = laws.close_loop(A, B[:, 0], real, Cy, Cyd)[0]
    nc = real.states
    if loop == "tilt":
        K = np.concatenate([tl.D0 * Cy[1] + tl.D1 * Cyd[1], np.zeros(nc)])
        b = np.concatenate([B[:, 1], np.zeros(nc)])
    else:
        K = np.concatenate([real.D0[:2] @ Cy + real.D1[:2] @ Cyd, real.C])
        b = np.concatenate([B[:, 0], np.zeros(nc)])
    return LoopTransfer(Acl - np.outer(b, K), b, K, loop)


def characteristic(plants, h, eta, design, loop, g):
    """Coefficients (rows; leading zero columns dropped) of the closed loop of
    ``loop`` with the law scaled by each factor ``g``, from the generated
    polynomials (``charpoly_pd``, ``charpoly_combined``, ``charpoly_tilt``;
    ``_full`` for rows ``pf``): ``plants`` rows ``p`` or ``pf``, ``h`` per row."""
    d = Design.of(design)
    g = np.asarray(g, float)
    kp, kd, kn = d.kp * g, d.kd * g, d.knut * g
    if d.tilt and loop in ("combined", "tilt"):
        if loop == "tilt":
            C = loops.tilt_any(plants, h, eta, d.kp, d.kd, d.k, d.knut, d.tau1, d.tau2,
                               d.ktp * g, d.ktd * g)
        else:
            C = loops.tilt_any(plants, h, eta, kp, kd, d.k, kn, d.tau1, d.tau2, d.ktp, d.ktd)
    elif loop == "pd" or d.knut == 0:
        C = loops.pd_any(plants, h, eta, kp, kd, 0.0 if loop == "nutation" else d.k)
    else:
        C = loops.combined_any(plants, h, eta, kp, kd, 0.0 if loop == "nutation" else d.k,
                               kn, d.tau1, d.tau2)
    lead = np.nonzero(np.any(C != 0, axis=0))[0]
    return C[:, lead[0]:] if lead.size else C


# --------------------------------------------------------------------------
# Crossovers
# --------------------------------------------------------------------------

def _grids(transfers):
    """One frequency grid per loop (rows of equal length, ascending): a
    log grid two decades beyond the poles and zeros of ``L`` and, around
    each lightly damped one (``|Re z| < LIGHT |z|``), points at ``|Im z| (1 +-
    10^-12 .. 0.5)``, so that a resonance or notch of any width is resolved
    (the log grid resolves the others)."""
    rows = []
    off = np.geomspace(1e-12, 0.5, PER_FEATURE)
    for t in transfers:
        p = t.poles()
        z = np.concatenate([p, t.zeros()])
        # a pole or zero within ORIGIN of the largest pole is at s = 0 (rounding)
        z = z[np.isfinite(z) & (np.abs(z) > ORIGIN * np.max(np.abs(p), initial=0.0))]
        a = np.abs(z) if z.size else np.ones(1)
        lo, hi = np.log10(a.min()) - 2, np.log10(a.max()) + 2
        base = np.logspace(lo, hi, int(np.ceil((hi - lo) * PER_DECADE)) + 1)
        c = np.abs(z.imag[np.abs(z.real) < LIGHT * np.abs(z)])
        c = c[c > 0]
        rows.append(np.unique(np.concatenate([base, (c[:, None] * (1 - off)).ravel(),
                                              (c[:, None] * (1 + off)).ravel()])))
    n = max(r.size for r in rows)
    return np.array([np.pad(r, (0, n - r.size), mode="edge") for r in rows])


def frequency_grid(transfer):
    """The frequencies (rad/s, ascending) at which the crossovers of
    ``transfer`` are sought (:func:`_grids`): what a Bode figure of it draws."""
    return _grids([transfer])[0]


def _stack(transfers):
    return (np.array([t.A for t in transfers]), np.array([t.b for t in transfers]),
            np.array([t.K for t in transfers]))


def _refine(mats, idx, lo, hi, f):
    """Refine the brackets ``(lo, hi)`` (rad/s) of the loops ``idx`` of the
    stacks ``mats`` to a sign change of ``f(L(j w))``: the Illinois method
    in ``log w``, each bracket until ``|f| < TOL`` or ``ITERATIONS`` steps
    (a jump of ``f`` never gets there). Returns ``(w, L(j w), f)``."""
    A, b, K = (m[idx] for m in mats)
    ev = lambda j, x: f(response(A[j], b[j], K[j], np.exp(x)[:, None])[:, 0])
    a, c = np.log(lo), np.log(hi)
    fa, fc = ev(slice(None), a), ev(slice(None), c)
    x, fx = a.copy(), fa.copy()
    side = np.zeros(a.size)
    act = np.arange(a.size)
    for _ in range(ITERATIONS):
        if act.size == 0:
            break
        xa, xc, ya, yc = a[act], c[act], fa[act], fc[act]
        xn = (xa * yc - xc * ya) / (yc - ya)
        xn = np.where(np.isfinite(xn) & (xn > xa) & (xn < xc), xn, (xa + xc) / 2)
        yn = ev(act, xn)
        x[act], fx[act] = xn, yn
        right = np.sign(yn) == np.sign(yc)
        a[act], fa[act] = np.where(right, xa, xn), np.where(right, ya * np.where(side[act] < 0,
                                                                               0.5, 1.0), yn)
        c[act], fc[act] = np.where(right, xn, xc), np.where(right, yn, yc * np.where(
            side[act] > 0, 0.5, 1.0))
        side[act] = np.where(right, -1.0, 1.0)
        act = act[(np.abs(yn) >= TOL) & (np.abs(xc - xa) > 1e-15 * np.abs(xa) + 1e-300)]
    w = np.exp(x)
    Lw = response(A, b, K, w[:, None])[:, 0]
    return w, Lw, f(Lw)


def _sin_arg(L):
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(np.abs(L) > 0, L.imag / np.abs(L), 0.0)


def _log_abs(L):
    with np.errstate(divide="ignore"):
        return np.log(np.abs(L))


def _brackets(W, F):
    """``(loop, lo, hi)`` of every sign change of ``F`` along each grid row."""
    s = np.sign(F)
    i, j = np.nonzero(s[:, :-1] * s[:, 1:] < 0)
    return i, W[i, j], W[i, j + 1]


def _grazing(W, F, every=True):
    """``(loop, lo, hi)`` around each small local minimum of ``|F|`` with no
    sign change beside it (``|F| < GRAZE``): a near tangency, where two
    crossings may lie between two grid points. ``every=False``: only the
    smallest such minimum of each row."""
    a = np.abs(F)
    mid = (a[:, 1:-1] <= a[:, :-2]) & (a[:, 1:-1] <= a[:, 2:]) & (a[:, 1:-1] < GRAZE)
    same = (np.sign(F[:, :-2]) == np.sign(F[:, 1:-1])) & (np.sign(F[:, 2:]) == np.sign(F[:, 1:-1]))
    ok = mid & same & (W[:, 2:] > W[:, :-2])
    if not every:
        best = np.argmin(np.where(ok, a[:, 1:-1], np.inf), axis=1)
        ok = ok & (np.arange(ok.shape[1])[None, :] == best[:, None])
    i, j = np.nonzero(ok)
    return i, W[i, j], W[i, j + 2]


def _sign_changes(mats, W, F, f):
    """Every bracket of a sign change of ``f(L)``: those of the grid, and those
    found by resampling each near tangency (:func:`_grazing`) ``GRAZE_POINTS``
    times finer, and the smallest minimum there again, ``GRAZE_LEVELS`` times
    over."""
    i, lo, hi = _brackets(W, F)
    parts = [(i, lo, hi)]
    g = _grazing(W, F)
    for _ in range(GRAZE_LEVELS):
        if g[0].size == 0:
            break
        Wd = np.geomspace(g[1], g[2], GRAZE_POINTS, axis=1)
        Fd = f(response(*(m[g[0]] for m in mats), Wd))
        i2, lo2, hi2 = _brackets(Wd, Fd)
        parts.append((g[0][i2], lo2, hi2))
        g2 = _grazing(Wd, Fd, every=False)
        g = (g[0][g2[0]], g2[1], g2[2])
    return tuple(np.concatenate(c) for c in zip(*parts))


def crossovers(transfers):
    """Every phase crossover (``L(j w)`` real, a finite factor ``g = -1/L``)
    and gain crossover (``|L(j w)| = 1``) of each loop of ``transfers``.

    Returns
    -------
    list of (phase, gain)
        Per loop: ``phase`` a list of ``(w, L(j w) real)``, ``gain`` a list of
        ``(w, L(j w))``, both ascending in ``w``. A sign change of ``Im L``
        across a pole or zero on the axis (a jump of ``arg L`` by 180 deg, not
        a crossing) is recognised and left out. ``w = 0`` is a phase crossover
        when ``L(0)`` is finite (a real pole passes through ``s = 0`` there).
    """
    mats = _stack(transfers)
    W = _grids(transfers)
    L = response(*mats, W)
    out = [([], []) for _ in transfers]
    i, lo, hi = _sign_changes(mats, W, _sin_arg(L), _sin_arg)
    if i.size:
        w, Lw, fw = _refine(mats, i, lo, hi, _sin_arg)
        # a jump of arg L across a pole or zero on the axis is no crossing; nor is
        # |L| beyond 1 / MIN_FACTOR (a pole on the axis: g = 0, the open loop)
        keep = ((np.abs(fw) < JUMP) & np.isfinite(Lw) & (np.abs(Lw.real) > 0)
                & (np.abs(Lw.real) < 1.0 / MIN_FACTOR))
        for m, x, v in zip(i[keep], w[keep], Lw[keep]):
            out[m][0].append((float(x), float(v.real)))
    i, lo, hi = _sign_changes(mats, W, _log_abs(L), _log_abs)
    if i.size:
        w, Lw, _ = _refine(mats, i, lo, hi, _log_abs)
        for m, x, v in zip(i, w, Lw):
            out[m][1].append((float(x), complex(v)))
    for m, t in enumerate(transfers):
        L0 = _at_zero(t)
        if L0 is not None:
            out[m][0].append((0.0, L0))
    return [(sorted(p), sorted(g, key=lambda c: c[0])) for p, g in out]


def _at_zero(t):
    """``L(0)`` when ``A`` is invertible (well conditioned), else None."""
    if np.linalg.cond(t.A) > 1e12:
        return None
    v = float(-t.K @ np.linalg.solve(-t.A, t.b))
    return v if v != 0 and np.isfinite(v) else None


# --------------------------------------------------------------------------
# Margins
# --------------------------------------------------------------------------

def _wrap180(deg):
    """``deg`` wrapped to ``(-180, 180]``."""
    return float(180.0 - (180.0 - deg) % 360.0)


@dataclass(frozen=True)
class PhaseCrossover:
    """``L(j w)`` real at ``frequency`` (rad/s): the law scaled by
    ``gain_factor = -1 / L(j w)`` puts closed-loop poles at ``+- j w``
    (a negative factor: the law's sign reversed)."""
    frequency: float
    loop_value: float

    @property
    def gain_factor(self):
        return -1.0 / self.loop_value

    def to_json(self):
        g = self.gain_factor
        return {"frequency": self.frequency, "loop_value": self.loop_value, "gain_factor": g,
                "gain_db": float(20 * np.log10(g)) if g > 0 else None}


@dataclass(frozen=True)
class GainCrossover:
    """``|L(j w)| = 1`` at ``frequency`` (rad/s), ``arg L = phase_deg``."""
    frequency: float
    phase_deg: float

    @property
    def phase_margin_deg(self):
        """``180 + arg L`` wrapped to ``(-180, 180]`` (deg)."""
        return _wrap180(180.0 + self.phase_deg)

    @property
    def delay_margin(self):
        """The delay (s) that first puts a closed-loop pole at ``+- j w`` here:
        ``(PM mod 360 deg) / w``."""
        return float(np.radians(self.phase_margin_deg % 360.0) / self.frequency)

    def to_json(self):
        return {"frequency": self.frequency, "phase_deg": self.phase_deg,
                "phase_margin_deg": self.phase_margin_deg, "delay_margin_s": self.delay_margin}


def _db(g):
    return None if g is None or not (0 < g < np.inf) else float(20 * np.log10(g))


@dataclass(frozen=True)
class Margins(Record):
    """The margins of one loop on one plant.

    Attributes
    ----------
    loop, broken_at : str
        :data:`LOOPS`, :data:`BROKEN_AT`.
    stable : bool
        The closed loop at the design (``g = 1``), certified.
    stable_gain_factors : tuple of (float, float or None)
        The open intervals of factors ``g > 0`` on the law that keep the
        loop stable (None: no upper end).
    gain_range : tuple or None
        The interval of them that holds 1 (the gain margin: ``(g_lo, g_hi)``,
        ``g_lo = 0`` when no factor below 1 destabilises, ``g_hi`` None when
        none above does); None when the loop is not stable.
    lower_frequency, upper_frequency : float or None
        The phase crossovers at ``g_lo``, ``g_hi`` (rad/s).
    phase_crossovers, gain_crossovers : tuple
        Every :class:`PhaseCrossover`, :class:`GainCrossover`, ascending.
    """
    loop: str
    broken_at: str
    stable: bool
    stable_gain_factors: tuple
    gain_range: Optional[tuple]
    lower_frequency: Optional[float]
    upper_frequency: Optional[float]
    phase_crossovers: tuple
    gain_crossovers: tuple

    @property
    def phase_margin(self):
        """The :class:`GainCrossover` of the smallest ``|PM|`` (None: none, or unstable)."""
        if not self.stable or not self.gain_crossovers:
            return None
        return min(self.gain_crossovers, key=lambda c: abs(c.phase_margin_deg))

    @property
    def delay_margin(self):
        """The :class:`GainCrossover` of the smallest delay margin (None: none, or unstable)."""
        if not self.stable or not self.gain_crossovers:
            return None
        return min(self.gain_crossovers, key=lambda c: c.delay_margin)

    @property
    def gain_margin_db(self):
        """``(20 log10 g_lo, 20 log10 g_hi)`` (None for an absent end), or None."""
        return None if self.gain_range is None else tuple(_db(g) for g in self.gain_range)

    def to_json(self):
        pm, dm = self.phase_margin, self.delay_margin
        lo, hi = self.gain_range or (None, None)
        return {
            "loop": self.loop, "broken_at": self.broken_at, "stable": bool(self.stable),
            "stable_gain_factors": [list(iv) for iv in self.stable_gain_factors],
            "gain_margin": None if self.gain_range is None else {
                "lower_factor": lo, "upper_factor": hi, "lower_db": self.gain_margin_db[0],
                "upper_db": self.gain_margin_db[1], "lower_frequency": self.lower_frequency,
                "upper_frequency": self.upper_frequency},
            "phase_margin": None if pm is None else {"deg": pm.phase_margin_deg,
                                                     "frequency": pm.frequency},
            "delay_margin": None if dm is None else {"s": dm.delay_margin,
                                                     "frequency": dm.frequency},
            "phase_crossovers": [c.to_json() for c in self.phase_crossovers],
            "gain_crossovers": [c.to_json() for c in self.gain_crossovers]}


def _tests(bounds):
    """One test factor per interval between the sorted ``bounds`` (1 in its own)."""
    edges = [0.0] + list(bounds) + [np.inf]
    out = []
    for a, b in zip(edges[:-1], edges[1:]):
        if a < 1.0 < b:
            out.append(1.0)
        elif a == 0.0:
            out.append(b / 2)
        elif b == np.inf:
            out.append(2 * a)
        else:
            out.append(np.sqrt(a * b))
    return edges, out


def _intervals(edges, ok):
    """The stable intervals (merged) from per-interval verdicts ``ok``."""
    ivs = []
    for a, b, s in zip(edges[:-1], edges[1:], ok):
        if not s:
            continue
        if ivs and ivs[-1][1] == a:
            ivs[-1][1] = b
        else:
            ivs.append([a, b])
    return tuple((float(a), None if b == np.inf else float(b)) for a, b in ivs)


def _record(loop, ok_at_1, ivs, phase, gain):
    pc = tuple(PhaseCrossover(w, v) for w, v in phase)
    gc = tuple(GainCrossover(w, float(np.degrees(np.angle(v)))) for w, v in gain)
    held = [iv for iv in ivs if iv[0] < 1.0 and (iv[1] is None or iv[1] > 1.0)]
    rng = held[0] if (ok_at_1 and held) else None
    freq = {c.gain_factor: c.frequency for c in reversed(pc) if c.gain_factor > 0}
    lo_f = None if rng is None or rng[0] == 0 else freq.get(rng[0])
    hi_f = None if rng is None or rng[1] is None else freq.get(rng[1])
    return Margins(loop, BROKEN_AT[loop], bool(ok_at_1 and rng is not None), ivs, rng, lo_f,
                   hi_f, pc, gc)


def margins_over(plants, design, loop="combined"):
    """The :class:`Margins` of ``loop`` (:data:`LOOPS`) under ``design`` on
    each of ``plants`` (:class:`~derive.analysis.plant.types.Plant`, one
    model: all general or none; e.g. the corners of an uncertainty box)."""
    plants = list(plants)
    real = law(Design.of(design), loop)
    tfs = [loop_transfer(p, design, loop, real) for p in plants]
    cross = crossovers(tfs)
    rows = np.array([p.pf if p.general else p.p for p in plants], float)
    per, P, H, G = [], [], [], []
    for m, (phase, _) in enumerate(cross):
        bounds = sorted({-1.0 / v for _, v in phase if -1.0 / v > 0})
        edges, g = _tests(bounds)
        per.append((edges, len(g)))
        P += [rows[m]] * len(g)
        H += [plants[m].h] * len(g)
        G += g
    ok = locus.certified_stable(characteristic(np.array(P), np.array(H), plants[0].eta, design,
                                               loop, np.array(G)))
    out, o = [], 0
    for m, (edges, n) in enumerate(per):
        verdict = ok[o:o + n]
        i1 = int(np.searchsorted(edges, 1.0, side="left")) - 1
        out.append(_record(loop, bool(verdict[i1]), _intervals(edges, verdict), *cross[m]))
        o += n
    return out


def margins(plant, design, loop="combined"):
    """The :class:`Margins` of ``loop`` on one ``plant`` (:func:`margins_over`)."""
    return margins_over([plant], design, loop)[0]
