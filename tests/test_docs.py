"""What the README and generated/DERIVATION.md say the model is, checked.

Truth here is independent of the code under test: an independent numpy model
of the gyrostat (inertia (1), wheel momentum h (sin eta, 0, cos eta), the
orbit-frame kinematics of the spec) solved with scipy, closed forms of the
neglected effects, and the generated CasADi functions for the statements
about them. The numbers are parsed from the committed generated/DERIVATION.md,
docs/model.md (what the model is, moved out of the README) and README.md, so a
stated number that is not the computed one fails here.
"""
import pydoc
import re
import types
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import least_squares

ROOT = Path(__file__).resolve().parents[1]
REPORT = (ROOT / "generated" / "DERIVATION.md").read_text()
README = (ROOT / "README.md").read_text()
MODEL = (ROOT / "docs" / "model.md").read_text()

# Table I values (the paper's spacecraft), typed from the paper.
IX, IY, IZ, IXZ, H, W0 = 17581.0, 16533.0, 3529.0, 482.0, 475.0, 7.2722e-5
P = [IX, IY, IZ, IXZ, W0]


# ----------------------------------------------------------------------------
# An independent numpy model
# ----------------------------------------------------------------------------

def inertia(p=P):
    ix, iy, iz, ixz = p[:4]
    return np.array([[ix, 0, -ixz], [0, iy, 0], [-ixz, 0, iz]])


def axis(eta):
    return np.array([np.sin(eta), 0.0, np.cos(eta)])


def rot(i, a):
    """Frame rotation by a about axis i (the spec's R_i)."""
    c, s = np.cos(a), np.sin(a)
    if i == 0:
        return np.array([[1, 0, 0], [0, c, s], [0, -s, c]])
    if i == 1:
        return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])
    return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])


def c_bo(q):
    return rot(0, q[0]) @ rot(1, q[1]) @ rot(2, q[2])


def steady_residual(q, eta, gravity=False, p=P, h=H):
    """Body turning with the orbit frame at attitude q: w = C_bo (0, 0, w0);
    H = I w + h a is constant in body axes, so Euler's equation (3) asks
    w x H = T (T = gravity-gradient torque or 0)."""
    I = inertia(p)
    w0 = p[4]
    w = c_bo(q) @ np.array([0, 0, w0])
    T = np.zeros(3)
    if gravity:
        r = c_bo(q) @ np.array([1.0, 0, 0])
        T = 3 * w0**2 * np.cross(r, I @ r)
    return np.cross(w, I @ w + h * axis(eta)) - T


def solve_steady(eta, gravity=False, p=P, h=H):
    """(psi, phi) of the steady state, pitch held at 0 (scaled residual)."""
    f = lambda v: steady_residual([v[0], v[1], 0.0], eta, gravity, p, h) / abs(p[4] * h)
    sol = least_squares(f, [0.0, -eta], xtol=1e-15, ftol=1e-15, gtol=1e-15)
    assert np.max(np.abs(sol.fun)) < 1e-12
    return sol.x


# ----------------------------------------------------------------------------
# Reading what the documents state
# ----------------------------------------------------------------------------

def stated(name):
    """A value of the report's table "The computed values"."""
    m = re.search(rf"^\| `{re.escape(name)}` \| ([^|]+) \|", REPORT, re.M)
    assert m, f"DERIVATION.md does not state {name}"
    return float(m.group(1))


def close(stated_value, truth, digits=6):
    """Equal at the stated number of significant digits."""
    return abs(stated_value - truth) <= 0.6 * 10.0 ** (1 - digits) * abs(truth) + 1e-300


def readme_number(pattern):
    m = re.search(pattern, MODEL, re.S)
    assert m, f"docs/model.md does not state: {pattern}"
    return float(m.group(1))


def assumed_wheel():
    """The wheel the report assumes: its speed (rpm) and Jt / Js."""
    rpm = float(re.search(r"momentum at\s+(\d+) rpm", REPORT).group(1))
    ratio = stated("Jt") / stated("Js")
    return rpm, ratio


# ----------------------------------------------------------------------------
# The state: inertial body rates, the holding torque, the initial state
# ----------------------------------------------------------------------------

@pytest.mark.parametrize("eta", [0.0, 0.3, -0.7])
def test_orbit_frame_equilibrium_has_wz_omega0_and_needs_the_torque_of_c(cm, eta):
    x = [0, 0, 0, 0, 0, W0, H, eta]
    hold = W0 * (H * np.sin(eta) - IXZ * W0)     # the roll torque
    xdot = np.array(cm.dynamics(P, x, [0, 0, 0, hold, 0])).ravel()
    assert np.max(np.abs(xdot)) < 1e-20
    free = np.array(cm.dynamics(P, x, [0] * 5)).ravel()
    assert abs(free[4] + hold / IY) < 1e-12 * abs(hold / IY)   # it drifts in roll without it
    _, _, c = cm.linear_model(P, H, eta)
    assert abs(-IY * float(c[4]) - hold) < 1e-12 * abs(hold)   # the torque c carries
    # what the documents state about it
    assert stated("wz_orbit") == pytest.approx(W0, rel=1e-12)
    assert close(stated("holding_roll_torque"), -IXZ * W0**2)
    assert "wz = omega_0" in REPORT and "**inertial** angular velocity" in MODEL
    assert close(readme_number(r"at eta = 0, (-?[\d.e-]+) in-lbf: it cancels"), -IXZ * W0**2, 3)


def _readme_snippet():
    blocks = re.findall(r"```python\n(.*?)```", MODEL, re.S)
    found = [b for b in blocks if "initial_state" in b]
    assert found, "docs/model.md has no snippet that builds an initial state"
    return found[0]


def test_readme_initial_state_snippet_runs_and_is_an_equilibrium(capsys):
    ns = {}
    exec(compile(_readme_snippet(), "docs/model.md", "exec"), ns)
    x0 = np.asarray(ns["x0"], float)
    assert np.array_equal(x0[3:6], [0.0, 0.0, W0])
    assert np.max(np.abs(np.array(ns["xdot"]).ravel())) < 1e-20
    assert capsys.readouterr().out.strip()          # it prints the rates


def test_initial_state_adds_the_orbit_rate_in_body_axes():
    from derive.analysis.plant import config
    from derive.analysis.sim import simulate
    sc = config.example("paper")
    q = (0.1, -0.2, 0.3)
    rel = np.array([1e-3, -2e-3, 5e-4])
    x0 = simulate.initial_state(sc, initial_rate=rel, attitude=q)
    assert np.allclose(x0[3:6], rel + c_bo(q) @ [0, 0, sc.omega_0], rtol=0, atol=1e-15)
    assert "simulate.initial_state" in MODEL and "simulate.initial_state" in REPORT


# ----------------------------------------------------------------------------
# The gyrostat
# ----------------------------------------------------------------------------

def test_gyrostat_motor_torque_difference(cm):
    rpm, _ = assumed_wheel()
    js = H / (2 * np.pi * rpm / 60)
    assert close(stated("Js"), js)
    # u_s = h_dot + Js a . w'; with only h_dot acting, w' = -I^-1 a h_dot
    a = axis(0.0)
    ratio = 1 - js * a @ np.linalg.solve(inertia(), a)
    assert close(stated("motor_torque_ratio"), ratio)
    # the generated dynamics agree on d w' / d h_dot (central difference)
    x = [0, 0, 0, 0, 0, W0, H, 0]
    d = 1e-3
    fp = np.array(cm.dynamics(P, x, [d, 0, 0, 0, 0])).ravel()[3:6]
    fm = np.array(cm.dynamics(P, x, [-d, 0, 0, 0, 0])).ravel()[3:6]
    assert np.allclose((fp - fm) / (2 * d), -np.linalg.solve(inertia(), a), rtol=1e-8)
    assert close(readme_number(r"this is `u_s = ([\d.]+) h_dot`"), ratio)
    assert close(readme_number(r"`Js = h / Omega` = ([\d.]+) in-lbf-s\^2"), js, 3)
    assert re.search(r"I.{0,12}is the inertia of the whole\s+spacecraft, rotor included", MODEL)


# ----------------------------------------------------------------------------
# The neglected effects
# ----------------------------------------------------------------------------

def test_pivot_inertia_change_and_transverse_momentum():
    _, tr = assumed_wheel()
    js = stated("Js")
    jt = tr * js
    assert close(stated("Jt"), js / 2)
    eta = stated("eta_example")
    rotor = lambda e: jt * np.eye(3) + (js - jt) * np.outer(axis(e), axis(e))
    dJ = rotor(eta) - rotor(0.0)
    assert close(stated("dIx_pivot"), dJ[0, 0])
    assert close(stated("dIz_pivot"), dJ[2, 2])
    assert close(stated("dIxz_pivot"), -dJ[0, 2])            # I13 = -Ixz
    e = 1e-6
    slope = -(rotor(e) - rotor(-e))[0, 2] / (2 * e)
    assert close(stated("dIxz_deta"), slope, 5)
    assert close(stated("transverse_roll_kick"), jt / IY)
    assert close(readme_number(r"at eta = 0.3 Ixz changes by (-[\d.]+) in-lbf-s\^2"), -dJ[0, 2], 3)
    assert close(readme_number(r"by ([\d.e-]+) `d eta_dot`"), jt / IY, 3)


def test_gravity_gradient_against_the_secular_term():
    r = np.array([1.0, 0, 0])
    T = 3 * W0**2 * np.cross(r, inertia() @ r)
    assert T[0] == 0 and T[2] == 0
    assert close(stated("gg_roll_torque"), T[1])
    assert close(stated("secular_torque"), IXZ * W0**2)
    assert close(stated("gg_over_secular"), 3.0)
    # the roll equilibria, without and with gravity gradient (independent model)
    _, phi0 = solve_steady(0.0)
    _, phig = solve_steady(0.0, gravity=True)
    assert close(stated("roll_eq_secular"), phi0, 5)
    assert close(stated("roll_eq_gravity"), phig, 5)
    # the README's rounded figures
    assert close(readme_number(r"`3 omega_0\^2 Ixz` = ([\d.e-]+) in-lbf"), T[1], 3)
    assert close(readme_number(r"roll equilibrium from ([\d.e-]+) rad"), phi0, 3)
    assert close(readme_number(r"rad to\s+([\d.e-]+) rad\."), phig, 3)


def test_eccentricity():
    e = 1e-3
    assert re.search(r"e = 1/1000", REPORT)
    assert close(stated("eccentric_pitch_torque"), 2 * e * W0**2 * IZ)
    assert close(stated("eccentric_libration"), 2 * e)
    assert close(readme_number(r"2 e omega_0\^2 Iz`, ([\d.e-]+) in-lbf at e = 0.001"),
                 2 * e * W0**2 * IZ, 3)


# ----------------------------------------------------------------------------
# eta != 0: the equilibrium without the holding torque
# ----------------------------------------------------------------------------

def test_free_equilibrium_at_eta_0_3(cm):
    eta = stated("eta_example")
    assert eta == 0.3
    psi, phi = solve_steady(eta)
    assert close(stated("roll_eq_free"), phi)
    assert abs(stated("yaw_eq_free")) < 1e-12 and abs(psi) < 1e-12
    assert -0.31 < phi < -0.29                          # "roll near -0.3 rad"
    # the generated dynamics rest there with no torque
    q = [psi, phi, 0.0]
    x = [*q, *(c_bo(q) @ [0, 0, W0]), H, eta]
    xdot = np.array(cm.dynamics(P, x, [0] * 5)).ravel()
    assert np.max(np.abs(xdot)) < 1e-18
    # the linear model's offset: the roll torque of c against p3 of (9)
    p3 = (IZ - IX) * W0**2 + W0 * H * np.cos(eta)
    assert close(stated("roll_eq_linear"), -W0 * (H * np.sin(eta) - IXZ * W0) / p3)
    assert close(readme_number(r"rest at\s+roll (-[\d.]+) rad"), phi)
    assert close(readme_number(r"offset would say (-[\d.]+) rad"),
                 -W0 * (H * np.sin(eta) - IXZ * W0) / p3, 3)
    # said wherever eta-general results are shown
    assert re.search(r"about the orbit frame held\s+there by the roll torque in `c`", MODEL)
    assert "for eta != 0 these are loops about the orbit frame held" in REPORT


@pytest.mark.parametrize("name, eta", [("paper", 0.3), ("leo_small", -0.2),
                                       ("si_example", 0.05)])
@pytest.mark.slow
def test_analyze_says_what_holds_the_orbit_frame_for_eta_nonzero(name, eta):
    from derive.analysis.report import analyze
    from derive.analysis.plant import config
    sc = config.example(name).with_overrides(eta=eta)
    r = analyze.analyze(sc)
    of = r["orbit_frame"]
    assert close(of["roll_torque"], sc.omega_0 * (sc.h * np.sin(eta) - sc.Ixz * sc.omega_0), 12)
    psi, phi = solve_steady(eta, p=sc.p, h=sc.h)
    assert of["free_attitude"][1] == pytest.approx(phi, rel=1e-9, abs=1e-12)
    assert of["free_attitude"][0] == pytest.approx(psi, abs=1e-12)
    text = analyze.format_table(r)
    assert "eta != 0: the loops above are about the orbit frame, held there" in text
    assert f"rests at roll {phi:.6g} rad" in text
    r0 = analyze.analyze(sc.with_overrides(eta=0.0))
    assert "orbit_frame" not in r0 and "eta != 0" not in analyze.format_table(r0)


# ----------------------------------------------------------------------------
# The CasADi functions document themselves
# ----------------------------------------------------------------------------

def _functions(cm):
    return {n: v for n, v in vars(cm).items() if isinstance(v, ca.Function)}


def test_all_is_complete(cm):
    public = {n for n, v in vars(cm).items()
              if not n.startswith("_") and not isinstance(v, types.ModuleType)}
    assert set(cm.__all__) == public
    assert len(cm.__all__) == len(set(cm.__all__))


def test_describe_covers_every_function_input_and_output(cm):
    fns = _functions(cm)
    assert set(cm.DOCS) == set(fns)
    for name, f in fns.items():
        entry = cm.DOCS[name]
        assert entry["description"].strip()
        for group, names, size in (("inputs", f.name_in(), f.size_in),
                                   ("outputs", f.name_out(), f.size_out)):
            assert [io["name"] for io in entry[group]] == names, (name, group)
            for i, io in enumerate(entry[group]):
                assert tuple(io["shape"]) == tuple(size(i)), (name, io["name"])
                assert len(io["elements"]) == size(i)[0] * size(i)[1], (name, io["name"])
                assert io["doc"].strip()
                for el, unit in io["elements"]:
                    assert unit and unit.strip(), (name, io["name"], el)
        text = cm.describe(name)
        assert text.startswith(f"{name}({', '.join(f.name_in())}) -> ({', '.join(f.name_out())})")
        for io in entry["inputs"] + entry["outputs"]:
            assert re.search(rf"^  {re.escape(io['name'])} \(\d+x\d+\): ", text, re.M)
        assert f.__doc__ == text
    with pytest.raises(KeyError):
        cm.describe("no_such_function")


def test_help_shows_the_documentation(cm):
    shown = pydoc.render_doc(cm.controller_step, renderer=pydoc.plaintext)
    assert "controller_step(coef, mem, theta, phi, theta_ref, hdot_max)" in shown
    assert "hdot_cmd" in shown and "[torque]" in shown and "[rad]" in shown
    shown = pydoc.render_doc(cm.dynamics, renderer=pydoc.plaintext)
    assert "inertial body rates" in shown


@pytest.mark.slow
def test_docs_come_from_the_specs_that_write_the_c_header(derivation, cm):
    from derive.emit import controller, functions
    header = (ROOT / "generated" / "c" / "bias_momentum.h").read_text()
    flat = " ".join(header.replace("*", " ").split())
    for spec in functions.model_functions(derivation):
        entry = cm.DOCS[spec.name]
        assert entry["description"] == spec.doc
        assert " ".join(spec.doc.split()) in flat
        for a, io in zip(spec.inputs + spec.outputs, entry["inputs"] + entry["outputs"]):
            assert io["doc"] == a.doc
            assert f"{a.name}: {a.doc}" in header
    prm = cm.DOCS["controller_coefficients"]["inputs"][0]["elements"]
    assert list(prm) == [(n, u) for n, _, _, u in controller.PARAMS]
    assert [n for n, _ in prm] == list(cm.CTRL_PARAM_NAMES)


def test_readme_lists_the_controller_functions_with_inputs_and_outputs(cm):
    casadi = (ROOT / "docs" / "casadi.md").read_text()
    section = (README[README.index("## The generated CasADi functions"):
                      README.index("## The C library")]
               + casadi[casadi.index("## The functions"):casadi.index("## Five lines")])
    for name in ("controller_coefficients", "controller_step"):
        f = getattr(cm, name)
        row = re.search(rf"^\| `{name}` \|(.*)$", section, re.M)
        assert row, name
        ins, outs = row.group(1).split("|")[:2]
        for n in f.name_in():
            assert re.search(rf"\b{n}\b", ins), (name, n)
        for n in f.name_out():
            assert re.search(rf"\b{n}\b", outs), (name, n)
    for n in list(cm.CTRL_PARAM_NAMES) + list(cm.CTRL_COEF_NAMES) + list(cm.CTRL_MEM_NAMES):
        assert n in section
    assert "describe(" in section and "help(m.controller_step)" in section
