"""Helpers of the controller and C-hygiene tests: compile generated/c with
gcc into a temporary folder, load it with ctypes, run C harnesses.

Nothing here comes from the code under test except the C it compiles: the
ctypes structures are read from the generated header, so a header that does
not match its documentation fails the tests.
"""
import ctypes
import re
import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GEN_C = ROOT / "generated" / "c"
TESTS = Path(__file__).resolve().parent
CC = shutil.which("gcc") or shutil.which("cc")

#: The strict warning set of the issue (both precisions must pass it).
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wconversion",
          "-Wdouble-promotion", "-Wcast-qual", "-Werror"]
PRECISIONS = {"double": [], "float": ["-DBM_REAL_FLOAT"]}

# Error codes, as the issue fixes them (not read from the code under test).
BM_OK, BM_ERR_NULL, BM_ERR_NONFINITE = 0, -1, -2
BM_ERR_OVERFLOW, BM_ERR_PARAM, BM_ERR_RANGE = -5, -6, -7


def sources():
    return sorted(GEN_C.glob("*.c"))


def run(cmd, **kw):
    """Run a command, return CompletedProcess; raise with its output on failure."""
    res = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    if res.returncode != 0:
        raise AssertionError(f"command failed ({res.returncode}): {' '.join(map(str, cmd))}\n"
                             f"{res.stdout}\n{res.stderr}")
    return res


def header_text():
    return (GEN_C / "bias_momentum.h").read_text()


def header_define(name):
    m = re.search(rf"^#define {name} (\d+)", header_text(), re.M)
    if not m:
        raise AssertionError(f"{name} not defined in bias_momentum.h")
    return int(m.group(1))


def header_struct_fields(struct):
    """Field names of ``typedef struct { ... } struct;`` in the header, in order."""
    m = re.search(r"typedef struct \{([^{}]*)\}\s*" + struct + ";", header_text())
    if not m:
        raise AssertionError(f"{struct} not found in bias_momentum.h")
    body = re.sub(r"/\*.*?\*/", "", m.group(1), flags=re.S)
    fields = []
    for decl in body.split(";"):
        decl = decl.strip()
        if not decl:
            continue
        m2 = re.match(r"bm_real\s+(.*)$", decl)
        if not m2:
            raise AssertionError(f"unexpected field declaration {decl!r} in {struct}")
        for item in m2.group(1).split(","):
            fields.append(item.strip())
    return fields


class CLib:
    """The generated library compiled as a shared object, with ctypes types."""

    def __init__(self, path, precision):
        self.precision = precision
        self.real = ctypes.c_float if precision == "float" else ctypes.c_double
        self.lib = ctypes.CDLL(str(path))
        real = self.real
        self.param_names = header_struct_fields("bm_ctrl_params")
        self.ncoef = header_define("BM_CTRL_NCOEF")
        self.nmem = header_define("BM_CTRL_NMEM")

        class Params(ctypes.Structure):
            _fields_ = [(n, real) for n in self.param_names]

        fields = []
        for f in header_struct_fields("bm_ctrl_state"):
            m = re.match(r"(\w+)\[(\w+)\]$", f)
            if m:
                fields.append((m.group(1), real * header_define(m.group(2))))
            else:
                fields.append((f, real))

        class State(ctypes.Structure):
            _fields_ = fields

        self.Params, self.State = Params, State
        P, S = ctypes.POINTER(Params), ctypes.POINTER(State)
        L = self.lib
        L.bm_ctrl_validate.argtypes = [P]
        L.bm_ctrl_init.argtypes = [P, S]
        L.bm_ctrl_reset.argtypes = [S]
        L.bm_ctrl_step.argtypes = [P, S, real, real, real, ctypes.POINTER(real)]
        for fn in (L.bm_ctrl_validate, L.bm_ctrl_init, L.bm_ctrl_reset, L.bm_ctrl_step):
            fn.restype = ctypes.c_int

    def params(self, **values):
        prm = self.Params()
        for n, v in values.items():
            if n not in self.param_names:
                raise KeyError(n)
            setattr(prm, n, float(v))
        return prm

    def init(self, prm):
        st = self.State()
        rc = self.lib.bm_ctrl_init(ctypes.byref(prm), ctypes.byref(st))
        return rc, st

    def step(self, prm, st, theta, phi, theta_ref=0.0):
        out = self.real(0.0)
        rc = self.lib.bm_ctrl_step(ctypes.byref(prm), ctypes.byref(st), theta, phi,
                                   theta_ref, ctypes.byref(out))
        return rc, out.value

    def run(self, prm, st, theta, phi, theta_ref=None):
        """Step through sequences; returns (codes, commands) as lists."""
        theta_ref = [0.0] * len(theta) if theta_ref is None else theta_ref
        codes, cmds = [], []
        for a, b, c in zip(theta, phi, theta_ref):
            rc, u = self.step(prm, st, float(a), float(b), float(c))
            codes.append(rc)
            cmds.append(u)
        return codes, cmds


def build_shared(out_dir, precision):
    """Compile every generated source into one shared object."""
    out = Path(out_dir) / f"libbm_{precision}.so"
    run([CC, *STRICT, "-O2", "-fPIC", "-shared", *PRECISIONS[precision], f"-I{GEN_C}",
         *sources(), "-lm", "-o", out])
    return out


def build_program(out_dir, name, main_source, precision="double", extra=()):
    """Compile a test harness against the generated library."""
    out = Path(out_dir) / f"{name}_{precision}"
    run([CC, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", *PRECISIONS[precision],
         *extra, f"-I{GEN_C}", main_source, *sources(), "-lm", "-o", out])
    return out
