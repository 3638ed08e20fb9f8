"""``make prove``: Frama-C EVA on every function of the generated C library
(beyond the paper).

Table-driven from what is emitted: the model functions are the prototypes
``int bm_...(...)`` of ``generated/c/bias_momentum.h`` (so functions added to
the emitter are analysed when they arrive); the inputs of each get their
documented physical ranges from the validity table
(:mod:`derive.model.validity`: the rules of the function's scopes,
:data:`~derive.model.validity.FUNCTION_SCOPES`; a rule on one input gives its
interval or union of intervals, a rule on several the projection of the rule
onto the input over the corners of the others' ranges); the
struct-argument variants ``bm_<fn>_s`` likewise, the scalars as the fields
of their struct (their own alarms counted; those in the function they call
must be the function's own run's). The flight controller is analysed
through validate, init, rounds of ``bm_ctrl_step_tilt`` and ``bm_ctrl_step``
from init's state, one more round from any memory within the step's bound
``BM_CTRL_MEM_MAX`` (which every step keeps, so that the analysis covers
any number of steps) and reset, its parameters and samples likewise. Each harness is written from a template
(``prove/*.c.j2``) into ``build/prove/`` and analysed in both precisions::

    frama-c -eva -eva-precision 3 -machdep x86_32 -warn-special-float non-finite

(the alarms: invalid memory access, division by zero, overflow, a
non-finite float; loops up to 64 iterations unrolled, so that the clearing
loops initialise every element). Precision 0: ``-eva-precision 1`` already
takes over 100 s for ``bm_charpoly_pd`` on the 2-core machine, 0 about 2 s. Every alarm is either absent or listed in
``prove/allowed.toml`` with its reason; an alarm not listed, or a listed one
that no longer occurs, fails the run (exit 1). The table (function,
precision, alarms, explained, statements reached, time) is printed and
written to ``docs/prove.md``. ``--jobs`` analyses run at once (2).

Frama-C has no ARM machine description; ``x86_32`` stands in (IEEE binary32
and binary64, 32-bit ``int`` and pointers, as on the Cortex-M).
"""
import argparse
import functools
import itertools
import json
import re
import shutil
import subprocess
import sys
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import jinja2
import sympy as sp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from derive.codegen.c_backend import CConfig  # noqa: E402
from derive.emit import controller  # noqa: E402
from derive.model import symbols, validity  # noqa: E402

GEN_C = ROOT / "generated" / "c"
HERE = Path(__file__).resolve().parent
ALLOWED = HERE / "allowed.toml"
DOC = ROOT / "docs" / "prove.md"
PRECISIONS = {"double": [], "float": ["-DBM_REAL_FLOAT"]}
FRAMA_C = ["-eva", "-eva-precision", "0", "-eva-auto-loop-unroll", "64", "-machdep", "x86_32",
           "-warn-special-float", "non-finite", "-eva-no-show-progress"]
#: Rounds of steps of the controller from init's state in its harness (then
#: one from any memory the step's bound admits).
CTRL_STEPS = 4
#: The controller's row of the table.
CTRL_JOB = "bm_ctrl (validate, init, step_tilt, step, reset)"
NEED = "prove: needs frama-c (the Debian package frama-c-base, installed as root)"

#: The vector inputs of the emitted functions and their elements.
VECTORS = {"p": symbols.P_NAMES, "pf": symbols.PF_NAMES, "x": symbols.X_NAMES,
           "u": symbols.U_NAMES}


@dataclass(frozen=True)
class Piece:
    """A closed interval ``[lo, hi]`` of an input, as C literals."""
    lo: str
    hi: str


@dataclass(frozen=True)
class Value:
    """An input of a harness: ``target`` gets one of ``pieces``."""
    target: str
    pieces: tuple
    scalar: bool = False


def _hull_pieces(s):
    """The pieces of a SymPy set (intervals closed, finite points as
    degenerate pieces), as ``(lo, hi)`` floats."""
    parts = s.args if isinstance(s, sp.Union) else (s,)
    out = []
    for part in parts:
        if isinstance(part, sp.FiniteSet):
            out += [(float(v), float(v)) for v in part]
        elif isinstance(part, sp.Interval):
            out.append((float(part.start), float(part.end)))
        else:
            raise ValueError(f"no interval form for {part}")
    return sorted(set(out))


def _hull(s):
    """The isolated points of ``s`` and one interval spanning the rest
    (a superset of the projection between the corners)."""
    pts = [p for p in _hull_pieces(s) if p[0] == p[1]]
    ivs = [p for p in _hull_pieces(s) if p[0] != p[1]]
    out = [sp.FiniteSet(p[0]) for p in pts]
    if ivs:
        out.append(sp.Interval(min(a for a, _ in ivs), max(b for _, b in ivs)))
    return sp.Union(*out)


@functools.lru_cache(maxsize=None)
def _as_set(condition):
    """``condition.as_set()``: SymPy's set solver takes seconds on the
    rules; every scope shares them, and both precisions share every scope."""
    return condition.as_set()


def ranges(scopes):
    """``{symbol name: [(lo, hi), ...]}`` of every input the rules of
    ``scopes`` constrain: a one-input rule gives its set; an input no such rule
    bounds gets the projection of the rules naming it over the corners of the
    other inputs' ranges."""
    return {name: list(pieces) for name, pieces in _ranges(tuple(scopes)).items()}


@functools.lru_cache(maxsize=None)
def _ranges(scopes):
    rules = validity.rules(*scopes)
    sets = {}
    for r in rules:
        if len(r.symbols) == 1:
            (sym,) = r.symbols
            s = _as_set(r.numeric())
            sets[sym] = sets[sym].intersect(s) if sym in sets else s
    for r in rules:
        for sym in sorted(r.symbols - set(sets), key=lambda x: x.name):
            others = sorted(r.symbols - {sym}, key=lambda x: x.name)
            if not all(o in sets for o in others):
                continue
            corners = itertools.product(*[(float(sets[o].inf), float(sets[o].sup))
                                          for o in others])
            proj = sp.EmptySet
            for c in corners:
                cond = r.numeric().xreplace(dict(zip(others, map(sp.Float, c))))
                proj = proj.union(_as_set(cond))
            sets[sym] = _hull(proj)
    return {validity._NAME[s]: _hull_pieces(v) for s, v in sets.items()}


def _pieces(name, rng, printer):
    if name not in rng:
        raise SystemExit(f"prove: no documented range for input {name!r} in the validity table")
    return tuple(Piece(printer.literal(lo), printer.literal(hi)) for lo, hi in rng[name])


def prototypes(header):
    """``[(function, [(is_array, name, size), ...])]`` of the model
    functions declared in ``header`` (the controller's aside, and the
    struct-argument variants ``bm_<fn>_s``: each is a NULL test of its
    struct and a call of ``bm_<fn>``, which is analysed here)."""
    out = []
    for m in re.finditer(r"^int (bm_\w+)\(([^)]*)\);$", header, re.M):
        name, args = m.group(1), m.group(2)
        if name.startswith("bm_ctrl_") or re.search(r"\bconst \w+_args \*", args):
            continue
        params = []
        for a in args.split(","):
            am = re.fullmatch(r"\s*(?:const )?bm_real (\w+)(?:\[([^\]]+)\])?\s*", a)
            if am is None:
                raise SystemExit(f"prove: cannot read parameter {a!r} of {name}")
            params.append((am.group(2) is not None, am.group(1), am.group(2)))
        out.append((name, params))
    return out


def variants(header):
    """``[(variant, function, struct type, [(is_array, name, size), ...])]``
    of the struct-argument variants ``bm_<fn>_s`` declared in ``header``:
    the parameters are the variant's, the struct's fields (``a->x``) given
    as scalars ``a.x`` in the order of its typedef."""
    out = []
    for m in re.finditer(r"^int (bm_\w+)_s\(([^)]*)\);$", header, re.M):
        base, args = m.group(1), m.group(2)
        sm = re.search(r"\bconst (\w+_args) \*(\w+)", args)
        if sm is None:
            continue
        typ, arg = sm.group(1), sm.group(2)
        body = re.search(r"typedef struct \{\n([^{}]*)\n\} " + typ + ";", header)
        if body is None:
            raise SystemExit(f"prove: no typedef of {typ} in the header")
        fields = re.findall(r"^\s*bm_real (\w+);", body.group(1), re.M)
        params = []
        for a in args.split(","):
            if typ in a:
                params += [(False, f"{arg}.{f}", None) for f in fields]
                continue
            am = re.fullmatch(r"\s*(?:const )?bm_real (\w+)(?:\[([^\]]+)\])?\s*", a)
            if am is None:
                raise SystemExit(f"prove: cannot read parameter {a!r} of {base}_s")
            params.append((am.group(2) is not None, am.group(1), am.group(2)))
        out.append((f"{base}_s", base, (typ, arg), params))
    return out


def model_harness(env, fn, params, precision, printer, struct=None):
    """The harness of the model function ``fn`` (or, with ``struct`` =
    ``(type, name)``, of its struct-argument variant: the struct's fields
    ``name.x`` are inputs, passed as ``&name``)."""
    short = fn[len("bm_"):]
    rng = ranges(validity.FUNCTION_SCOPES[short])
    inputs = [p for p in params if not p[0] or p[1] in VECTORS]
    values, arrays = [], [{"name": n, "size": s} for a, n, s in params if a]
    for is_array, name, _ in inputs:
        if is_array:
            values += [Value(f"{name}[{i}]", _pieces(e, rng, printer))
                       for i, e in enumerate(VECTORS[name])]
        else:
            field = name.rpartition(".")[2]
            values.append(Value(name, _pieces(field, rng, printer), scalar=field == name))
    args = [n for _, n, _ in params]
    call = fn
    if struct is not None:
        typ, arg = struct
        call = fn + "_s"
        args = [a for a in args if not a.startswith(arg + ".")]
        first = next(i for i, (_, n, _) in enumerate(params) if n.startswith(arg + "."))
        args.insert(first, "&" + arg)
    return env.get_template("model_harness.c.j2").render(
        fn=call, precision=precision, header="bias_momentum.h", arrays=arrays, values=values,
        args=args, struct=struct)


def controller_harness(env, precision, printer, steps=CTRL_STEPS):
    rng = ranges(("controller",))
    values = [Value(f"prm.{n}", _pieces(n, rng, printer)) for n, *_ in controller.ALL_PARAMS]
    mrng = ranges(("measurement",))
    samples = [Value(n, _pieces(n, mrng, printer)) for n, _, _ in controller.MEASUREMENTS]
    view = controller.views(controller.tilt_spec(), names=controller.CASADI_NAMES["tilt"])["c"]
    return env.get_template("controller_harness.c.j2").render(
        precision=precision, header="bias_momentum.h", values=values, samples=samples,
        steps=steps, step=view.names.step, step_all=view.names.step_all,
        results=[r.result for r in view.results], pointers=["&" + r.result for r in view.results],
        nmem=view.names.nmem,
        mem_max=str(controller.MEMORY_BOUND))


@dataclass(frozen=True)
class Alarm:
    function: str
    precision: str
    target: str       # what the statement of the alarm assigns (t7, xdot[3], ...)
    kind: str         # Frama-C's message: "non-finite double value", ...
    line: int


_ALARM = re.compile(r"^\[eva:alarm\] (\S+?):(\d+): Warning: *\n((?: .*\n?)*)", re.M)


def _target(source_lines, line):
    text = source_lines[line - 1] if 0 < line <= len(source_lines) else ""
    m = re.search(r"(\w+(?:\[\d+\])?)\s*=[^=]", text)
    return m.group(1) if m else text.strip()


def parse_alarms(out, function, precision):
    alarms = []
    for m in _ALARM.finditer(out):
        path, line = Path(m.group(1)), int(m.group(2))
        kind = " ".join(m.group(3).split()).split(". ")[0].rstrip(".")
        src = path.read_text().splitlines() if path.is_file() else []
        alarms.append(Alarm(function, precision, _target(src, line), kind, line))
    return alarms


def analyse(harness, sources, precision):
    """Run EVA; returns (alarms text, statements reached, total, seconds)."""
    cmd = ["frama-c", *FRAMA_C,
           "-cpp-extra-args=" + " ".join([f"-I{GEN_C}", *PRECISIONS[precision]]),
           str(harness), *map(str, sources)]
    t0 = time.monotonic()
    res = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.monotonic() - t0
    out = res.stdout + res.stderr
    if res.returncode != 0:
        raise SystemExit(f"prove: frama-c failed on {harness.name}:\n{out}")
    cov = re.search(r"(\d+) statements reached \(out of (\d+)\)", out)
    return out, (int(cov.group(1)), int(cov.group(2))) if cov else (0, 0), dt


def function_lines(source, fn):
    """The line numbers (1-based) of the definition of ``fn`` in ``source``
    (a C file's text: from ``int fn(`` to the first ``}`` in column 0)."""
    lines = source.splitlines()
    start = next(i for i, t in enumerate(lines) if t.startswith(f"int {fn}("))
    end = next(i for i in range(start, len(lines)) if lines[i].startswith("}"))
    return range(start + 1, end + 2)


def split_variant(alarms, variant, source):
    """``(own, callee)``: the alarms of a struct-argument variant's run in
    its own lines (the NULL test and the fields it reads) and in the
    function it calls (analysed under that function's name: a run of the
    variant must find the callee's alarms as the direct run does)."""
    own = function_lines(source, variant)
    return ([a for a in alarms if a.line in own], [a for a in alarms if a.line not in own])


def _alarm_set(alarms):
    return sorted((a.target, a.kind, a.line) for a in alarms)


def load_allowed(path=ALLOWED):
    """The allow-list: ``{(function, precision, target, kind): (count, reason)}``."""
    if not path.is_file():
        return {}
    data = tomllib.loads(path.read_text())
    out = {}
    for a in data.get("alarm", []):
        for prec in (PRECISIONS if a.get("precision", "both") == "both" else [a["precision"]]):
            out[(a["function"], prec, a["target"], a["kind"])] = (int(a.get("count", 1)),
                                                                 a["reason"])
    return out


def jobs(env, build):
    """``[(function, precision, harness path, sources)]`` of every analysis."""
    printer_of = {p: CConfig().printer() for p in PRECISIONS}
    out = []
    header = (GEN_C / "bias_momentum.h").read_text()
    for precision in PRECISIONS:
        pr = printer_of[precision]
        for fn, params in prototypes(header):
            h = build / f"harness_{fn}_{precision}.c"
            h.write_text(model_harness(env, fn, params, precision, pr))
            out.append((fn, precision, h, [GEN_C / f"{fn}.c"]))
        for variant, fn, struct, params in variants(header):
            h = build / f"harness_{variant}_{precision}.c"
            h.write_text(model_harness(env, fn, params, precision, pr, struct))
            out.append((variant, precision, h, [GEN_C / f"{fn}.c"]))
        h = build / f"harness_bm_ctrl_{precision}.c"
        h.write_text(controller_harness(env, precision, pr))
        out.append((CTRL_JOB, precision, h, [GEN_C / "bm_controller.c"]))
    return out


def alarm_table(text):
    """The lines of a ``docs/prove.md`` text that a run decides: all of them,
    the run-time column of the first table aside (run times vary)."""
    head, _, rest = text.partition("\n## ")
    return ([row.rsplit("|", 2)[0] if row.startswith("| `") else row
             for row in head.splitlines()] + rest.splitlines())


def render_doc(rows, explained):
    lines = ["# make prove: Frama-C EVA on the generated C library", "",
             "Written by `make prove` (`prove/run.py`); do not edit. Each function with",
             "its inputs in the documented ranges of the validity table, both precisions:",
             "`frama-c " + " ".join(FRAMA_C) + "`.", "",
             "| function | precision | alarms | explained | statements reached | time [s] |",
             "| --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| `{r['function']}` | {r['precision']} | {r['alarms']} | "
                     f"{r['explained']} | {r['reached']}/{r['total']} | {r['time']:.1f} |")
    lines += ["", "## Remaining alarms and their reasons (`prove/allowed.toml`)", ""]
    if not explained:
        lines.append("None.")
    else:
        lines += ["| function | precision | statement | alarm | count | reason |",
                  "| --- | --- | --- | --- | --- | --- |"]
        for (fn, prec, target, kind), (n, reason) in sorted(explained.items()):
            lines.append(f"| `{fn}` | {prec} | `{target}` | {kind} | {n} | {reason} |")
    return "\n".join(lines) + "\n"


def _job_alarms(out, fn, precision, sources, direct, bad):
    """The alarms of one run that count for ``fn``: a struct-argument
    variant's own (:func:`split_variant`; a difference in the callee's
    from its direct run, ``direct``, is appended to ``bad``)."""
    alarms = parse_alarms(out, fn, precision)
    base = fn.removesuffix("_s")
    if base != fn and (base, precision) in direct:
        alarms, callee = split_variant(alarms, fn, sources[0].read_text())
        if _alarm_set(callee) != direct[(base, precision)]:
            bad.append(f"{fn} ({precision}): the alarms in {base} differ from its own run")
    direct[(fn, precision)] = _alarm_set(alarms)
    return alarms


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=str(ROOT / "build" / "prove"))
    ap.add_argument("--doc", default=str(DOC), help="where the table goes ('' for nowhere)")
    ap.add_argument("--jobs", type=int, default=2, help="analyses run at once (default 2)")
    ap.add_argument("--check", action="store_true",
                    help="compare the table with docs/prove.md (run times aside) instead of "
                         "writing it (exit 1 when stale)")
    args = ap.parse_args(argv)
    if shutil.which("frama-c") is None:
        print(NEED)
        return 2
    build = Path(args.build)
    build.mkdir(parents=True, exist_ok=True)
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(HERE)),
                             undefined=jinja2.StrictUndefined, trim_blocks=True,
                             lstrip_blocks=True, keep_trailing_newline=True)
    allowed = load_allowed()
    rows, found, t_all = [], {}, time.monotonic()
    print(f"{'function':34s} {'precision':9s} {'alarms':>6s} {'explained':>9s} "
          f"{'reached':>9s} {'time':>6s}")
    todo = jobs(env, build)
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        runs = pool.map(lambda j: analyse(j[2], j[3], j[1]), todo)
        direct, bad = {}, []
        for (fn, precision, _, sources), (out, (reached, total), dt) in zip(todo, runs):
            alarms = _job_alarms(out, fn, precision, sources, direct, bad)
            keys = {}
            for a in alarms:
                k = (a.function, a.precision, a.target, a.kind)
                keys[k] = keys.get(k, 0) + 1
            found.update(keys)
            ok = sum(n for k, n in keys.items() if k in allowed and allowed[k][0] == n)
            rows.append(dict(function=fn, precision=precision, alarms=len(alarms), explained=ok,
                             reached=reached, total=total, time=dt))
            print(f"{fn:34s} {precision:9s} {len(alarms):6d} {ok:9d} {reached:4d}/{total:<4d} "
                  f"{dt:6.1f}", flush=True)
    bad += [f"unexplained: {k[0]} ({k[1]}) {k[2]}: {k[3]} x{n}" for k, n in sorted(found.items())
            if k not in allowed or allowed[k][0] != n]
    bad += [f"allowed but not found: {k[0]} ({k[1]}) {k[2]}: {k[3]} x{allowed[k][0]}"
            for k in sorted(allowed) if k not in found]
    explained = {k: v for k, v in allowed.items() if found.get(k) == v[0]}
    (build / "alarms.json").write_text(json.dumps(
        [dict(function=k[0], precision=k[1], target=k[2], kind=k[3], count=n)
         for k, n in sorted(found.items())], indent=1))
    text = render_doc(rows, explained)
    if args.check:
        stale = not DOC.is_file() or alarm_table(DOC.read_text()) != alarm_table(text)
        print(f"prove: docs/prove.md is {'stale: run make prove' if stale else 'up to date'}")
        bad += ["docs/prove.md is stale"] if stale else []
    elif args.doc:
        Path(args.doc).write_text(text)
    print(f"prove: {sum(r['alarms'] for r in rows)} alarms, "
          f"{sum(r['explained'] for r in rows)} explained, {len(bad)} problems, "
          f"{time.monotonic() - t_all:.1f} s")
    for b in bad:
        print("prove: " + b)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
