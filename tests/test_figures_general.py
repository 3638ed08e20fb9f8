"""The figures draw the spacecraft ``analyze`` analyses: a LEO
microsatellite with products of inertia and gravity gradient, its Figs. 2,
4, 5 and 8 read back from the CSV written beside each PNG and checked
against an independent numpy model (written here: Euler's equation (3) with
the full inertia tensor and the gravity-gradient torque, linearised about
the orbit frame by complex-step and central differences) and against
``analyze``.

The case of the issue: for this spacecraft k < 0 damps nutation; the
paper-form model (no Ixy, Iyz, gravity gradient) says the opposite."""
import csv

import numpy as np
import pytest

from derive.analysis.report import analyze
from derive.analysis.plant import config
from derive.analysis.report import figures
from support import physical

LEO = """
name = "LEO microsatellite, 550 km, products of inertia, gravity gradient"
units = "SI"
[inertia]
Ix = 4.1
Iy = 3.6
Iz = 2.9
Ixz = 0.12
Ixy = 0.03
Iyz = -0.02
[orbit]
altitude = 550.0
[wheel]
h = 0.8
eta = 0.0
[pd]
kp = 0.01
kd = 0.2
k = 1.0
[nutation_network]
knut = 0.02
tau1 = 4.8
tau2 = 4.8
[environment]
gravity_gradient = true
"""

#: Roots of the figures' polynomials against the numpy model's eigenvalues:
#: within this fraction of the largest root's magnitude (the polynomial's
#: roots and the finite differences both reach about 1e-9 here).
ROOT_TOL = 1e-7


# --------------------------------------------------------------------------
# The independent model
# --------------------------------------------------------------------------

def _inertia(sc):
    return np.array([[sc.Ix, -sc.Ixy, -sc.Ixz], [-sc.Ixy, sc.Iy, -sc.Iyz],
                     [-sc.Ixz, -sc.Iyz, sc.Iz]])


def _rate(sc, q, qd):
    """Inertial body rate: e_x psi' + Rx e_y phi' + Rx Ry e_z theta' + C_bo (0, 0, omega_0)."""
    e = np.eye(3)
    Rx, Ry = physical.Rx(q[0]), physical.Ry(q[1])
    C = Rx @ Ry @ physical.Rz(q[2])
    return e[0] * qd[0] + Rx @ e[1] * qd[1] + Rx @ Ry @ e[2] * qd[2] + C @ [0, 0, sc.omega_0]


def _residual(sc, q, qd, qdd, hdot, Ixz=None):
    """Euler's equation (3), wheel on the pitch axis (eta = 0), the
    gravity-gradient torque 3 omega_0^2 r x (I r) (r the local vertical,
    the orbit frame's x axis, in body axes); zero on the motion."""
    I = _inertia(sc)
    if Ixz is not None:
        I[0, 2] = I[2, 0] = -Ixz
    w = _rate(sc, q, qd)
    hstep = 1e-30                         # complex step: the derivative along (q', q'')
    wdot = np.imag(_rate(sc, q + 1j * hstep * qd, qd + 1j * hstep * qdd)) / hstep
    a = np.array([0.0, 0.0, 1.0])
    r = (physical.Rx(q[0]) @ physical.Ry(q[1]) @ physical.Rz(q[2]))[:, 0].real
    T = 3 * sc.omega_0**2 * np.cross(r, I @ r)
    return (I @ wdot + hdot * a + np.cross(w.real, I @ w.real + sc.h * a) - T).real


def _second_order(sc, Ixz=None):
    """``(M, D, K, b)`` of the residual linearised about the orbit frame:
    ``M q'' + D q' + K q + b h_dot = 0`` (central differences)."""
    z3 = np.zeros(3)
    F = lambda q, qd, qdd, u: _residual(sc, q, qd, qdd, u, Ixz)
    jac = lambda f: physical.central_jacobian(f, 3, 1e-6)
    M = jac(lambda d: F(z3, z3, d, 0.0))
    K = jac(lambda d: F(d, z3, z3, 0.0))
    D = jac(lambda d: F(z3, d, z3, 0.0))
    b = (F(z3, z3, z3, 1e-6) - F(z3, z3, z3, -1e-6)) / 2e-6
    return M, D, K, b


def closed_loop(sc, kp, kd, k, knut=0.0, Ixz=None):
    """Eigenvalues of (31) (``knut = 0``) or of (41) / the combined law:
    ``h_dot = (kp + kd s)(theta + k phi) + knut s / ((1 + tau1 s)(1 + tau2 s)) phi``
    (the body receives -h_dot about pitch), about the orbit frame."""
    M, Cq, Kq, b = _second_order(sc, Ixz)
    Mi = np.linalg.inv(M)
    lq = np.array([0.0, kp * k, kp])            # h_dot from (psi, phi, theta)
    ld = np.array([0.0, kd * k, kd])            # and from their rates
    t1, t2 = sc.tau1, sc.tau2
    # state: q (3), q' (3), the network's x1 = phi / (1 + t1 s), x2 = x1 / (1 + t2 s);
    # its output knut s x2 = knut (x1 - x2) / t2
    A = np.zeros((8, 8))
    A[:3, 3:6] = np.eye(3)
    A[3:6, :3] = -Mi @ (Kq + np.outer(b, lq))
    A[3:6, 3:6] = -Mi @ (Cq + np.outer(b, ld))
    A[3:6, 6:8] = -Mi @ np.outer(b, [knut / t2, -knut / t2])
    A[6, 1], A[6, 6] = 1 / t1, -1 / t1
    A[7, 6], A[7, 7] = 1 / t2, -1 / t2
    ev = np.linalg.eigvals(A)
    return ev if knut else np.linalg.eigvals(A[:6, :6])


def bode(sc, w):
    """Pitch, yaw, roll responses to the wheel torque h_dot at ``j w``."""
    M, Cq, Kq, b = _second_order(sc)
    G = np.array([np.linalg.solve(-(x**2) * M + 1j * x * Cq + Kq, -b) for x in w])
    return G[:, 2], G[:, 0], G[:, 1]


# --------------------------------------------------------------------------
# The figures
# --------------------------------------------------------------------------

@pytest.fixture(scope="module")
def leo(tmp_path_factory):
    path = tmp_path_factory.mktemp("leo") / "leo.toml"
    path.write_text(LEO)
    return config.load(path)


@pytest.fixture(scope="module")
def drawn(leo, tmp_path_factory):
    out = tmp_path_factory.mktemp("leo_figures")
    figures.make_figures(leo, out, only=["fig2", "fig4", "fig5", "fig8"], quick=True,
                         stream=open("/dev/null", "w"))
    return out


def _csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    head, body = rows[0], np.array([[float(v) for v in r] for r in rows[1:]])
    return head, body


def _roots(head, row):
    re = [i for i, n in enumerate(head) if n.endswith("_re")]
    return np.array([row[i] + 1j * row[i + 1] for i in re])


def _match(got, want):
    """Largest distance from each wanted root to its nearest got root, over
    the largest magnitude."""
    d = max(np.min(np.abs(got - z)) for z in want)
    return d / np.max(np.abs(want))


def _nutation(ev, sc):
    """The upper nutation root: the largest imaginary part well above the orbit rate."""
    up = ev[ev.imag > 10 * sc.omega_0]
    return up[np.argmax(up.imag)]


def test_the_case_needs_the_general_model(leo):
    """On the independent model k = +1 leaves nutation undamped and k = -1
    damps it; analyze gives the same sign (the paper-form model, without
    Ixy, Iyz and gravity gradient, damps it at k = +1)."""
    assert leo.general
    assert _nutation(closed_loop(leo, leo.kp, leo.kd, 1.0), leo).real > 0
    assert _nutation(closed_loop(leo, leo.kp, leo.kd, -1.0), leo).real < 0
    assert analyze.analyze(leo).pd.damping.sign < 0


@pytest.mark.slow
def test_fig4_csv_is_the_general_models_locus(leo, drawn):
    """Rows of the CSV beside Fig. 4 (the locus over the sweep) are the
    numpy model's closed-loop eigenvalues at the same k; at k = +1 the
    locus, analyze and the numpy model have the same nutation root, with a
    positive real part."""
    from derive.analysis.loops import locus
    head, body = _csv(drawn / "fig4_root_locus_k.csv")
    assert head[0] == "k" and len(head) == 1 + 2 * 6
    ks = body[:, 0]
    assert ks.min() < -1 and ks.max() > 1
    for i in (0, len(ks) // 3, int(np.argmin(np.abs(ks - 1.0))), len(ks) - 1):
        want = closed_loop(leo, leo.kp, leo.kd, ks[i])
        assert _match(_roots(head, body[i]), want) < ROOT_TOL, ks[i]
    got = _nutation(locus.in_k(leo, [1.0]).roots[0], leo)
    want = _nutation(closed_loop(leo, leo.kp, leo.kd, 1.0), leo)
    assert got.real > 0 and abs(got - want) <= ROOT_TOL * abs(want)
    poles = [m.pole for m in analyze.analyze(leo).pd.modes]     # at the design, k = +1
    assert min(abs(complex(z) - want) for z in poles) <= ROOT_TOL * abs(want)


@pytest.mark.slow
def test_fig5_and_fig8_csv_are_the_general_models(leo, drawn):
    """Rows of the CSVs beside Fig. 5 (Ixz magnified, at the damping k) and
    Fig. 8 ((41) in K_nut) are the numpy model's eigenvalues."""
    head, body = _csv(drawn / "fig5_root_locus_ixz.csv")
    assert head[0] == "epsilon" and len(head) == 1 + 2 * 6
    k = analyze.analyze(leo).pd.damping.sign * abs(leo.k)
    for i in (1, len(body) // 2, len(body) - 1):
        want = closed_loop(leo, leo.kp, leo.kd, k, Ixz=body[i, 0] * leo.Ixz)
        assert _match(_roots(head, body[i]), want) < ROOT_TOL, body[i, 0]
    head, body = _csv(drawn / "fig8_root_locus_knut.csv")
    assert head[0] == "knut" and len(head) == 1 + 2 * 8
    for i in (0, len(body) // 2, len(body) - 1):
        want = closed_loop(leo, leo.kp, leo.kd, 0.0, knut=body[i, 0])
        assert _match(_roots(head, body[i]), want) < ROOT_TOL, body[i, 0]


@pytest.mark.slow
def test_fig2_csv_is_the_general_models_response(leo, drawn):
    """The CSV beside Fig. 2: the numpy model's responses to the wheel
    torque; below the gravity-gradient pitch poles (+-sqrt(3 omega_0^2
    (Ix - Iy) / Iz) = 7.87e-4 rad/s here) the pitch response is flat at
    1 / (Iz p^2), not the paper-form 1 / (Iz omega^2)."""
    head, body = _csv(drawn / "fig2_bode.csv")
    assert head == ["omega_rad_s", "pitch_db", "yaw_db", "roll_db"]
    pick = np.linspace(0, len(body) - 1, 7).astype(int)
    for col, want in zip((1, 2, 3), bode(leo, body[pick, 0])):
        np.testing.assert_allclose(body[pick, col], 20 * np.log10(np.abs(want)), atol=1e-6)
    p2 = 3 * leo.omega_0**2 * (leo.Ix - leo.Iy) / leo.Iz
    assert abs(np.sqrt(p2) - 7.87e-4) < 1e-6
    w, pitch = body[0, 0], 10 ** (body[0, 1] / 20)
    assert w < 0.1 * np.sqrt(p2)
    assert abs(pitch * leo.Iz * p2 - 1) < 0.05
