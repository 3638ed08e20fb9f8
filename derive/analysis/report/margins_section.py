"""The margins section of ``analyze`` (beyond the paper): the gain, phase and
delay margins (:mod:`derive.analysis.loops.margins`) of the paper's loops
(31) and (41), of the combined law (the design the flight code flies; with the
tilt loop closed for a tilt design), all broken at the wheel command
``h_dot``, and of the tilt loop broken at the pivot command ``eta_dot`` (a
tilt design), on the nominal plant and, worst case, over the corners of the
uncertainty box ``tune`` uses (:func:`derive.analysis.design.tune_box.corners`).
"""
import dataclasses
from dataclasses import dataclass
from typing import Optional

import numpy as np

from derive.analysis.design import tune_box
from derive.analysis.loops import margins as mg
from derive.analysis.plant.types import Design, Record
from derive.errors import InputError

#: The convention, as printed and in the JSON.
CONVENTION = ("L(s) = -C(s) P(s), the loop broken at the command (h_dot; eta_dot for the tilt "
              "loop), the other loop closed; the closed loop is 1 + L = 0; a gain factor g "
              "scales the whole law; the ideal continuous law (no sampling, no derivative filter)")

#: The loops whose margins are also taken over the box: the design's.
BOX_LOOPS = ("combined", "tilt")

#: The box's ``error`` of the other loops (not printed).
NOT_BOXED = "not evaluated (the design's loops only)"

#: What each loop is, for display.
TITLES = {"pd": "(31) PD + roll", "nutation": "(41) network, k = 0",
          "combined": "combined law (the design)", "tilt": "tilt loop"}


@dataclass(frozen=True)
class Worst:
    """The worst value of one margin over the box and the corner it is at
    (``corner``: ``{name: -1 or +1}``; ``value``, ``corner`` None: unbounded
    at every corner)."""
    value: Optional[float]
    frequency: Optional[float]
    corner: Optional[dict]

    def to_json(self):
        return {"value": self.value, "frequency": self.frequency, "corner": self.corner}


@dataclass(frozen=True)
class BoxMargins(Record):
    """The margins of one loop over the box's corners: how many, how many are
    unstable (the first of them), the worst of each margin when every corner
    is stable (``gain_lower``, ``gain_upper``: factors; ``phase``: deg;
    ``delay``: s); ``error`` says why there are none (the box could not be
    formed, or the nominal loop is not stable: its margins are moot)."""
    corners: int
    names: tuple
    unstable: int
    unstable_corner: Optional[dict]
    gain_lower: Optional[Worst]
    gain_upper: Optional[Worst]
    phase: Optional[Worst]
    delay: Optional[Worst]
    error: Optional[str] = None


@dataclass(frozen=True)
class LoopMargins(Record):
    """One loop: its nominal :class:`~derive.analysis.loops.margins.Margins`
    and its :class:`BoxMargins`."""
    loop: str
    title: str
    broken_at: str
    nominal: mg.Margins
    box: BoxMargins


@dataclass(frozen=True)
class MarginsSection(Record):
    """The ``margins`` object of ``analyze --json``; ``error`` says why no
    margin was computed (a plant or design beyond double precision), else None."""
    convention: str
    loops: tuple
    error: Optional[str] = None


def corner_plants(sc):
    """``(plants, signs, names)``: the box's corners around ``sc`` as
    :class:`~derive.analysis.plant.types.Plant` (the paper's model or the
    general one, as ``sc``), their sign rows and the names of the columns."""
    P, H, signs = tune_box.corners(sc)
    names = tune_box.box_names(sc)
    cols = (("Ix", "Iy", "Iz", "Ixy", "Ixz", "Iyz") if sc.general else ("Ix", "Iy", "Iz", "Ixz"))
    plants = [dataclasses.replace(sc.plant, h=float(h), **{n: float(v) for n, v in zip(cols, p)})
              for p, h in zip(P, H)]
    return plants, signs, names


def _worst(ms, corners, item, pick):
    """The :class:`Worst` of ``item(m) -> (order, value, frequency)`` over
    the corners, ``pick`` (min or max) on ``order``."""
    order, value, w, c = pick(((*item(m), c) for m, c in zip(ms, corners)),
                              key=lambda t: t[0])
    return Worst(value, w, None if value is None else c)


def _box(ms, signs, names):
    corners = [{n: int(s) for n, s in zip(names, row)} for row in signs]
    bad = [c for m, c in zip(ms, corners) if not m.stable]
    if bad:
        return BoxMargins(len(ms), tuple(names), len(bad), bad[0], None, None, None, None)
    none = (np.inf, None, None)
    lower = _worst(ms, corners, lambda m: (m.gain_range[0], m.gain_range[0],
                                           m.lower_frequency), max)
    upper = _worst(ms, corners, lambda m: none if m.gain_range[1] is None else
                   (m.gain_range[1], m.gain_range[1], m.upper_frequency), min)
    pm = _worst(ms, corners, lambda m: none if m.phase_margin is None else
                (abs(m.phase_margin.phase_margin_deg), m.phase_margin.phase_margin_deg,
                 m.phase_margin.frequency), min)
    dm = _worst(ms, corners, lambda m: none if m.delay_margin is None else
                (m.delay_margin.delay_margin, m.delay_margin.delay_margin,
                 m.delay_margin.frequency), min)
    return BoxMargins(len(ms), tuple(names), 0, None, lower, upper, pm, dm)


def margins_section(sc):
    """The :class:`MarginsSection` of the spacecraft ``sc``: the loops
    (31), (41), the combined law and, for a tilt design, the tilt loop, on
    the nominal plant; the design's loops (:data:`BOX_LOOPS`) also over the box."""
    try:
        return _margins_section(sc)
    except (np.linalg.LinAlgError, FloatingPointError, ValueError, ZeroDivisionError) as e:
        return MarginsSection(CONVENTION, (), f"not computed: the loop's frequency response "
                                              f"is not finite in double precision ({e})")


def _margins_section(sc):
    d = Design.of(sc.design)
    try:
        box, err = corner_plants(sc), None
    except InputError as e:
        box, err = None, f"not formed: {e}"
    out = []
    for loop in mg.LOOPS:
        if loop == "tilt" and not d.tilt:
            continue
        nominal = mg.margins(sc.plant, d, loop)
        why = (NOT_BOXED if loop not in BOX_LOOPS else err or
               (None if nominal.stable else "not evaluated: the nominal loop is not stable"))
        if why is not None:
            bm = BoxMargins(0, (), 0, None, None, None, None, None, why)
        else:
            bm = _box(mg.margins_over(box[0], d, loop), box[1], box[2])
        out.append(LoopMargins(loop, TITLES[loop], mg.BROKEN_AT[loop], nominal, bm))
    return MarginsSection(CONVENTION, tuple(out))


# --------------------------------------------------------------------------
# Text
# --------------------------------------------------------------------------

def corner_text(c):
    return " ".join(f"{n}{'+' if s > 0 else '-'}" for n, s in c.items())


def _factor(g, w):
    if g is None:
        return "unbounded"
    if g == 0:
        return "0 (none below)"
    return f"{g:.4g} ({20 * np.log10(g):+.2f} dB, at {w:.4e} rad/s)"


def _nominal_lines(m):
    if not m.stable:
        ivs = " or ".join(f"{lo:.4g} < g" + ("" if hi is None else f" < {hi:.4g}")
                          for lo, hi in m.stable_gain_factors) or "no g > 0"
        return [f"    NOT asymptotically stable; stable for gain factors: {ivs}"]
    lo, hi = m.gain_range
    L = [f"    gain margin: g from {_factor(lo, m.lower_frequency)} to "
         f"{_factor(hi, m.upper_frequency)}"]
    pm, dm = m.phase_margin, m.delay_margin
    if pm is None:
        L.append("    phase margin: no gain crossover (|L| never 1)")
    else:
        lead = (f", negative: a phase lead of {-pm.phase_margin_deg:.2f} deg puts poles on the "
                "axis" if pm.phase_margin_deg < 0 else "")
        L.append(f"    phase margin {pm.phase_margin_deg:.2f} deg at {pm.frequency:.4e} rad/s "
                 f"(smallest |PM| of {len(m.gain_crossovers)} crossover(s){lead}); delay margin "
                 f"{dm.delay_margin:.4g} s at {dm.frequency:.4e} rad/s")
    return L


def _box_lines(b):
    if b.error == NOT_BOXED:
        return []
    if b.error is not None:
        return [f"    box: {b.error}"]
    if b.unstable:
        return [f"    box: unstable at {b.unstable} of {b.corners} corners "
                f"(e.g. {corner_text(b.unstable_corner)})"]
    gl, gu, pm, dm = b.gain_lower, b.gain_upper, b.phase, b.delay
    lo = "0" if gl.value == 0 else f"{gl.value:.4g} ({corner_text(gl.corner)})"
    hi = "unbounded" if gu.value is None else f"{gu.value:.4g} ({corner_text(gu.corner)})"
    L = [f"    worst of {b.corners} corners: g from {lo} to {hi}"]
    if pm.value is not None:
        L.append(f"      phase margin {pm.value:.2f} deg ({corner_text(pm.corner)}); delay "
                 f"margin {dm.value:.4g} s ({corner_text(dm.corner)})")
    return L


def format_lines(sec):
    """The text of the section (no unit system: dB, deg, rad/s, s)."""
    if sec is None:
        return []
    import textwrap
    L = [""] + textwrap.wrap("Margins (beyond the paper): " + sec.convention, 100,
                             subsequent_indent="  ")
    if sec.error is not None:
        L.append(f"  {sec.error}")
    for lm in sec.loops:
        L.append(f"  {lm.title}, broken at {lm.broken_at}: "
                 f"{'stable' if lm.nominal.stable else 'NOT stable'} (nominal)")
        L += _nominal_lines(lm.nominal) + _box_lines(lm.box)
    return L
