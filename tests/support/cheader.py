"""The model functions as the generated header declares them, for the
table-driven C tests (a new emitted function is covered when it appears),
and valid inputs by parameter name (the paper's spacecraft, a small state)."""
import re

from support import cbuild

#: Valid vector inputs by parameter name.
VALID_VECTORS = {"p": [17581.0, 16533.0, 3529.0, 482.0, 7.2722e-5],
                 "pf": [17581.0, 16533.0, 3529.0, 10.0, 482.0, 5.0, 7.2722e-5, 1.0],
                 "x": [0.01, -0.02, 0.03, 1e-4, -2e-4, 7.3e-5, 475.0, 0.05],
                 "u": [0.1, 0.01, 1e-3, -1e-3, 2e-3]}
#: Valid scalar inputs by parameter name (the wheel-tilt gains: a tilt design
#: of the controller tests; the environment's torques and orbit angle of
#: bm_env_torque).
VALID_SCALARS = {"h": 475.0, "eta": 0.05, "kp": 30.0, "kd": 600.0, "k": 1.0, "knut": 1000.0,
                 "tau1": 10.0, "tau2": 20.0, "ktp": 1e-3, "ktd": -0.9, "nu": 0.7,
                 "Tx": 1e-3, "Ty": -2e-3, "Tz": 5e-4, "Tix": 8.85e-5, "Tiy": -3e-5,
                 "Tiz": 1e-5}


def defines():
    """``{name: value}`` of the header's integer ``BM_*`` macros."""
    return {m.group(1): int(m.group(2))
            for m in re.finditer(r"^#define (BM_\w+) (\d+)", cbuild.header_text(), re.M)}


def length(expr, table=None):
    """The value of an array length of a prototype (``BM_NZ * BM_NU``, ``9``)."""
    table = defines() if table is None else table
    n = 1
    for f in expr.split("*"):
        f = f.strip()
        n *= int(f) if f.isdigit() else table[f]
    return n


def prototypes():
    """``{name: [(const, type, param, size)]}`` of every ``int bm_*(...)`` of
    the header (``type`` ends in ``*`` for a pointer, ``size`` None for a
    scalar)."""
    out = {}
    for m in re.finditer(r"^int (bm_\w+)\(([^)]*)\);", cbuild.header_text(), re.M):
        params = []
        for decl in m.group(2).split(","):
            d = re.fullmatch(r"\s*(const )?(\w+) (\*?)(\w+)(?:\[([^\]]+)\])?\s*", decl)
            assert d, f"{m.group(1)}: unexpected parameter {decl!r}"
            params.append((bool(d.group(1)), d.group(2) + d.group(3), d.group(4), d.group(5)))
        out[m.group(1)] = params
    return out
