"""python-control objects of the derived model at numeric parameters.

* :func:`plant_tf` -- (21), (23), (24): ``Theta/Hw_dot = -Delta/Gamma``,
  ``Psi/Hw_dot = -A/Gamma``, ``Phi/Hw_dot = -B/Gamma`` (``eta = 0`` only), from
  the generated ``transfer_polynomials``;
* :func:`pointing_tf` -- (35), (36): ``Theta/R = (KP + KD s) Delta / CL``,
  ``Phi/R = (KP + KD s) B / CL`` with ``CL`` the left side of (31)
  (``eta = 0`` only);
* :func:`plant_ss` -- the linear model (8)-(10) from ``linear_model`` (any
  ``eta``), input ``h_dot``, outputs ``psi, phi, theta``;
* :func:`closed_loop_ss` -- the closed loop of the combined law (25)-(27) +
  (37)-(38) as a ``control.StateSpace`` from the pitch reference ``r``
  (``e = theta + k phi - r``) to ``psi, phi, theta``; ``knut = 0`` gives (31)
  (6 states), ``k = 0`` gives (41) (8 states).

One rule for the pivot angle: every function uses the configured ``sc.eta``.
The polynomials (14)-(24), (35), (36) exist at ``eta = 0`` only (the generated
``transfer_polynomials`` has no ``eta`` input), so :func:`plant_tf` and
:func:`pointing_tf` raise :class:`~derive.errors.InputError` for
``eta != 0`` instead of silently using 0; the state-space functions hold for
any ``eta``.

The derivative term acts on ``r`` too (the ideal PD of the paper); it is
realized exactly by the state shift ``w = x + KD b r`` (``b`` is the input
column, zero in the angle rows), so ``D = 0``. The constant secular torque of
(9) is an offset of the equilibrium and is not part of these LTI objects.
"""
import numpy as np

from derive.errors import InputError
from derive.model import laws
from derive.analysis.loops import loops

OUTPUTS = ["psi", "phi", "theta"]


def _control():
    import control
    return control


def _eta_zero_only(sc, what, instead):
    """InputError for ``eta != 0`` in a function built on the ``eta = 0``
    polynomials (14)-(24)."""
    if sc.eta != 0:
        raise InputError(f"{what} holds for eta = 0 only (the polynomials (14)-(24) are "
                         f"derived at eta = 0), got eta = {sc.eta!r} rad; for any eta use "
                         f"{instead}")


def plant_tf(sc):
    """``{"theta": (21), "psi": (23), "phi": (24)}`` as ``control.TransferFunction``
    (input: wheel torque command ``h_dot``).

    Raises
    ------
    InputError
        When ``sc.eta != 0``: (21)-(24) are derived at ``eta = 0``
        (use :func:`plant_ss`, which holds for any ``eta``).
    """
    _eta_zero_only(sc, "plant_tf, (21), (23), (24),", "plant_ss")
    ct = _control()
    delta, a, b, gamma = loops.transfer(sc.p, sc.h)
    return {"theta": ct.tf(-delta, gamma, name="theta_over_hdot"),
            "psi": ct.tf(-a, gamma, name="psi_over_hdot"),
            "phi": ct.tf(-b, gamma, name="phi_over_hdot")}


def pointing_tf(sc, kp=None, kd=None, k=None):
    """``{"theta": (35), "phi": (36)}`` as ``control.TransferFunction``.

    Raises
    ------
    InputError
        When ``sc.eta != 0``: (35), (36) are built from ``Delta`` and ``B`` of
        (19), (24) at ``eta = 0`` (use :func:`closed_loop_pd_ss`, which holds
        for any ``eta``).
    """
    _eta_zero_only(sc, "pointing_tf, (35), (36),", "closed_loop_pd_ss")
    ct = _control()
    kp = sc.kp if kp is None else kp
    kd = sc.kd if kd is None else kd
    k = sc.k if k is None else k
    delta, _, b, _ = loops.transfer(sc.p, sc.h)
    cl = loops.pd(sc.p, sc.h, sc.eta, kp, kd, k)[0]
    gc = np.array([kd, kp])
    return {"theta": ct.tf(np.convolve(gc, delta), cl, name="theta_over_r"),
            "phi": ct.tf(np.convolve(gc, b), cl, name="phi_over_r")}


def plant_ss(sc):
    """Linear model (8)-(10) as ``control.StateSpace``: state
    ``z = [psi, phi, theta, psi', phi', theta']``, input ``h_dot``, outputs the angles."""
    ct = _control()
    A, B, _ = loops.linear_model(sc.p, sc.h, sc.eta)
    C = np.hstack([np.eye(3), np.zeros((3, 3))])
    return ct.ss(A, B[:, :1], C, np.zeros((3, 1)), inputs=["h_dot"], outputs=OUTPUTS,
                 states=["psi", "phi", "theta", "psi_dot", "phi_dot", "theta_dot"])


#: Rows of the linear model's state ``z = [psi, phi, theta, psi', phi', theta']``
#: giving the law's measured inputs ``(theta, phi)`` and their rates.
Z_ANGLES = np.array([[0, 0, 1, 0, 0, 0], [0, 1, 0, 0, 0, 0]], float)
Z_RATES = np.array([[0, 0, 0, 0, 0, 1], [0, 0, 0, 0, 1, 0]], float)


def _gains(sc, **given):
    """The six gains of :data:`derive.model.laws.GAIN_NAMES`: ``sc``'s,
    overridden by the ``given`` ones that are not None."""
    g = sc.gains()
    return {n: float(g[n] if given.get(n) is None else given[n]) for n in laws.GAIN_NAMES}


def closed_loop_matrices(sc, kp=None, kd=None, k=None, knut=None, tau1=None, tau2=None,
                         network=None):
    """``(A_cl, b_r, C, D)`` of the closed loop from the pitch reference.

    The plant is ``linear_model`` (8)-(10) at the configured ``eta``; the law
    is the combined law (25)-(27) plus the network (37)-(38), realised once in
    :func:`derive.model.laws.realisation` and closed by
    :func:`derive.model.laws.close_loop`. The state is ``z`` (6), followed
    by the network's two states when ``network`` is true; by default
    (``network=None``) the network states are present only when
    ``knut != 0``, so ``knut = 0`` gives the 6 states of (31). With
    ``network=True`` and ``knut = 0`` the (uncoupled) network poles
    ``-1/tau1, -1/tau2`` of (41) are kept.
    """
    g = _gains(sc, kp=kp, kd=kd, k=k, knut=knut, tau1=tau1, tau2=tau2)
    if network is None:
        network = g["knut"] != 0
    if not network and g["knut"] != 0:
        raise InputError(f"knut = {g['knut']!r} needs the network states (network=True)")
    real = laws.realisation("combined" if network else "pd", **g)
    A, B, _ = loops.plant_model(sc)
    Acl, bref, bref_rate = laws.close_loop(A, B[:, 0], real, Z_ANGLES, Z_RATES)
    # the reference's rate term: the shift w = x - bref_rate r removes r'
    br = bref + Acl @ bref_rate
    ny = Acl.shape[0]
    C = np.zeros((3, ny))
    C[:, :3] = np.eye(3)
    D = (C @ bref_rate).reshape(3, 1)              # zero: b has no angle rows
    return Acl, br.reshape(-1, 1), C, D


def closed_loop_ss(sc, **gains):
    """Closed loop of the combined law as ``control.StateSpace`` (input ``r``,
    outputs ``psi, phi, theta``); keyword gains override ``sc``'s
    (``kp, kd, k, knut, tau1, tau2``)."""
    ct = _control()
    A, B, C, D = closed_loop_matrices(sc, **gains)
    return ct.ss(A, B, C, D, inputs=["theta_ref"], outputs=OUTPUTS)


def closed_loop_pd_ss(sc, k=None, kp=None, kd=None):
    """(31) closed loop (no network) as ``control.StateSpace``."""
    return closed_loop_ss(sc, k=k, kp=kp, kd=kd, knut=0.0)


def closed_loop_nutation_ss(sc, knut=None, tau1=None, tau2=None, kp=None, kd=None):
    """(41) closed loop (``k = 0``) as ``control.StateSpace``."""
    knut = sc.knut if knut is None else knut
    if knut == 0:
        raise InputError("knut must be non-zero for the network loop (41); use closed_loop_pd_ss")
    return closed_loop_ss(sc, k=0.0, knut=knut, tau1=tau1, tau2=tau2, kp=kp, kd=kd)
