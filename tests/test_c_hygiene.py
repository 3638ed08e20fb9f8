"""Build hygiene of the whole C library in generated/c (model and controller):

* both precisions compile warning-free under the strict flag set;
* the objects reference no allocator and no stdio, only the math library,
  and hold no writable static data (``nm``);
* a bad-input harness runs clean under ``-fsanitize=address,undefined``;
* cppcheck (warning, style, performance, portability) reports nothing;
* the example flight loop builds (strict flags) and runs (``make c-example``):
  tests/test_docs_fresh.py, from the run that writes docs/c.md.
"""
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from support import cbuild as cb

pytestmark = pytest.mark.skipif(cb.CC is None, reason="no C compiler (gcc/cc) on PATH")

# What the objects may call: the C math library (both precisions; gcc merges
# sin and cos of one argument into sincos), the four functions gcc requires
# even of a freestanding environment (it may turn loops into them), and the
# stack protector of toolchains that enable it by default.
_MATH = {"sin", "cos", "tan", "sqrt", "fabs", "exp", "log", "pow", "atan2", "sincos"}
ALLOWED_UNDEFINED = (_MATH | {f + "f" for f in _MATH} | {"memcpy", "memmove", "memset", "memcmp"}
                     | {"__stack_chk_fail"})
FORBIDDEN = {"malloc", "calloc", "realloc", "free", "aligned_alloc", "alloca",
             "printf", "fprintf", "sprintf", "snprintf", "puts", "putchar", "fputs", "fwrite",
             "fopen", "fclose", "stdout", "stderr", "abort", "exit"}
# nm types of writable data: initialised data, BSS, common, small data
WRITABLE = set("dDbBCgGsS")


#: The library sources the bad-input harness calls into (and so links): the
#: code the sanitizers watch is the code the harness runs.
BAD_INPUT_LINKS = ("bm_controller", "bm_dynamics", "bm_linear_model", "bm_transfer_polynomials",
                   "bm_charpoly_pd", "bm_charpoly_nutation")


@pytest.fixture(scope="module")
def objects(tmp_path_factory):
    """Every source compiled with the strict flags, each precision, at -O0
    and -O2 (some warnings need the optimiser); returns {precision: [objs]}.
    The -O2 objects are the library's (:func:`support.cbuild.library_objects`,
    position-independent: the shared objects are linked from them)."""
    out = tmp_path_factory.mktemp("hygiene")
    objs, cmds = {}, []
    lib = cb.library_objects(out)
    for prec in cb.PRECISIONS:
        objs[prec] = []
        for src in cb.sources():
            o = out / f"{src.stem}_{prec}-O0.o"
            cmds.append(cb.compile_command(o, prec, [src], opt="-O0", link=False))
            objs[prec].append(o)
        objs[prec] += lib[prec]
    cb.run_all(cmds)
    return objs


def test_library_has_the_controller():
    names = {p.name for p in cb.sources()}
    assert "bm_controller.c" in names and "bm_dynamics.c" in names
    assert (cb.GEN_C / "README.md").is_file()


@pytest.mark.slow
@pytest.mark.parametrize("precision", list(cb.PRECISIONS))
def test_strict_compile(objects, precision):
    assert len(objects[precision]) == 2 * len(cb.sources())


@pytest.mark.parametrize("precision", list(cb.PRECISIONS))
def test_header_alone_compiles_as_c_and_cpp(tmp_path, precision):
    src = tmp_path / "only_header.c"
    src.write_text('#include "bias_momentum.h"\nint bm_header_only(void) { return BM_OK; }\n')
    cb.run(cb.compile_command(tmp_path / "h.o", precision, [src], opt="-O0", link=False))
    cxx = shutil.which("g++")
    if cxx:
        cb.run([cxx, "-x", "c++", "-std=c++11", "-Wall", "-Wextra", "-Werror",
                *cb.PRECISIONS[precision], f"-I{cb.GEN_C}", "-c", src, "-o", tmp_path / "h2.o"])


def _nm(obj):
    res = cb.run(["nm", "-P", obj])
    syms = []
    for line in res.stdout.splitlines():
        parts = line.split()
        if len(parts) >= 2:
            syms.append((parts[0], parts[1]))
    return syms


@pytest.mark.slow
@pytest.mark.parametrize("precision", list(cb.PRECISIONS))
def test_nm_no_allocator_stdio_or_writable_data(objects, precision):
    if shutil.which("nm") is None:
        pytest.skip("nm (binutils) not installed")
    problems = []
    for o in objects[precision]:
        for name, kind in _nm(o):
            if kind == "U":
                if name in FORBIDDEN or name not in ALLOWED_UNDEFINED:
                    problems.append(f"{o.name}: references {name}")
            elif kind in WRITABLE:
                problems.append(f"{o.name}: writable static data {name} ({kind})")
    assert not problems, "\n".join(problems)


@pytest.mark.slow
@pytest.mark.parametrize("precision", list(cb.PRECISIONS))
def test_bad_input_harness_under_sanitizers(tmp_path, precision):
    try:
        exe = cb.build_program(tmp_path, "bad_input", cb.TESTS / "ctrl_bad_input.c", precision,
                               opt="-O1", functions=BAD_INPUT_LINKS, extra=["-g", "-fsanitize=address,undefined",
                                                 "-fno-sanitize-recover=all",
                                                 "-fno-omit-frame-pointer"])
    except AssertionError as err:
        if "asan" in str(err).lower() or "ubsan" in str(err).lower():
            pytest.skip(f"sanitizer runtime not installed: {err}")
        raise
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:exitcode=23",
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1")
    res = subprocess.run([str(exe)], capture_output=True, text=True, env=env)
    if res.returncode != 0 and "LeakSanitizer does not work under ptrace" in res.stderr:
        env["ASAN_OPTIONS"] = "detect_leaks=0:exitcode=23"
        res = subprocess.run([str(exe)], capture_output=True, text=True, env=env)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "runtime error" not in res.stderr and "ERROR: AddressSanitizer" not in res.stderr
    assert "all checks passed" in res.stdout


@pytest.mark.slow
@pytest.mark.lint
def test_cppcheck_clean(cppcheck_findings):
    """cppcheck checks each file in double and in float (BM_REAL_FLOAT); any
    finding but the MISRA addon's (whose count the record states:
    tests/test_misra.py) fails."""
    for precision, (status, out) in cppcheck_findings.items():
        findings = [ln for ln in out.splitlines()
                    if ln.startswith("FINDING") and not re.search(r"\[misra-[\w.-]+\]$", ln)]
        assert status == 0 and not findings, (precision, "\n".join(findings) or out)
    double, single = cppcheck_findings["double"][1], cppcheck_findings["float"][1]
    for src in cb.sources():
        name = re.escape(src.name)
        assert re.search(rf"^Checking \S*{name} \.\.\.$", double, re.M), \
            f"double configuration of {src.name} unchecked"
        assert not re.search(rf"{name}: BM_REAL_FLOAT", double), src.name
        # "x.c: BM_REAL_FLOAT..." (cppcheck 2.10) or "x.c: BM_REAL_FLOAT=1..." (2.22)
        assert re.search(rf"{name}: BM_REAL_FLOAT(=\S*)?\.\.\.", single), \
            f"float configuration of {src.name} unchecked"


def test_readme_documents_api_errors_and_misra():
    text = (cb.GEN_C / "README.md").read_text()
    for code in ("BM_OK", "BM_ERR_NULL", "BM_ERR_NONFINITE", "BM_ERR_PARAM", "BM_ERR_OVERFLOW"):
        assert f"`{code}`" in text, code
    for fn in ("bm_ctrl_validate", "bm_ctrl_init", "bm_ctrl_reset", "bm_ctrl_step"):
        assert fn in text, fn
    assert "-DBM_REAL_FLOAT" in text and "MISRA C:2012" in text
    rows = re.findall(r"^\| (Dir [\d.]+|Rule [\d., ]+) \| (advisory|required) \| .+ \| .+ \|$",
                      text, re.M)
    assert len(rows) >= 3, "each MISRA deviation needs its rule, category and reason"
    assert any(r[0] == "Dir 4.9" for r in rows)


def test_one_simulated_spacecraft_for_the_example_and_the_tests():
    """The RK4 closed loop is written once (examples/spacecraft_sim.c): the
    example flight loop and the closed-loop harness include it and call
    bm_dynamics only through it."""
    sim = (cb.EXAMPLES / "spacecraft_sim.c").read_text()
    assert "bm_dynamics(" in sim and "int sim_hold(" in sim
    for user in (cb.EXAMPLES / "flight_loop.c", cb.TESTS / "ctrl_sim.c"):
        text = user.read_text()
        assert '#include "spacecraft_sim.h"' in text and "sim_hold(" in text, user.name
        assert "bm_dynamics(" not in text and "rk4(" not in text, user.name
