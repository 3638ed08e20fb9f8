"""python-control objects: (21), (23), (24), (35), (36) as TransferFunction,
the closed loops as StateSpace, against the linear model and the
characteristic polynomials."""
import control as ct
import numpy as np
import pytest

from derive.analysis.loops import interop
from derive.analysis.loops import locus
from derive.analysis.loops import loops

W = np.logspace(-5.5, -0.5, 23)


def _fr(sys, i=0):
    return np.array([sys(1j * w) if sys.noutputs == 1 else sys(1j * w)[i, 0] for w in W])


def test_plant_tf_types(paper):
    tf = interop.plant_tf(paper)
    assert set(tf) == {"theta", "psi", "phi"}
    assert all(isinstance(g, ct.TransferFunction) for g in tf.values())
    assert isinstance(interop.plant_ss(paper), ct.StateSpace)


@pytest.mark.parametrize("i, key", [(0, "psi"), (1, "phi"), (2, "theta")])
def test_plant_tf_equals_linear_model(paper, i, key):
    """-Delta/Gamma etc. from transfer_polynomials = C (sI - A)^-1 b of linear_model."""
    a = _fr(interop.plant_tf(paper)[key])
    b = _fr(interop.plant_ss(paper), i)
    assert np.allclose(a, b, rtol=1e-8, atol=1e-10 * np.abs(b).max())


def test_plant_tf_sign_pitch(paper):
    """The body receives -h_dot: at high frequency Theta/Hw_dot -> -1/(Iz' s^2), negative."""
    g = interop.plant_tf(paper)["theta"]
    w = 10.0
    assert (g(1j * w) * (1j * w) ** 2).real < 0


@pytest.mark.parametrize("k", [1.0, -1.0, 5.0])
def test_pointing_tf_equals_closed_loop_ss(paper, k):
    pt = interop.pointing_tf(paper, k=k)
    cl = interop.closed_loop_pd_ss(paper, k=k)
    for i, key in ((1, "phi"), (2, "theta")):
        a, b = _fr(pt[key]), _fr(cl, i)
        assert np.allclose(a, b, rtol=1e-6, atol=1e-9 * np.abs(b).max())


def test_pointing_dc_gains(paper):
    """(35): Theta tracks a constant reference; (36): Phi's DC gain is 0 (B(0) = 0)."""
    pt = interop.pointing_tf(paper, k=1.0)
    assert pt["theta"].dcgain() == pytest.approx(1.0, rel=1e-9)
    assert abs(pt["phi"].dcgain()) < 1e-12
    cl = interop.closed_loop_pd_ss(paper, k=1.0)
    assert cl.dcgain()[2, 0] == pytest.approx(1.0, rel=1e-6)


@pytest.mark.parametrize("gains, fn", [
    ({"k": 1.0, "knut": 0.0}, lambda paper: loops.pd(paper.p, paper.h, 0, paper.kp, paper.kd, 1.0)),
    ({"k": 0.0, "knut": 1e4}, lambda paper: loops.nutation(paper.p, paper.h, 0, paper.kp, paper.kd, 1e4,
                                                         paper.tau1, paper.tau2)),
    ({"k": 2.0, "knut": 2e4, "tau1": 30.0, "tau2": 45.0},
     lambda paper: loops.combined(paper.p, paper.h, 0, paper.kp, paper.kd, 2.0, 2e4, 30.0, 45.0)),
])
def test_closed_loop_poles_are_charpoly_roots(paper, gains, fn):
    ev = np.sort_complex(interop.closed_loop_ss(paper, **gains).poles())
    r = np.sort_complex(locus.batch_roots(fn(paper))[0])
    assert np.allclose(ev, r, rtol=1e-9, atol=1e-13)


def test_closed_loop_network_tracks_pitch(paper):
    """With the network (41) theta still tracks r (DC gain 1) and roll is not
    offset (the network's differentiator: DC gain 0)."""
    cl = interop.closed_loop_nutation_ss(paper)
    g = cl.dcgain()
    assert g[2, 0] == pytest.approx(1.0, rel=1e-6) and abs(g[1, 0]) < 1e-9
    t = np.linspace(0, 100, 501)
    theta = np.squeeze(ct.step_response(cl, t).outputs)[2]
    assert theta.max() > 0.9                      # pitch loop responds within ~100 s
    with pytest.raises(ValueError, match="knut"):
        interop.closed_loop_nutation_ss(paper, knut=0.0)


# --------------------------------------------------------------------------
# one rule for the pivot angle eta
# --------------------------------------------------------------------------

@pytest.mark.parametrize("fn", [lambda s: interop.plant_tf(s),
                                lambda s: interop.pointing_tf(s, k=1.0)])
def test_eta_zero_only_functions_refuse_eta(paper, fn):
    """(21)-(24), (35), (36) are derived at eta = 0: given eta != 0 these
    functions raise InputError naming eta (they used eta = 0 silently)."""
    from derive.errors import InputError
    with pytest.raises(InputError, match=r"eta = 0 only.*got eta = 0\.3"):
        fn(paper.with_overrides(eta=0.3))

