"""`make bench`: benchmarks (never timed unit tests).

1. Wall time of each derivation stage and of the whole `make derive` job
   (warm environment).
2. Interleaved timing, in one process, of the generated bm_dynamics against
   the C that CasADi's Function.generate emits for the same `dynamics`, and
   against careful hand-written C, all compiled with the same flags.
3. Operation counts after CSE of every emitted function.
4. Further benchmark modules under bench/ that expose run() -> rows.
"""
import importlib.util
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from derive.codegen.cflags import read as read_cflags  # noqa: E402  the strict C flags

#: The project's strict flags (derive/codegen/cflags.txt) less -Werror, which
#: each compile below adds (or replaces by -w for CasADi's own file).
CFLAGS = [f for f in read_cflags() if f != "-Werror"] + ["-O2"]


def bench_derivation(tmp, repeats=3):
    from derive.emit import build
    runs = []
    for _ in range(repeats):
        _, _, ops, times = build.build(Path(tmp) / "gen", quiet=True)
        runs.append(times)
    stages = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
    walls = []
    for _ in range(repeats):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "derive", "derive", "--out", str(Path(tmp) / "gen2")],
                       check=True, capture_output=True, cwd=ROOT)
        walls.append(time.perf_counter() - t)
    return stages, statistics.median(walls), ops


def render_kernel(out_path):
    """The emitted arithmetic of bm_dynamics without its checks, printed by
    the same code printer from the same CSE block (bench/templates/kernel.c.j2)."""
    from derive.emit import files as emit, functions
    from derive.model import pipeline
    from derive.codegen import c_backend, cse, render
    d = pipeline.run()
    import dataclasses
    spec = [s for s in functions.model_functions(d) if s.name == "dynamics"][0]
    spec = dataclasses.replace(spec, guards=())      # the arithmetic alone
    view = c_backend.function_view(spec, cse.spec_block(spec), emit.C_CONFIG)
    env = render.environment(ROOT / "bench" / "templates", render.TEMPLATES)
    render.write(out_path, env.get_template("kernel.c.j2").render(fn=view, cfg=emit.C_CONFIG))


def _generated_symbol():
    """The symbol of the generated bm_dynamics that the linker (and so
    callgrind) sees: the header maps it to its double-precision link name."""
    from derive.emit import files as emit
    return emit.C_CONFIG.link_name("bm_dynamics", "double")


#: The implementations of the C benchmark: the key it prints, its C function
#: (the symbol callgrind reports).
C_IMPLEMENTATIONS = (("generated", _generated_symbol()), ("kernel", "kernel_dynamics"),
                     ("casadi", "cas_raw"), ("casadi_checked", "cas_checked"),
                     ("hand", "hand_dynamics"), ("generated_libm", "bm_dynamics_libm"))

#: The generated bm_dynamics built a second time with libm's sine and cosine
#: (``-DBM_TRIG_LIBM``), under its own link name: the cost of the header's
#: own bounded sine and cosine against libm's, in the same run.
LIBM_BUILD = ("-DBM_TRIG_LIBM", f"-D{_generated_symbol()}=bm_dynamics_libm")


def build_c(tmp, cdir=None):
    """Build the interleaved C benchmark (bench/c/bench_dynamics.c and the
    implementations it calls); return the path of the executable."""
    import shutil

    import casadi as ca
    from generated import casadi_model as m
    f = m.dynamics
    g = ca.Function("cas_dynamics", f.sx_in(), f.call(f.sx_in()))
    cwd = Path(tmp)
    g.generate("cas_dynamics.c", {"with_header": False, "casadi_real": "double",
                                  "casadi_int": "long long int", "with_mem": False})
    shutil.move("cas_dynamics.c", cwd / "cas_dynamics.c")
    render_kernel(cwd / "kernel_dynamics.c")
    cdir = Path(cdir) if cdir else ROOT / "generated" / "c"
    objs = []
    for src, werror in ((cdir / "bm_dynamics.c", True), (cwd / "kernel_dynamics.c", True),
                        (cwd / "cas_dynamics.c", False),
                        (ROOT / "bench" / "c" / "cas_wrappers.c", True),
                        (ROOT / "bench" / "c" / "hand_dynamics.c", True)):
        obj = cwd / (src.stem + ".o")
        # CasADi's own file is compiled with the same optimisation, warnings off
        flags = CFLAGS + (["-Werror"] if werror else ["-w"])
        subprocess.run(["gcc", *flags, f"-I{cdir}", "-c", str(src), "-o", str(obj)], check=True)
        objs.append(str(obj))
    obj = cwd / "bm_dynamics_libm.o"
    subprocess.run(["gcc", *CFLAGS, "-Werror", *LIBM_BUILD, f"-I{cdir}", "-c",
                    str(cdir / "bm_dynamics.c"), "-o", str(obj)], check=True)
    objs.append(str(obj))
    exe = cwd / "bench_dynamics"
    subprocess.run(["gcc", "-std=c99", "-O2", f"-I{cdir}",
                    str(ROOT / "bench" / "c" / "bench_dynamics.c"), *objs, "-o", str(exe), "-lm"],
                   check=True)
    return exe


#: Rounds the C benchmark runs before the counted ones (bench/c/bench_dynamics.c).
WARMUP_ROUNDS = 1


def pinned(cmd):
    """``cmd`` pinned to one CPU with ``taskset`` when it is available (the
    last CPU this process may use), else ``cmd`` as it is: a benchmark that
    migrates between cores mid-round times the migration too."""
    import os
    import shutil
    if shutil.which("taskset") is None or not hasattr(os, "sched_getaffinity"):
        return list(cmd)
    return ["taskset", "-c", str(max(os.sched_getaffinity(0))), *cmd]


def bench_c(tmp, cdir=None):
    """Build and run the interleaved C benchmark (pinned to one CPU when
    ``taskset`` is available).

    Returns
    -------
    times : dict
        ``{name: median ns per call}`` over the rounds.
    ratios : dict
        ``{name: median over the rounds of its time / CasADi's unchecked
        time in the same round}``.
    """
    out = subprocess.run(pinned([str(build_c(tmp, cdir))]), check=True, capture_output=True,
                         text=True).stdout
    vals = dict(line.split() for line in out.strip().splitlines())
    times = {k: float(v) for k, v in vals.items() if k != "checksum" and not k.startswith("ratio_")}
    ratios = {k[len("ratio_"):]: float(v) for k, v in vals.items() if k.startswith("ratio_")}
    return times, ratios


def callgrind_counts(text, calls):
    """Instructions per call of each of :data:`C_IMPLEMENTATIONS` in the
    output ``text`` of ``callgrind_annotate --inclusive=yes`` for a run of
    ``calls`` calls of each (the ones it does not name are left out)."""
    import re
    counts = {}
    for key, fn in C_IMPLEMENTATIONS:
        m = re.search(r"^\s*([\d,]+)\s.*[:\s]" + re.escape(fn) + r"(?:\s|$|\[)", text, re.M)
        if m:
            # cas_checked calls cas_raw too: callgrind's inclusive count sums both
            n = 2 * calls if fn == "cas_raw" else calls
            counts[key] = int(m.group(1).replace(",", "")) / n
    return counts


def count_c(tmp, cdir=None, calls=2000):
    """Instructions per call of each implementation (callgrind, inclusive of
    the libm calls: a noise-free second figure), or None without valgrind."""
    import shutil
    if shutil.which("valgrind") is None or shutil.which("callgrind_annotate") is None:
        return None
    exe = build_c(tmp, cdir)
    prof = Path(tmp) / "callgrind.out"
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={prof}", str(exe),
                    "1", str(calls)], check=True, capture_output=True)
    text = subprocess.run(["callgrind_annotate", "--inclusive=yes", str(prof)], check=True,
                          capture_output=True, text=True).stdout
    # one counted round of ``calls`` calls, after the warm-up rounds
    return callgrind_counts(text, (1 + WARMUP_ROUNDS) * calls)


#: The rows of the C table: the benchmark's key, what it is.
C_ROWS = (("generated", "bm_dynamics (validates inputs, guards, outputs)"),
          ("kernel", "same emitted arithmetic, no checks"),
          ("casadi", "CasADi Function.generate (no checks)"),
          ("casadi_checked", "CasADi's code behind bm_dynamics' checks"),
          ("hand", "hand-written C with the same checks"),
          ("generated_libm", "bm_dynamics with libm's sin, cos (-DBM_TRIG_LIBM)"))


def print_c_table(t, ratio, counts):
    """Print the C benchmark: ns per call, the median per-round time ratio
    to CasADi's unchecked C, instructions per call and their ratio."""
    print(f"  {'':<50}{'ns':>8}{'t/cas':>8}{'instr.':>9}{'i/cas':>8}")
    for key, label in C_ROWS:
        if counts and key in counts and "casadi" in counts:
            n = f"{counts[key]:9.0f}{counts[key] / counts['casadi']:8.3f}"
        else:
            n = f"{'-':>9}{'-':>8}"
        print(f"  {label:<50}{t[key]:8.2f}{ratio[key]:8.3f}{n}")
    print("  (t/cas: median over the rounds of the time / CasADi's in the same round;"
          " instructions per call: callgrind, libm included; '-' without valgrind)")
    ic = f"{counts['generated'] / counts['casadi']:.3f}" if counts else "-"
    print(f"  checked bm_dynamics / CasADi unchecked:  time {ratio['generated']:.3f},"
          f" instructions {ic}  (target <= 1.0)")
    ih = f"{counts['generated'] / counts['hand']:.3f}" if counts else "-"
    print(f"  emitted / hand-written, same checks:     time "
          f"{ratio['generated'] / ratio['hand']:.3f}, instructions {ih}")
    print(f"  emitted / CasADi, same checks:           time "
          f"{ratio['generated'] / ratio['casadi_checked']:.3f}")
    print(f"  emitted / CasADi, arithmetic alone:      time {ratio['kernel']:.3f}")
    il = f"{counts['generated_libm'] / counts['casadi']:.3f}" if counts else "-"
    print(f"  checked, libm's sin and cos / CasADi:    time {ratio['generated_libm']:.3f},"
          f" instructions {il}")


def c_benchmark(tmp):
    """Run and print the interleaved C benchmark and its callgrind counts."""
    print("\n== dynamics, ns per call (median of 301 interleaved rounds of 4,000 calls"
          " after a warm-up round; -O2, same flags) ==")
    t, ratio = bench_c(tmp)
    print_c_table(t, ratio, count_c(tmp))


def main(argv=None):
    """``make bench``; ``--c-only`` runs the C benchmark alone."""
    import argparse
    import os
    ap = argparse.ArgumentParser(description="benchmarks (never timed unit tests)")
    ap.add_argument("--c-only", action="store_true",
                    help="only the interleaved C benchmark of dynamics and its callgrind counts")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)
        if args.c_only:
            c_benchmark(tmp)
            return
        print("== derivation (warm environment, median of 3) ==")
        stages, wall, ops = bench_derivation(tmp)
        for k, v in stages.items():
            print(f"  {k:<20}{v:8.2f} s")
        print(f"  {'sum of stages':<20}{sum(stages.values()):8.2f} s   target <= 5 s")
        print(f"  {'make derive (wall)':<20}{wall:8.2f} s   target < 10 s")
        print("\n== operation counts after CSE ==")
        for name, (c_ops, _) in ops.items():
            print(f"  {name:<24}{c_ops:6d}")
        c_benchmark(tmp)
        for mod in sorted((ROOT / "bench").glob("bench_*.py")):
            spec = importlib.util.spec_from_file_location(mod.stem, mod)
            m = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(m)
            if hasattr(m, "run"):
                print(f"\n== {mod.stem} ==")
                for name, secs, note in m.run():
                    unit = "  " if "ratio" in note else " s"
                    print(f"  {name:<42}{secs:10.4f}{unit}   {note}")


if __name__ == "__main__":
    main()
