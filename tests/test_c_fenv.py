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
import numpy as np
import pytest

from support import cheader

#: glibc's x86 and ARM values of the three flags (fenv.h).
_FLAGS = {"x86_64": {"FE_INVALID": 0x01, "FE_DIVBYZERO": 0x04, "FE_OVERFLOW": 0x08},
          "aarch64": {"FE_INVALID": 0x01, "FE_DIVBYZERO": 0x02, "FE_OVERFLOW": 0x04}}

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
    table = cheader.defines()
    out = []
    for name, params in cheader.prototypes().items():
        if all(typ == "bm_real" for _, typ, _, _ in params):
            out.append((name, [(pname, "scalar" if size is None else ("in" if const else "out"),
                                1 if size is None else cheader.length(size, table))
                               for const, _, pname, size in params]))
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
            vals[pname] = list(cheader.VALID_VECTORS[pname])
        elif kind == "scalar":
            vals[pname] = [cheader.VALID_SCALARS[pname]]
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
