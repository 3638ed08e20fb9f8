"""The registry of control laws (:mod:`derive.model.registry`).

* The bundled laws, as descriptors, give the closed-loop polynomials the
  derivation builds by hand: (31), (41) and the combined law at any pivot
  angle, the combined law on the general model, the tilt loop's.
* A law defined in this file only -- a roll PD through the external roll
  torque, ``Ty = -(a phi + b phi')`` (derivative filter ``tau_d`` in its
  sampled form) -- gets, with no edit under ``derive/`` or ``templates/``:
  its characteristic polynomial, emitted in C and CasADi and equal to the
  eigenvalues of the AD linearisation of ``dynamics_full`` closed by the
  law; its sampled step in C and CasADi, equal to python-control's Tustin
  map; a nonlinear simulation, equal at small angles to the sampled linear
  loop (c2d of the AD linearisation); and a search over its gains.
"""
import ctypes
import importlib.util

import casadi as ca
import control
import numpy as np
import pytest
import scipy.linalg
import sympy as sp

from derive.model import registry as laws
from derive.analysis.plant import config
from derive.analysis.sim import law_sim
from derive.analysis.design import law_tune
from derive.emit import files
from derive.flight import build
from derive.model.registry import Gain, Law, Section, closed_loop
from derive.model import polynomials
from derive.model.symbols import s, tau_d
from test_general_model import holding_torque, z_dynamics_full
from test_generated_code import kin_casadi

a, b = sp.symbols("a b", real=True)

#: The new law: roll PD through the external roll torque.
ROLL_PD = Law(
    "roll_pd_ty", "roll PD through the external roll torque", "a test law",
    gains=(Gain("a", a, "torque/rad", -1e3, 1e3, 1e-3, "roll gain"),
           Gain("b", b, "torque s/rad", -1e5, 1e5, 0.05, "roll-rate gain")),
    sections=(Section("Ty", "phi", -(a * (1 + tau_d * s) + b * s), 1 + tau_d * s),))

SC = config.example("leo_small")
PF, H, ETA = np.array(SC.pf, float), float(SC.h), float(SC.eta)
GAINS = {"a": 1e-3, "b": 0.05}
TAU_D, DT = 0.5, 0.25


def _same_polynomial(got, want):
    return len(got) == len(want) and all(polynomials.is_identity(x, y)
                                         for x, y in zip(got, want))


@pytest.mark.slow
def test_bundled_laws_are_the_hand_derived_polynomials(derivation):
    d = derivation
    assert laws.names()[:4] == ("pd", "nutation", "combined", "tilt")
    assert _same_polynomial(closed_loop.charpoly_coefficients(laws.get("combined"), d.lin_full),
                            d.cl_comb_full)
    assert _same_polynomial(closed_loop.charpoly_coefficients(laws.get("tilt"), d.lin_full),
                            d.cl_tilt_full)
    for name, ref in (("pd", d.cl_pd_eta), ("nutation", d.cl_nut_eta),
                      ("combined", d.cl_comb_eta)):
        got = closed_loop.charpoly_coefficients(laws.get(name), d.lin)
        assert _same_polynomial(got, sp.Poly(ref, s).all_coeffs()), name


def test_bad_descriptors_are_refused_by_name():
    with pytest.raises(ValueError, match="drives 'Tq'"):
        Law("x", "", "", (), (Section("Tq", "phi", 1),))
    with pytest.raises(ValueError, match="uses c, not a gain"):
        Law("x", "", "", (), (Section("Ty", "phi", sp.Symbol("c")),))
    with pytest.raises(KeyError, match="unknown law 'nope': one of pd"):
        laws.get("nope")
    ideal = Law("ideal", "", "", ROLL_PD.gains, (Section("Ty", "phi", -(a + b * s)),))
    from derive.model.registry import sampled
    with pytest.raises(ValueError, match="not proper .* filter it with tau_d"):
        sampled.tustin(ideal)


@pytest.fixture(scope="module")
def emitted(tmp_path_factory, derivation):
    """generated/ emitted with the new law beside the bundled functions; its
    three C functions built with the strict flags, its CasADi module loaded."""
    out = tmp_path_factory.mktemp("law") / "generated"
    files.emit(derivation, out, laws=(ROLL_PD,))
    fns = ("bm_charpoly_roll_pd_ty_full", "bm_law_roll_pd_ty_coefficients",
           "bm_law_roll_pd_ty_step")
    so = build.shared_library(out, "double", functions=fns, gen_c=out / "c")
    spec = importlib.util.spec_from_file_location("law_casadi", out / "casadi_model.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return ctypes.CDLL(str(so)), mod


def _c_call(lib, name, scalars, arrays, outs):
    """``(rc, [output arrays])`` of a double C function of the library."""
    dbl = ctypes.POINTER(ctypes.c_double)
    bufs = [np.ascontiguousarray(v, float) for v in arrays]
    res = [np.zeros(n) for n in outs]
    f = getattr(lib, name + "_d")
    f.restype = ctypes.c_int
    args = ([x.ctypes.data_as(dbl) for x in bufs] + [ctypes.c_double(v) for v in scalars]
            + [r.ctypes.data_as(dbl) for r in res])
    return f(*args), res


def _ad_closed_loop(cm):
    """The AD linearisation of dynamics_full about the orbit frame (held by
    its holding torque), closed by Ty = -(a phi + b phi')."""
    g = z_dynamics_full(cm, PF, H, ETA)
    u0 = np.r_[0.0, 0.0, holding_torque(PF, H, ETA)]
    _, A, B = (np.array(v) for v in g(np.zeros(6), u0))
    K = np.zeros((5, 6))
    K[3, 1], K[3, 4] = -GAINS["a"], -GAINS["b"]
    return A, B, A + B @ K


def _match(got, want, rel):
    got, want = sorted(got, key=lambda z: (z.imag, z.real)), sorted(want, key=lambda z: (z.imag, z.real))
    scale = max(np.max(np.abs(want)), 1e-300)
    return np.max(np.abs(np.array(got) - np.array(want))) <= rel * scale


@pytest.mark.slow
def test_new_law_charpoly_is_the_ad_closed_loop(cm, emitted):
    lib, mod = emitted
    _, _, Acl = _ad_closed_loop(cm)
    want = np.linalg.eigvals(Acl)
    rc, (c_coeffs,) = _c_call(lib, "bm_charpoly_roll_pd_ty_full", [H, ETA, GAINS["a"],
                                                                    GAINS["b"]], [PF], [7])
    assert rc == 0
    cas = np.array(mod.charpoly_roll_pd_ty_full(PF, H, ETA, GAINS["a"], GAINS["b"])).ravel()
    assert np.allclose(cas, c_coeffs, rtol=1e-13, atol=0)
    assert _match(np.roots(c_coeffs), want, 1e-7)
    # out of its range, a gain is refused with the parameter error
    rc, _ = _c_call(lib, "bm_charpoly_roll_pd_ty_full", [H, ETA, 2e3, 0.05], [PF], [7])
    assert rc == -6


@pytest.mark.slow
def test_new_law_sampled_step_is_the_tustin_map(emitted):
    lib, mod = emitted
    rc, (coef,) = _c_call(lib, "bm_law_roll_pd_ty_coefficients",
                          [GAINS["a"], GAINS["b"], TAU_D, DT], [], [3])
    assert rc == 0
    assert np.allclose(np.array(mod.law_roll_pd_ty_coefficients(
        GAINS["a"], GAINS["b"], TAU_D, DT)).ravel(), coef, rtol=1e-14, atol=0)
    y = np.random.default_rng(7).normal(0.0, 1e-3, 60)
    mem_c, mem_cas, out_c, out_cas = np.zeros(1), np.zeros(1), [], []
    for v in y:
        rc, (u, mem_c) = _c_call(lib, "bm_law_roll_pd_ty_step", [], [coef, mem_c, [v]], [1, 1])
        assert rc == 0
        out_c.append(u[0])
        u2, mem_cas = mod.law_roll_pd_ty_step(coef, mem_cas, [v])
        out_cas.append(float(u2))
        mem_cas = np.array(mem_cas).ravel()
    ct = control.tf([-(GAINS["a"] * TAU_D + GAINS["b"]), -GAINS["a"]], [TAU_D, 1.0])
    ref = control.forced_response(control.sample_system(ct, DT, method="tustin"),
                                  U=y).outputs.ravel()
    assert np.allclose(out_c, ref, rtol=1e-10, atol=1e-18)
    assert np.allclose(out_cas, out_c, rtol=1e-14, atol=0)


@pytest.mark.slow
def test_new_law_flies_as_its_sampled_linear_loop(cm):
    """At 1e-4 rad the nonlinear run and the linear sampled loop (the AD
    plant discretised with a zero-order hold, the Tustin law) agree."""
    A, B, _ = _ad_closed_loop(cm)
    phi0, n, dt = 1e-4, 400, 1.0
    w0 = PF[6]
    x0 = np.r_[0.0, phi0, 0.0, 0.0, 0.0, 0.0, H, ETA]
    x0[3:6] = np.array(kin_casadi(w0, ca.DM(x0[:3]), ca.DM.zeros(3))).ravel()   # q' = 0
    fl = law_sim.simulate(ROLL_PD, GAINS, PF, x0, dt, n * dt, tau_d=TAU_D,
                          torque=holding_torque(PF, H, ETA))
    M = scipy.linalg.expm(np.block([[A, B[:, 3:4]], [np.zeros((1, 7))]]) * dt)
    Ad, Bd = M[:6, :6], M[:6, 6:7]
    law = law_sim.sampled_law(ROLL_PD, GAINS, TAU_D, dt)
    z, mem, phi = np.r_[0.0, phi0, 0, 0, 0, 0], np.zeros(1), []
    for _ in range(n + 1):
        phi.append(z[1])
        u, mem = law.step(mem, [z[1]])
        z = Ad @ z + Bd[:, 0] * u[0]
    assert np.max(np.abs(fl.x[:, 1] - np.array(phi))) < 2e-3 * phi0
    wobble = np.abs(np.diff(fl.x[:, 1]))        # the nutation in roll, damped by the law
    assert np.max(wobble[-50:]) < 0.1 * np.max(wobble[:50])


@pytest.mark.slow
def test_new_law_tune_raises_its_worst_damping(derivation):
    res = law_tune.tune(ROLL_PD, derivation.lin_full, PF, H, ETA, start=GAINS,
                        box={"Ix": 0.05, "Iz": 0.05}, max_evaluations=120)
    assert res.corners == 4
    assert res.objective > res.start + 0.01
    for g in ROLL_PD.gains:
        assert g.lo <= res.gains[g.name] <= g.hi
    again = law_tune.Objective(ROLL_PD, derivation.lin_full, PF, H, ETA,
                               {"Ix": 0.05, "Iz": 0.05})
    assert again([res.gains[n] for n in ROLL_PD.gain_names]) == pytest.approx(res.objective,
                                                                               rel=1e-12)
