"""The divisors of the emitted model functions carry guards an interval
analyser reads (beyond the paper; ``make prove`` runs Frama-C EVA on them):

* every division is by a named value (an input or a temporary) that a test
  before it bounds away from zero: an input by its range, a temporary by
  ``t >= BM_...`` (the inertia determinant against the bound its
  smallest-principal-moment rule implies, ``BM_DET_MIN`` / ``BM_DET_FULL_MIN``)
  or by ``(t >= C) || (t <= -C)`` (cos(phi) on either side of zero) with an
  ACSL ``split`` annotation on it, so that the analysis keeps the two sides
  apart;
* the determinant guards reject nothing the other guards accept: a library
  whose header disables them (bound -1e30) returns the same code and the
  same bits as the library as generated, in float and double, at the corners
  of the validity ranges, on the boundary of the smallest-moment rule and on
  random draws inside the ranges. The one exception, float only: a full
  tensor float cannot resolve (smallest / largest principal moment below
  1e-5), whose determinant float computes as at most 0 or below the bound
  (the unguarded code then returned BM_ERR_OVERFLOW after a division by
  zero, or BM_OK from a determinant off by orders of magnitude), is refused
  with BM_ERR_RANGE.
"""
import itertools
import math
import re

import numpy as np
import pytest

from derive.model.validity import constant
from support import cbuild as cb
from derive.flight.clib import CLib

C = {n: constant(n).value for n in ("BM_I_MIN", "BM_I_MAX", "BM_H_MAX", "BM_ETA_MAX",
                                    "BM_ANGLE_MAX", "BM_RATE_MAX", "BM_TORQUE_MAX",
                                    "BM_OMEGA0_MIN", "BM_OMEGA0_MAX")}
M, HI = C["BM_I_MIN"], C["BM_I_MAX"]
DET_BOUNDS = ("BM_DET_MIN", "BM_DET_FULL_MIN")
#: The functions that divide by an inertia determinant (what the edited
#: libraries below are built of).
GUARDED = ("bm_dynamics", "bm_dynamics_full", "bm_linear_model", "bm_linear_model_full",
           "bm_linear_model_tilt", "bm_linear_model_tilt_full")


# ------------------------------------------------------------ structure


def _model_sources():
    return sorted(p for p in cb.GEN_C.glob("bm_*.c") if p.name != "bm_controller.c")


def _body(text, fn):
    """The text of C function ``fn`` (from its definition to its closing
    brace), comments dropped except ACSL annotations (``/*@ ... */``)."""
    start = text.index(f"\nint {fn}(")
    end = text.index("\n}\n", start)
    return re.sub(r"/\*(?!@).*?\*/", "", text[start:end], flags=re.S)


def _divisors(body):
    """``(position, divisor text)`` of every division in ``body`` (the
    operand after ``/``, outer parentheses dropped)."""
    out = []
    for m in re.finditer(r"(?<![/*])/(?![*/])", body):
        i = m.end()
        if body[i] == "(":
            depth, j = 0, i
            while True:
                depth += {"(": 1, ")": -1}.get(body[j], 0)
                j += 1
                if depth == 0:
                    break
            op = body[i:j]
            while op.startswith("(") and op.endswith(")") and _balanced(op[1:-1]):
                op = op[1:-1]
        else:
            op = re.match(r"\w+(?:\([^()]*\))?", body[i:]).group(0)
        out.append((m.start(), op))
    return out


def _balanced(s):
    depth = 0
    for ch in s:
        depth += {"(": 1, ")": -1}.get(ch, 0)
        if depth < 0:
            return False
    return depth == 0


def _positive(name):
    return constant(name).value > 0


def _guarded_before(body, pos, d):
    """Whether ``body`` bounds ``d`` away from zero before position ``pos``."""
    before = body[:pos]
    if any(_positive(c) for c in re.findall(rf"isgreaterequal\({d}, (BM_\w+)\)", before)):
        return True    # an input, by its range
    if any(_positive(c) for c in re.findall(rf"\({d} >= (BM_\w+)\)", before)
           if not re.search(rf"\({d} >= {c}\) \|\|", before)):
        return True    # a temporary, by a one-sided bound
    for c in re.findall(rf"\(\({d} >= (BM_\w+)\) \|\| \({d} <= \(-\1\)\)\)", before):
        if _positive(c) and f"/*@ split ({d} >= {c}); */" in before:
            return True   # both sides of zero, kept apart by the analysis
    return False


def test_every_division_is_by_a_value_guarded_before_it():
    """In every model function, each divisor is a name (the value the guard
    tested, not an expression recomputed) bounded away from zero before the
    division; the determinant and cos(phi) are among them."""
    seen = set()
    for path in _model_sources():
        fn = path.stem
        body = _body(path.read_text(), fn)
        for pos, d in _divisors(body):
            if re.fullmatch(r"BM_R\([0-9.]+\)", d):
                continue    # a number
            assert re.fullmatch(r"\w+", d), f"{fn}: division by the expression {d!r}"
            assert _guarded_before(body, pos, d), f"{fn}: no guard on {d} before its division"
            seen.add((fn, d))
    fns = {f for f, _ in seen}
    for fn in GUARDED:
        assert fn in fns
    text = {p.stem: _body(p.read_text(), p.stem) for p in _model_sources()}
    for fn, bound in (("bm_dynamics", "BM_DET_MIN"), ("bm_dynamics_full", "BM_DET_FULL_MIN"),
                      ("bm_linear_model_tilt_full", "BM_DET_FULL_MIN")):
        assert any(re.search(rf"\({d} >= {bound}\)", text[fn]) for f, d in seen if f == fn)
    assert "/*@ split (t1 >= BM_COS_PHI_MIN); */" in text["bm_dynamics"]


# ------------------------------------------------------------ same verdicts


def _rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.diag(r))


def _tensor(moments, R):
    """``[Ix, Iy, Iz, Ixy, Ixz, Iyz]`` of the tensor ``R diag(moments) R^T``
    (products of inertia as in pf: the off-diagonal entries are ``-Ixy``...)."""
    T = R @ np.diag(moments) @ R.T
    return [T[0, 0], T[1, 1], T[2, 2], -T[0, 1], -T[0, 2], -T[1, 2]]


def _moments(rng):
    """Three principal moments in the ranges (log-uniform, the smallest at
    times exactly at or just above BM_I_MIN), satisfying the triangle rule."""
    lo = rng.choice([M, M * (1 + 1e-7), M * 10 ** rng.uniform(0, 12)])
    mid = lo * 10 ** rng.uniform(0, 12 - math.log10(lo / M))
    hi = min(mid + lo * rng.uniform(0, 1), HI) if rng.random() < 0.5 else mid
    return sorted([lo, min(mid, HI), min(hi, HI)])


def _paper_bodies(rng, n):
    """``[Ix, Iy, Iz, Ixz]``: the corners (every moment at a range end), the
    smallest-moment boundary (Ixz^2 = (Ix - I_MIN)(Iz - I_MIN), a few ulp
    either side) and random bodies turned about the pitch axis."""
    out = [[M, M, M, 0.0], [M, 2 * M, M, 0.0], [HI, HI, HI, 0.0], [M, HI, HI, 0.0],
           [HI, HI, M, 0.0], [0.5 * HI, HI, 0.5 * HI, 0.5 * HI - M]]
    for _ in range(n):
        Ix, Iz = (M * 10 ** rng.uniform(0, 12) for _ in range(2))
        edge = math.sqrt((Ix - M) * (Iz - M))
        # Iy between the difference and the sum of the other two moments
        spread = math.hypot(Ix - Iz, 2 * edge)
        Iy = min(rng.uniform(spread, Ix + Iz), HI)
        for k in (-4, -1, 0, 1, 4):
            out.append([Ix, Iy, Iz, edge * (1 + k * 2.0 ** -52)])
        a, b, c = _moments(rng)
        ang = rng.uniform(-math.pi, math.pi)
        ca, sa = math.cos(ang), math.sin(ang)
        out.append([a * ca * ca + c * sa * sa, b, a * sa * sa + c * ca * ca, (c - a) * sa * ca])
    return out


def _full_bodies(rng, n):
    """``([Ix, Iy, Iz, Ixy, Ixz, Iyz], smallest / largest moment)``: the
    corners and random tensors turned every way."""
    out = [([M, M, M, 0.0, 0.0, 0.0], 1.0), ([HI, HI, HI, 0.0, 0.0, 0.0], 1.0)]
    for _ in range(n):
        mo = _moments(rng)
        out.append((_tensor(mo, _rotation(rng)), mo[0] / mo[2]))
    return out


#: Below this smallest / largest principal moment float cannot tell a body
#: from a singular one (as in tests/test_validity.py).
FLOAT_RESOLVES = 1e-5


def _same_or_unresolved(a, b, precision, ratio):
    """:func:`_same`, except that in float a body float cannot resolve may
    be refused by the determinant guard (BM_ERR_RANGE) where the unguarded
    code divided by a determinant it computed as at most 0 or below the
    bound: then BM_ERR_OVERFLOW, or BM_OK with outputs from the wrong
    determinant. Returns whether that happened."""
    if precision == "float" and ratio < FLOAT_RESOLVES and a[0] != b[0]:
        assert a[0] == cb.BM_ERR_RANGE and b[0] in (cb.BM_OK, cb.BM_ERR_OVERFLOW)
        return True
    _same(a, b)
    return False


def _state(rng, corner=None):
    """(x, u) inside the ranges: random, or at the signs of ``corner``."""
    A, R, H, T = C["BM_ANGLE_MAX"], C["BM_RATE_MAX"], C["BM_H_MAX"], C["BM_TORQUE_MAX"]
    bounds_x = [A, 1.0, A, R, R, R, H, C["BM_ETA_MAX"]]
    bounds_u = [T, R, T, T, T]
    if corner is None:
        return ([b * rng.uniform(-1, 1) for b in bounds_x],
                [b * rng.uniform(-1, 1) for b in bounds_u])
    return ([b * s for b, s in zip(bounds_x, corner[:8])],
            [b * s for b, s in zip(bounds_u, corner[8:])])


def _same(a, b):
    """Same code and bit-identical outputs."""
    assert a[0] == b[0]
    for x, y in zip(a[1:], b[1:]):
        assert np.array_equal(np.asarray(x), np.asarray(y))


@pytest.fixture(scope="module")
def unguarded(tmp_path_factory):
    """The library with the determinant guards disabled (bounds -1e30), per precision."""
    if cb.CC is None:
        pytest.skip("no C compiler (gcc/cc) on PATH")
    paths = cb.build_shared_edited(tmp_path_factory.mktemp("unguarded"),
                                   {n: "BM_R(-1.0e30)" for n in DET_BOUNDS}, functions=GUARDED)
    return {p: CLib(path, p) for p, path in paths.items()}


def _omega0(rng):
    return rng.choice([C["BM_OMEGA0_MIN"], C["BM_OMEGA0_MAX"],
                       C["BM_OMEGA0_MIN"] * 10 ** rng.uniform(0, 5)])


@pytest.mark.slow
@pytest.mark.parametrize("precision", ["double", "float"])
def test_the_determinant_guards_reject_nothing_new(clibs, unguarded, precision):
    """dynamics, linear_model, linear_model_tilt and their _full twins give
    the same codes and bits with and without the determinant guards, on
    corners, the smallest-moment boundary and random draws; most calls are
    accepted (the test is not vacuous)."""
    lib, ref = clibs[precision], unguarded[precision]
    rng = np.random.default_rng(20021)
    H, E = C["BM_H_MAX"], C["BM_ETA_MAX"]
    ok = total = 0
    corners = list(itertools.product((-1.0, 1.0), repeat=13))[::97]
    for I in _paper_bodies(rng, 150):
        p = I + [_omega0(rng)]
        for h, eta in ((H, E), (-H, -E), (rng.uniform(-H, H), rng.uniform(-E, E))):
            for f in (CLib.linear_model, CLib.linear_model_tilt):
                _same(f(lib, p, h, eta), f(ref, p, h, eta))
        for x, u in [_state(rng), _state(rng, corners[rng.integers(len(corners))])]:
            got = lib.dynamics(p, x, u)
            _same(got, ref.dynamics(p, x, u))
            ok, total = ok + (got[0] == cb.BM_OK), total + 1
    unresolved = 0
    for I, ratio in _full_bodies(rng, 300):
        pf = I + [_omega0(rng), rng.choice([0.0, 1.0, rng.uniform()])]
        for h, eta in ((H, E), (-H, -E), (rng.uniform(-H, H), rng.uniform(-E, E))):
            for f in (CLib.linear_model_full, CLib.linear_model_tilt_full):
                unresolved += _same_or_unresolved(f(lib, pf, h, eta), f(ref, pf, h, eta),
                                                  precision, ratio)
        for x, u in [_state(rng), _state(rng, corners[rng.integers(len(corners))])]:
            got = lib.dynamics_full(pf, x, u)
            unresolved += _same_or_unresolved(got, ref.dynamics_full(pf, x, u), precision,
                                              ratio)
            ok, total = ok + (got[0] == cb.BM_OK), total + 1
    assert ok > total / 2, (ok, total)
    assert unresolved < total / 10, (unresolved, total)


@pytest.mark.slow
def test_a_determinant_below_the_bound_is_rejected(clib, tmp_path):
    """The guard is live: with the bound raised above a valid body's
    determinant, that body returns BM_ERR_RANGE (the smallest-moment
    rule's code) where the library as generated accepts it."""
    raised = CLib(cb.build_shared_edited(tmp_path, {"BM_DET_MIN": "BM_R(1.0e30)"},
                                         ("double",), functions=GUARDED)["double"], "double")
    p = [17581.0, 16533.0, 3529.0, 482.0, 7.2722e-5]
    x = [0.0, 0.1, 0.0, 0.0, 0.0, p[4], 475.0, 0.0]
    for lib, code in ((clib, cb.BM_OK), (raised, cb.BM_ERR_RANGE)):
        assert lib.linear_model(p, 475.0, 0.0)[0] == code
        assert lib.linear_model_tilt(p, 475.0, 0.0)[0] == code
        assert lib.dynamics(p, x, [0.0] * 5)[0] == code


@pytest.mark.slow
def test_dynamics_full_in_float_does_not_overflow_at_the_corners(clib_float):
    """The float alarms that ``make prove`` still allows in
    bm_dynamics_full (xdot[3..5], adjugate x torque / determinant) are an
    artefact of intervals, not an overflow: extreme bodies turned every way
    (smallest moment at BM_I_MIN, largest at BM_I_MAX), both orbit-rate
    ends, with and without gravity gradient, every rate, momentum, pivot
    and torque at +-its bound (roll at +-1 rad) give BM_OK and finite outputs (or
    BM_ERR_INERTIA / BM_ERR_RANGE for a body float cannot resolve)."""
    rng = np.random.default_rng(38)
    lo, n = 1.001 * M, 0
    moments = [(lo, lo, 1.5 * lo), (0.5 * HI, 0.5 * HI, 0.999 * HI), (lo, 0.5 * HI, 0.5 * HI),
               (0.4 * HI, 0.6 * HI, 0.999 * HI), (1.0, 1.0, 1.5), (lo, 1.0, 1.0)]
    turns = [np.eye(3)] + [_rotation(rng) for _ in range(2)]
    for mo, R in itertools.product(moments, turns):
        allowed = {cb.BM_OK} | ({cb.ERROR_CODES["BM_ERR_INERTIA"], cb.BM_ERR_RANGE}
                                if mo[0] / mo[2] < FLOAT_RESOLVES else set())
        for w0, gg in itertools.product((C["BM_OMEGA0_MIN"], C["BM_OMEGA0_MAX"]), (0.0, 1.0)):
            pf = _tensor(mo, R) + [w0, gg]
            for sg in itertools.product((-1.0, 1.0), repeat=6):
                x, u = _state(rng, sg + sg[:5] + (sg[0], sg[3]))
                rc, xd = clib_float.dynamics_full(pf, x, u)
                assert rc in allowed and np.all(np.isfinite(xd)), (pf, x, u, rc)
                n += rc == cb.BM_OK
    assert n > len(moments) * len(turns) * 4 * 64 // 2
