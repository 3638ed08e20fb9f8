"""The derived equations against the spec's printed forms, group by group."""
import pytest
import sympy as sp

from support import spec_forms as S
from derive.model import kinematics
from derive.model.symbols import Q, QD, QDD, eta, k, kd, kp, p1, p2, p3, p4, s, tau1, tau2, w0, Ixz


def zero(e):
    return sp.expand(e) == 0


def test_inertia_and_momentum_1_2(derivation):
    I = derivation.inertia
    assert I == sp.Matrix([[S.Ix, 0, -S.Ixz], [0, S.Iy, 0], [-S.Ixz, 0, S.Iz]])
    assert zero(I.det() - S.DET_I)


def test_euler_equations_4_6(derivation):
    r = derivation.residual
    for got, want in zip(r, (S.EQ4, S.EQ5, S.EQ6)):
        assert zero(got - want)


def test_small_angle_kinematics_7(derivation):
    w = derivation.rates_exact
    at0 = {v: 0 for v in Q + QD}
    first = w.subs(at0) + w.jacobian(Q + QD).subs(at0) * sp.Matrix(Q + QD)
    assert (first - S.eq7(*Q, *QD)).applyfunc(sp.expand) == sp.zeros(3, 1)
    assert derivation.rates_small == S.eq7(*Q, *QD)


def test_exact_kinematics_singular_at_cos_phi_zero():
    S_ = kinematics.rate_matrix()
    assert sp.simplify(S_.det() - sp.cos(Q[1])) == 0


def test_linearized_8_10_and_the_secular_term(derivation):
    lin = derivation.lin
    got = lin.equations()
    want = S.eq8_10(Q, QD, QDD)
    diff = (got - want).applyfunc(sp.expand)
    # (8) and (10) exactly; (9) carries the secular term the paper drops
    assert diff[0] == 0 and diff[2] == 0
    assert zero(diff[1] + Ixz * w0**2)
    assert zero(lin.secular[1] + Ixz * w0**2)
    assert lin.secular[0] == 0 and lin.secular[2] == 0


def test_p1_p4_recognised(derivation):
    pf = derivation.paper_lin
    assert zero(pf[0].coeff(p1) - Q[0]) and zero(pf[0].coeff(p2) - QD[1])
    assert zero(pf[1].coeff(p3) - Q[1]) and zero(pf[1].coeff(p4) - QD[0])
    back = pf.subs({p1: S.P1, p2: S.P2, p3: S.P3, p4: S.P4})
    assert (back - derivation.lin.equations()).applyfunc(sp.expand) == sp.zeros(3, 1)


def test_laplace_form_14_16(derivation):
    P = derivation.P0.subs({p1: S.p1, p2: S.p2, p3: S.p3, p4: S.p4})
    want = sp.Matrix([[S.Ix*s**2 + S.p1, S.p2*s, -S.Ixz*s**2],
                      [S.p4*s, S.Iy*s**2 + S.p3, -2*S.Ixz*w0*s],
                      [S.Ixz*(w0**2 - s**2), 2*S.Ixz*w0*s, S.Iz*s**2]])
    assert (P - want).applyfunc(sp.expand) == sp.zeros(3, 3)


def test_transfer_polynomials_19_22(derivation):
    tp = derivation.tp_phys
    assert zero(tp.Delta - S.DELTA)
    assert zero(tp.A - S.A)
    assert zero(tp.B - S.B)
    assert zero(tp.Gamma - S.GAMMA)
    g = sp.Poly(tp.Gamma, s)
    assert g.degree() == 6 and zero(g.LC() - S.DET_I)


def test_closed_loops_31_41(derivation):
    assert zero(derivation.cl_pd - S.CL31)
    assert zero(derivation.cl_nut - S.CL41)
    assert sp.degree(derivation.cl_pd, s) == 6
    assert sp.degree(derivation.cl_nut, s) == 8
    assert zero(sp.Poly(derivation.cl_nut, s).LC() - S.DET_I * tau1 * tau2)


@pytest.mark.slow
def test_eta_general_charpolys_reduce_to_31_41(derivation):
    assert zero(derivation.cl_pd_eta.subs(eta, 0) - S.CL31)
    assert zero(derivation.cl_nut_eta.subs(eta, 0) - S.CL41)
    # leading coefficients stay det(I) and det(I) tau1 tau2 for any eta
    assert zero(sp.Poly(derivation.cl_pd_eta, s).LC() - S.DET_I)
    assert zero(sp.Poly(derivation.cl_nut_eta, s).LC() - S.DET_I * tau1 * tau2)


def test_eta_general_charpoly_is_the_closed_loop_determinant(derivation):
    """Independent construction: det of the polynomial matrix of the
    spec's (8)-(10) under the feedback h_dot = (KP + KD s)(theta + k phi)."""
    F = S.eq8_10(Q, QD, QDD)
    hd = S.hdot
    zero_in = {v: 0 for v in (S.etadot, S.Tx, S.Ty, S.Tz)}
    Fl = F.subs(zero_in)
    P = sp.zeros(3, 3)
    for i in range(3):
        for j in range(3):
            P[i, j] = (sp.diff(Fl[i], QDD[j]) * s**2 + sp.diff(Fl[i], QD[j]) * s
                       + sp.diff(Fl[i], Q[j]))
    gcol = sp.Matrix([sp.diff(Fl[i], hd) for i in range(3)])
    law = sp.Matrix([[0, k * (kp + kd * s), kp + kd * s]])
    det = sp.expand((P + gcol * law).det(method="berkowitz"))
    assert zero(det - derivation.cl_pd_eta)


def test_pointing_dc_gains_35_36(derivation):
    from derive.model import transfer
    pt = transfer.pointing_transfer_functions(derivation.tp_phys, kp, kd, k)
    assert sp.simplify(pt["theta"].subs(s, 0)) == 1
    assert sp.simplify(pt["phi"].subs(s, 0)) == 0
