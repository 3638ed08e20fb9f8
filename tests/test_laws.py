"""The control law defined once (derive/model/laws.py): it reproduces (31),
(41) and the combined polynomial; its one numeric realisation has the roots
of the generated characteristic polynomials as eigenvalues; one owner each
for the damping sign, the nutation frequency and the rational conversion."""
import re
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from support import spec_forms as S
from derive.model import closed_loop, laws, numeric, stability
from derive.model.symbols import eta, k, kd, knut, kp, s, tau1, tau2, tau_d
from derive.analysis.plant import config
from derive.analysis.loops import exact
from derive.analysis.loops import interop
from derive.analysis.loops import locus
from derive.analysis.loops import modes
from derive.analysis.design import tune

ROOT = Path(__file__).resolve().parents[1]


def zero(e):
    return sp.expand(e) == 0


def test_law_reproduces_31_41_and_the_combined_polynomial(derivation):
    tp = derivation.tp_phys
    assert zero(laws.charpoly_transfer(tp, "pd") - S.CL31)
    assert zero(laws.charpoly_transfer(tp, "nutation") - S.CL41)
    # the combined law at eta = 0, written out by hand from (25)-(27), (37)-(38)
    den = (1 + tau1 * s) * (1 + tau2 * s)
    comb = den * (S.GAMMA + (kp + kd * s) * (S.DELTA + k * S.B)) + knut * s * S.B
    assert zero(laws.charpoly_transfer(tp, "combined") - comb)
    assert zero(derivation.cl_comb_eta.subs(eta, 0) - comb)


def test_law_sections():
    num, den = laws.pd_section(filtered=True)
    assert sp.simplify(num / den - (kp + kd * s / (1 + tau_d * s))) == 0
    assert sp.simplify(laws.pd_law() - (kp + kd * s)) == 0
    n, d = laws.network_section()
    assert sp.simplify(n / d - knut * s / ((1 + tau1 * s) * (1 + tau2 * s))) == 0
    # the combined law's phi channel is k C_pd + G_nut, its theta channel C_pd
    L = laws.law("combined")
    assert sp.simplify(L.channel("phi") / L.den - (k * (kp + kd * s) + n / d)) == 0
    assert sp.simplify(L.channel("theta_ref") + L.channel("theta")) == 0


#: The law's expressions, as they would be written: a reviewer grepping for
#: the PD or the network must find one definition (derive/model/registry/sections.py).
LAW_PATTERNS = [r"kp \+ kd \* s", r"kd \* s \+ kp", r"kp \* tau_d \+ kd", r"knut \* s\b",
                r"\(1 \+ tau1 \* s\)", r"- xc\[0\] - \(t1 \+ t2\)", r"kp \* Cp \+ kd \* Cd"]


def test_the_law_is_written_once():
    hits = {}
    for path in sorted((ROOT / "derive").rglob("*.py")):
        code = "\n".join(line.split("#")[0] for line in path.read_text().splitlines()
                         if not line.lstrip().startswith(("\"", "'", "``", "*")))
        for pat in LAW_PATTERNS:
            if re.search(pat, code):
                hits.setdefault(pat, set()).add(path.relative_to(ROOT).as_posix())
    # paper.py holds the paper's printed (31), (41), the forms the report
    # checks the derivation against (it feeds no computation)
    allowed = {"derive/model/registry/sections.py", "derive/model/paper.py"}
    others = {p: f for p, f in hits.items() if f - allowed}
    assert not others, others


CASES = [  # (spacecraft overrides, gains)
    ({}, dict(kp=20.0, kd=150.0, k=2.0, knut=2e4, tau1=30.0, tau2=45.0)),
    ({"eta": 0.3}, dict(kp=20.0, kd=150.0, k=-1.5, knut=-1e4, tau1=20.0, tau2=60.0)),
    ({"Ixz": -300.0, "h": -400.0}, dict(kp=5.0, kd=300.0, k=0.5, knut=3e3, tau1=5.0,
                                        tau2=90.0)),
]


@pytest.mark.parametrize("over, g", CASES)
def test_realisation_eigenvalues_are_the_generated_charpoly_roots(cm, over, g):
    sc = config.example("paper").with_overrides(**over)
    A, B, _ = (np.asarray(x) for x in cm.linear_model(sc.p, sc.h, sc.eta))
    for name, fn, args in (
            ("combined", cm.charpoly_combined, [g[n] for n in laws.GAIN_NAMES]),
            ("pd", cm.charpoly_pd, [g["kp"], g["kd"], g["k"]]),
            ("nutation", cm.charpoly_nutation, [g["kp"], g["kd"], g["knut"], g["tau1"],
                                                g["tau2"]])):
        real = laws.realisation(name, **g)
        Acl, _, _ = laws.close_loop(A, B[:, 0], real, interop.Z_ANGLES, interop.Z_RATES)
        ev = np.sort_complex(np.linalg.eigvals(Acl))
        coeffs = np.asarray(fn(sc.p, sc.h, sc.eta, *args)).ravel()
        roots = np.sort_complex(locus.batch_roots(coeffs)[0])
        scale = np.max(np.abs(roots))
        assert ev.size == roots.size
        assert np.max(np.abs(ev - roots)) < 1e-7 * scale, name


def test_interop_and_modes_use_the_one_realisation():
    sc = config.example("paper")
    g = dict(kp=20.0, kd=150.0, k=2.0, knut=2e4, tau1=30.0, tau2=45.0)
    A, B, _ = interop.loops.linear_model(sc.p, sc.h, sc.eta)
    Acl = laws.close_loop(A, B[:, 0], laws.realisation("combined", **g),
                          interop.Z_ANGLES, interop.Z_RATES)[0]
    assert np.array_equal(interop.closed_loop_matrices(sc, **g)[0], Acl)
    assert np.array_equal(modes.state_matrix(sc, "combined", **g), Acl)


def test_exact_evaluate_has_an_operator_for_every_generated_instruction(cm):
    import casadi as ca
    R = sp.ring([sp.Symbol("x")], sp.QQ)[0]
    table = exact._operators(R, lambda x, what: x, lambda fn, x: x)
    own = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST}
    for f in (cm.charpoly_pd, cm.charpoly_nutation, cm.charpoly_combined, cm.linear_model,
              cm.transfer_polynomials):
        ops = {f.instruction_id(i) for i in range(f.n_instructions())}
        assert ops - own <= set(table), f.name()


def test_exact_charpoly_combined_is_the_generated_function_replayed(derivation):
    sc = config.example("paper")
    d = dict(kp=20.0, kd=150.0, k=-1.0, knut=1e4, tau1=35.9712, tau2=35.9712)
    got = exact.charpoly_combined(sc.p, sc.h, 0.0, *d.values())
    vals = {**{n: getattr(sc, n) for n in ("Ix", "Iy", "Iz", "Ixz", "omega_0", "h")},
            "eta": 0.0, **d}
    ref = derivation.cl_comb_eta.xreplace(numeric.substitution(vals))
    assert zero(got - ref)


def test_one_rational_conversion():
    assert stability.rational is numeric.rational and exact.exact_number is numeric.rational
    assert numeric.rational(7.2722e-5) == sp.Rational(36361, 500000000)
    assert numeric.rational(Fraction(1, 3)) == sp.Rational(1, 3)
    assert numeric.rational(sp.Float("0.1")) == sp.Rational(1, 10)
    with pytest.raises(ValueError):
        numeric.rational(True)


def _nutation_real_part(sc, **g):
    """Re of the upper pole that the eigenvectors name nutation (closed-loop
    matrix eigenvalues: independent of the polynomials)."""
    A = modes.state_matrix(sc, "combined", **g)
    lam = np.linalg.eigvals(A)
    return modes.find(sc, lam, "combined", **g).real


@pytest.mark.parametrize("over", [{}, {"Ixz": -482.0}, {"h": -475.0}])
@pytest.mark.parametrize("gain", ["k", "knut"])
def test_damping_sign_of_k_and_knut_agrees_with_eigenvalues(over, gain):
    sc = config.example("paper").with_overrides(**over)
    om = modes.nutation_frequency(sc)
    if gain == "k":
        cl, sym = exact.charpoly_pd(sc.p, sc.h, sc.eta, sc.kp, sc.kd, k), k
        step, base = 1e-3, dict(knut=0.0)
    else:
        cl, sym = exact.charpoly_nutation(sc.p, sc.h, sc.eta, sc.kp, sc.kd, knut, sc.tau1,
                                          sc.tau2), knut
        step, base = 1.0, dict(k=0.0)
    d = closed_loop.damping_sign(cl, sym, om)
    assert d.sign in (1, -1) and not d.uncoupled
    g = {**sc.gains(), **base}
    plus = _nutation_real_part(sc, **{**g, gain: d.sign * step})
    minus = _nutation_real_part(sc, **{**g, gain: -d.sign * step})
    assert plus < minus


def test_damping_sign_is_zero_when_nothing_couples_and_tune_agrees():
    sc = config.example("paper").with_overrides(Ixz=0.0)
    om = modes.nutation_frequency(sc)
    for cl, sym in ((exact.charpoly_pd(sc.p, sc.h, 0.0, sc.kp, sc.kd, k), k),
                    (exact.charpoly_nutation(sc.p, sc.h, 0.0, sc.kp, sc.kd, knut, sc.tau1,
                                             sc.tau2), knut)):
        d = closed_loop.damping_sign(cl, sym, om)
        assert d.uncoupled and d.sign == 0 and d.sensitivity == 0
    # tune's baselines then offer no "damping sign" variant of the configured k
    names = [b["name"] for b in tune.baselines(sc)]
    assert not any("damping sign" in n for n in names), names


def test_one_nutation_frequency():
    sc = config.example("leo_small")
    assert not hasattr(tune, "_nutation_frequency")
    assert modes.nutation_frequency(sc) == closed_loop.nutation_frequency(
        modes.open_loop_poles(sc))
