"""``generated/DERIVATION.md``: every paper equation (1)-(41) as derived, with
whether it matches the paper's printed form (as restored in the spec), Table I
side by side, the secular term, the sign of k, and what the model is (the
state's rates, the wheel as a gyrostat, what is neglected, the equilibrium
for eta != 0), computed by :mod:`derive.model.assumptions`."""
from typing import NamedTuple

import sympy as sp

from derive.model import (assumptions, closed_loop, linearize, numeric, paper, polynomials,
                          transfer)
from derive.emit import controller, report_disturbance, report_tilt
from derive.model.symbols import Q, QD, QDD, Ix, Iy, Ixz, eta, h, k, kd, knut, kp, s

PSI, PHI, THETA = sp.symbols("Psi Phi Theta")
HW = sp.Symbol(r"\dot{H}_w")


_DISPLAY = {}
for _q, _qd, _qdd, _n in zip(Q, QD, QDD, (r"\psi", r"\phi", r"\theta")):
    _DISPLAY[_qd] = sp.Symbol(rf"\dot{{{_n}}}")
    _DISPLAY[_qdd] = sp.Symbol(rf"\ddot{{{_n}}}")
for _n in ("x", "y", "z"):
    _DISPLAY[sp.Symbol(f"omega_{_n}_dot", real=True)] = sp.Symbol(rf"\dot{{\omega}}_{_n}")


def _tex(e):
    """LaTeX with q', q'' and w' shown as dots."""
    e = sp.sympify(e)
    return sp.latex(e.xreplace(_DISPLAY) if hasattr(e, "xreplace") else e)


def _is_zero(diff):
    """``expand(diff) == 0`` (each entry of a matrix): decided in a sparse
    polynomial ring where ``diff`` is a polynomial, by ``expand`` otherwise."""
    if isinstance(diff, sp.MatrixBase):
        return all(_is_zero(e) for e in diff)
    same = polynomials.is_identity(diff, 0)
    return sp.expand(diff) == 0 if same is None else same


def _status(diff, what="the printed form"):
    """``matches {what}`` when ``diff`` expands to 0, else None."""
    return f"matches {what}" if _is_zero(diff) else None


def _status_same(a, b, what, at=None, b_at=None):
    """:func:`_status` of ``a.subs(at) - b.subs(b_at)``, by substitution in
    the sparse ring (``a``, ``b``: the derived and the printed polynomials)."""
    same = polynomials.is_identity(a, b, at, b_at)
    if same is None:
        same = sp.expand(sp.sympify(a).subs(at or {}) - sp.sympify(b).subs(b_at or {})) == 0
    return f"matches {what}" if same else None


def _physical():
    """The definitions of p1..p4 at ``eta = 0`` (:func:`derive.model.transfer.to_physical`)."""
    return {p_: v.subs(eta, 0) for p_, v in linearize.p_definitions().items()}


class EqRow(NamedTuple):
    """One equation check of the report: the paper's number, a title, the
    derived form as LaTeX lines, and its status against the printed form."""
    number: str
    title: str
    lines: list
    status: str


def _printed_closed_loops():
    """The paper's printed (31) and (41), from its printed (19), (22)."""
    Dp, _, Bp, Gp = paper.polynomials_19_22()
    return paper.closed_loop_31_41(Dp, Bp, Gp)


def _rows_rigid_body(d):
    """(1)-(7): inertia, momentum, Euler's equation, kinematics."""
    rows = []
    I = d.inertia
    rows.append(("(1)", "Inertia with the yaw-pitch product of inertia",
                 [r"I = " + _tex(I)], "definition (the model's input)"))
    rows.append(("(2)", "Angular momentum of body and pivoted wheel",
                 [r"H = I\omega + h(\sin\eta, 0, \cos\eta)^T = " + _tex(d.momentum)],
                 "definition"))
    rows.append(("(3)", "Euler's equation",
                 [r"\frac{dH}{dt} + \omega \times H = T"],
                 "applied by SymPy: time derivative of (2) and the cross product"))
    diff = d.residual - paper.euler_4_6()
    st = _status(diff) or "DIFFERS: " + _tex(diff)
    names = ("(4)", "(5)", "(6)")
    for n, r, ax in zip(names, d.residual, ("yaw (x)", "roll (y)", "pitch (z)")):
        rows.append((n, f"Nonlinear Euler equation, {ax}", [_tex(r) + " = 0"], st))
    # (7)
    lin_w = d.rates_exact.jacobian(Q + QD).subs({v: 0 for v in Q + QD}) * sp.Matrix(Q + QD) \
        + d.rates_exact.subs({v: 0 for v in Q + QD})
    st7 = _status(lin_w - d.rates_small, "the first-order expansion of the exact kinematics")
    rows.append(("(7)", "Kinematics: exact, and small-angle form",
                 [r"\omega = e_x\dot\psi + R_x(\psi)e_y\dot\phi + R_x(\psi)R_y(\phi)e_z\dot\theta"
                  r" + C_{bo}(0,0,\omega_0)^T",
                  r"\omega \approx " + _tex(d.rates_small)], st7 or "DIFFERS"))
    return rows


def _rows_linear(d):
    """(8)-(13): the linearization, p1..p4, eta = 0."""
    rows = []
    # (8)-(10)
    printed = paper.linear_8_10(Q, QD, QDD)
    dlin = (d.paper_lin - printed).applyfunc(sp.expand)
    for i, n in enumerate(("(8)", "(9)", "(10)")):
        st = _status(dlin[i])
        if st is None:
            st = (f"differs from the printed form by the constant ${_tex(dlin[i])}$: the "
                  "secular term the paper drops (see below)")
        rows.append((n, "Linearized about the orbit frame", [_tex(d.paper_lin[i]) + " = 0"], st))
    defs = linearize.p_definitions()
    rows.append(("p1..p4", "Coefficients recognised in (8)-(9)",
                 [f"{_tex(pk)} = {_tex(v)}" for pk, v in defs.items()],
                 "each coefficient of the derived (8)-(9) checked equal to its definition"))
    eta0 = [sp.expand(e.subs(eta, 0)) for e in d.paper_lin]
    rows.append(("(11)-(13)", "eta = 0", [_tex(e) + " = 0" for e in eta0],
                 "(8)-(10) at eta = 0 (eta_dot = 0 for the transfer functions)"))
    return rows


def _rows_transfer(d):
    """(14)-(24): Laplace form, Delta, A, B, Gamma, transfer functions."""
    rows = []
    I = d.inertia
    rows.append(("(14)-(16)", "Laplace form",
                 [_tex(d.P0) + r"\begin{pmatrix}\Psi\\\Phi\\\Theta\end{pmatrix} = "
                  r"\begin{pmatrix}0\\0\\-\dot H_w\end{pmatrix}"], "from (11)-(13)"))
    rows.append(("(17)-(18), (20)", "Yaw and roll in terms of pitch",
                 [r"\Psi = \frac{A(s)}{\Delta(s)}\Theta,\quad \Phi = \frac{B(s)}{\Delta(s)}\Theta"],
                 "Cramer's rule on (14)-(15)"))
    Dp, Ap, Bp, Gp = paper.polynomials_19_22()
    tp = d.tp
    for n, name, e, ref in (("(19)", r"\Delta(s)", tp.Delta, Dp), ("(19)", "A(s)", tp.A, Ap),
                            ("(19)", "B(s)", tp.B, Bp), ("(22)", r"\Gamma(s)", tp.Gamma, Gp)):
        st = _status(e - ref) or "DIFFERS"
        rows.append((n, f"${name}$", [f"{name} = " + _tex(sp.collect(e, s))], st))
    lead = sp.Poly(d.tp_phys.Gamma, s).LC()
    st = _status(lead - I.det(), "det(I)")
    rows.append(("(22)", "Gamma: degree and leading coefficient",
                 [rf"\deg\Gamma = {sp.degree(d.tp_phys.Gamma, s)},\quad "
                  rf"\mathrm{{LC}}(\Gamma) = {_tex(sp.factor(lead))}"],
                 "leading coefficient " + (st or "DIFFERS from det(I)")))
    tf = transfer.transfer_functions(tp)
    for n, var, key in (("(21)", r"\Theta", "theta"), ("(23)", r"\Psi", "psi"),
                        ("(24)", r"\Phi", "phi")):
        rows.append((n, "Transfer function", [rf"\frac{{{var}}}{{\dot H_w}} = " +
                                             _tex(tf[key])], "from (16), (18), (22)"))
    return rows


def _rows_pd(d):
    """(25)-(36): the PD-plus-roll law, (31), the pointing references."""
    rows = []
    rows.append(("(25)-(27)", "PD on pitch plus weighted roll",
                 [r"e = \theta + k\phi,\quad \dot H_w(s) = (K_P + K_D s) E(s)"], "control law"))
    rows.append(("(28)-(30)", "Loop through pitch",
                 [r"E = \left(1 + k\frac{B}{\Delta}\right)\Theta,\quad "
                  r"1 + \frac{\Delta}{\Gamma}(K_P + K_D s)\left(1 + k\frac{B}{\Delta}\right) = 0"],
                 "from (21), (20)"))
    p31, _ = _printed_closed_loops()
    st31 = _status_same(d.cl_pd, p31, "the printed form", b_at=_physical()) or "DIFFERS"
    rows.append(("(31)", "Closed loop, PD plus roll",
                 [r"\Gamma(s) + (K_P + K_D s)(\Delta(s) + k B(s)) = 0",
                  rf"\text{{degree {polynomials.degree(d.cl_pd)} in }} s"], st31))
    rows.append(("(32)-(34)", "Pointing references",
                 [r"e = \theta - \theta_{ref} + k\phi,\quad e = [\theta - k\phi_{ref}] + k\phi"],
                 "a roll reference acts as a pitch reference scaled by k"))
    pt = transfer.pointing_transfer_functions(d.tp_phys, kp, kd, k)
    dc_th = sp.simplify(pt["theta"].subs(s, 0))
    dc_ph = sp.simplify(pt["phi"].subs(s, 0))
    rows.append(("(35)-(36)", "Pointing transfer functions",
                 [r"\frac{\Theta}{R} = \frac{(K_P + K_D s)\Delta}{\mathrm{CL}(s)},\quad"
                  r"\frac{\Phi}{R} = \frac{(K_P + K_D s)B}{\mathrm{CL}(s)}",
                  rf"\frac{{\Theta}}{{R}}(0) = {_tex(dc_th)},\quad \frac{{\Phi}}{{R}}(0) = {_tex(dc_ph)}"],
                 "DC gains computed from the derived polynomials"))
    return rows


def _rows_network(d):
    """(37)-(41): the nutation network and (41)."""
    rows = []
    _, p41 = _printed_closed_loops()
    st41 = _status_same(d.cl_nut, p41, "the printed form", b_at=_physical()) or "DIFFERS"
    num, den = closed_loop.nutation_network()
    rows.append(("(37)-(38)", "Nutation control network",
                 [r"G_{nut}(s) = " + _tex(num / den),
                  r"\dot H_w = (K_P + K_D s)\Theta + G_{nut}(s)\Phi"], "control law"))
    rows.append(("(39)-(40)", "Loop through pitch",
                 [r"1 + \frac{\Delta}{\Gamma}\left(K_P + K_D s + G_{nut}\frac{B}{\Delta}\right) = 0"],
                 "from (21), (20)"))
    rows.append(("(41)", "Closed loop with the network",
                 [r"(\Gamma + (K_P + K_D s)\Delta)(1 + \tau_1 s)(1 + \tau_2 s) + K_{nut} s B = 0",
                  rf"\text{{degree {polynomials.degree(d.cl_nut)} in }} s"], st41))
    return rows


def _rows_any_eta(d):
    """The closed loops for any pivot angle and the combined law."""
    rows = []
    red31 = _status_same(d.cl_pd_eta, d.cl_pd, "(31)", {eta: 0})
    red41 = _status_same(d.cl_nut_eta, d.cl_nut, "(41)", {eta: 0})
    _, den = closed_loop.nutation_network()
    comb31 = _status_same(d.cl_comb_eta, den * d.cl_pd, "(1 + tau1 s)(1 + tau2 s) x (31)",
                          {eta: 0, knut: 0})
    comb41 = _status_same(d.cl_comb_eta, d.cl_nut, "(41)", {eta: 0, k: 0})
    rows.append(("any eta", "Closed loops for any pivot angle",
                 [r"\det\left(P_\eta(s) + g_\eta\,(K_P + K_D s)[0,\ k,\ 1]\right)",
                  r"(1+\tau_1 s)(1+\tau_2 s)\det\left(P_\eta(s) + g_\eta\,[0,\ G_{nut},\ K_P + K_D s]\right)",
                  r"g_\eta = " + _tex(d.g.T)],
                 f"at eta = 0: {red31 or 'DIFFERS from (31)'}; {red41 or 'DIFFERS from (41)'}; "
                 "for eta != 0 these are loops about the orbit frame held there by the "
                 "constant roll torque of c (see \"eta != 0\" below)"))
    rows.append(("combined", "The combined law, the one tune optimises and the flight code flies",
                 [r"\dot H_w = (K_P + K_D s)(\Theta + k\Phi) + G_{nut}(s)\Phi",
                  r"(1+\tau_1 s)(1+\tau_2 s)\det\left(P_\eta(s) + g_\eta\,[0,\ k(K_P + K_D s) "
                  r"+ G_{nut},\ K_P + K_D s]\right)",
                  rf"\text{{degree {polynomials.degree(d.cl_comb_eta)} in }} s"],
                 f"at eta = 0, K_nut = 0: {comb31 or 'DIFFERS from (1 + tau1 s)(1 + tau2 s) x (31)'}; "
                 f"at eta = 0, k = 0: {comb41 or 'DIFFERS from (41)'}; emitted as "
                 "charpoly_combined"))
    return rows


#: The equation checks of the report, in the paper's order: one function per
#: stage, each returning its :class:`EqRow` records.
EQUATION_GROUPS = (_rows_rigid_body, _rows_linear, _rows_transfer, _rows_pd, _rows_network,
                   _rows_any_eta)


def _eq_rows(d):
    """The :class:`EqRow` of every equation group, (1)-(41) and beyond."""
    return [EqRow(*row) for group in EQUATION_GROUPS for row in group(d)]


def _table_i(d):
    vals = {**paper.TABLE_I_PARAMETERS, "eta": 0}
    out = []
    for name, e in (("Gamma", d.tp_phys.Gamma), ("Delta", d.tp_phys.Delta),
                    ("A", d.tp_phys.A), ("B", d.tp_phys.B)):
        rs = numeric.roots(e, vals)
        rs = [z for z in rs if z == 0] + sorted((z for z in rs if z != 0),
                                                key=lambda z: (-abs(z), z.imag))
        text, printed = paper.TABLE_I[name]
        mags = sorted({float(f"{abs(z):.{paper.TABLE_I_DIGITS - 1}e}") for z in rs if z != 0},
                      reverse=True)
        verdict = ", ".join(
            f"{v:.{paper.TABLE_I_DIGITS - 1}e} " + ("agrees" if v == pv else f"≠ paper {pv:.{paper.TABLE_I_DIGITS - 1}e}")
            for v, pv in zip(mags, printed))
        out.append((name, text, numeric.fmt_roots_pm(rs, digits=6), verdict))
    disagree = [name for name, _, _, v in out if "≠" in v]
    return out, disagree


def _sign_of_k(d):
    vals = {**paper.TABLE_I_PARAMETERS, **paper.PAPER_GAINS}
    sub = numeric.substitution(vals)
    om = closed_loop.nutation_frequency(numeric.roots(d.tp_phys.Gamma, vals))
    om_estimate = float(sub[h] / sp.sqrt(sub[Ix] * sub[Iy]))    # printed beside it
    ds = closed_loop.damping_sign(d.cl_pd, k, om, sub)
    sens, root, sign = ds.sensitivity, ds.root, ds.sign
    at = {}
    for kv in (1, -1):
        rs = numeric.roots(d.cl_pd, {**vals, "k": kv})
        at[kv] = closed_loop.nutation_root(rs, om)
    # the same sensitivity with the opposite sign convention for the product
    # of inertia (I13 = +Ixz, i.e. Ixz -> -Ixz in (1))
    flipped = dict(sub)
    flipped[Ixz] = -sub[Ixz]
    ds_flip = closed_loop.damping_sign(d.cl_pd, k, om, flipped)
    sens_flip, sign_flip = ds_flip.sensitivity, ds_flip.sign
    return dict(sensitivity=sens, root=root, sign=sign, at=at, omega=om_estimate,
                paper_sign=paper.PAPER_K_SIGN, sign_flipped=sign_flip,
                sensitivity_flipped=sens_flip)


def _k_verdict(sk):
    word = lambda v: "negative" if v < 0 else "positive"
    text = f"The paper states that k must be {word(sk['paper_sign'])}"
    if sk["sign"] == sk["paper_sign"]:
        return text + ", which agrees."
    text += "; with the equations as printed the model says otherwise.\n"
    flip = (f"With the opposite sign convention for the product of inertia (I13 = +Ixz,\n"
            f"the same parameters) the sensitivity is {sk['sensitivity_flipped'].real:.4g} 1/s per "
            f"unit k,\nso k {word(sk['sign_flipped'])} would damp")
    if sk["sign_flipped"] == sk["paper_sign"]:
        return text + flip + ": the paper's claim matches that convention."
    return text + flip + ": neither convention gives the paper's sign."


def _law_rows():
    """The sampled flight law of generated/c/bm_controller.c, (25)-(27), (32),
    (37)-(38): the continuous law, Tustin's constants, the coefficients that
    bm_ctrl_init computes and the step's difference equations."""
    law = controller.discrete_law()
    cond, pre, plain = controller.network_tustin_constant()
    rows = [r"\dot h_{cmd} = \left(K_P + \frac{K_D s}{1 + \tau_d s}\right)"
            r"(\theta - \theta_{ref} + k\phi) + \frac{K_{nut} s}{(1 + \tau_1 s)(1 + \tau_2 s)}\phi",
            r"s \to c\,\frac{1 - z^{-1}}{1 + z^{-1}},\quad "
            rf"c_{{pd}} = {_tex(plain)},\quad "
            rf"c_{{nut}} = {_tex(pre)}\ \text{{(prewarped, when }}\omega_{{pw}} > 0\text{{) or }} {_tex(plain)}"]
    rows += [rf"\mathtt{{{n.replace('_', chr(92) + '_')}}} = {_tex(e)}" for n, e in law.coefficients]
    rows.append(r"\dot h_{cmd}[n] = " + _tex(law.step_output) +
                r",\quad |\dot h_{cmd}| \le \dot h_{max}")
    return rows


#: Below this, the largest |x'| at a computed equilibrium is shown as a bound
#: (rad/s^2: rounding, whose digits the processor decides).
RESIDUAL_SHOWN = 1e-18


def _model_facts(d):
    """Formatted facts of the section "What the model is" (see
    :func:`derive.model.assumptions.facts`): the state (7), the gyrostat (2)-(6),
    the neglected effects and the equilibrium without the torque of (9)."""
    f = assumptions.facts(d)
    g = lambda v, n=6: f"{v:.{n}g}"
    psi_f, phi_f, _ = f.free_equilibrium
    rows = [
        ("wz_orbit", g(f.values["omega_0"]), "rad/s",
         "wz at rest in the orbit frame (= omega_0)"),
        ("holding_roll_torque", g(float(f.holding[1].xreplace(numeric.substitution(
            f.values)))), "in-lbf", "roll torque that holds the orbit frame at eta = 0"),
        ("Js", g(f.js), "in-lbf-s^2",
         f"assumed rotor axial inertia h / Omega at {assumptions.WHEEL_SPEED_RPM} rpm"),
        ("Jt", g(f.jt), "in-lbf-s^2",
         f"assumed rotor transverse inertia ({assumptions.ROTOR_TRANSVERSE_RATIO} Js)"),
        ("motor_torque_ratio", g(1 + f.gyro_ratio), "-",
         "u_s / h_dot when only h_dot accelerates the body"),
        ("dIx_pivot", g(f.inertia_change[0]), "in-lbf-s^2",
         f"change of Ix at eta = {g(f.eta_example)}"),
        ("dIz_pivot", g(f.inertia_change[1]), "in-lbf-s^2",
         f"change of Iz at eta = {g(f.eta_example)}"),
        ("dIxz_pivot", g(f.inertia_change[2]), "in-lbf-s^2",
         f"change of Ixz at eta = {g(f.eta_example)}"),
        ("dIxz_deta", g(f.inertia_change_slope), "in-lbf-s^2/rad", "d Ixz / d eta at eta = 0"),
        ("transverse_roll_kick", g(f.transverse_roll), "-",
         "roll-rate change per pivot-rate change, Jt / Iy"),
        ("gg_roll_torque", g(f.gg_torque[1]), "in-lbf",
         "gravity-gradient roll torque at zero attitude, 3 omega_0^2 Ixz"),
        ("secular_torque", g(f.secular_torque), "in-lbf",
         "the secular term's roll torque, Ixz omega_0^2"),
        ("gg_over_secular", g(f.gg_torque[1] / f.secular_torque), "-", "their ratio"),
        ("roll_eq_secular", g(f.secular_equilibrium[1]), "rad",
         "roll equilibrium, eta = 0, no torque (nonlinear)"),
        ("roll_eq_gravity", g(f.gg_equilibrium[1]), "rad",
         "roll equilibrium, eta = 0, with gravity gradient (nonlinear)"),
        ("eccentric_pitch_torque", g(f.eccentric_torque), "in-lbf",
         f"pitch torque amplitude 2 e omega_0^2 Iz at e = {assumptions.ECCENTRICITY}"),
        ("eccentric_libration", g(f.eccentric_libration), "rad",
         f"libration of the local vertical, 2 e, at e = {assumptions.ECCENTRICITY}"),
        ("eta_example", g(f.eta_example), "rad", "pivot angle of the eta != 0 example"),
        ("roll_eq_free", g(phi_f), "rad", "roll equilibrium without the holding torque"),
        ("yaw_eq_free", g(psi_f + 0.0), "rad", "yaw equilibrium without the holding torque"),
        ("roll_eq_linear", g(f.linear_offset_eta), "rad",
         "the linear model's roll offset for the same case, -c_y / p3"),
    ]
    v = {n: val for n, val, _, _ in rows}
    return dict(
        rows=rows, v=v, orbit_state=_tex(f.orbit_state.T), holding=_tex(f.holding.T),
        gyro_expr=_tex(f.gyro_ratio_expr), wheel_speed=g(f.wheel_speed, 4),
        rpm=assumptions.WHEEL_SPEED_RPM, gyro_percent=g(-100 * f.gyro_ratio, 3),
        pivot_rel=g(abs(f.inertia_change[2]) / f.values["Ixz"], 3),
        # the residual at the solution is rounding: a bound, not its last digits
        free_resid=(f"below {RESIDUAL_SHOWN:.0e}" if f.free_residual < RESIDUAL_SHOWN
                    else f"{f.free_residual:.1e}"),
        holding_is_c="equals" if f.holding_is_c else "DIFFERS from",
        ecc=str(assumptions.ECCENTRICITY))


def _main_section(d, env):
    """The report's first part: (1)-(41), Table I and what the model is
    (:func:`_model_facts`)."""
    sec = d.lin.secular
    offset = linearize.secular_roll_offset(d.lin)
    vals = numeric.substitution(paper.TABLE_I_PARAMETERS)
    sk = _sign_of_k(d)
    table, disagree = _table_i(d)
    g = lambda v, n=6: f"{v:.{n}g}"
    ctx = dict(
        rows=_eq_rows(d), table=table, law_rows=_law_rows(), model_hash=d.model_hash(),
        secular=_tex(sec[1]), secular_offset=_tex(offset),
        secular_value=g(float(sec[1].subs(vals))),
        secular_offset_value=g(float(offset.subs(vals))),
        c_vector=_tex(d.lin.c.T),
        k_sens=f"{sk['sensitivity'].real:.4g}", k_root=numeric.fmt_complex(sk["root"], 6),
        k_sign="positive" if sk["sign"] > 0 else "negative",
        k_verdict=_k_verdict(sk),
        table_verdict=(
            f"The paper's entries for {' and '.join(disagree)} do not follow from its own\n"
            "equations (19), (22); the toolkit reports what the equations give. Every other\n"
            "entry agrees at the paper's printed precision." if disagree else
            "Every entry agrees at the paper's printed precision."),
        k_plus=numeric.fmt_complex(sk["at"][1], 4), k_minus=numeric.fmt_complex(sk["at"][-1], 4),
        omega_nut=g(sk["omega"]),
        params=", ".join(f"{n} = {float(v):g}" for n, v in paper.TABLE_I_PARAMETERS.items()),
        mf=_model_facts(d),
    )
    return env.get_template("report/DERIVATION.md.j2").render(**ctx)


#: The parts of DERIVATION.md, in order (each computed on its own, so that
#: the build can render some beside the emitters and the rest after them).
PARTS = ("main", "general", "disturbance", "tilt")


def render_parts(d, env, parts=PARTS):
    """``{part: text}`` of the named :data:`PARTS` of the report."""
    make = {"main": _main_section, "general": general_model_section,
            "disturbance": report_disturbance.section, "tilt": report_tilt.section}
    return {name: make[name](d, env) for name in parts}


def render(d, env):
    """Render DERIVATION.md for derivation ``d`` with the jinja2 ``env``:
    every part of :data:`PARTS` in order ((1)-(41), Table I, what the model
    is; the general model; the torque responses; the wheel-tilt loop)."""
    text = render_parts(d, env)
    return "".join(text[name] for name in PARTS)


# --------------------------------------------------------------------------
# The general model: its reduction to the paper's, and its new terms
# --------------------------------------------------------------------------

#: Illustrative products of inertia for the sizes of the new terms: 1 % of
#: Table I's Ixz each (Table I has none), with gravity gradient on (gg = 1).
GENERAL_PRODUCT_FRACTION = sp.Rational(1, 100)


def _zero_after(diff):
    """True when every entry of ``diff`` (rational functions) is exactly 0:
    in the sparse ring for a polynomial entry, else by its numerator."""
    return all(polynomials.is_identity(e, 0) or (
        sp.expand(sp.numer(sp.together(e))) == 0) for e in sp.Matrix(diff))


def _reductions(d):
    """``(what, paper's counterpart, verdict)``: each general expression at
    ``Ixy = Iyz = gg = 0`` minus the paper's, by symbolic subtraction."""
    from derive.model.symbols import PAPER_CASE, Q, QD, QDD
    pc = lambda m: m.xreplace(PAPER_CASE)
    ok = lambda z: "0: identical" if z else "DIFFERS"
    rows = [("inertia tensor", "(1)", ok(_zero_after(pc(d.inertia_full) - d.inertia))),
            ("Euler's equation, general (4)-(6)", "(4)-(6) as printed",
             ok(_zero_after(pc(d.residual_full) - paper.euler_4_6()))),
            ("dynamics_full", "dynamics", ok(_zero_after(pc(d.dynamics_full) - d.dynamics)))]
    lin = d.lin_full.special_case(PAPER_CASE)
    for name in ("M", "D", "K", "G", "c"):
        rows.append((f"linearization, {name}", f"{name} of (8)-(10)",
                     ok(_zero_after(getattr(lin, name) - getattr(d.lin, name)))))
    printed = linearize.paper_equations(lin)[0] - paper.linear_8_10(Q, QD, QDD)
    rows.append(("general (8)-(10)", "(8)-(10) as printed",
                 "the secular term only: $" + _tex(printed.applyfunc(sp.expand).T) + "$"))
    for name, a, b in zip(("A", "B", "c"), d.state_space_full, d.state_space):
        rows.append((f"linear_model_full, {name}", f"linear_model, {name}",
                     ok(_zero_after(pc(a) - b))))
    comb = sum(c * s**(8 - i) for i, c in enumerate(d.cl_comb_full))
    rows.append(("charpoly_combined_full", "charpoly_combined (and through it (31), (41))",
                 ok(polynomials.is_identity(comb, d.cl_comb_eta, PAPER_CASE))))
    return rows


def _term_name(block, mono):
    """Name of a new term ``mono`` of block M, D, K or c of the general (8)-(10)."""
    from derive.model.symbols import Ixy, Iyz, gg
    who = [n for n, v in (("Ixy", Ixy), ("Iyz", Iyz)) if mono.has(v)]
    if block == "c":
        return "constant gravity-gradient torque at zero attitude" if mono.has(gg) else \
            "constant torque at zero attitude from " + ", ".join(who)
    if mono.has(gg):
        kind = {"K": "gravity-gradient stiffness", "D": "gravity-gradient damping",
                "M": "gravity-gradient inertia"}[block]
        return kind + (" through " + ", ".join(who) if who else "")
    kind = {"K": "stiffness", "D": "gyroscopic coupling", "M": "inertial coupling"}[block]
    return f"{kind} by {', '.join(who)}"


def _new_terms(d):
    """The terms of the general (8)-(10) that the paper's lack, each with its
    name and its size at Table I values (``Ixy = Iyz`` =
    :data:`GENERAL_PRODUCT_FRACTION` of Ixz, ``gg = 1``, eta = 0)."""
    from derive.model.symbols import Ixy, Iyz, Q, QD, QDD, eta, gg
    sub = numeric.substitution(paper.TABLE_I_PARAMETERS)
    ixz = sub[Ixz]
    vals = {**sub, Ixy: GENERAL_PRODUCT_FRACTION * ixz, Iyz: GENERAL_PRODUCT_FRACTION * ixz,
            gg: 1, eta: 0}
    var = {"M": [_DISPLAY[v] for v in QDD], "D": [_DISPLAY[v] for v in QD], "K": list(Q)}
    rows = []
    for block in ("M", "D", "K", "c"):
        new, old = getattr(d.lin_full, block), getattr(d.lin, block)
        for i in range(new.rows):
            for j in range(new.cols):
                diff = sp.expand(new[i, j] - old[i, j])
                if diff == 0:
                    continue
                groups = {}
                for mono in sp.Add.make_args(diff):
                    key = _term_name(block, mono)
                    groups[key] = groups.get(key, 0) + mono
                for name, term in groups.items():
                    size = float(term.xreplace(vals))
                    what = "1" if block == "c" else sp.latex(var[block][j])
                    rows.append((("(8)", "(9)", "(10)")[i], what, _tex(sp.factor(term)), name,
                                 f"{size:.4g}"))
    return rows


def general_model_section(d, env):
    """The report's section on the general model (full inertia tensor,
    gravity gradient): the reduction to the paper's (1), (4)-(10), the
    emitted functions and the combined law's polynomial ((25)-(27) with
    (37)-(38)), and the new terms of (8)-(10) with their sizes."""
    from derive.model.symbols import Ixy, Iyz
    I = d.inertia_full
    return env.get_template("report/general_model.md.j2").render(
        inertia=_tex(I), gravity=r"g_g\, 3\omega_0^2\, r \times (I r),\quad r = C_{bo}(1, 0, 0)^T",
        reductions=_reductions(d), terms=_new_terms(d),
        product=f"{float(GENERAL_PRODUCT_FRACTION * paper.TABLE_I_PARAMETERS['Ixz']):g}",
        percent=f"{float(100 * GENERAL_PRODUCT_FRACTION):g}",
        params=", ".join(f"{n} = {float(v):g}" for n, v in paper.TABLE_I_PARAMETERS.items()))
