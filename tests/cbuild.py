"""Compile generated/c into a shared library (double or float) and load it
with ctypes, for the tests and the benchmarks."""
import ctypes
import subprocess
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CDIR = ROOT / "generated" / "c"
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion",
          "-Wdouble-promotion", "-Werror"]
MODEL_SOURCES = ["bm_dynamics.c", "bm_linear_model.c", "bm_transfer_polynomials.c",
                 "bm_charpoly_pd.c", "bm_charpoly_nutation.c", "bm_charpoly_combined.c",
                 "bm_dynamics_full.c", "bm_linear_model_full.c", "bm_charpoly_combined_full.c"]


def compile_library(out_dir, precision="double", sources=None, extra=(), opt="-O2"):
    """Build ``libbm_<precision>.so`` from generated/c with the strict flags."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    lib = out_dir / f"libbm_{precision}.so"
    srcs = [str(CDIR / s) for s in (sources or MODEL_SOURCES)]
    flags = STRICT + [opt, "-fPIC", "-shared", f"-I{CDIR}"] + list(extra)
    if precision == "float":
        flags.append("-DBM_REAL_FLOAT")
    subprocess.run(["gcc", *flags, *srcs, "-o", str(lib), "-lm"], check=True,
                   capture_output=True, text=True)
    return lib


class Model:
    """ctypes view of the model functions of bias_momentum.h."""

    def __init__(self, lib_path, precision="double"):
        self.lib = ctypes.CDLL(str(lib_path))
        self.real = ctypes.c_double if precision == "double" else ctypes.c_float
        self.dtype = np.float64 if precision == "double" else np.float32
        R, P = self.real, ctypes.POINTER(self.real)
        sig = {
            "bm_dynamics": [P, P, P, P],
            "bm_linear_model": [P, R, R, P, P, P],
            "bm_transfer_polynomials": [P, R, P, P, P, P],
            "bm_charpoly_pd": [P, R, R, R, R, R, P],
            "bm_charpoly_nutation": [P, R, R, R, R, R, R, R, P],
            "bm_charpoly_combined": [P, R, R, R, R, R, R, R, R, P],
            "bm_dynamics_full": [P, P, P, P],
            "bm_linear_model_full": [P, R, R, P, P, P],
            "bm_charpoly_combined_full": [P, R, R, R, R, R, R, R, R, P],
        }
        for name, args in sig.items():
            f = getattr(self.lib, name)
            f.argtypes = args
            f.restype = ctypes.c_int

    def arr(self, values, n=None):
        a = np.ascontiguousarray(values if n is None else np.zeros(n), dtype=self.dtype)
        return a, a.ctypes.data_as(ctypes.POINTER(self.real))

    def dynamics(self, p, x, u):
        (pa, pp), (xa, xp), (ua, up) = self.arr(p), self.arr(x), self.arr(u)
        out, op = self.arr(None, 8)
        rc = self.lib.bm_dynamics(pp, xp, up, op)
        return rc, out.astype(float)

    def linear_model(self, p, h, eta):
        pa, pp = self.arr(p)
        A, Ap = self.arr(None, 36)
        B, Bp = self.arr(None, 30)
        c, cp = self.arr(None, 6)
        rc = self.lib.bm_linear_model(pp, h, eta, Ap, Bp, cp)
        return rc, A.reshape(6, 6).astype(float), B.reshape(6, 5).astype(float), c.astype(float)

    def transfer_polynomials(self, p, h):
        pa, pp = self.arr(p)
        outs = [self.arr(None, n) for n in (5, 5, 4, 7)]
        rc = self.lib.bm_transfer_polynomials(pp, h, *[o[1] for o in outs])
        return (rc, *[o[0].astype(float) for o in outs])

    def charpoly_pd(self, p, h, eta, kp, kd, k):
        pa, pp = self.arr(p)
        c, cp = self.arr(None, 7)
        rc = self.lib.bm_charpoly_pd(pp, h, eta, kp, kd, k, cp)
        return rc, c.astype(float)

    def charpoly_nutation(self, p, h, eta, kp, kd, knut, tau1, tau2):
        pa, pp = self.arr(p)
        c, cp = self.arr(None, 9)
        rc = self.lib.bm_charpoly_nutation(pp, h, eta, kp, kd, knut, tau1, tau2, cp)
        return rc, c.astype(float)


    def charpoly_combined(self, p, h, eta, kp, kd, k, knut, tau1, tau2):
        pa, pp = self.arr(p)
        c, cp = self.arr(None, 9)
        rc = self.lib.bm_charpoly_combined(pp, h, eta, kp, kd, k, knut, tau1, tau2, cp)
        return rc, c.astype(float)

    # the general model (pf of 8 elements): same outputs as dynamics,
    # linear_model, charpoly_combined
    def dynamics_full(self, pf, x, u):
        (pa, pp), (xa, xp), (ua, up) = self.arr(pf), self.arr(x), self.arr(u)
        out, op = self.arr(None, 8)
        return self.lib.bm_dynamics_full(pp, xp, up, op), out.astype(float)

    def linear_model_full(self, pf, h, eta):
        pa, pp = self.arr(pf)
        (A, Ap), (B, Bp), (c, cp) = (self.arr(None, n) for n in (36, 30, 6))
        rc = self.lib.bm_linear_model_full(pp, h, eta, Ap, Bp, cp)
        return rc, A.reshape(6, 6).astype(float), B.reshape(6, 5).astype(float), c.astype(float)

    def charpoly_combined_full(self, pf, *gains):
        pa, pp = self.arr(pf)
        c, cp = self.arr(None, 9)
        return self.lib.bm_charpoly_combined_full(pp, *gains, cp), c.astype(float)


def error_codes():
    """Error-code macros parsed from the generated header (name -> value)."""
    import re
    text = (CDIR / "bias_momentum.h").read_text()
    return {m.group(1): int(m.group(2))
            for m in re.finditer(r"#define (BM_(?:OK|ERR_\w+)) \((-?\d+)\)", text)}
