"""``make target``: the generated C cross-compiled for Cortex-M4F and
Cortex-M7, run bare metal under QEMU, compared with the host, measured
(beyond the paper).

Steps (each prints one line):

1. the tools: ``arm-none-eabi-gcc`` (with ``libnewlib-arm-none-eabi``) and
   ``qemu-system-arm``; when one is missing, one line names it and the exit
   status is 2;
2. every source of ``generated/c`` compiled for each :data:`TARGETS` entry
   with the strict flags of ``derive/codegen/cflags.txt`` (``-Werror``
   included) and ``-fstack-usage``; the float objects must reference no
   double-precision helper (``__aeabi_d*``, ``__aeabi_f2d``) and no double
   libm function (the C backend's math table);
3. the harness (``target/harness.c``, ``target/startup.c``,
   ``target/link.ld``, and ``cases.c`` rendered from the function list by
   ``templates/c/target_cases.c.j2``) linked with newlib and semihosting,
   run under ``qemu-system-arm -icount shift=0``;
4. the same harness built for the host (gcc, same flags) and run: the
   controller's outputs must be bit-identical, each output of a model
   function within its libm bound: the range of the host's output when
   every libm result of the call moves by up to one ulp
   (``target/libm_bound.c``, :func:`within_libm_bound`);
5. the table (code size, static stack, measured peak stack, instructions,
   typical and worst case) written to ``docs/target.md`` (``--check``
   compares instead of writing, exit 1 when stale).
"""
import argparse
import re
import shutil
import struct
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from derive.codegen import cflags, render
from derive.codegen.c_backend import C_CONFIG
from derive.errors import ToolkitError
from derive.target import cases

ROOT = Path(__file__).resolve().parents[2]
GEN_C = ROOT / "generated" / "c"
HARNESS = ROOT / "target"
CFLAGS_FILE = cflags.FILE
DOC = ROOT / "docs" / "target.md"
BUILD = ROOT / "build" / "target"
CROSS = "arm-none-eabi-"

@dataclass(frozen=True)
class Target:
    """A processor, its floating-point unit, the precision and QEMU's board."""
    name: str
    cpu: str
    fpu: str
    precision: str
    machine: str

    @property
    def arch_flags(self):
        return [f"-mcpu={self.cpu}", "-mthumb", "-mfloat-abi=hard", f"-mfpu={self.fpu}"]


TARGETS = (Target("M4F float", "cortex-m4", "fpv4-sp-d16", "float", "mps2-an386"),
           Target("M7 float", "cortex-m7", "fpv5-d16", "float", "mps2-an500"),
           Target("M7 double", "cortex-m7", "fpv5-d16", "double", "mps2-an500"))

#: What each tool is, and the Debian package that has it.
TOOLS = (("arm-none-eabi-gcc", "gcc-arm-none-eabi"), ("arm-none-eabi-nm", "binutils-arm-none-eabi"),
         ("arm-none-eabi-size", "binutils-arm-none-eabi"), ("qemu-system-arm", "qemu-system-arm"))


def missing_tool():
    """The one line naming the first missing tool, or None."""
    for tool, pkg in TOOLS:
        if shutil.which(tool) is None:
            return f"target: needs {tool} (Debian package {pkg}) on PATH"
    lib = subprocess.run([CROSS + "gcc", "-print-file-name=librdimon.a"], capture_output=True,
                         text=True).stdout.strip()
    if not Path(lib).is_absolute():
        return "target: needs newlib for arm-none-eabi (Debian package libnewlib-arm-none-eabi)"
    return None


def strict_flags():
    """The strict flags (:func:`derive.codegen.cflags.read`)."""
    return cflags.read(CFLAGS_FILE)


def _run(cmd, timeout=None):
    res = subprocess.run([str(c) for c in cmd], capture_output=True, text=True,
                         timeout=timeout)
    if res.returncode != 0:
        raise ToolkitError(f"target: command failed ({res.returncode}): "
                           f"{' '.join(map(str, cmd))}: {(res.stderr or res.stdout).strip()}")
    return res.stdout


def _parallel(cmds):
    with ThreadPoolExecutor(max_workers=4) as pool:
        return list(pool.map(_run, cmds))


def precision_flags(precision):
    return [f"-D{C_CONFIG.macro_prefix}REAL_FLOAT"] if precision == "float" else []


def render_cases(out, tilt):
    """Write ``cases.c`` (the harness's function table and the closed
    loops' parameters, ``tilt`` the tilt loop's gains) into ``out``."""
    from generated import casadi_model as cm
    header = (GEN_C / C_CONFIG.header).read_text()
    fns = cases.functions(cm.DOCS, set(C_CONFIG.public_functions(header)), C_CONFIG.prefix)
    pr = C_CONFIG.printer()
    lit = pr.literal
    view = [dict(name=f.name, inputs=[dict(name=a.name, array=a.array, n=a.n,
                                           per_case=[[lit(v) for v in vals] for vals in a.values])
                                      for a in f.inputs],
                 outputs=[dict(name=o.name, n=o.n) for o in f.outputs]) for f in fns]
    loop = cases.LOOP
    plant = [cases.typical_values()["Iz"], loop["dt"], loop["theta0"], loop["phi0"],
             loop["a1"], loop["a2"]]
    text = render.environment().get_template(f"{C_CONFIG.template_dir}/target_cases.c.j2").render(
        fns=view, case_names=cases.CASES, cfg=C_CONFIG,
        ctrl_params=[(n, lit(v)) for n, v in cases.ctrl_params(cm.CTRL_PARAM_NAMES)],
        ctrl_params_tilt=[(n, lit(v)) for n, v in
                          cases.ctrl_params(cm.CTRL_TILT_PARAM_NAMES, tilt=tilt)],
        plant=[lit(v) for v in plant], steps=loop["steps"])
    out.mkdir(parents=True, exist_ok=True)
    path = out / "cases.c"
    path.write_text(text)
    return path, [f.name for f in fns]


# --------------------------------------------------------------------------
# builds

def compile_library(t, out):
    """Objects of every generated source for target ``t`` (strict flags,
    -Werror, -fstack-usage); returns ``{source stem: object}``."""
    out.mkdir(parents=True, exist_ok=True)
    objs, cmds = {}, []
    for src in sorted(GEN_C.glob("*.c")):
        obj = out / f"{src.stem}.o"
        objs[src.stem] = obj
        cmds.append([CROSS + "gcc", *strict_flags(), "-O2", *t.arch_flags,
                     *precision_flags(t.precision), "-fstack-usage", f"-I{GEN_C}", "-c", src,
                     "-o", obj])
    _parallel(cmds)
    return objs


def undefined_symbols(objs):
    """``{source stem: [undefined symbol]}`` of the objects (``nm -u``)."""
    return {stem: re.findall(r"^\s+U (\S+)$", _run([CROSS + "nm", "-u", obj]), re.M)
            for stem, obj in objs.items()}


def double_references(objs, undefined=None):
    """``{object: [symbol]}`` of the double-precision references: the
    undefined symbols a float object must not have, the AEABI double
    helpers and the double libm functions of the C backend's math table."""
    libm = {fn for _, fn in C_CONFIG.math_macros("double")}
    bad = {}
    for stem, names in (undefined or undefined_symbols(objs)).items():
        hits = [n for n in names if n.startswith("__aeabi_d") or n == "__aeabi_f2d"
                or n in libm]
        if hits:
            bad[objs[stem].name] = hits
    return bad


def libm_calls(undefined, precision):
    """``{source stem: {libm function}}`` of the objects that call a
    function of the C backend's math table."""
    libm = {fn for _, fn in C_CONFIG.math_macros(precision)}
    return {stem: libm & set(names) for stem, names in undefined.items() if libm & set(names)}


def unbounded_libm(undefined, host, precision, names):
    """One line per model function whose libm differences the libm bound
    does not cover: it calls a function neither wrapped nor exact, or it
    calls libm and the host counted no call in any case."""
    wrapped = set(libm_names(precision))
    exact = set(libm_names(precision, LIBM_EXACT))
    out = []
    for fn, calls in sorted(libm_calls(undefined, precision).items()):
        if fn not in names:
            continue
        if calls - wrapped - exact:
            out.append(f"{fn}: calls {sorted(calls - wrapped - exact)}, which the libm bound "
                       "does not move")
        elif calls & wrapped and all(host["bound"][(fn, c)][0] == 0 for c in cases.CASES):
            out.append(f"{fn}: calls libm, but the host's libm bound counted no call")
    return out


def link_image(t, objs, cases_c, out):
    """The bare-metal image of the harness for ``t``."""
    flags = ["-std=c99", "-O2", *t.arch_flags, *precision_flags(t.precision), f"-I{GEN_C}",
             f"-I{HARNESS}"]
    elf = out / "harness.elf"
    _run([CROSS + "gcc", *flags, "--specs=rdimon.specs", "-nostartfiles", "-T",
          HARNESS / "link.ld", HARNESS / "startup.c", HARNESS / "harness.c", cases_c,
          *objs.values(), "-lm", "-o", elf])
    return elf


def run_qemu(t, elf):
    return _run(["qemu-system-arm", "-M", t.machine, "-semihosting", "-nographic",
                 "-icount", "shift=0", "-monitor", "none", "-serial", "none", "-kernel", elf],
                timeout=300)


#: The libm functions ``target/libm_bound.c`` wraps (``sincos``: the call
#: GCC makes of a sine and a cosine of one argument where the C library has
#: it, glibc), and those IEEE 754 defines exactly (``sqrt`` correctly
#: rounded, ``fabs`` exact), which need no bound.
LIBM_WRAPPED = ("sin", "cos", "tan", "sincos")
LIBM_EXACT = ("sqrt", "fabs")


def libm_names(precision, names=LIBM_WRAPPED):
    """The link names of ``names`` in ``precision`` (``sinf`` for float)."""
    suffix = "f" if precision == "float" else ""
    return [n + suffix for n in names]


def run_host(precision, cases_c, out):
    """Build and run the harness with the host's gcc; returns its output.
    (The library's own strict host builds are the tests'; here the harness
    is compiled in the same command, so warnings are not errors.)"""
    cc = shutil.which("gcc") or shutil.which("cc")
    exe = out / f"harness_host_{precision}"
    wrap = ",".join(f"--wrap={fn}" for fn in libm_names(precision))
    _run([cc, *strict_flags(), "-O2", *precision_flags(precision), f"-I{GEN_C}",
          *sorted(GEN_C.glob("*.c")), "-Wno-error", "-w", f"-I{HARNESS}",
          HARNESS / "harness.c", HARNESS / "libm_bound.c", cases_c, f"-Wl,{wrap}", "-lm",
          "-o", exe])
    return _run([exe], timeout=120)


# --------------------------------------------------------------------------
# results

def parse(text):
    """``{"out": {(fn, case): (rc, bits)}, "ctrl": [line], "tilt": [line], "stack": {..},
    "insn": {..}, "cal": float}`` of a harness run."""
    if "END" not in text.split():
        raise ToolkitError(f"target: the harness did not finish: {text[-300:]!r}")
    res = {"out": {}, "ctrl": [], "tilt": [], "stack": {}, "insn": {}, "cal": None, "libm": {},
           "bound": {}}
    for line in text.splitlines():
        w = line.split()
        if not w:
            continue
        if w[0] == "OUT":
            res["out"][(w[1], w[2])] = (int(w[3]), tuple(int(b, 16) for b in w[4:]))
        elif w[0] in ("CTRL", "TILT"):
            res[w[0].lower()].append(" ".join(w[1:]))
        elif w[0] in ("STACK", "INSN"):
            res[w[0].lower()][(w[1], w[2])] = int(w[3])
        elif w[0] == "LIBM":
            res["libm"][w[1]] = (int(w[2]), int(w[3]), int(w[4], 16))
        elif w[0] == "BOUND":
            ends = [int(b, 16) for b in w[5:]]
            res["bound"][(w[1], w[2])] = (int(w[3]), int(w[4]),
                                          tuple(zip(ends[0::2], ends[1::2])))
        elif w[0] == "CAL":
            res["cal"] = int(w[1]) / 1000.0
    return res


def ulps(a, b, bits):
    """Distance of two reals of ``bits`` bits (their patterns) in units in the last place."""
    return abs(_order(a, bits) - _order(b, bits))


def _order(v, bits):
    """An integer that orders reals of ``bits`` bits as their values (-0 = +0)."""
    sign = 1 << (bits - 1)
    return -(v & (sign - 1)) if v & sign else v


def within_libm_bound(target, host, bits):
    """The comparison of each model function's outputs with the host's, by
    the libm bound of ``target/libm_bound.c``: ``{function: (largest
    difference [ulp], largest distance of a range end from the host's
    output [ulp], [failure])}``. A failure is an output of the target
    outside the range the host's arithmetic gives with every libm result
    moved by up to one ulp, or a range that could not be computed (too
    many libm calls, or a moved call rejected)."""
    out = {}
    for key, (_, vals) in target["out"].items():
        fn, case = key
        hvals = host["out"][key][1]
        ncall, bad, ends = host["bound"][key]
        fails = [f"{fn} {case}: the libm bound is incomplete ({ncall} calls, {bad} rejected)"] \
            if bad or len(ends) != len(vals) else []
        diff = bound = 0
        for i, (y, h) in enumerate(zip(vals, hvals)):
            lo, hi = ends[i] if i < len(ends) else (h, h)
            diff = max(diff, ulps(y, h, bits))
            bound = max(bound, ulps(lo, h, bits), ulps(hi, h, bits))
            if not _order(lo, bits) <= _order(y, bits) <= _order(hi, bits):
                fails.append(f"{fn} {case}: output {i} is {ulps(y, h, bits)} ulp from the "
                             f"host's, outside its libm bound ({ulps(lo, h, bits)} below, "
                             f"{ulps(hi, h, bits)} above)")
        d0, b0, f0 = out.get(fn, (0, 0, []))
        out[fn] = (max(d0, diff), max(b0, bound), f0 + fails)
    return out


def compare(target, host, bits):
    """``(per function (ulp, bound ulp, failures) of :func:`within_libm_bound`,
    both controller loops identical, codes equal)``."""
    codes_equal = all(rc == host["out"][key][0] for key, (rc, _) in target["out"].items())
    loops_equal = target["ctrl"] == host["ctrl"] and target["tilt"] == host["tilt"]
    return within_libm_bound(target, host, bits), loops_equal, codes_equal


def stack_usage(objdir):
    """``{function: bytes}`` of the -fstack-usage files (link names)."""
    out = {}
    for su in objdir.glob("*.su"):
        for line in su.read_text().splitlines():
            parts = line.split("\t")
            out[parts[0].split(":")[-1]] = int(parts[1])
    return out


def object_text(objs):
    """``{link name: text bytes of the object that defines it}`` (its static
    helpers included) from ``nm -S``."""
    out = {}
    for obj in objs.values():
        syms = re.findall(r"^[0-9a-f]+ ([0-9a-f]+) ([Tt]) (\S+)$",
                          _run([CROSS + "nm", "-S", obj]), re.M)
        total = sum(int(s, 16) for s, _, _ in syms)
        out.update({n: total for _, kind, n in syms if kind == "T"})
    return out


#: The controller's functions the harness measures (besides the model functions).
CTRL_MEASURED = ("bm_ctrl_init", "bm_ctrl_step", "bm_ctrl_step_tilt")


@dataclass
class Result:
    """One target's measurements and comparisons."""
    target: Target
    rows: list
    ulp_max: int
    bound_fails: tuple
    rejected: tuple
    ctrl_identical: bool
    codes_equal: bool
    double_refs: dict
    insn_per_tick: float
    libm: dict
    tilt: dict
    tilt_active: bool


def measure(t, objs, run, host, names, tilt):
    bits = 32 if t.precision == "float" else 64
    ulp, ctrl_ok, codes_ok = compare(run, host, bits)
    su, size = stack_usage(objs["bm_dynamics"].parent), object_text(objs)
    rows = []
    for name in list(names) + list(CTRL_MEASURED):
        link = C_CONFIG.link_name(name, t.precision)
        worst = [c for c in cases.CASES if c != "typical" and (name, c) in run["insn"]]
        peak_w = max((run["stack"].get((name, c), 0) for c in worst), default=None)
        insn_w = max((run["insn"].get((name, c), 0) for c in worst), default=None)
        rows.append(dict(name=name, size=size.get(link), static=su.get(link),
                         peak=run["stack"].get((name, "typical")), peak_worst=peak_w,
                         insn=run["insn"].get((name, "typical")), insn_worst=insn_w,
                         ulp=ulp.get(name, (0,))[0],
                         bound=ulp[name][1] if name in ulp else None))
    # every case must run the whole function: a rejected call measures nothing
    rejected = tuple(f"{fn} {case}: code {rc}" for (fn, case), (rc, _) in run["out"].items()
                     if rc != 0)
    undefined = undefined_symbols(objs)
    uncounted = unbounded_libm(undefined, host, t.precision, set(names))
    return Result(t, rows, max((u[0] for u in ulp.values()), default=0),
                  tuple(f for u in ulp.values() for f in u[2]) + tuple(uncounted), rejected,
                  ctrl_ok, codes_ok,
                  double_references(objs, undefined) if t.precision == "float" else {},
                  run["cal"], {n: (m, at, _real(x, bits)) for n, (m, at, x) in run["libm"].items()},
                  tilt, tilt_active(run["tilt"]))


def tilt_active(lines):
    """Whether the tilt loop's lines (``k rc hdot theta etadot eta``) show
    an accepted init and steps and a pivot command that is not always 0."""
    rows = [ln.split() for ln in lines]
    steps = [r for r in rows if r[0] != "init"]
    return bool(steps) and all(r[1] == "0" for r in rows) and \
        any(_real(int(r[4], 16), 4 * len(r[4])) != 0.0 for r in steps)


def _real(pattern, bits):
    """The real of a bit pattern (``bits`` 32 or 64)."""
    fmt, size = ("<f", "<I") if bits == 32 else ("<d", "<Q")
    return struct.unpack(fmt, struct.pack(size, pattern))[0]


def _cell(v):
    return "-" if v is None else str(v)


def _preamble(tilt):
    """The lines of ``docs/target.md`` before the targets' sections: what
    runs, the columns, the libm bound (``tilt``: the tilt loop's gains)."""
    return ["# The flight C on its processors", "",
             "Written by `make target` (`python -m derive.target.run`); do not edit.",
             "`make target TARGET_ARGS=--check` (CI) fails when it is stale.",
             "", "Every source of `generated/c` is compiled with `arm-none-eabi-gcc` at `-O2`",
             "with the strict flags of `derive/codegen/cflags.txt` (`-Werror`) and",
             "`-fstack-usage`, linked bare metal with newlib and semihosting (`target/`),",
             "and run under `qemu-system-arm -icount shift=0`: every emitted function on",
             "its typical inputs (Table I, the paper's design, small angles) and on its",
             "worst cases (every angle of the validity table at its bound, + and -; the",
             "table is the maximum of the two), then a closed loop of",
             f"{cases.LOOP['steps']} steps of `bm_ctrl_step` on a plant recurrence, and the",
             "same loop with `bm_ctrl_step_tilt` and the wheel-tilt gains that",
             "`derive.analysis.loops.tilt.choose` computes for Table I and the loop's law",
             f"(K_tp = {tilt['ktp']:.7g} 1/s, K_td = {tilt['ktd']:.7g}, etadot_max =",
             f"{tilt['etadot_max']:g} rad/s; stable, also at {tilt['margin']:g} times the "
             "gains).", "",
             "Columns: code = bytes of text of the function's object (static helpers",
             "included); static = the function's own frame (`-fstack-usage`, callees",
             "not included); peak = measured peak stack of one call, libm included",
             "(the stack below the caller's stack pointer painted, the high-water mark",
             "found after the call; the harness's call wrapper included); insn = executed instructions of",
             "one call (SysTick over QEMU's instruction-counted clock, 256 calls minus",
             "256 calls of an empty function, calibrated on 1000 nops; the worst case",
             "of a function may exceed its column by, per sin or cos it calls, the",
             "second table's maximum less its count at the bound); ulp = largest",
             "difference of an output from the host build (gcc, glibc) in units in the",
             "last place; bound = the libm bound of that function, below, in ulp.", "",
             "The sine and cosine of every model function are the header's own",
             "(`BM_SIN`, `BM_COS`: a reduction and polynomials, no libm;",
             "`derive/codegen/trig.py`), so libm is no longer a difference for",
             "them: the bound column is 0 and their outputs must be bit-identical.",
             "The libm bound (beyond the paper) stays as the check of any libm call a",
             "model function makes (none today; the `-DBM_TRIG_LIBM` build is not",
             "run here): the generated C is ISO C99 (no",
             "contraction of `a * b + c`) and IEEE on both processors, so the target",
             "and the host execute the same roundings and differ only in the results",
             "of libm (newlib against glibc). Two libms that are each within one ulp",
             "of the true sine or cosine give results at most one ulp apart, so the",
             "host build (`target/libm_bound.c`, linked with `-Wl,--wrap` on the libm",
             "calls) runs every case again with each libm result of the call moved",
             "by -1, 0 or +1 ulp, in all 3^K combinations of its K calls, and keeps",
             "each output's smallest and largest value: every output of the target",
             "must lie in that range (a check per output, a failure of `make target`",
             "otherwise). The bound column is the farthest end of those ranges from",
             "the host's output over a function's outputs and cases: it is the",
             "function's own condition (a coefficient that is a difference of large",
             "terms moves by many ulps when one sine moves by one), not a tolerance.",
             "The controller loops call no libm (no prewarping) and must be",
             "bit-identical.", ""]


def table(results):
    """The text of ``docs/target.md``."""
    lines = _preamble(results[0].tilt)
    for r in results:
        t = r.target
        lines += [f"## {t.name}: `-mcpu={t.cpu} -mfpu={t.fpu}`, `{t.precision}`, "
                  f"QEMU `-M {t.machine}`", "",
                  f"- controller closed loops (without and with the tilt loop) bit-identical "
                  "to the host: "
                  f"{'yes' if r.ctrl_identical else 'NO'}",
                  f"- error codes equal to the host's on every case: "
                  f"{'yes' if r.codes_equal else 'NO'}",
                  f"- largest output difference from the host: {r.ulp_max} ulp; outputs "
                  f"outside the libm bound: {len(r.bound_fails)}",
                  f"- instructions per SysTick tick (calibration): {r.insn_per_tick:g}"]
        if t.precision == "float":
            refs = ", ".join(f"{k}: {v}" for k, v in sorted(r.double_refs.items())) or "none"
            lines.append(f"- double-precision references of the float objects: {refs}")
        lines += ["", "| function | code [B] | static [B] | peak typ. [B] | peak worst [B] "
                  "| insn typ. | insn worst | ulp | bound [ulp] |",
                  "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
        for row in r.rows:
            lines.append("| `{name}` | {size} | {static} | {peak} | {peak_worst} | {insn} | "
                         "{insn_worst} | {ulp} | {bound} |".format(
                             **{k: (v if k == "name" else _cell(v)) for k, v in row.items()}))
        lines += ["", "BM_SIN, BM_COS (the header's own) and libm's tan on the accepted "
                  "arguments (sin, cos on [0, BM_ANGLE_MAX]: 1025 points and the multiples "
                  "of pi/2; tan on [0, BM_CTRL_PREWARP_MAX / 2]):", "",
                  "| call | insn max | at argument | insn at the bound |",
                  "| --- | ---: | ---: | ---: |"]
        for name, (most, at_bound, x) in r.libm.items():
            lines.append(f"| `{name}` | {most} | {x:.7g} | {at_bound} |")
        lines.append("")
    return "\n".join(lines)


def failures(results):
    """One line per failed check."""
    bad = []
    for r in results:
        n = r.target.name
        if not r.ctrl_identical:
            bad.append(f"{n}: the controller's outputs differ from the host's")
        if not r.tilt_active:
            bad.append(f"{n}: the tilt loop was rejected or never commanded the pivot")
        bad.extend(f"{n}: {c} (not a measured path)" for c in r.rejected)
        if not r.codes_equal:
            bad.append(f"{n}: an error code differs from the host's")
        bad.extend(f"{n}: {f}" for f in r.bound_fails)
        if r.double_refs:
            bad.append(f"{n}: float objects reference double precision: {r.double_refs}")
    return bad


def run_all(build=BUILD, log=print):
    """Build, run and compare on every target; returns the results."""
    tilt = cases.tilt_gains()
    cases_c, names = render_cases(build, tilt)
    hosts = {}
    results = []
    for t in TARGETS:
        t0 = time.monotonic()
        out = build / t.name.replace(" ", "-").lower()
        objs = compile_library(t, out)
        elf = link_image(t, objs, cases_c, out)
        if t.precision not in hosts:
            hosts[t.precision] = parse(run_host(t.precision, cases_c, build))
        run = parse(run_qemu(t, elf))
        results.append(measure(t, objs, run, hosts[t.precision], names, tilt))
        log(f"target: {t.name:<10} built and run under qemu -M {t.machine} "
            f"({time.monotonic() - t0:.1f} s)")
    return results


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m derive.target.run", description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true",
                    help="compare with docs/target.md instead of writing it (exit 1 when stale)")
    args = ap.parse_args(argv)
    need = missing_tool()
    if need:
        print(need, file=sys.stderr)
        return 2
    t0 = time.monotonic()
    try:
        results = run_all()
    except ToolkitError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    text = table(results)
    bad = failures(results)
    for b in bad:
        print(f"target: FAIL {b}", file=sys.stderr)
    if args.check:
        stale = not DOC.is_file() or DOC.read_text() != text
        print(f"target: {DOC.relative_to(ROOT)} is {'stale' if stale else 'up to date'}")
        return 1 if stale or bad else 0
    DOC.write_text(text)
    print(text)
    print(f"target: wrote {DOC.relative_to(ROOT)} ({time.monotonic() - t0:.1f} s)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
