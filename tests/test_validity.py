"""One set of validity rules: the C guards, the Python checks in front of the
CasADi functions and the spacecraft files give the same verdict on the same
table of good and bad cases; inside the documented ranges nothing overflows,
in double or in float (corners of the box)."""
import itertools
import math
import tomllib

import numpy as np
import pytest

from support import cbuild as cb
from derive.model import validity
from derive.analysis.plant import config
from derive.errors import ConfigError, InputError
from generated import casadi_model as cm

C = {c.name: c.value for c in validity.CONSTANTS}
PAPER = dict(Ix=17581.0, Iy=16533.0, Iz=3529.0, Ixz=482.0, omega_0=7.2722e-5, h=475.0,
             eta=0.0, kp=20.0, kd=150.0, k=1.0, knut=1e3, tau1=36.0, tau2=36.0)

# (changes to the paper's values, expected C code of bm_charpoly_nutation, or
# of bm_charpoly_pd for k, which only it takes). Written from the documented
# ranges, not read from the code.
CASES = [
    ({}, "BM_OK"),
    ({"Ix": -1.0}, "BM_ERR_RANGE"),
    ({"Ix": 1e154, "Iz": 1e154}, "BM_ERR_RANGE"),
    ({"Iy": 5e-5}, "BM_ERR_RANGE"),
    ({"Iz": 2e8}, "BM_ERR_RANGE"),
    ({"Ixz": -2e8}, "BM_ERR_RANGE"),
    ({"Ixz": 9000.0}, "BM_ERR_INERTIA"),
    ({"Iy": 30000.0}, "BM_ERR_INERTIA"),                 # Iy > Ix + Iz
    # principal moments (5e-5, 1, 1): a physical body, its smallest moment below 1e-4
    ({"Ix": 0.500025, "Iy": 1.0, "Iz": 0.500025, "Ixz": 0.499975}, "BM_ERR_RANGE"),
    ({"Ix": 0.50025, "Iy": 1.0, "Iz": 0.50025, "Ixz": 0.49975}, "BM_OK"),   # 5e-4
    ({"omega_0": 0.0}, "BM_ERR_RANGE"),
    ({"omega_0": -7.2722e-5}, "BM_ERR_RANGE"),
    ({"omega_0": 1e300}, "BM_ERR_RANGE"),
    ({"omega_0": 1e-300}, "BM_ERR_RANGE"),
    ({"omega_0": 1e-2}, "BM_OK"),
    ({"h": -475.0}, "BM_OK"),
    ({"h": 1e300}, "BM_ERR_RANGE"),
    ({"h": -1.5e5}, "BM_ERR_RANGE"),
    ({"eta": 100.0}, "BM_ERR_RANGE"),
    ({"eta": -1.0}, "BM_OK"),
    ({"kp": 1e20}, "BM_ERR_RANGE"),
    ({"kp": -20.0}, "BM_OK"),
    ({"kd": 2e8}, "BM_ERR_RANGE"),
    ({"k": -1e5}, "BM_ERR_RANGE"),
    ({"knut": -1e4}, "BM_OK"),
    ({"knut": 2e10}, "BM_ERR_RANGE"),
    ({"tau2": 1e-300}, "BM_ERR_RANGE"),
    ({"tau1": 1e300}, "BM_ERR_RANGE"),
    ({"tau1": -1.0}, "BM_ERR_RANGE"),
    ({"tau1": 1e-6}, "BM_OK"),
]
P_KEYS = ("Ix", "Iy", "Iz", "Ixz", "omega_0")


def _c_code(clib, E, v):
    p = [v[n] for n in P_KEYS]
    rc, _ = clib.charpoly_nutation(p, v["h"], v["eta"], v["kp"], v["kd"], v["knut"],
                                     v["tau1"], v["tau2"])
    rc_pd, _ = clib.charpoly_pd(p, v["h"], v["eta"], v["kp"], v["kd"], v["k"])
    names = {code: name for name, code in E.items()}
    return names[rc], names[rc_pd]


@pytest.mark.parametrize("change,expected", CASES)
def test_same_verdict_from_c_python_and_config(clib, change, expected):
    E = cb.ERROR_CODES
    v = {**PAPER, **change}
    c_nut, c_pd = _c_code(clib, E, v)
    assert (c_pd if "k" in change else c_nut) == expected
    # the Python check in front of the CasADi functions
    args = ([v[n] for n in P_KEYS], v["h"], v["eta"], v["kp"], v["kd"], v["knut"], v["tau1"],
            v["tau2"])
    assert validity.call_code(cm.charpoly_nutation, args) == c_nut
    pd_args = ([v[n] for n in P_KEYS], v["h"], v["eta"], v["kp"], v["kd"], v["k"])
    assert validity.call_code(cm.charpoly_pd, pd_args) == c_pd
    if c_nut == "BM_OK":
        validity.check_call(cm.charpoly_nutation, *args)
    else:
        with pytest.raises(InputError):
            validity.check_call(cm.charpoly_nutation, *args)
    # the spacecraft file / command-line options (the design rules add h != 0
    # and tau1, tau2 > 0 to the same table; none of these cases touches them
    # but tau1 = -1)
    sc = config.example("paper")
    if expected == "BM_OK":
        sc.with_overrides(**change)
    else:
        with pytest.raises(ConfigError) as e:
            sc.with_overrides(**change)
        assert any(n in str(e.value) for n in change)


CTRL = dict(kp=20.0, kd=150.0, k=1.0, knut=1e3, tau1=36.0, tau2=36.0, tau_d=0.25, dt=0.5,
            hdot_max=0.5, omega_pw=0.0278, ktp=0.0, ktd=0.0, etadot_max=0.0)
_KTP_MAX = validity.constant("BM_KTP_MAX").value
_KTD_MAX = validity.constant("BM_KTD_MAX").value
CTRL_CASES = [({}, True), ({"dt": 1e-5}, False), ({"dt": 1e-4}, True), ({"dt": 2e4}, False),
              ({"knut": 5.0, "tau1": 0.0}, False), ({"knut": 0.0, "tau1": 0.0, "tau2": 0.0}, True),
              ({"kd": 0.0, "tau_d": 0.0}, True), ({"tau_d": 0.0}, False),
              ({"tau_d": 1e-7}, False), ({"hdot_max": 1e5}, False), ({"kp": -1e7}, False),
              ({"omega_pw": 6.1}, False), ({"omega_pw": 5.9}, True), ({"knut": -1e10}, True),
              # the wheel-tilt loop (beyond the paper): fields appended to bm_ctrl_params
              ({"ktp": 1e-3, "etadot_max": 1e-3}, True), ({"ktp": 1e-3}, False),
              ({"ktd": -0.9, "etadot_max": 0.0}, False), ({"etadot_max": 0.0}, True),
              ({"ktp": -_KTP_MAX, "etadot_max": 10.0}, True),
              ({"ktp": 1.1 * _KTP_MAX, "etadot_max": 1.0}, False),
              ({"ktd": 2 * _KTD_MAX, "etadot_max": 1.0}, False),
              ({"ktd": -_KTD_MAX, "etadot_max": 1.0}, True),
              ({"etadot_max": 11.0}, False), ({"etadot_max": -1e-3}, False),
              ({"ktd": 0.5, "etadot_max": 1.0, "kd": 0.0, "tau_d": 0.0}, False),
              ({"ktp": 0.5, "etadot_max": 1.0, "kd": 0.0, "tau_d": 0.0}, True)]

#: The tilt fields of CTRL_CASES that a spacecraft file's [tilt] table holds.
TILT_FILE_KEYS = ("ktp", "ktd", "etadot_max")


@pytest.mark.parametrize("change,ok", CTRL_CASES)
def test_controller_same_verdict(clibs, change, ok):
    import ctypes
    d = {**CTRL, **change}
    lib = clibs["double"]
    rc = lib.lib.bm_ctrl_validate(ctypes.byref(lib.params(**d)))
    assert (rc == cb.BM_OK) == ok and rc in (cb.BM_OK, cb.BM_ERR_PARAM)
    assert (not validity.violations(d, ("controller",))) == ok
    # a spacecraft file's [tilt] table: the same rules (those it can see: not
    # the sampling parameters' tau_d)
    tilt = {n: d[n] for n in TILT_FILE_KEYS if n in d}
    if change and not set(change) - set(TILT_FILE_KEYS):
        data = tomllib.loads(config.example_path("paper").read_text())
        data["tilt"] = tilt
        if ok:
            config.from_dict(data)
        else:
            with pytest.raises(ConfigError, match=r"\[tilt\]"):
                config.from_dict(data)


@pytest.mark.parametrize("eta_max,ok", [(0.1, True), (1.0, True), (1.5, False), (0.0, False),
                                        (-0.1, False)])
def test_pivot_travel_within_the_eta_rule(eta_max, ok):
    data = tomllib.loads(config.example_path("paper").read_text())
    data["tilt"] = {"eta_max": eta_max}
    assert (not validity.violations({"eta": eta_max}, ("wheel",)) and eta_max > 0) == ok
    if ok:
        assert config.from_dict(data).eta_max == eta_max
    else:
        with pytest.raises(ConfigError, match=r"\[tilt\] eta_max"):
            config.from_dict(data)


def _body(a, b, c, ang):
    """Inertia (1) of principal moments a (x'), b (y), c (z') turned by ``ang``
    about roll: an independent construction of physical extreme bodies."""
    ca, sa = math.cos(ang), math.sin(ang)
    return [a * ca * ca + c * sa * sa, b, a * sa * sa + c * ca * ca, (c - a) * sa * ca]


LO, HI = 1.001 * C["BM_I_MIN"], C["BM_I_MAX"]
BODIES = [_body(a, b, c, ang) for a, b, c in
          [(LO, LO, 1.5 * LO), (0.5 * HI, 0.5 * HI, 0.999 * HI), (LO, 0.5 * HI, 0.5 * HI),
           (0.5 * HI, LO, 0.5 * HI), (0.4 * HI, 0.6 * HI, 0.999 * HI), (1.0, 1.0, 1.5)]
          for ang in (0.0, 0.785, -0.3)]


def _ill_conditioned(I, precision):
    """Smallest/largest principal moment below what the precision resolves:
    float cannot tell such a body from a singular one."""
    Ix, Iy, Iz, Ixz = I
    m, r = 0.5 * (Ix + Iz), math.hypot(0.5 * (Ix - Iz), Ixz)
    lo, hi = min(Iy, m - r), max(Iy, m + r)
    return precision == "float" and lo / hi < 1e-5


@pytest.mark.slow
@pytest.mark.parametrize("precision", ["double", "float"])
def test_no_overflow_at_the_corners_of_the_ranges(clibs, precision):
    """Every model function at the corners of the documented box (extreme
    physical bodies, both orbit-rate ends, every other input at +-its bound)
    returns BM_OK with finite outputs: nothing overflows inside the ranges.
    Float rejects (BM_ERR_INERTIA) only bodies it cannot resolve."""
    m = clibs[precision]
    E = cb.ERROR_CODES
    H, K, KD, KN = C["BM_H_MAX"], C["BM_KP_MAX"], C["BM_KD_MAX"], C["BM_KNUT_MAX"]
    A, R, T = C["BM_ANGLE_MAX"], C["BM_RATE_MAX"], C["BM_TORQUE_MAX"]
    taus = (C["BM_TAU_MIN"], C["BM_TAU_MAX"])
    n = 0
    for I in BODIES:
        allowed = {E["BM_OK"]} | ({E["BM_ERR_INERTIA"]} if _ill_conditioned(I, precision)
                                  else set())
        for w0 in (C["BM_OMEGA0_MIN"], C["BM_OMEGA0_MAX"]):
            p = I + [w0]
            for h, eta in itertools.product((-H, 1e-9 * H, H), (-1.0, 1.0)):
                rc, *outs = m.linear_model(p, h, eta)
                assert rc in allowed and all(np.all(np.isfinite(o)) for o in outs)
                rc, *outs = m.transfer_polynomials(p, h)
                assert rc in allowed and all(np.all(np.isfinite(o)) for o in outs)
                for kp, kd, k in itertools.product((-K, K), (-KD, KD), (-C["BM_K_MAX"], 0.0)):
                    rc, c = m.charpoly_pd(p, h, eta, kp, kd, k)
                    assert rc in allowed and np.all(np.isfinite(c)), (p, h, kp, kd, k)
                    for knut, t1, t2 in itertools.product((-KN, KN), taus, taus):
                        rc, c = m.charpoly_nutation(p, h, eta, kp, kd, knut, t1, t2)
                        assert rc in allowed and np.all(np.isfinite(c)), (p, h, knut, t1, t2)
                        n += 1
            for sg in itertools.product((-1.0, 1.0), repeat=6):
                x = [A * sg[0], 1.0 * sg[1], A * sg[2], R * sg[3], R * sg[4], R * sg[5], H * sg[0],
                     sg[1]]
                u = [T * sg[5], R * sg[4], T * sg[3], T * sg[2], T * sg[1]]
                rc, xd = m.dynamics(p, x, u)
                assert rc in allowed and np.all(np.isfinite(xd)), (p, x, u)
    assert n == len(BODIES) * 2 * 6 * 8 * 8


@pytest.mark.parametrize("precision", ["double", "float"])
def test_controller_never_overflows_inside_the_ranges(clibs, precision):
    """Extreme legal parameters, driven by the worst legal samples (+-pi,
    alternating at Nyquist, and held): every step returns BM_OK (never
    BM_ERR_OVERFLOW) and the memory stays finite."""
    lib = clibs[precision]
    n = 0
    for kp, kd, knut, tau, tau_d, dt in itertools.product(
            (C["BM_KP_MAX"],), (-C["BM_KD_MAX"], C["BM_KD_MAX"]), (-C["BM_KNUT_MAX"],),
            (C["BM_TAU_MIN"], C["BM_TAU_MAX"]), (C["BM_TAU_MIN"], C["BM_TAU_MAX"]),
            (C["BM_DT_MIN"], C["BM_DT_MAX"])):
        prm = lib.params(kp=kp, kd=kd, k=C["BM_K_MAX"], knut=knut, tau1=tau, tau2=tau,
                         tau_d=tau_d, dt=dt, hdot_max=C["BM_TORQUE_MAX"], omega_pw=0.0)
        rc, st = lib.init(prm)
        assert rc == cb.BM_OK
        big = C["BM_MEAS_MAX"] * (1 - 1e-6)
        seq = [big * (-1) ** i for i in range(200)] + [big] * 200
        codes, cmds = lib.run(prm, st, seq, seq, [-v for v in seq])
        assert set(codes) == {cb.BM_OK}
        assert all(math.isfinite(v) for v in list(st.mem) + cmds)
        n += 1
    assert n == 16


@pytest.mark.parametrize("precision", ["double", "float"])
def test_tilt_loop_never_overflows_inside_the_ranges(clibs, precision):
    """The tilt section at its extreme legal gains, filter and sample period,
    driven by the worst legal roll samples: every bm_ctrl_step_tilt returns
    BM_OK and the memory stays finite."""
    lib = clibs[precision]
    n = 0
    for ktp, ktd, tau_d, dt in itertools.product(
            (-C["BM_KTP_MAX"], C["BM_KTP_MAX"]), (-C["BM_KTD_MAX"], C["BM_KTD_MAX"]),
            (C["BM_TAU_MIN"], C["BM_TAU_MAX"]), (C["BM_DT_MIN"], C["BM_DT_MAX"])):
        prm = lib.params(kp=1.0, kd=1.0, k=0.0, knut=0.0, tau1=0.0, tau2=0.0, tau_d=tau_d,
                         dt=dt, hdot_max=1.0, omega_pw=0.0, ktp=ktp, ktd=ktd,
                         etadot_max=C["BM_ETADOT_MAX_MAX"])
        rc, st = lib.init(prm)
        assert rc == cb.BM_OK
        big = C["BM_MEAS_MAX"] * (1 - 1e-6)
        for i in range(400):
            ph = big * (-1) ** i if i < 200 else big
            rc, _, e = lib.step_tilt(prm, st, 0.0, ph)
            assert rc == cb.BM_OK and abs(e) <= C["BM_ETADOT_MAX_MAX"]
        assert all(math.isfinite(v) for v in st.mem)
        n += 1
    assert n == 16


def test_python_check_names_the_input_and_range():
    with pytest.raises(InputError, match=r"omega_0 = 0.0: must satisfy omega_0 in \[1e-7, 1e-2\]"):
        validity.check({"omega_0": 0.0}, ("model",))
    with pytest.raises(InputError, match=r"Ix must be finite"):
        validity.check({"Ix": math.nan}, ("model",))
    with pytest.raises(InputError, match=r"Iy must be a number"):
        validity.check({"Iy": True}, ("model",))


def test_every_rule_is_emitted_where_it_applies():
    """Each rule of a C scope appears as a guard of some emitted function,
    by its documentation line (the C sources are generated from the table)."""
    from pathlib import Path
    text = "".join(p.read_text() for p in cb.GEN_C.glob("*.c"))
    for r in validity.RULES:
        if set(r.scopes) & {"model", "state", "wheel", "gains", "controller", "measurement"}:
            assert f"/* {r.doc} */" in text, r.doc
    header = (cb.GEN_C / "bias_momentum.h").read_text()
    for c in validity.CONSTANTS:
        assert f"#define {c.name} " in header


def test_constant_names_are_unique():
    """Each bound of the table is defined once (a second definition of the
    same name would print two #defines of it into the header)."""
    names = [c.name for c in validity.CONSTANTS]
    assert len(names) == len(set(names)), sorted(n for n in names if names.count(n) > 1)
