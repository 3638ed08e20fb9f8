"""``python -m derive figures``: the paper's Figs. 2, 4-8, and the tuned design beside the paper's.

Written to the folder ``--out`` (default ``./figures`` in the working
directory; ``make figures`` passes ``--out generated/figures``), as PNG with
matplotlib's Agg backend. The folder is checked before any work: an existing
file where the folder is wanted, or a folder that cannot be written, raises
:class:`~derive.errors.OutputError` naming the path.

* ``fig2_bode.png`` -- Bode magnitude of (21), (23), (24);
* ``fig4_root_locus_k.png`` -- root locus of (31) in the roll weighting k;
* ``fig5_root_locus_ixz.png`` -- root locus of (31) in the Ixz magnification factor;
* ``fig6_sim_pitch_only.png`` -- nonlinear simulation, k = 0;
* ``fig7_sim_roll_feedback.png`` -- nonlinear simulation with roll feedback
  (k of the sign that damps nutation, computed);
* ``fig8_root_locus_knut.png`` -- root locus of (41) in K_nut;
* ``tuned_poles.png``, ``tuned_simulation.png`` -- the tuned design (``tune``)
  against the configured designs stable at every corner (the titles name
  them, or say that none is);
* ``pointing_bode.png``, ``pointing_simulation.png`` (``--only pointing``,
  beyond the paper) -- the disturbance responses and a simulation under the
  solar torque of the configured, the pointing-tuned and the tilt-loop
  designs (:mod:`derive.analysis.report.figures_pointing`);
* ``loop_bode.png`` (``--only loop``, beyond the paper) -- Bode magnitude and
  phase of the design's loop broken at the wheel command, margins marked
  (:mod:`derive.analysis.report.figures_margins`).

With ``--history csv`` (or ``mat``) every run of the simulation figures
(fig6, fig7, tuned, pointing) is also written beside its figure as
``<figure>_history_<run>.csv`` (``.mat``): the time history of
:mod:`derive.analysis.sim.history`, quaternion and units included.

Every sweep range, marker and label is computed from the model (stability
boundaries from :mod:`derive.model.stability`), for either sign of ``Ixz`` and ``h``
and for stable ranges without an end: :func:`k_sweep` and :func:`knut_sweep`
compute the sweeps and their labels apart from the plotting (an unbounded
end is labelled "unbounded"). Long steps print progress.
"""
import math
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from derive.errors import InputError, OutputError
from derive.analysis.report import analyze as an
from derive.analysis.report import figures_margins
from derive.analysis.report import figures_pointing
from derive.analysis.report.figure_files import (FIGURE_NAMES, Progress as _Progress,
                                                 display_path, plt as _plt, root_columns,
                                                 save as _save, save_csv,
                                                 sim_columns as _sim_columns, write as _write,
                                                 write_histories)
from derive.analysis.loops import locus
from derive.analysis.loops import loops
from derive.analysis.loops import modes
from derive.analysis.sim import simulate
from derive.analysis.design import tune

#: Default output folder, relative to the working directory.
DEFAULT_OUT = Path("figures")
NAMES = FIGURE_NAMES
#: The figures that draw nonlinear simulations (``--history`` writes their runs).
SIMULATION_FIGURES = ("fig6", "fig7", "tuned", "pointing")


def _check_history(history, sel):
    """InputError for a ``history`` format other than csv, mat (or None), or
    one asked of a selection without a simulation figure."""
    from derive.analysis.sim import history as hist
    if history is None:
        return
    if history not in hist.FORMATS:
        raise InputError(f"--history must be one of {', '.join(hist.FORMATS)}, got {history!r}")
    if not sel & set(SIMULATION_FIGURES):
        raise InputError(f"--history: none of the selected figures draws a simulation "
                         f"({', '.join(SIMULATION_FIGURES)})")


def _scatter_locus(ax, L, cmap, norm, s=2):
    vals = np.repeat(L.values, L.roots.shape[1])
    r = L.roots.ravel()
    return ax.scatter(r.real, r.imag, c=vals, cmap=cmap, norm=norm, s=s, lw=0, rasterized=True)


def _zoom(ax, center, half_w, half_h):
    ax.set_xlim(center.real - half_w, center.real + half_w)
    ax.set_ylim(center.imag - half_h, center.imag + half_h)


def _label_units(sc):
    return sc.unit_labels



def prepare_out(out=None):
    """The output folder, created if needed and checked writable, before any
    long work. ``None`` gives :data:`DEFAULT_OUT` in the working directory.

    Raises
    ------
    OutputError
        Naming the path: an existing file where the folder (or one of its
        parents) is wanted, or a folder that cannot be created or written.
    """
    out = Path(DEFAULT_OUT if out is None else out)
    shown = display_path(out)
    for q in [out, *out.parents]:
        if q.exists() and not q.is_dir():
            what = "the output folder" if q == out else f"a parent of the output folder {shown}"
            raise OutputError(f"--out {shown}: {display_path(q)} is a file, not a folder "
                              f"({what})")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"--out {shown}: cannot create the folder ({e.strerror or e})") \
            from None
    try:
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as e:
        raise OutputError(f"--out {shown}: the folder is not writable ({e.strerror or e})") \
            from None
    return out


# --------------------------------------------------------------------------
# Sweeps: ranges and labels, computed apart from the plotting
# --------------------------------------------------------------------------

def _fmt(v):
    return f"{v:.6g}"


def range_text(name, intervals):
    """Text of a stable set: ``"0 < k < 72.2877"``, ``"k > 0 (unbounded)"``,
    ``"every k (unbounded)"``, ``"no k"``; intervals joined by "or"."""
    parts = []
    for lo, hi in intervals:
        if lo is None and hi is None:
            parts.append(f"every {name} (unbounded)")
        elif lo is None:
            parts.append(f"{name} < {_fmt(hi)} (unbounded below)")
        elif hi is None:
            parts.append(f"{name} > {_fmt(lo)} (unbounded above)")
        else:
            parts.append(f"{_fmt(lo)} < {name} < {_fmt(hi)}")
    return " or ".join(parts) if parts else f"no {name}"


@dataclass
class Sweep:
    """A gain sweep of a root-locus figure and its labels.

    ``lo, hi``: the swept range; ``stable``: the exact stable intervals of the
    gain (``None`` for an unbounded end); ``boundaries``: the finite
    stability boundaries (edges of the stable set) drawn as markers;
    ``unbounded``: whether some stable interval has no end; ``stable_text``,
    ``damping_text``: the labels."""
    gain: str
    lo: float
    hi: float
    stable: list
    boundaries: list
    unbounded: bool
    stable_text: str
    damping_text: str = ""
    notes: list = field(default_factory=list)

    def values(self, n):
        """``n`` values spanning ``[lo, hi]``."""
        return np.linspace(self.lo, self.hi, n)


def _ends(intervals):
    return [abs(v) for iv in intervals for v in iv if v is not None and v != 0]


def _weighted_norm(c, w):
    """``sum |c_j| w^j`` of descending coefficients ``c``: the size of a
    polynomial's terms at ``|s| = w``."""
    c = np.ravel(c)
    return float(np.sum(np.abs(c) * w ** np.arange(c.size)[::-1]))


def equal_size_gain(sc, gain, omega_nut):
    """The gain at which its term in the characteristic polynomial is as large
    as the PD term at ``|s| = omega_nut``: for ``k`` in (31),
    ``|(KP + KD s) Delta| / |(KP + KD s) B|``; for ``K_nut`` in (41), the PD
    term over the network term per unit ``K_nut`` (any ``eta``, from the
    generated polynomials). The model's own scale of a gain, used where the
    stable range has no end; None when the gain's term vanishes."""
    if gain == "k":
        f = lambda k: loops.pd_full(sc.pf, sc.h, sc.eta, sc.kp, sc.kd, k)[0]
        pd_term = f(0.0) - loops.open_loop_full(sc.pf, sc.h, sc.eta)[0]
        gain_term = f(1.0) - f(0.0)
    else:
        f = lambda kp, kd, kn: loops.nutation_full(sc.pf, sc.h, sc.eta, kp, kd, kn, sc.tau1,
                                                   sc.tau2)[0]
        pd_term = f(sc.kp, sc.kd, 0.0) - f(0.0, 0.0, 0.0)
        gain_term = f(sc.kp, sc.kd, 1.0) - f(sc.kp, sc.kd, 0.0)
    den = _weighted_norm(gain_term, omega_nut)
    return _weighted_norm(pd_term, omega_nut) / den if den > 0 else None


def k_sweep(sc, res):
    """The sweep of Fig. 4 (root locus of (31) in ``k``), from the exact
    analysis ``res`` (an :class:`~derive.analysis.report.analyze.AnalysisResult`).

    Always both signs, ``[-K, K]``, with ``K`` 1.25 times the largest of the
    finite nonzero ends of the stable set and 3 times the design ``|k|``;
    where the stable set has no end (or no finite nonzero end), also of
    :func:`equal_size_gain` (1 when even that is absent: roll and pitch
    errors weighted alike). An unbounded end is labelled "unbounded"."""
    g, dmp = res.pd.stable_set, res.pd.damping
    ivs = [tuple(iv) for iv in g.interval_ends()]
    edges = g.edges()
    unb = any(lo is None or hi is None for lo, hi in ivs)
    finite = _ends(ivs) + [abs(e) for e in edges if e != 0]
    cands = finite + [3 * abs(sc.k)]
    if unb or not finite:
        cands.append(equal_size_gain(sc, "k", res.nutation_frequency) or 0.0)
    scale = max(cands)
    K = 1.25 * (scale if scale > 0 else 1.0)
    if dmp.uncoupled:
        damp = "k does not move the nutation pair (nothing couples nutation to the wheel)"
    elif dmp.sign == 0:
        damp = "no sign of k is preferred by the nutation pair"
    else:
        damp = f"nutation damped for k {'>' if dmp.sign > 0 else '<'} 0"
    notes = [f"stable range unbounded: swept to |k| = {_fmt(K)}"] if unb else []
    return Sweep("k", -K, K, ivs, edges, unb, range_text("k", ivs), damp, notes)


def knut_sweep(sc, res):
    """The sweep of Fig. 8 (root locus of (41) in ``K_nut``).

    The range covers every sign of ``K_nut`` where the exact stable set lies
    (both when it is empty), the design ``K_nut`` and every finite boundary,
    to 1.5 times the largest of them; where the stable set has no end (or no
    finite nonzero end), also of :func:`equal_size_gain` (10 times
    ``max(|K_nut|, KD)`` -- the two gains share a unit -- when even that is
    absent)."""
    g = res.network.stable_set
    ivs = [tuple(iv) for iv in g.interval_ends()]
    edges = g.edges()
    unb = any(lo is None or hi is None for lo, hi in ivs)
    finite = _ends(ivs) + [abs(e) for e in edges if e != 0]
    cands = finite + [abs(sc.knut)]
    if unb or not finite:
        cands.append(equal_size_gain(sc, "knut", res.nutation_frequency) or 0.0)
    top = 1.5 * max(cands)
    if not top > 0:
        top = 10.0 * max(abs(sc.knut), abs(sc.kd), 1.0)
    neg = any(lo is None or lo < 0 for lo, hi in ivs) or sc.knut < 0 or not ivs
    pos = any(hi is None or hi > 0 for lo, hi in ivs) or sc.knut > 0 or not ivs
    notes = [f"stable range unbounded: swept to |K_nut| = {_fmt(top)}"] if unb else []
    return Sweep("K_nut", -top if neg else 0.0, top if pos else 0.0, ivs, edges, unb,
                 range_text("K_nut", ivs), "", notes)


def _norm(lo, hi):
    from matplotlib.colors import Normalize, TwoSlopeNorm
    if lo < 0 < hi:
        return TwoSlopeNorm(vcenter=0.0, vmin=lo, vmax=hi)
    return Normalize(vmin=lo, vmax=hi)

def bode_curves(sc, s):
    """The curves of Fig. 2 at the points ``s``: ``([(values, label), ...], title)``.

    The responses ``C (sI - A)^-1 b`` from the wheel torque of the general
    model's linear model (8)-(10) about the orbit frame, at the configured
    ``eta`` (gravity gradient and products of inertia as configured: the
    plant ``analyze`` sees). For the paper's model at ``eta = 0`` these are
    the transfer functions (21), (23), (24) (``-Delta/Gamma``, ...)."""
    s = np.asarray(s, complex)
    A, B, _ = loops.linear_model_full(sc.pf, sc.h, sc.eta)
    resp = np.linalg.solve(s[:, None, None] * np.eye(6)[None] - A[None], B[None, :, :1]
                           * np.ones((s.size, 1, 1)))[:, :3, 0]
    if not sc.general and sc.eta == 0:
        labels = (r"$\Theta/\dot H_w = -\Delta/\Gamma$ (21), pitch",
                  r"$\Psi/\dot H_w = -A/\Gamma$ (23), yaw",
                  r"$\Phi/\dot H_w = -B/\Gamma$ (24), roll")
        what = "transfer functions from the wheel torque"
    else:
        labels = (r"$\Theta/\dot H_w$, pitch", r"$\Psi/\dot H_w$, yaw",
                  r"$\Phi/\dot H_w$, roll")
        what = (f"linear model (8)-(10) at eta = {sc.eta:g} rad"
                + (", general model" if sc.general else "") + ", from the wheel torque")
    curves = [(resp[:, 2], labels[0]), (resp[:, 0], labels[1]), (resp[:, 1], labels[2])]
    return curves, what


def fig2_bode(sc, res, out, prog):
    """Bode magnitude of (21), (23), (24) (the paper's Fig. 2)."""
    plt = _plt()
    wn = res.nutation_frequency
    w = np.logspace(math.log10(sc.omega_0) - 1.5, math.log10(wn) + 1.5, 6000)
    curves, what = bode_curves(sc, 1j * w)
    ul = _label_units(sc)
    fig, ax = plt.subplots(figsize=(8, 5))
    for val, lab in curves:
        with np.errstate(divide="ignore"):
            ax.semilogx(w, 20 * np.log10(np.abs(val)), label=lab, lw=1.2)
    for f, lab in ((sc.omega_0, f"orbit rate {sc.omega_0:.4e} rad/s"),
                   (wn, f"nutation {wn:.5e} rad/s")):
        ax.axvline(f, color="0.5", ls=":", lw=1)
        ax.text(f, 0.02, " " + lab, rotation=90, transform=ax.get_xaxis_transform(),
                fontsize=7, va="bottom", color="0.3")
    ax.set_xlabel("frequency (rad/s)")
    ax.set_ylabel(f"magnitude (dB re 1 rad/({ul['torque']}))")
    ax.set_title(f"Fig. 2: {what}, {sc.name}", fontsize=9)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    with np.errstate(divide="ignore"):
        data = [("omega_rad_s", w)] + [(f"{n}_db", 20 * np.log10(np.abs(val)))
                                       for n, (val, _) in zip(("pitch", "yaw", "roll"), curves)]
    return _write(fig, out, "fig2_bode.png", prog, data=data)


def _nutation_root(sc, roots, loop, **gains):
    """The upper nutation pole among ``roots`` (named from its eigenvector)."""
    z = modes.find(sc, roots, loop, "nutation", **gains)
    if z is None:                                   # a hybrid: the yaw/roll-most pole
        ms = [m for m in modes.label(sc, roots, loop, **gains) if m.pole.imag > 0]
        z = max(ms, key=lambda m: m.shares[0]).pole
    return z


def _span(x, floor):
    x = np.asarray(x, float)
    return max(float(np.max(np.abs(x))) if x.size else 0.0, floor)


def _locus_panel(ax, L, cmap, norm, title, marks):
    """One root-locus panel: ``L`` coloured by its gain, ``marks`` (``[(roots,
    fmt, plot keywords)]``) over it, the imaginary axis, labels; returns the
    scatter (for the colour bar)."""
    mappable = _scatter_locus(ax, L, cmap, norm)
    for roots, fmt, kw in marks:
        ax.plot(roots.real, roots.imag, fmt, **kw)
    ax.axvline(0, color="k", lw=0.6)
    ax.set_xlabel("real part (1/s)")
    ax.set_ylabel("imaginary part (rad/s)")
    ax.set_title(title, fontsize=9)
    ax.grid(True, lw=0.3)
    return mappable


# --------------------------------------------------------------------------
# Fig. 4: computed first (k_locus), drawn second
# --------------------------------------------------------------------------

@dataclass
class KLocus:
    """Everything Fig. 4 shows, computed before any drawing.

    ``locus``: (31) over ``sweep``; ``at0``: the roots at ``k = 0``;
    ``boundaries``: ``[(k, roots)]`` at the finite stability boundaries;
    ``nut0``, ``orb0``: the nutation and orbit-rate poles at ``k = 0``;
    ``zoom``: ``[(label, colour, roots)]`` of the nutation pair for
    ``|k| <= 3 zoom_k`` (``zoom_k``: the design's ``|k|``, 1 when it is 0),
    ``markers``: ``[(k, root)]`` of the nutation root at ``k = -+zoom_k``;
    ``nut_window``, ``orbit_window``: ``(centre, half width, half height)``
    of the two zooms; ``orbit_slope``: ``d Re s_orbit / dk``; ``seconds``:
    the time of the sweep."""
    sweep: Sweep
    locus: object
    at0: np.ndarray
    boundaries: list
    nut0: complex
    orb0: complex
    zoom_k: float
    zoom: list
    markers: list
    nut_window: tuple
    orbit_window: tuple
    orbit_slope: float
    seconds: float


def _nutation_zoom(sc, nut0, wn, zoom_k, n):
    """The nutation pair of (31) for ``|k| <= 3 zoom_k``: the pieces, the
    design markers and the window of Fig. 4's middle panel."""
    kz = np.linspace(-3 * zoom_k, 3 * zoom_k, max(n // 5, 400))
    Lz = locus.in_k(sc, kz)
    zoom = []
    for sel, col, lab in ((kz < 0, "C0", "k < 0"), (kz > 0, "C3", "k > 0")):
        r = Lz.roots[sel]
        zoom.append((lab, col, r[np.abs(r - nut0) < 0.5 * wn]))
    markers = []
    for kv in (-zoom_k, zoom_k):
        rk = locus.in_k(sc, [kv]).roots[0]
        markers.append((kv, rk[np.argmin(np.abs(rk - nut0))]))
    nd = Lz.roots[np.abs(Lz.roots - nut0) < 0.5 * wn]
    hw = 1.3 * _span(nd.real - nut0.real, 1e-6 * wn)
    return zoom, markers, (nut0, hw, max(1.3 * _span(nd.imag - nut0.imag, 0.0), 0.25 * hw))


def k_locus(sc, res, n=10000):
    """The root locus of (31) in ``k`` over :func:`k_sweep` and the zooms of
    Fig. 4 (:class:`KLocus`), from the analysis ``res``."""
    sw = k_sweep(sc, res)
    t = time.perf_counter()
    L = locus.in_k(sc, sw.values(n))
    secs = time.perf_counter() - t
    L0 = locus.in_k(sc, [0.0]).roots[0]
    wn = res.nutation_frequency
    nut0 = _nutation_root(sc, L0, "pd", k=0.0)
    orb0 = L0[np.argmin(np.abs(L0 - 1j * sc.omega_0))]
    zoom_k = abs(sc.k) if sc.k else 1.0
    zoom, markers, nut_window = _nutation_zoom(sc, nut0, wn, zoom_k, n)
    ro = L.roots[np.abs(L.roots - orb0) < sc.omega_0]
    orbit_window = (orb0, 1.3 * _span(ro.real - orb0.real, 1e-9 * sc.omega_0),
                    1.3 * _span(ro.imag - orb0.imag, 1e-3 * sc.omega_0))
    slope = locus.in_k(sc, [1.0]).roots[0] - L0
    return KLocus(sw, L, L0, [(b, locus.in_k(sc, [b]).roots[0]) for b in sw.boundaries
                              if b != 0],
                  nut0, orb0, zoom_k, zoom, markers, nut_window, orbit_window,
                  float(slope[np.argmin(np.abs(L0 - 1j * sc.omega_0))].real), secs)


def marker_labels(markers, window):
    """The labels of Fig. 4's design markers ``[(k, root)]``: one per marker,
    ``(text, root, offset in points)``, the negative ``k`` below and the
    positive above; markers closer than a twentieth of the zoom ``window``
    ``(centre, half width, half height)`` share one label (e.g. ``Ixz = 0``:
    ``k`` moves no pole, so ``k = -1`` and ``k = +1`` give the same root)."""
    _, hw, hh = window
    out = []
    for kv, z in markers:
        near = [o for o in out if abs(o[1].real - z.real) < hw / 20
                and abs(o[1].imag - z.imag) < hh / 20]
        if near:
            i = out.index(near[0])
            out[i] = (f"{out[i][0]}, {kv:+g} (the same root)", out[i][1], (6, 6))
        else:
            out.append((f"k = {kv:+g}", z, (6, 6) if kv > 0 else (6, -12)))
    return out


def _draw_nutation_zoom(ax, d):
    for lab, col, r in d.zoom:
        ax.plot(r.real, r.imag, ".", ms=1.5, color=col, label=lab)
    for _, z in d.markers:
        ax.plot(z.real, z.imag, "o", mfc="none", color="k", ms=6)
    for text, z, off in marker_labels(d.markers, d.nut_window):
        ax.annotate(text, (z.real, z.imag), textcoords="offset points", xytext=off,
                    fontsize=7)
    ax.plot(d.nut0.real, d.nut0.imag, "kx", ms=7)
    ax.axvline(0, color="k", lw=0.6)
    ax.legend(fontsize=7)
    ax.grid(True, lw=0.3)
    ax.set_xlabel("real part (1/s)")
    ax.set_ylabel("imaginary part (rad/s)")
    _zoom(ax, *d.nut_window)
    ax.set_title(f"nutation pair, |k| <= {3 * d.zoom_k:g}", fontsize=9)


def draw_k_locus(sc, d):
    """Fig. 4 from the computed :class:`KLocus` ``d``; returns the figure."""
    plt = _plt()
    sw = d.sweep
    norm = _norm(sw.lo, sw.hi)
    fig, axs = plt.subplots(1, 3, figsize=(14, 4.8))
    marks = [(d.at0, "kx", {"ms": 7, "label": "k = 0"})] + [
        (r, "k*", {"ms": 8, "label": f"k = {b:.6g} (stability boundary)"})
        for b, r in d.boundaries]
    for ax, title in ((axs[0], "all poles"), (axs[2], "orbit-rate pair")):
        mappable = _locus_panel(ax, d.locus, "coolwarm", norm, title, marks)
    axs[0].legend(fontsize=7, loc="upper left")
    _draw_nutation_zoom(axs[1], d)
    _zoom(axs[2], *d.orbit_window)
    axs[2].set_title(f"orbit-rate pair: Re s = {d.orbit_slope:.3e} k 1/s", fontsize=9)
    fig.subplots_adjust(top=0.85, right=0.9, wspace=0.3)
    fig.colorbar(mappable, cax=fig.add_axes([0.92, 0.15, 0.01, 0.65]), label="roll weighting k")
    extra = f"\n{'; '.join(sw.notes)}" if sw.notes else ""
    fig.suptitle(f"Fig. 4: root locus of (31) in k (KP = {sc.kp:g}, KD = {sc.kd:g}); "
                 f"{sw.damping_text}; asymptotically stable for {sw.stable_text}{extra}",
                 fontsize=9)
    return fig


def fig4_root_locus_k(sc, res, out, prog, n=10000):
    """Root locus of (31) in k (the paper's Fig. 4), 10,000 values of k over
    :func:`k_sweep` (both signs; stable-range ends marked; "unbounded" where
    the stable set has no end): :func:`k_locus`, then :func:`draw_k_locus`."""
    d = k_locus(sc, res, n)
    prog(f"fig4: root locus of (31), {d.locus.values.size} values of k in [{d.sweep.lo:.4g}, "
         f"{d.sweep.hi:.4g}] ({d.seconds:.2f} s)")
    return _write(draw_k_locus(sc, d), out, "fig4_root_locus_k.png", prog, bbox_inches="tight",
                  data=root_columns("k", d.locus.values, d.locus.roots))


def _damping_k(sc, res):
    """The roll weighting of Figs. 5 and 7: ``|k|`` of the design (1 when it
    is 0) with the computed sign that damps nutation (the design's sign, or
    +, when no sign damps it)."""
    mag = abs(sc.k) if sc.k else 1.0
    sign = res.pd.damping.sign or (math.copysign(1.0, sc.k) if sc.k else 1.0)
    return sign * mag


def _physical_eps(sc, eps):
    from derive.model import rigid_body as model
    ok = []
    for e in eps:
        try:
            model.validate_parameters(sc.Ix, sc.Iy, sc.Iz, e * sc.Ixz, sc.omega_0)
            ok.append(True)
        except ValueError:
            ok.append(False)
    return np.array(ok)


# --------------------------------------------------------------------------
# Fig. 5
# --------------------------------------------------------------------------

@dataclass
class IxzLocus:
    """What Fig. 5 shows: (31) at the damping ``k`` over the physical
    magnification factors ``eps`` of Ixz (``locus``), the roots at
    ``eps = 1`` (``at1``), the limits of the nutation zoom (None when no
    root is near the nutation frequency) and the time of the sweep."""
    k: float
    eps: np.ndarray
    locus: object
    at1: np.ndarray
    xlim: Optional[tuple]
    ylim: Optional[tuple]
    seconds: float


def ixz_locus(sc, res, n=4000):
    """The root locus of (31) in the Ixz magnification factor (:class:`IxzLocus`)."""
    k = _damping_k(sc, res)
    eps = np.linspace(0.0, 10.0, n)
    eps = eps[_physical_eps(sc, eps)]
    t = time.perf_counter()
    L = locus.in_ixz_factor(sc, eps, k=k)
    secs = time.perf_counter() - t
    wn = res.nutation_frequency
    rn = L.roots[(np.abs(L.roots.imag - wn) < 0.4 * wn)]
    xlim = ylim = None
    if rn.size:
        xlim = (1.2 * min(rn.real.min(), 0), max(-0.05 * rn.real.min(), 1e-6))
        ylim = (0.6 * wn, 1.4 * wn)
    return IxzLocus(k, eps, L, locus.in_ixz_factor(sc, [1.0], k=k).roots[0], xlim, ylim, secs)


def draw_ixz_locus(sc, d):
    """Fig. 5 from the computed :class:`IxzLocus` ``d``; returns the figure."""
    plt = _plt()
    from matplotlib.colors import Normalize
    norm = Normalize(vmin=0, vmax=d.eps[-1])
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.8))
    marks = [(d.at1, "kx", {"ms": 7, "label": f"Ixz = Ixz0 = {sc.Ixz:g}"})]
    for ax, title in zip(axs, ("all poles", "nutation pair")):
        mappable = _locus_panel(ax, d.locus, "viridis", norm, title, marks)
    axs[0].legend(fontsize=7)
    if d.xlim is not None:
        axs[1].set_xlim(*d.xlim)
        axs[1].set_ylim(*d.ylim)
    fig.colorbar(mappable, ax=axs,
                 label=r"magnification factor $\epsilon$ (Ixz = $\epsilon$ Ixz0)", shrink=0.85)
    note = ("; Ixz0 = 0: nothing to magnify, every factor gives the same loop" if sc.Ixz == 0
            else "")
    fig.suptitle(f"Fig. 5: root locus of (31) in Ixz (KP = {sc.kp:g}, KD = {sc.kd:g}, "
                 f"k = {d.k:g}){note}", fontsize=9)
    return fig


def fig5_root_locus_ixz(sc, res, out, prog, n=4000):
    """Root locus of (31) in the magnification factor of Ixz (the paper's Fig. 5)."""
    d = ixz_locus(sc, res, n)
    prog(f"fig5: root locus of (31), {d.eps.size} values of Ixz/Ixz0 in [0, {d.eps[-1]:.3g}] "
         f"({d.seconds:.2f} s)")
    return _write(draw_ixz_locus(sc, d), out, "fig5_root_locus_ixz.png", prog,
                  bbox_inches="tight", data=root_columns("epsilon", d.eps, d.locus.roots))


# --------------------------------------------------------------------------
# Figs. 6, 7: simulations
# --------------------------------------------------------------------------

def _sim_axes(plt, title):
    fig, axs = plt.subplots(4, 1, figsize=(8, 8.5), sharex=True)
    for ax, lab in zip(axs, ("yaw psi (deg)", "roll phi (deg)", "pitch theta (deg)")):
        ax.set_ylabel(lab)
        ax.grid(True, lw=0.3)
    axs[3].grid(True, lw=0.3)
    axs[-1].set_xlabel("time (s)")
    fig.suptitle(title, fontsize=9)
    return fig, axs


def _plot_sim(axs, S, label, sc, **kw):
    label = f"{label} ({S.law_label})"          # which law flew (simulate.Simulation)
    a = np.degrees(S.angles)
    for i in range(3):
        axs[i].plot(S.t, a[:, i], label=label, **kw)
    axs[3].plot(S.t, S.h_dot, label=label, **kw)
    axs[3].set_ylabel(f"wheel torque h_dot ({sc.unit_labels['torque']})")


def _sim_figure(title, runs, sc, path):
    """A simulation figure: ``runs`` = ``[(Simulation, label, plot keywords)]``,
    its numbers beside it (:func:`_sim_columns`)."""
    fig, axs = _sim_axes(_plt(), title)
    for S, label, kw in runs:
        _plot_sim(axs, S, label, sc, **kw)
    axs[0].legend(fontsize=7)
    fig.tight_layout()
    save_csv(Path(path).with_suffix(".csv"), _sim_columns([(lab, S) for S, lab, _ in runs]))
    return _save(fig, path)


def fig6_7_simulations(sc, res, out, prog, history=None):
    """Nonlinear simulations without (Fig. 6) and with (Fig. 7) roll feedback;
    with ``history`` (``"csv"`` or ``"mat"``) their runs' histories beside
    (:func:`write_histories`)."""
    k = _damping_k(sc, res)
    t = time.perf_counter()
    S0 = simulate.simulate(sc, {"k": 0.0, "knut": 0.0}, progress=prog)
    S1 = simulate.simulate(sc, {"k": k, "knut": 0.0}, progress=prog)
    prog(f"fig6, fig7: nonlinear simulations, {sc.duration:g} s each "
         f"({time.perf_counter() - t:.2f} s)")
    w = sc.initial_rate
    ic = f"initial body rate ({w[0]:g}, {w[1]:g}, {w[2]:g}) rad/s about (yaw, roll, pitch)"
    why = ("k moves no pole: nothing couples nutation to the wheel"
           if res.pd.damping.uncoupled else "sign computed: damps nutation")
    paths = [
        _sim_figure(f"Fig. 6: pitch control only (k = 0), KP = {sc.kp:g}, KD = {sc.kd:g}\n{ic}",
                    [(S0, "k = 0", {"color": "C0", "lw": 1})], sc,
                    out / "fig6_sim_pitch_only.png"),
        _sim_figure(f"Fig. 7: pitch and roll control, k = {k:g} ({why}), KP = {sc.kp:g}, "
                    f"KD = {sc.kd:g}\n{ic}",
                    [(S0, "k = 0 (Fig. 6)", {"color": "0.7", "lw": 0.8}),
                     (S1, f"k = {k:g}", {"color": "C3", "lw": 1})], sc,
                    out / "fig7_sim_roll_feedback.png")]
    prog(f"wrote {paths[0].name}, {paths[1].name} (and their .csv)")
    write_histories(paths[0], [("k = 0", S0)], sc.units, history, prog)
    write_histories(paths[1], [("k = 0", S0), (f"k = {k:g}", S1)], sc.units, history, prog)
    return paths


# --------------------------------------------------------------------------
# Fig. 8
# --------------------------------------------------------------------------

@dataclass
class KnutLocus:
    """What Fig. 8 shows: (41) over ``sweep`` (``locus``), the roots at
    ``K_nut = 0`` and at the design, ``boundaries`` ``[(K_nut, roots)]`` at
    the finite stability boundaries, the time of the sweep."""
    sweep: Sweep
    locus: object
    at0: np.ndarray
    at_design: np.ndarray
    boundaries: list
    seconds: float


def knut_locus(sc, res, n=10000):
    """The root locus of (41) in ``K_nut`` over :func:`knut_sweep` (:class:`KnutLocus`)."""
    sw = knut_sweep(sc, res)
    t = time.perf_counter()
    L = locus.in_knut(sc, sw.values(n))
    secs = time.perf_counter() - t
    return KnutLocus(sw, L, locus.in_knut(sc, [0.0]).roots[0],
                     locus.in_knut(sc, [sc.knut]).roots[0],
                     [(b, locus.in_knut(sc, [b]).roots[0]) for b in sw.boundaries if b != 0],
                     secs)


def draw_knut_locus(sc, res, d):
    """Fig. 8 from the computed :class:`KnutLocus` ``d``; returns the figure."""
    plt = _plt()
    sw = d.sweep
    norm = _norm(sw.lo, sw.hi)
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.8))
    wn = res.nutation_frequency
    marks = [(d.at0, "kx", {"ms": 7, "label": "K_nut = 0"}),
             (d.at_design, "ko", {"mfc": "none", "ms": 6,
                                  "label": f"K_nut = {sc.knut:g} (design)"})] + [
        (r, "r*", {"ms": 9, "label": f"K_nut = {b:.6g} (stability boundary, exact)"})
        for b, r in d.boundaries]
    cmap = "coolwarm" if sw.lo < 0 < sw.hi else "viridis"
    for ax, title in zip(axs, ("all poles", "nutation and pitch region")):
        mappable = _locus_panel(ax, d.locus, cmap, norm, title, marks)
    axs[0].legend(fontsize=7)
    axs[1].set_xlim(-2.2 * wn, 0.6 * wn)
    axs[1].set_ylim(-0.1 * wn, 3.5 * wn)
    fig.colorbar(mappable, ax=axs, label=f"K_nut ({sc.unit_labels['knut']})", shrink=0.85)
    extra = f"; {'; '.join(sw.notes)}" if sw.notes else ""
    fig.suptitle(f"Fig. 8: root locus of (41) in K_nut (tau1 = {sc.tau1:g} s, tau2 = "
                 f"{sc.tau2:g} s, KP = {sc.kp:g}, KD = {sc.kd:g})\nasymptotically stable for "
                 f"{sw.stable_text}{extra}", fontsize=9)
    return fig


def fig8_root_locus_knut(sc, res, out, prog, n=10000):
    """Root locus of (41) in K_nut (the paper's Fig. 8), over :func:`knut_sweep`
    (the sign(s) where the stable set lies; boundaries marked)."""
    d = knut_locus(sc, res, n)
    prog(f"fig8: root locus of (41), {n} values of K_nut in [{d.sweep.lo:.4g}, "
         f"{d.sweep.hi:.4g}] ({d.seconds:.2f} s)")
    return _write(draw_knut_locus(sc, res, d), out, "fig8_root_locus_knut.png", prog,
                  bbox_inches="tight", data=root_columns("knut", d.locus.values, d.locus.roots))


# --------------------------------------------------------------------------
# The tuned design against the configured ones
# --------------------------------------------------------------------------

@dataclass
class TunedComparison:
    """What the two ``tuned_*`` figures show: the tune ``result``, the
    ``designs`` compared (``[(name, Design, worst-case damping, colour)]``:
    the tuned one, then the configured ones stable at every corner), each
    one's closed-loop poles at every corner (orbit-rate pair left out) and
    the largest of their magnitudes."""
    result: object
    designs: list
    poles: list
    rmax: float


def tuned_comparison(sc, result):
    """The poles over the box of the tuned and the configured designs (:class:`TunedComparison`)."""
    designs = [("tuned", result.design, result.worst_case_damping_ratio, "C3")]
    for b, col in zip([b for b in result.baselines if b.stable_at_all_corners],
                      ("C0", "C2", "C1")):
        designs.append((b.name, b.design, b.worst_case_damping_ratio, col))
    box = tune.corners(sc)
    poles, rmax = [], 0.0
    for _, design, _, _ in designs:
        _, _, _, roots = tune.evaluate(sc, [design], box, return_roots=True)
        R = np.concatenate(roots[0])
        R = R[np.abs(R) >= 2 * sc.omega_0]
        rmax = max(rmax, np.max(np.abs(R)))
        poles.append(R)
    return TunedComparison(result, designs, poles, rmax)


def tuned_poles_titles(r, compared="vs configured designs"):
    """The titles of ``tuned_poles.png`` for a tune result ``r``: ``(axes,
    figure)``, the corners counted and the box listed as ``tune`` used them;
    ``compared`` says what the tuned design is drawn beside (:func:`compared_text`)."""
    g = r.design
    unc = tune.box_text(r.uncertainty, r.uncertainty_absolute, r.box_defaults)
    return (f"closed-loop poles at the {r.corners} corners (orbit-rate pair not shown)",
            f"{'Tuned' if r.certified else 'Best (NOT certified)'} design (k = {g.k:.4g}, "
            f"K_nut = {g.knut:.4g}, tau1 = {g.tau1:.4g} s, tau2 = {g.tau2:.4g} s)\n"
            f"{compared}; box {unc}")


def draw_tuned_poles(sc, d):
    """The closed-loop poles at the corners, tuned vs configured; returns the figure."""
    plt = _plt()
    fig, axs = plt.subplots(1, 2, figsize=(12, 5))
    for (name, _, z, col), R in zip(d.designs, d.poles):
        for ax in axs:
            ax.scatter(R.real, R.imag, s=9, color=col, alpha=0.7, lw=0,
                       label=f"{name}: worst-case damping {z:.3f}")
    for ax in axs:
        for name, _, z, col in d.designs:
            if z > 0:
                th = math.acos(min(z, 1.0))
                ax.plot([0, -d.rmax * math.cos(th)], [0, d.rmax * math.sin(th)], color=col,
                        lw=0.6, ls="--")
        ax.axvline(0, color="k", lw=0.6)
        ax.set_xlabel("real part (1/s)")
        ax.set_ylabel("imaginary part (rad/s)")
        ax.grid(True, lw=0.3)
    top, sup = tuned_poles_titles(d.result, compared_text(d))
    axs[0].set_title(top, fontsize=9)
    handles, labels = axs[0].get_legend_handles_labels()
    axs[1].set_xlim(-0.4 * d.rmax, 0.02 * d.rmax)
    axs[1].set_ylim(0, 0.6 * d.rmax)
    axs[1].set_title("zoom; dashed: worst-case damping ray", fontsize=9)
    fig.suptitle(sup, fontsize=9)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    fig.legend(handles, labels, loc="lower center", fontsize=7.5, ncol=1, frameon=False)
    return fig


def compared_text(d):
    """What the tuned figures compare the tuned design with: the configured
    designs of :class:`TunedComparison` ``d`` stable at every corner, or that
    there is none (then none is drawn)."""
    n = len(d.designs) - 1
    if n == 0:
        return "(no configured design is stable at every corner: none drawn)"
    return f"vs the {n} configured design{'s' if n > 1 else ''} stable at every corner"


def draw_tuned_simulation(sc, designs, sims, d=None):
    """Nonlinear simulations ``sims`` (one per entry of ``designs``; ``d``
    the :class:`TunedComparison`, for the title); returns the figure."""
    what = "vs configured designs" if d is None else compared_text(d)
    fig, axs = _sim_axes(_plt(), f"Nonlinear simulation: tuned design {what} (nominal plant)")
    for (name, _, _, col), S in zip(reversed(designs), reversed(sims)):
        _plot_sim(axs, S, name, sc, color=col, lw=1.0 if name == "tuned" else 0.8)
    axs[0].legend(fontsize=6.5)
    fig.tight_layout()
    return fig


def tuned_figures(sc, out, prog, budget=6000, stream=None, history=None):
    """Poles over the uncertainty box and a simulation: tuned vs configured
    designs (with ``history``, the runs' histories beside: :func:`write_histories`)."""
    from derive.analysis.design import regions
    why = regions.uncoupled(sc)
    if why is not None:
        prog(f"tuned: tuned_poles.png, tuned_simulation.png not written: {why} (nothing "
             "to tune)")
        return []
    prog(f"tune: budget {budget} designs (progress below)")
    r = tune.tune(sc, budget=budget, progress=stream)
    prog(f"tune: worst-case damping {r.worst_case_damping_ratio:.4f} ({r.seconds:.1f} s)")
    d = tuned_comparison(sc, r)
    poles = []
    for (name, _, _, _), R in zip(d.designs, d.poles):
        poles += [(f"{name}_re", R.real), (f"{name}_im", R.imag)]
    p1 = _write(draw_tuned_poles(sc, d), out, "tuned_poles.png", prog, data=poles)
    sims = [simulate.simulate(sc, design) for _, design, _, _ in d.designs]
    runs = [(n, S) for (n, *_), S in zip(d.designs, sims)]
    p2 = _write(draw_tuned_simulation(sc, d.designs, sims, d), out, "tuned_simulation.png", prog,
                data=_sim_columns(runs))
    write_histories(p2, runs, sc.units, history, prog)
    return [p1, p2]


def make_figures(sc, out=None, only=None, quick=False, stream=sys.stderr, history=None):
    """Write the figures; returns their paths.

    Parameters
    ----------
    sc : Spacecraft
    out : path, optional
        Folder (default :data:`DEFAULT_OUT`, ``figures`` in the working
        directory; ``make figures`` passes ``generated/figures``), checked
        by :func:`prepare_out` before any work.
    only : iterable of str, optional
        Subset of ``fig2, fig4, fig5, fig6, fig7, fig8, tuned, pointing, loop``.
    quick : bool
        Fewer sweep points and a small tuning budget (for tests).
    history : {None, "csv", "mat"}
        Also write the time history of every run of the simulation figures
        (:data:`SIMULATION_FIGURES`) beside them, ``<figure>_history_<run>.csv``
        or ``.mat`` (:mod:`derive.analysis.sim.history`).

    Raises
    ------
    InputError
        For an unknown figure name.
    OutputError
        For an output folder that cannot be used (:func:`prepare_out`) or a
        figure that cannot be written.
    NumericalError
        When a simulation cannot be completed (:func:`simulate.simulate`).
    """
    sel = set(only or NAMES)
    bad = sel - set(NAMES)
    if bad:
        raise InputError(f"unknown figure(s) {', '.join(sorted(bad))}; choose from "
                         f"{', '.join(NAMES)}")
    _check_history(history, sel)
    out = prepare_out(out)
    if sel & {"fig6", "fig7", "tuned"}:    # the simulations' inputs, before any long work
        simulate.check_inputs(sc)
    prog = _Progress(stream)
    n = 1000 if quick else 10000
    prog(f"figures for {sc.name} -> {display_path(out)}/")
    res = an.analyze(sc)
    prog("exact analysis (stability boundaries) done")
    paths = []
    if "fig2" in sel:
        paths.append(fig2_bode(sc, res, out, prog))
    if "fig4" in sel:
        paths.append(fig4_root_locus_k(sc, res, out, prog, n=n))
    if "fig5" in sel:
        paths.append(fig5_root_locus_ixz(sc, res, out, prog, n=max(n // 2, 200)))
    if sel & {"fig6", "fig7"}:
        ps = fig6_7_simulations(sc, res, out, prog, history)
        paths += [p for p, nm in zip(ps, ("fig6", "fig7")) if nm in sel]
    if "fig8" in sel:
        paths.append(fig8_root_locus_knut(sc, res, out, prog, n=n))
    if "tuned" in sel:
        paths += tuned_figures(sc, out, prog, budget=300 if quick else 6000, stream=stream,
                               history=history)
    if "pointing" in sel:
        paths += figures_pointing.pointing_figures(sc, out, prog, quick=quick, stream=stream,
                                                   history=history)
    if "loop" in sel:
        paths.append(figures_margins.loop_bode(sc, res, out, prog))
    prog(f"done: {len(paths)} figures")
    return paths
