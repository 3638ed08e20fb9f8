"""Which float alarms of ``make prove`` are true overflows (beyond the paper).

EVA bounds every statement of a generated function over the documented input
box (the validity table's ranges, the ranges of ``prove/run.py``) by interval
arithmetic, factor by factor; where that bound passes FLT_MAX it reports a
"non-finite float value". This module finds, for each statement, the TRUE
largest magnitude over the box that the validity table accepts, by reading
the statements of the emitted C (``generated/c/<function>.c``: the same
expressions, in the same order of operations) and evaluating them with every
intermediate result recorded:

1. on a grid of the box's corners (each input at its range ends, zero where
   zero is in range, the inertia on a grid of legal bodies), in double;
2. refined by coordinate search from the worst grid point of each output
   (each input in turn over a fine grid of its range, batched);
3. checked at the witness in float: numpy float32 on the same statements and
   the float C library itself (``BM_ERR_OVERFLOW`` or not).

A statement whose largest intermediate stays below FLT_MAX is an interval
artefact (the margin is reported); one that passes it at a legal input is a
true overflow of the float library (the witness and magnitude are reported).

Run as ``python prove/overflow.py [function ...]``; the result is printed and,
with ``--json``, written as a list of records.
"""
import argparse
import ctypes
import itertools
import json
import math
import re
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sympy as sp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

sys.path.insert(0, str(ROOT / "prove"))

import run  # noqa: E402  (the harnesses' ranges and the header's prototypes)
from derive.codegen.c_backend import C_CONFIG  # noqa: E402
from derive.flight import build as cbuild  # noqa: E402
from derive.model import symbols, validity  # noqa: E402

GEN_C = ROOT / "generated" / "c"
FLT_MAX = float(np.finfo(np.float32).max)
#: Statements whose grid peak is within this factor of FLT_MAX are refined
#: (the others keep their grid peak and its point).
REFINE_WITHIN = 1e3
#: The functions whose float alarms are examined.
FUNCTIONS = ("bm_charpoly_combined", "bm_charpoly_combined_full", "bm_charpoly_tilt",
             "bm_charpoly_tilt_full", "bm_disturbance_polynomials",
             "bm_disturbance_polynomials_full")
VECTORS = {"p": symbols.P_NAMES, "pf": symbols.PF_NAMES}
#: The C library's math macros and their numpy functions.
_MATH = {"COS": np.cos, "SIN": np.sin, "SQRT": np.sqrt, "FABS": np.abs}
_STMT = re.compile(r"^\s*(?:const bm_real (\w+)|(\w+\[\d+\])) = (.*);\s*$")


@dataclass
class Statement:
    """One assignment of the emitted code: ``target = expr`` (``expr`` as
    Python over :class:`Tracked` values); ``output`` for an output element."""
    target: str
    expr: str
    output: bool


def c_function(source, fn):
    """The text of the definition of ``fn`` in ``source``."""
    m = re.search(rf"^int {fn}\(.*?\)\n\{{\n(.*?)^\}}\n", source, re.M | re.S)
    if m is None:
        raise ValueError(f"no definition of {fn}")
    return m.group(1)


def _python(expr, consts):
    expr = re.sub(r"BM_R\(([^()]*)\)", r"\1", expr)
    expr = re.sub(r"BM_([A-Z]+)\(", lambda m: f"_m_{m.group(1)}(", expr)
    return re.sub(r"\bBM_\w+\b", lambda m: repr(consts[m.group(0)]), expr)


def header_constants(header):
    """``{name: value}`` of the header's real constants ``BM_R(...)``."""
    return {m.group(1): float(m.group(2)) for m in
            re.finditer(r"^#define (BM_\w+) BM_R\(([^()]+)\)", header, re.M)}


def statements(fn):
    """The assignments of ``fn``'s generated C, in order (the unpacking of
    the vector inputs, the guards' temporaries, the body, the outputs)."""
    consts = header_constants((GEN_C / "bias_momentum.h").read_text())
    body = c_function((GEN_C / f"{fn}.c").read_text(), fn)
    out = []
    for line in body.splitlines():
        m = _STMT.match(line)
        if m:
            out.append(Statement(m.group(1) or m.group(2), _python(m.group(3), consts),
                                 m.group(2) is not None))
    return out


class Recorder:
    """The largest magnitude of every operation's result, per statement."""

    def __init__(self):
        self.label = None
        self.peak = {}

    def see(self, v):
        a = np.abs(v)
        m = np.where(np.isnan(a), np.inf, a)
        self.peak[self.label] = np.maximum(self.peak.get(self.label, 0.0), m)


class Tracked:
    """A numpy array whose arithmetic results are reported to a recorder."""
    __slots__ = ("v", "rec")

    def __init__(self, v, rec):
        self.v, self.rec = v, rec

    def _new(self, v):
        self.rec.see(v)
        return Tracked(v, self.rec)

    def _val(self, o):
        return o.v if isinstance(o, Tracked) else self.v.dtype.type(o)

    def __add__(self, o):
        return self._new(self.v + self._val(o))

    def __radd__(self, o):
        return self._new(self._val(o) + self.v)

    def __sub__(self, o):
        return self._new(self.v - self._val(o))

    def __rsub__(self, o):
        return self._new(self._val(o) - self.v)

    def __mul__(self, o):
        return self._new(self.v * self._val(o))

    def __rmul__(self, o):
        return self._new(self._val(o) * self.v)

    def __truediv__(self, o):
        return self._new(self.v / self._val(o))

    def __rtruediv__(self, o):
        return self._new(self._val(o) / self.v)

    def __neg__(self):
        return Tracked(-self.v, self.rec)

    def __getitem__(self, i):
        return Tracked(self.v[i], self.rec)


def evaluate(stmts, inputs, dtype=np.float64):
    """Run ``stmts`` on ``inputs`` (``{C argument: array, or list of arrays
    for a vector}``); returns ``{target: peak magnitude per point}`` and the
    values ``{target: array}``."""
    rec = Recorder()
    env = {f"_m_{k}": (lambda f: lambda x: x._new(f(x.v)))(f) for k, f in _MATH.items()}
    for name, v in inputs.items():
        if isinstance(v, list):
            env[name] = [Tracked(np.asarray(e, dtype), rec) for e in v]
        else:
            env[name] = Tracked(np.asarray(v, dtype), rec)
    values = {}
    first = next(iter(inputs.values()))
    shape = np.shape(first[0] if isinstance(first, list) else first)
    with np.errstate(all="ignore"):
        for s in stmts:
            rec.label = s.target
            val = eval(s.expr, env)  # the emitted C statement, read as Python
            if not isinstance(val, Tracked):
                val = Tracked(np.full(shape, val, dtype), rec)  # a constant statement
            rec.see(val.v)
            if s.output:
                values[s.target] = val.v
            else:
                env[s.target] = val
    return rec.peak, values


# ---------------------------------------------------------------- the box

def _ranges(fn):
    """The harness's ranges of ``fn``'s inputs (:func:`run.ranges`)."""
    return run.ranges(validity.FUNCTION_SCOPES[fn[len("bm_"):]])


def arguments(fn):
    """``[(C argument, element names or None)]`` of ``fn``'s inputs (the
    header's prototype, read as ``make prove`` reads it)."""
    header = (GEN_C / "bias_momentum.h").read_text()
    (params,) = [ps for f, ps in run.prototypes(header) if f == fn]
    return [(name, VECTORS[name] if is_array else None) for is_array, name, _ in params
            if not is_array or name in VECTORS]


def _inside(x, lo, hi):
    """``x`` as a float inside ``[lo, hi]`` (so that float rounding keeps it
    in range)."""
    f = float(np.float32(x))
    if f < lo:
        f = float(np.nextafter(np.float32(f), np.float32(np.inf)))
    if f > hi:
        f = float(np.nextafter(np.float32(f), np.float32(-np.inf)))
    return f


#: Inertia grid: the moments and products of inertia tried per element
#: (fractions of the range's upper end; the validity table keeps the legal).
INERTIA_GRID = {"moment": (1e-12, 0.5, 1.0), "product": (-0.5, -0.25, 0.0, 0.25, 0.5)}


def candidates(name, pieces, full):
    """The grid values of one input: its range ends (the coefficients are
    multilinear in the gains and time constants, so their extremes over
    those are at the ends); zero too for the angle; the inertia on
    :data:`INERTIA_GRID`."""
    lo, hi = pieces[0][0], pieces[-1][1]
    if name in ("Ix", "Iy", "Iz"):
        return [_inside(max(lo, f * hi), lo, hi) for f in INERTIA_GRID["moment"]]
    if name in ("Ixy", "Ixz", "Iyz"):
        prods = INERTIA_GRID["product"] if (full or name == "Ixz") else (0.0,)
        return [f * hi for f in prods]
    vals = {_inside(lo, lo, hi), _inside(hi, lo, hi)}
    if name == "eta":
        vals.add(0.0)
    return sorted(vals)


def legal(fn, names, cols):
    """Mask of the points the validity table accepts."""
    rules = validity.rules(*validity.FUNCTION_SCOPES[fn[len("bm_"):]])
    ok = np.ones(len(cols[0]), bool)
    for r in rules:
        syms = sorted(r.symbols, key=lambda s: s.name)
        if not all(validity._NAME[s] in names for s in syms):
            continue  # a rule of another function's inputs
        f = sp.lambdify(syms, r.numeric(), "numpy")
        with np.errstate(all="ignore"):
            ok &= np.asarray(f(*[cols[names.index(validity._NAME[s])] for s in syms]), bool)
    return ok


def grid(fn):
    """``(names, matrix)``: the corner grid of ``fn``'s box, legal points
    only (the legal inertias first, then every corner of the other inputs)."""
    rng = _ranges(fn)
    args = arguments(fn)
    names = [e for a, el in args for e in (el if el else [a])]
    full = any(a == "pf" for a, _ in args)
    body = [n for n in names if n in ("Ix", "Iy", "Iz", "Ixy", "Ixz", "Iyz")]
    rest = [n for n in names if n not in body]
    ib = np.array(list(itertools.product(*[candidates(n, rng[n], full) for n in body])))
    ib = ib[legal(fn, body, [ib[:, i] for i in range(len(body))])]
    rb = np.array(list(itertools.product(*[candidates(n, rng[n], full) for n in rest])))
    rb = rb[legal(fn, rest, [rb[:, i] for i in range(len(rest))])]
    pts = np.empty((len(ib) * len(rb), len(names)))
    for i, n in enumerate(names):
        pts[:, i] = (np.repeat(ib[:, body.index(n)], len(rb)) if n in body
                     else np.tile(rb[:, rest.index(n)], len(ib)))
    return names, pts


def _inputs(fn, names, pts):
    out = {}
    for a, el in arguments(fn):
        if el:
            out[a] = [pts[:, names.index(e)] for e in el]
        else:
            out[a] = pts[:, names.index(a)]
    return out


def peaks(fn, stmts, names, pts, chunk=20000):
    """``{target: (peak, index of the point)}`` over ``pts`` in double (by
    chunks), and ``{output: largest magnitude of its value}``."""
    peak, vals = {}, {}
    for i in range(0, len(pts), chunk):
        n = len(pts[i:i + chunk])
        p, v = evaluate(stmts, _inputs(fn, names, pts[i:i + chunk]))
        for k, a in p.items():
            a = np.broadcast_to(a, (n,))
            j = int(np.argmax(a))
            if k not in peak or a[j] > peak[k][0]:
                peak[k] = (float(a[j]), i + j)
        for k, a in v.items():
            vals[k] = max(vals.get(k, 0.0), float(np.max(np.abs(a))))
    return peak, vals


def refine(fn, stmts, names, x0, target, rounds=4, steps=41):
    """Coordinate search from ``x0`` for the largest peak of ``target``: each
    input in turn over ``steps`` values of its range (log-spaced where the
    range is wide), keeping legal points; returns ``(x, peak)``."""
    rng = _ranges(fn)
    x = np.array(x0, dtype=np.float64)
    best = None
    for _ in range(rounds):
        for i, n in enumerate(names):
            lo, hi = rng[n][0][0], rng[n][-1][1]
            if lo == hi:
                continue
            if lo > 0 and hi / lo > 100:
                line = np.geomspace(lo, hi, steps)
            elif lo < 0 < hi and hi > 100:
                mag = np.geomspace(hi * 1e-6, hi, steps // 2)
                line = np.concatenate([-mag[::-1], [0.0], mag])
            else:
                line = np.linspace(lo, hi, steps)
            line = np.array([_inside(v, lo, hi) for v in line])
            pts = np.repeat(x[None, :], len(line) + 1, axis=0)
            pts[1:, i] = line
            ok = legal(fn, names, [pts[:, j] for j in range(len(names))])
            pts = pts[ok]
            pk, _ = peaks(fn, stmts, names, pts)
            best, j = pk[target]
            x = pts[j].copy()
    return x, best


# ---------------------------------------------------------------- the C check

def float_library(fn, out_dir):
    """Build ``fn``'s generated C as a float shared object; returns a ctypes
    function taking the arguments in order and the output arrays."""
    so = cbuild.shared_library(out_dir, "float", functions=(fn,))
    return getattr(ctypes.CDLL(str(so)), C_CONFIG.link_name(fn, "float"))


def call_float(cfn, fn, names, x, stmts):
    """``(return code, {output: values})`` of the float C library at ``x``."""
    args, outs = [], {}
    for a, el in arguments(fn):
        if el:
            args.append((ctypes.c_float * len(el))(*[x[names.index(e)] for e in el]))
        else:
            args.append(ctypes.c_float(x[names.index(a)]))
    for s in stmts:
        if s.output:
            arr = s.target.split("[")[0]
            outs[arr] = max(outs.get(arr, 0), int(s.target.split("[")[1][:-1]) + 1)
    bufs = {a: (ctypes.c_float * n)() for a, n in outs.items()}
    rc = cfn(*args, *bufs.values())
    return rc, {a: list(b) for a, b in bufs.items()}


# ---------------------------------------------------------------- the record

def examine(fn, build=None):
    """The facts of ``fn``: per output statement, the largest magnitude of its
    value and of any intermediate result (in double, grid then refined), the
    witness input, the float32 evaluation and the float C library there."""
    stmts = statements(fn)
    names, pts = grid(fn)
    pk, vals = peaks(fn, stmts, names, pts)
    temps_peak = max(pk[s.target][0] for s in stmts if not s.output)
    build = build or tempfile.mkdtemp()
    cfn = float_library(fn, build)
    out = []
    for s in (s for s in stmts if s.output):
        x, peak = pts[pk[s.target][1]], pk[s.target][0]
        if peak * REFINE_WITHIN > FLT_MAX:
            x, peak = refine(fn, stmts, names, x, s.target)
        xv = x[None, :]
        _, v64 = evaluate(stmts, _inputs(fn, names, xv))
        _, v32 = evaluate(stmts, _inputs(fn, names, xv.astype(np.float32)), np.float32)
        rc, _ = call_float(cfn, fn, names, x, stmts)
        out.append(dict(
            function=fn, target=s.target, grid_points=len(pts),
            peak=peak, value=float(np.abs(v64[s.target]).max()),
            value_grid_max=vals[s.target],
            temporaries_peak=temps_peak, margin=FLT_MAX / peak if peak else math.inf,
            true_overflow=bool(peak > FLT_MAX),
            float32_finite=bool(np.all(np.isfinite(v32[s.target]))),
            float_rc=int(rc), witness=dict(zip(names, map(float, x)))))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("functions", nargs="*", default=list(FUNCTIONS))
    ap.add_argument("--json", default="", help="write the records here")
    ap.add_argument("--all", action="store_true",
                    help="print every output (default: those within REFINE_WITHIN of FLT_MAX)")
    args = ap.parse_args(argv)
    rows = []
    for fn in args.functions:
        for r in examine(fn):
            rows.append(r)
            if args.json:
                Path(args.json).write_text(json.dumps(rows, indent=1))
            if not args.all and r["peak"] * REFINE_WITHIN <= FLT_MAX:
                continue
            print(f"{r['function']:32s} {r['target']:10s} peak {r['peak']:.3e} "
                  f"value {r['value']:.3e} FLT_MAX/peak {r['margin']:.3g} "
                  f"{'TRUE OVERFLOW' if r['true_overflow'] else 'artefact':13s} "
                  f"float32 finite {r['float32_finite']} float rc {r['float_rc']}",
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
