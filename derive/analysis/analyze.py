"""``python -m derive analyze``: the design numbers of one spacecraft.

Open-loop modes (22), the closed-loop poles and damping of (31) and (41), the
sign of ``k`` that damps nutation (sensitivity of the nutation root at
``k = 0``, :func:`derive.model.closed_loop.damping_sign`), and the exact
stability ranges: the ``k`` interval of (31) at the given ``KP, KD`` and the
critical ``K_nut`` of (41) at the given ``tau1, tau2``, from the Hurwitz
determinants of the characteristic polynomials (:mod:`derive.model.stability`).

The polynomials are the generated CasADi functions replayed in exact
rational arithmetic (:mod:`derive.analysis.exact`); poles are
:func:`derive.model.numeric.roots` of those exact polynomials (deterministic).
Every pole and every boundary crossing is named from its eigenvector
(:mod:`derive.analysis.modes`: participation of the yaw/roll, pitch and
network states), and the nutation root whose sensitivity gives the sign of
``k`` is the one named "nutation" at ``k = 0``. When ``dCL/dk`` of (31)
vanishes identically (``Ixz = 0`` at ``eta = 0``: nothing couples nutation
to the wheel) no sign is reported, and the reason is (``k_damping_reason``).
"""
import math

import numpy as np
import sympy as sp

from derive.model import closed_loop, numeric, paper, stability
from derive.model.symbols import k as K, knut as KNUT, s as S
from derive.analysis import equilibrium, exact, modes

def _pair(z):
    return [float(z.real), float(z.imag)]


def _zeta(z):
    m = abs(z)
    return None if m == 0 else float(-z.real / m) + 0.0   # + 0.0: no -0.0


def _finite(v):
    return None if v is None or not math.isfinite(v) else float(v)


def _interval(iv):
    return None if iv is None else [_finite(iv[0]) if math.isfinite(iv[0]) else None,
                                    _finite(iv[1]) if math.isfinite(iv[1]) else None]


def _crossing_mode(sc, loop, gain, value, freq, omega_nut):
    """Name (from the eigenvector, :mod:`modes`) of the pole that crosses the
    imaginary axis at ``+- i freq`` when the gain ``gain`` of ``loop`` is ``value``."""
    A = modes.state_matrix(sc, loop, **{gain: float(value)})
    lam = np.linalg.eigvals(A)
    z = lam[np.argmin(np.abs(lam - 1j * abs(freq)))]
    return modes.label(sc, [z], loop, omega_nut, **{gain: float(value)})[0].name


def _boundaries(sc, res, gain, loop, omega_nut):
    out = []
    for b in res.boundaries:
        d = {gain: b.value, "conditions": b.conditions, "kind": b.kind, "edge": b.edge}
        if b.crossing_frequency is not None:
            d["crossing_frequency"] = b.crossing_frequency
            d["mode"] = ("real root through s = 0" if b.kind == "zero root" else
                         _crossing_mode(sc, loop, gain, b.value, b.crossing_frequency,
                                        omega_nut))
        out.append(d)
    return out


def _poles(expr):
    rs = numeric.roots(expr, {})
    return sorted(rs, key=lambda z: (-abs(z), z.imag))


def _pole_rows(ms):
    return [{"pole": _pair(m.pole), "damping_ratio": _zeta(m.pole), "mode": m.name}
            for m in ms]


def _shares(ms):
    return [dict(zip(("yaw_roll", "pitch", "network"), m.shares)) for m in ms]


def _sign_reason(sc, sign, uncoupled):
    """Why the sign of ``k`` that damps nutation is what it is (one line)."""
    if uncoupled:
        if sc.kp == 0 and sc.kd == 0:
            return ("k does not act on (31): it multiplies KP + KD s = 0, so no sign of k "
                    "damps nutation")
        why = ("Ixz = 0 and eta = 0, so the wheel torque does not reach roll: B(s) = 0 "
               "in (24)" if sc.Ixz == 0 and sc.eta == 0 else
               "the roll response to the wheel torque is identically zero")
        return (f"nothing couples nutation to the wheel ({why}); d CL/dk = 0 identically in "
                "(31), so k moves no pole and no sign of k damps nutation")
    if sign == 0:
        return "d Re s_nut / dk = 0 at k = 0 (to double precision): no sign is preferred"
    return (f"d Re s_nut / dk {'<' if sign > 0 else '>'} 0 at k = 0: small k of sign "
            f"{sign:+d} moves the nutation pair left")


def _is_paper_spacecraft(sc):
    ref = paper.TABLE_I_PARAMETERS
    return all(math.isclose(float(getattr(sc, n)), float(ref[n]), rel_tol=1e-12)
               for n in ("Ix", "Iy", "Iz", "Ixz", "h", "omega_0")) and sc.eta == 0


def analyze(sc):
    """All numbers of ``analyze`` for the :class:`~derive.analysis.config.Spacecraft`
    ``sc``, as a JSON-ready dict (poles as ``[re, im]`` pairs, rad/s)."""
    p, h, eta = sc.p, sc.h, sc.eta
    ol_poles = modes.open_loop_poles(sc)
    omega_0 = float(sc.omega_0)
    omega_nut = modes.nutation_frequency(poles=ol_poles)
    ol_modes = modes.label(sc, ol_poles, "open", omega_nut)
    # (31), k free
    cl31 = exact.charpoly_pd(p, h, eta, sc.kp, sc.kd, K)
    res31 = stability.stable_gain_set(cl31, K)
    # Item: does k act at all? d CL/dk = (KP + KD s) (roll numerator) of (31);
    # identically zero when nothing couples nutation to the wheel.
    uncoupled = sp.expand(sp.diff(cl31, K)) == 0
    # the nutation root at k = 0, named from its eigenvector
    nut0 = modes.find(sc, _poles(cl31.subs(K, 0)), "pd", "nutation", omega_nut, k=0.0)
    dsign = closed_loop.damping_sign(cl31, K, omega_nut if nut0 is None else abs(nut0.imag))
    sens, root0, sign = dsign.sensitivity, dsign.root, dsign.sign
    nz = [abs(b.value) for b in res31.boundaries if b.value != 0]
    tiny = sp.Rational(min(nz) / 1000 if nz else 1e-6).limit_denominator(10**12)
    sign_ok = bool(sign != 0 and res31.contains(sign * tiny))
    k_val = exact.exact_number(sc.k)
    poles31 = _poles(cl31.subs(K, k_val))
    modes31 = modes.label(sc, poles31, "pd", omega_nut)
    stable31 = res31.contains(k_val)
    # (41), knut free
    cl41 = exact.charpoly_nutation(p, h, eta, sc.kp, sc.kd, KNUT, sc.tau1, sc.tau2)
    res41 = stability.stable_gain_set(cl41, KNUT)
    kn_val = exact.exact_number(sc.knut)
    poles41 = _poles(cl41.subs(KNUT, kn_val))
    modes41 = modes.label(sc, poles41, "nutation", omega_nut)
    stable41 = res41.contains(kn_val)
    crit = stability.critical_from(res41)
    kn_range = stability.pick_interval(res41, sc.knut)
    w0 = exact.exact_number(sc.omega_0)
    orbit_factor = sp.Poly(S**2 + w0**2, S)

    def on_axis(expr):
        """Exact: does s^2 + omega_0^2 divide the polynomial?"""
        return bool(sp.rem(sp.Poly(sp.expand(expr), S), orbit_factor).is_zero)
    k_range = stability.pick_interval(res31, sc.k)

    def orbit(ms):
        o = [m.pole for m in ms if m.name == "orbit-rate" and m.pole.imag > 0]
        if not o:
            return None
        z = o[0]
        return {"pole": _pair(z), "real_part": float(z.real),
                "time_constant": (None if z.real == 0 else float(-1.0 / z.real))}

    out = {
        "spacecraft": {"name": sc.name, "source": sc.source, "units": sc.units,
                       "Ix": sc.Ix, "Iy": sc.Iy, "Iz": sc.Iz, "Ixz": sc.Ixz,
                       "omega_0": sc.omega_0, "h": sc.h, "eta": sc.eta},
        "design": sc.gains(),
        "orbit_rate": omega_0,
        "nutation_frequency": float(omega_nut),
        "nutation_period": float(2 * math.pi / omega_nut),
        "nutation_frequency_estimate": float(abs(sc.h) / math.sqrt(sc.Ix * sc.Iy)),
        "open_loop_poles": [_pair(z) for z in ol_poles],
        "open_loop": _pole_rows(ol_modes),
        "open_loop_mode_participation": _shares(ol_modes),
        "pd": {
            "equation": "(31)",
            "kp": sc.kp, "kd": sc.kd, "k": sc.k,
            "poles": [_pair(z) for z in poles31],
            "damping_ratios": [_zeta(z) for z in poles31],
            "modes": [m.name for m in modes31],
            "mode_participation": _shares(modes31),
            "stable": bool(stable31),
            "orbit_pair": orbit(modes31),
            "orbit_pair_on_axis_at_k0": on_axis(cl31.subs(K, 0)),
            "k_damping_sign": sign,
            "k_damping_sensitivity": _pair(sens),
            "k_damping_uncoupled": bool(uncoupled),
            "k_damping_reason": _sign_reason(sc, sign, uncoupled),
            "k_damping_sign_small_k_stable": sign_ok,
            "nutation_pole_at_k0": _pair(root0),
            "k_stable_range": _interval(k_range),
            "k_stable_range_is_open": True,
            "k_stable_intervals": [_interval(iv) for iv in res31.intervals],
            "k_boundaries": _boundaries(sc, res31, "k", "pd", omega_nut),
        },
        "nutation_network": {
            "equation": "(41)",
            "knut": sc.knut, "tau1": sc.tau1, "tau2": sc.tau2, "kp": sc.kp, "kd": sc.kd,
            "poles": [_pair(z) for z in poles41],
            "damping_ratios": [_zeta(z) for z in poles41],
            "modes": [m.name for m in modes41],
            "mode_participation": _shares(modes41),
            "stable": bool(stable41),
            "orbit_pair": orbit(modes41),
            "orbit_pair_on_axis_at_knut0": on_axis(cl41.subs(KNUT, 0)),
            "knut_critical": _finite(crit),
            "knut_critical_unbounded": crit is not None and not math.isfinite(crit),
            "knut_stable_range": _interval(kn_range),
            "knut_stable_intervals": [_interval(iv) for iv in res41.intervals],
            "knut_boundaries": _boundaries(sc, res41, "knut", "nutation", omega_nut),
        },
        "stability_rule": stability.RULE,
    }
    if _is_paper_spacecraft(sc):
        text = lambda v: v[0] if isinstance(v, tuple) else v
        out["paper"] = {"table_I_Gamma": text(paper.TABLE_I["Gamma"]),
                        "table_I_Delta": text(paper.TABLE_I["Delta"]),
                        "k_sign_stated": paper.PAPER_K_SIGN}
    if sc.eta != 0:
        # the eta-general loops are about the orbit frame held by the roll torque of c
        out["orbit_frame"] = equilibrium.orbit_frame_hold(sc)
    return out


# --------------------------------------------------------------------------
# Text table
# --------------------------------------------------------------------------

def _c(re, im, d=6):
    if im == 0:
        return f"{re: .{d}e}"
    return f"{re: .{d}e} ± {abs(im):.{d}e} i"


def _pole_table(poles, zetas, modes, indent="    "):
    lines = [f"{indent}{'pole (1/s)':<34}{'damping':>10}   mode"]
    seen = set()
    for (re, im), z, m in zip(poles, zetas, modes):
        key = (re, abs(im))
        if key in seen and im != 0:
            continue
        seen.add(key)
        zs = "-" if z is None else f"{z:.4g}"
        lines.append(f"{indent}{_c(re, im):<34}{zs:>10}   {m}")
    return lines


def _g(v, d=6):
    return "unbounded" if v is None else f"{v:.{d}g}"


def _orbit_line(o):
    tc = o["time_constant"]
    if tc is None:
        what = "on the imaginary axis"
    elif tc > 0:
        what = f"decay time constant {tc:.3g} s"
    else:
        what = f"GROWS, e-folding time {-tc:.3g} s"
    return f"  orbit-rate pair real part {o['real_part']:.4e} 1/s ({what})"


def _range(name, iv):
    lo, hi = iv
    if lo is None and hi is None:
        return f"every {name}"
    if lo is None:
        return f"{name} < {hi:.9g}"
    if hi is None:
        return f"{name} > {lo:.9g}"
    return f"{lo:.9g} < {name} < {hi:.9g}"


def format_table(r):
    """Readable text of an :func:`analyze` result."""
    sc, u = r["spacecraft"], r["spacecraft"]["units"]
    from derive.analysis.config import UNITS
    ul = UNITS[u]
    L = [f"{sc['name']}  ({sc['source']})",
         f"  Ix {sc['Ix']:g}  Iy {sc['Iy']:g}  Iz {sc['Iz']:g}  Ixz {sc['Ixz']:g} {ul['inertia']}"
         f"   omega_0 {sc['omega_0']:.6g} rad/s   h {sc['h']:g} {ul['momentum']}"
         f"   eta {sc['eta']:g} rad", ""]
    L.append("Open loop, Gamma (22) / det P(s)")
    nut = f"  nutation frequency  {r['nutation_frequency']:.6e} rad/s   period {r['nutation_period']:.1f} s" \
          f"   (|h|/sqrt(Ix Iy) = {r['nutation_frequency_estimate']:.4e})"
    L.append(nut)
    if "paper" in r:
        L.append(f"  paper, Table I: Gamma {r['paper']['table_I_Gamma']}; "
                 f"Delta {r['paper']['table_I_Delta']}")
    L.extend(_pole_table(r["open_loop_poles"],
                         [x["damping_ratio"] for x in r["open_loop"]],
                         [x["mode"] for x in r["open_loop"]]))
    pd = r["pd"]
    L += ["", f"PD + roll (31): kp {pd['kp']:g} {ul['kp']}, kd {pd['kd']:g} {ul['kd']}, k {pd['k']:g}"]
    L.extend(_pole_table(pd["poles"], pd["damping_ratios"], pd["modes"]))
    L.append(f"  asymptotically stable at k = {pd['k']:g}: {'yes' if pd['stable'] else 'NO'}")
    if pd["orbit_pair"]:
        L.append(_orbit_line(pd["orbit_pair"]))
    sgn = pd["k_damping_sign"]
    sr, si = pd["k_damping_sensitivity"]
    if pd["k_damping_uncoupled"]:
        L.append("  sign of k that damps nutation: none   (d Re s_nut / dk = 0 exactly)")
        L.append(f"    {pd['k_damping_reason']}")
    else:
        L.append(f"  sign of k that damps nutation: {sgn:+d}   (d Re s_nut / dk = {sr:.4e} 1/s "
                 "at k = 0)")
    if not pd["k_damping_uncoupled"] and not pd["k_damping_sign_small_k_stable"]:
        L.append("    but small k of that sign is NOT asymptotically stable: another mode "
                 "(see the boundaries below) needs the other sign")
    if "paper" in r and r["paper"]["k_sign_stated"] != sgn:
        L.append(f"    the paper states {r['paper']['k_sign_stated']:+d}: with the equations as "
                 "printed (I13 = -Ixz, Ixz > 0) the opposite sign damps")
    kr = pd["k_stable_range"]
    if kr is None:
        L.append("  no k makes (31) asymptotically stable at these kp, kd")
    else:
        L.append(f"  k range for asymptotic stability (exact, Hurwitz): {_range('k', kr)}")
        if len(pd["k_stable_intervals"]) > 1:
            L.append(f"    all stable intervals: {pd['k_stable_intervals']}")
    for b in pd["k_boundaries"]:
        if b["edge"]:
            L.append(f"    k = {b['k']:<14.9g} {b['kind']}: crossing at ±{b['crossing_frequency']:.6e} i "
                     f"({b['mode']}; {', '.join(b['conditions'])} = 0)")
    nn = r["nutation_network"]
    L += ["", f"Nutation network (41): knut {nn['knut']:g} {ul['knut']}, tau1 {nn['tau1']:g} s, "
              f"tau2 {nn['tau2']:g} s (kp, kd as above)"]
    L.extend(_pole_table(nn["poles"], nn["damping_ratios"], nn["modes"]))
    L.append(f"  asymptotically stable at knut = {nn['knut']:g}: {'yes' if nn['stable'] else 'NO'}")
    if nn["orbit_pair"]:
        L.append(_orbit_line(nn["orbit_pair"]))
    if nn["knut_critical"] is None:
        L.append("  critical knut: " + ("none (stable for every knut > 0)"
                                        if nn["knut_critical_unbounded"] else
                                        "none (small knut > 0 is not stable)"))
    else:
        L.append(f"  critical knut (exact, Hurwitz): {nn['knut_critical']:.9g}   "
                 f"(stable for {_range('knut', nn['knut_stable_range'])})")
    for b in nn["knut_boundaries"]:
        if b["edge"]:
            L.append(f"    knut = {b['knut']:<14.9g} {b['kind']}: crossing at ±{b['crossing_frequency']:.6e} i "
                     f"({b['mode']}; {', '.join(b['conditions'])} = 0)")
    if "orbit_frame" in r:
        of = r["orbit_frame"]
        rest = ("no rest attitude found" if of["free_attitude"] is None else
                f"rests at roll {of['free_attitude'][1]:.6g} rad, yaw {of['free_attitude'][0]:.6g} rad")
        L += ["", "eta != 0: the loops above are about the orbit frame, held there by the constant",
              f"  roll torque {of['roll_torque']:.6g} {ul['torque']} of c in (9); without it the "
              f"spacecraft {rest}"]
    L += ["", "Rule: " + r["stability_rule"]]
    return "\n".join(L)
