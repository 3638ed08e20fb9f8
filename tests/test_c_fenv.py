"""Rejected inputs raise no floating-point exception (beyond the paper).

Every model function of ``bias_momentum.h`` (read from its prototypes, so a
new function is covered when it is emitted) is called once with valid inputs
and then with each input, in turn, replaced by a value its range refuses
(huge, NaN, infinite). After each refused call the function must have
returned an error and left FE_INVALID, FE_DIVBYZERO and FE_OVERFLOW clear:
no guard may compute a product of an input before the range that makes it
safe has been checked, and no test of an unchecked input may be a
signalling comparison. The flags are read through the C library's own
``feclearexcept`` / ``fetestexcept`` (ctypes), around each call.
"""
import ctypes
import ctypes.util
import math
import re

import numpy as np
import pytest

from support import cbuild

#: glibc's x86 and ARM values of the three flags (fenv.h).
_FLAGS = {"x86_64": {"FE_INVALID": 0x01, "FE_DIVBYZERO": 0x04, "FE_OVERFLOW": 0x08},
          "aarch64": {"FE_INVALID": 0x01, "FE_DIVBYZERO": 0x02, "FE_OVERFLOW": 0x04}}

#: Valid inputs, by parameter name (the paper's spacecraft, a small state).
_VECTORS = {"p": [17581.0, 16533.0, 3529.0, 482.0, 7.2722e-5],
            "pf": [17581.0, 16533.0, 3529.0, 10.0, 482.0, 5.0, 7.2722e-5, 1.0],
            "x": [0.01, -0.02, 0.03, 1e-4, -2e-4, 7.3e-5, 475.0, 0.05],
            "u": [0.1, 0.01, 1e-3, -1e-3, 2e-3]}
_SCALARS = {"h": 475.0, "eta": 0.05, "kp": 30.0, "kd": 600.0, "k": 1.0, "knut": 1000.0,
            "tau1": 10.0, "tau2": 20.0}
#: Values every range refuses.
_REFUSED = (1e300, -1e300, 1e30, float("nan"), float("inf"), -float("inf"))


def _machine():
    import platform
    m = platform.machine()
    if m not in _FLAGS:
        pytest.skip(f"fenv flag values of {m} not known to this test")
    return _FLAGS[m]


def _prototypes():
    """``[(name, [(param, kind, length)])]`` of the model functions whose
    parameters are all bm_real scalars or arrays (kind "in", "out", "scalar")."""
    text = cbuild.header_text()
    defines = {m.group(1): int(m.group(2))
               for m in re.finditer(r"^#define (BM_N\w*) (\d+)", text, re.M)}
    out = []
    for m in re.finditer(r"^int (bm_\w+)\(([^)]*)\);", text, re.M):
        params, ok = [], True
        for decl in m.group(2).split(","):
            d = re.fullmatch(r"\s*(const )?bm_real (\w+)(?:\[([^\]]+)\])?\s*", decl)
            if d is None:
                ok = False
                break
            const, pname, size = d.groups()
            if size is None:
                params.append((pname, "scalar", 1))
            else:
                n = math.prod(defines[f.strip()] if not f.strip().isdigit() else int(f)
                              for f in size.split("*"))
                params.append((pname, "in" if const else "out", n))
        if ok:
            out.append((m.group(1), params))
    return out


def _call(lib, libm, name, params, values, flags):
    """Call ``name`` with ``values`` ({param: list}); returns (rc, raised flags)."""
    real = ctypes.c_double
    args, keep = [], []
    for pname, kind, n in params:
        if kind == "scalar":
            args.append(real(values[pname][0]))
        else:
            a = np.ascontiguousarray(values[pname] if kind == "in" else np.zeros(n), dtype=float)
            keep.append(a)
            args.append(a.ctypes.data_as(ctypes.POINTER(real)))
    fn = getattr(lib, name)
    fn.restype = ctypes.c_int
    mask = sum(flags.values())
    libm.feclearexcept(mask)
    rc = fn(*args)
    raised = libm.fetestexcept(mask)
    return rc, [f for f, v in flags.items() if raised & v]


def _nominal(params):
    vals = {}
    for pname, kind, n in params:
        if kind == "in":
            vals[pname] = list(_VECTORS[pname])
        elif kind == "scalar":
            vals[pname] = [_SCALARS[pname]]
    return vals


def test_every_model_function_is_covered():
    names = {n for n, _ in _prototypes()}
    assert {"bm_dynamics", "bm_linear_model", "bm_charpoly_nutation",
            "bm_dynamics_full"} <= names


@pytest.mark.slow
def test_rejected_inputs_raise_no_fp_exception(clib):
    flags = _machine()
    libm = ctypes.CDLL(ctypes.util.find_library("m"))
    bad = []
    for name, params in _prototypes():
        nominal = _nominal(params)
        rc, raised = _call(clib.lib, libm, name, params, nominal, flags)
        assert rc == 0 and not raised, f"{name}: valid call gave {rc}, raised {raised}"
        for pname, kind, n in params:
            if kind == "out":
                continue
            for i in range(n):
                for v in _REFUSED:
                    vals = {k: list(x) for k, x in nominal.items()}
                    vals[pname][i] = v
                    rc, raised = _call(clib.lib, libm, name, params, vals, flags)
                    assert rc < 0, f"{name}: {pname}[{i}] = {v} accepted"
                    if raised:
                        bad.append(f"{name}: {pname}[{i}] = {v!r} raised {', '.join(raised)}")
    assert not bad, "\n".join(bad)
