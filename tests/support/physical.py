"""Random physical spacecraft for the tests (independent of the code under test)."""
import numpy as np


def random_spacecraft(rng, omega_range=(1e-4, 2e-3)):
    """Principal moments that satisfy the triangle inequality, turned about
    the roll (y) axis to give a product of inertia Ixz; a wheel momentum of
    either sign, an orbit rate, a pivot angle."""
    while True:
        a, b = rng.uniform(500.0, 20000.0, size=2)
        c = rng.uniform(abs(a - b) + 50.0, a + b - 50.0) if a + b - 50.0 > abs(a - b) + 50.0 else None
        if c is not None:
            break
    m = np.array([a, b, c])            # principal moments about x', y, z'
    ang = rng.uniform(-0.4, 0.4)       # rotation about y mixes x and z
    ca, sa = np.cos(ang), np.sin(ang)
    R = np.array([[ca, 0, sa], [0, 1, 0], [-sa, 0, ca]])
    Ib = R @ np.diag(m) @ R.T
    Ix, Iy, Iz, Ixz = Ib[0, 0], Ib[1, 1], Ib[2, 2], -Ib[0, 2]
    h = rng.uniform(50.0, 800.0) * rng.choice([-1.0, 1.0])
    w0 = rng.uniform(*omega_range)
    eta = rng.uniform(-0.5, 0.5)
    return dict(Ix=Ix, Iy=Iy, Iz=Iz, Ixz=Ixz, omega_0=w0, h=h, eta=eta)


def inertia(sc):
    return np.array([[sc["Ix"], 0.0, -sc["Ixz"]], [0.0, sc["Iy"], 0.0],
                     [-sc["Ixz"], 0.0, sc["Iz"]]])


def Rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, s], [0, -s, c]])


def Ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])


def Rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])


def body_rate(sc, q, qd):
    """Exact kinematics of the spec: w = e_x psi' + Rx e_y phi' + Rx Ry e_z theta' + C_bo (0,0,w0)."""
    psi, phi, theta = q
    e = np.eye(3)
    C = Rx(psi) @ Ry(phi) @ Rz(theta)
    return (e[0] * qd[0] + Rx(psi) @ e[1] * qd[1] + Rx(psi) @ Ry(phi) @ e[2] * qd[2]
            + C @ np.array([0.0, 0.0, sc["omega_0"]]))


def implicit_residual(sc, q, qd, qdd, u, eps=1e-5):
    """F(q, q', q'', u) of Euler's equation (3) with the exact kinematics;
    w' by a central difference of w along the trajectory."""
    q, qd, qdd = map(np.asarray, (q, qd, qdd))
    w = body_rate(sc, q, qd)
    wdot = (body_rate(sc, q + eps * qd, qd + eps * qdd)
            - body_rate(sc, q - eps * qd, qd - eps * qdd)) / (2 * eps)
    h, eta = sc["h"], sc["eta"]
    hdot, etadot, T = u[0], u[1], np.asarray(u[2:5])
    a = np.array([np.sin(eta), 0.0, np.cos(eta)])
    da = np.array([np.cos(eta), 0.0, -np.sin(eta)])
    I = inertia(sc)
    H = I @ w + h * a
    return I @ wdot + hdot * a + h * etadot * da + np.cross(w, H) - T


def extreme_bodies(i_min, i_max, extra=()):
    """The extreme legal bodies of the corner tests: principal moments near
    ``i_min`` and ``i_max`` (and the triples ``extra``), each as it is and
    turned about all three axes. Yields ``(tensor, ill, turned)``:
    ``tensor = (Ix, Iy, Iz, Ixy, Ixz, Iyz)`` of ``[[Ix, -Ixy, -Ixz], [-Ixy,
    Iy, -Iyz], [-Ixz, -Iyz, Iz]]``; ``ill`` where float cannot resolve the
    principal moments (ratio below 1e-5, or 1e-3 once turned)."""
    lo, hi = 1.001 * i_min, 0.999 * i_max
    for lam in ((lo, lo, 1.5 * lo), (0.5 * hi, 0.5 * hi, 0.999 * hi),
                (lo, 0.5 * hi, 0.5 * hi)) + tuple(extra):
        for ang in ((0.0, 0.0, 0.0), (0.3, -0.5, 0.7)):
            Rm = Rx(ang[0]) @ Ry(ang[1]) @ Rz(ang[2])
            I = Rm @ np.diag(lam) @ Rm.T
            turned = ang != (0.0, 0.0, 0.0)
            ratio = min(lam) / max(lam)
            yield ((I[0, 0], I[1, 1], I[2, 2], -I[0, 1], -I[0, 2], -I[1, 2]),
                   ratio < 1e-5 or (turned and ratio < 1e-3), turned)


def central_jacobian(f, n, step):
    """``df/dx`` at 0 by central differences: column ``i`` is
    ``(f(step e_i) - f(-step e_i)) / (2 step)``."""
    cols = []
    for i in range(n):
        e = np.zeros(n)
        e[i] = step
        cols.append((f(e) - f(-e)) / (2 * step))
    return np.array(cols).T
