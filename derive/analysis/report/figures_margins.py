"""``loop_bode.png`` (beyond the paper): the Bode magnitude and phase of the
design's loop transfer function ``L(j w) = -C P`` broken at the wheel
command ``h_dot`` (:mod:`derive.analysis.loops.margins`), on the nominal plant
and at the box corner of the smallest phase margin, and of the tilt loop
broken at ``eta_dot`` for a tilt design, with the margins marked: the gain
margin's factors at the phase crossovers, the phase margin at the gain
crossovers. The numbers go to ``loop_bode.csv`` beside it. Fig. 2 stays the
paper's plant-only Bode magnitude."""
import numpy as np

from derive.analysis.loops import margins as mg
from derive.analysis.plant.types import Design
from derive.analysis.report import margins_section as msec
from derive.analysis.report.figure_files import plt as _plt, write as _write

#: The file name.
NAME = "loop_bode.png"


def _phase(L):
    """``arg L`` in deg wrapped to ``(-360, 0]`` (so -180 is in the middle),
    NaN where it wraps (no vertical line)."""
    ph = -((-np.degrees(np.angle(L))) % 360.0)
    ph[1:][np.abs(np.diff(ph)) > 180] = np.nan
    return ph


def curves(sc, res):
    """``[(label, key, loop entry, w, L(j w))]`` (``key``: the CSV's name of
    the curve, no commas): the design's loop on the nominal
    plant, at the worst-phase-margin corner (when the box gives one), and the
    tilt loop (a tilt design)."""
    d = Design.of(sc.design)
    out = []
    for lm in res.margins.loops:
        if lm.loop not in msec.BOX_LOOPS:
            continue
        t = mg.loop_transfer(sc.plant, d, lm.loop)
        w = mg.frequency_grid(t)
        what = "" if lm.nominal.stable else " (NOT stable: no margins)"
        out.append((f"{lm.title}, at {lm.broken_at}, nominal{what}",
                    f"{lm.loop} at {lm.broken_at} nominal", lm, w, t.at(w)))
        ph = lm.box.phase
        if ph is not None and ph.value is not None:
            plants, signs, names = msec.corner_plants(sc)
            row = [i for i, sg in enumerate(signs)
                   if all(int(v) == ph.corner[n] for n, v in zip(names, sg))][0]
            tc = mg.loop_transfer(plants[row], d, lm.loop)
            corner = msec.corner_text(ph.corner)
            out.append((f"{lm.title}, corner {corner}",
                        f"{lm.loop} at {lm.broken_at} corner {corner}", None, w, tc.at(w)))
    return out


def _marks(axm, axp, m, colour):
    """The margins of ``m`` (:class:`~derive.analysis.loops.margins.Margins`) on the panels."""
    if not m.stable:
        return
    for g, w in zip(m.gain_range, (m.lower_frequency, m.upper_frequency)):
        if g and w:
            db = -20 * np.log10(g)
            axm.plot([w, w], [0, db], color=colour, lw=2.2, alpha=0.6)
            axm.annotate(f"GM {-db:+.1f} dB", (w, db / 2), fontsize=7, color=colour)
    for c in m.gain_crossovers:
        ph = -((-c.phase_deg) % 360.0)
        axp.plot([c.frequency, c.frequency], [-180, ph], color=colour, lw=2.2, alpha=0.6)
        axp.annotate(f"PM {c.phase_margin_deg:.1f} deg", (c.frequency, (ph - 180) / 2),
                     fontsize=7, color=colour)


def draw(sc, res):
    """The figure and its CSV columns."""
    plt = _plt()
    fig, (axm, axp) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    cols = []
    for i, (label, key, lm, w, L) in enumerate(curves(sc, res)):
        colour = f"C{i}"
        with np.errstate(divide="ignore"):
            mag = 20 * np.log10(np.abs(L))
        ph = _phase(L)
        axm.semilogx(w, mag, color=colour, lw=1.1, ls="-" if lm else "--", label=label)
        axp.semilogx(w, ph, color=colour, lw=1.1, ls="-" if lm else "--")
        if lm is not None:
            _marks(axm, axp, lm.nominal, colour)
        cols += [(f"{key}: omega_rad_s", w), (f"{key}: magnitude_db", mag),
                 (f"{key}: phase_deg", ph)]
        if lm is not None:
            m = lm.nominal
            cols += [(f"{key}: gain_crossover_rad_s", [c.frequency for c in m.gain_crossovers]),
                     (f"{key}: phase_margin_deg", [c.phase_margin_deg for c in m.gain_crossovers]),
                     (f"{key}: phase_crossover_rad_s", [c.frequency for c in m.phase_crossovers]),
                     (f"{key}: gain_factor", [c.gain_factor for c in m.phase_crossovers])]
    axm.axhline(0, color="0.4", lw=0.8)
    axp.axhline(-180, color="0.4", lw=0.8)
    axm.set_ylabel("|L(j w)| (dB)")
    axp.set_ylabel("arg L(j w) (deg, in (-360, 0])")
    axp.set_xlabel("frequency (rad/s)")
    axp.set_ylim(-360, 0)
    axm.set_title(f"Loop transfer function L = -C P and its margins, {sc.name}\n"
                  "(ideal continuous law; 1 + L = 0 is the closed loop)", fontsize=9)
    for ax in (axm, axp):
        ax.grid(True, which="both", lw=0.3)
    axm.legend(fontsize=7)
    fig.tight_layout()
    return fig, cols


def loop_bode(sc, res, out, prog):
    """Write ``loop_bode.png`` and ``loop_bode.csv`` into ``out``."""
    fig, cols = draw(sc, res)
    return _write(fig, out, NAME, prog, data=cols)
