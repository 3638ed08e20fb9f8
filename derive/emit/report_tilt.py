"""The report's section "The wheel-tilt loop (beyond the paper)": the
tilt-state terms, the structure of the tilt loop's polynomial and its
relation to (31), (41) and the combined law, and at Table I values the exact
stable ranges of the tilt gains, the signs that damp the orbit-rate pair and
the damping of a computed tilt design (:mod:`derive.model.tilt`)."""
import numpy as np
import sympy as sp

from derive.model import closed_loop, numeric, paper, polynomials, tilt
from derive.model.symbols import PAPER_CASE, k, ktd, ktp, s


def _tex(e):
    return sp.latex(e)


def _poly(cs):
    n = len(cs) - 1
    return sp.Add(*[c * s**(n - i) for i, c in enumerate(cs)])


def _ok(zero):
    return "0, identical" if zero else "DIFFERS"


def _reductions(d):
    """The general tilt-state model at ``Ixy = Iyz = gg = 0`` minus the
    paper's, by symbolic subtraction."""
    ss = all((a.xreplace(PAPER_CASE) - b).applyfunc(sp.cancel).is_zero_matrix
             for a, b in zip(d.state_space_tilt_full, d.state_space_tilt))
    return _ok(ss)


def _fmt_set(st, digits=6):
    f = lambda v: "-inf" if v == -np.inf else "inf" if v == np.inf else f"{v:.{digits}g}"
    return " ∪ ".join(f"({f(lo)}, {f(hi)})" for lo, hi in st.intervals) or "empty"


def _design_values(d):
    """Table I, the paper's PD gains, the computed sign of k, K_nut = 0 and
    tau1 = tau2 = 1 / omega_nut (the open-loop nutation frequency)."""
    vals = {**paper.TABLE_I_PARAMETERS, **paper.PAPER_GAINS, "eta": 0}
    gamma = sp.Poly(d.tp_phys.Gamma.xreplace(numeric.substitution(vals)), s).all_coeffs()
    om = closed_loop.nutation_frequency(np.roots([float(c) for c in gamma]))
    sign = closed_loop.damping_sign(d.cl_pd, k, om, numeric.substitution(vals)).sign
    tau = sp.Rational(repr(1.0 / om))
    return {**vals, "k": sign, "knut": 0, "tau1": tau, "tau2": tau}, om


def section(d, env):
    """The rendered section (markdown) for derivation ``d``."""
    vals, om = _design_values(d)
    sub = numeric.substitution(vals)
    cl = polynomials.expand(_poly(d.cl_tilt), sub)
    fn = sp.lambdify((ktp, ktd), sp.Poly(cl, s).all_coeffs(), "numpy")
    coeffs_of = lambda a, b: np.array(fn(a, b), dtype=float)
    w0 = float(sub[sp.Symbol("omega_0", real=True)])
    choice = tilt.choose_gains(coeffs_of, w0, om)
    edge = tilt.choose_gains(coeffs_of, w0, om, nutation_loss=1.0, margin=1.0, rounds=2)
    ex = tilt.exact_ranges(cl, choice.ktp, choice.ktd, w0)
    e, g_e = tilt.tilt_terms(d.lin)
    A_t = d.state_space_tilt[0]
    red_ss = _reductions(d)
    g = lambda v, n=4: f"{v:.{n}g}"
    word = lambda sg: "positive" if sg > 0 else "negative" if sg < 0 else "neither (uncoupled)"
    ctx = dict(
        e=_tex(e.T), g_e=_tex(g_e.T), a_col=_tex(A_t[:, 6].T),
        reduction_ss=red_ss,
        degree=tilt.DEGREE,
        params=", ".join(f"{n} = {float(v):g}" for n, v in paper.TABLE_I_PARAMETERS.items()),
        kp=g(float(vals["kp"])), kd=g(float(vals["kd"])), k=f"{vals['k']:+d}",
        tau=g(float(vals["tau1"]), 6),
        orbit0=numeric.fmt_complex(choice.without.orbit, 4),
        zeta_orbit0=g(choice.without.zeta_orbit),
        nut0=numeric.fmt_complex(choice.without.nutation, 4),
        zeta_nut0=g(choice.without.zeta_nutation),
        ktp=g(choice.ktp), ktd=g(choice.ktd),
        ktp_set=_fmt_set(ex.ktp_stability), ktd_set=_fmt_set(ex.ktd_stability),
        sign_ktp=word(ex.ktp_sign.sign), sens_ktp=numeric.fmt_complex(ex.ktp_sign.sensitivity, 4),
        sign_ktd=word(ex.ktd_sign.sign), sens_ktd=numeric.fmt_complex(ex.ktd_sign.sensitivity, 4),
        margin=g(choice.margin), loss=g(100 * choice.nutation_loss), evaluated=choice.evaluated,
        orbit1=numeric.fmt_complex(choice.with_tilt.orbit, 4),
        zeta_orbit1=g(choice.with_tilt.zeta_orbit),
        nut1=numeric.fmt_complex(choice.with_tilt.nutation, 4),
        zeta_nut1=g(choice.with_tilt.zeta_nutation),
        zeta_orbit_edge=g(edge.with_tilt.zeta_orbit), ktp_edge=g(edge.ktp), ktd_edge=g(edge.ktd),
        tilt_root=g(choice.with_tilt.tilt_root),
        ktp_lo=g(w0 * 10.0**tilt.KTP_DECADES[0]), ktp_hi=g(w0 * 10.0**tilt.KTP_DECADES[1]),
        ktd_lo=g(10.0**tilt.KTD_DECADES[0]), ktd_hi=g(10.0**tilt.KTD_DECADES[1]),
    )
    if not ex.stable:
        raise AssertionError("the chosen tilt design is not stable in exact arithmetic")
    return env.get_template("report/tilt.md.j2").render(**ctx)
