"""The one C build helper: gcc command lines for ``generated/c`` (a shared
object, objects, a program against the library) with the strict flags of
``derive/codegen/cflags.txt``; each build adds only its optimisation level
and, for float, ``-DBM_REAL_FLOAT``."""
import shutil
import subprocess
from pathlib import Path

from derive.codegen import cflags
from derive.errors import ToolkitError
from derive.codegen.c_header import GEN_C

#: The compiler (gcc, else cc); None without one.
CC = shutil.which("gcc") or shutil.which("cc")

#: Preprocessor flags of each precision of the one C source.
PRECISIONS = {"double": [], "float": ["-DBM_REAL_FLOAT"]}

#: The strict warning set (both precisions pass it).
STRICT = cflags.read()


def sources(gen_c=GEN_C):
    """Every C source of the generated library."""
    return sorted(Path(gen_c).glob("*.c"))


def compile_command(out, precision="double", srcs=(), opt="-O2", extra=(), link=True,
                    gen_c=GEN_C):
    """The gcc command line of one build with the strict flags: a program or
    shared object (``link``) or objects (``-c``, one source)."""
    mode = [] if link else ["-c"]
    libs = ["-lm"] if link else []
    return [CC, *STRICT, opt, *PRECISIONS[precision], *extra, f"-I{gen_c}", *mode, *srcs,
            *libs, "-o", out]


def shared_command(out, precision="double", srcs=None, gen_c=GEN_C):
    """The command of a shared object ``out`` built from ``srcs`` (default:
    every source of ``gen_c``) in one compile."""
    srcs = sources(gen_c) if srcs is None else srcs
    return compile_command(out, precision, srcs, extra=("-fPIC", "-shared"), gen_c=gen_c)


def shared_library(out_dir, precision="double", functions=None, gen_c=GEN_C,
                   extra_sources=()):
    """Compile ``generated/c`` (or the sources of ``functions``, names such
    as ``"bm_controller"``), with ``extra_sources`` (C files that include
    ``bias_momentum.h``, e.g. a rendered harness), into
    ``out_dir/libbm_<precision>.so``; returns its path.

    Raises
    ------
    ToolkitError
        Without a C compiler, or when the compile fails (one line: the
        compiler's first error).
    """
    if CC is None:
        raise ToolkitError("no C compiler (gcc or cc) on PATH")
    srcs = sources(gen_c) if functions is None else [Path(gen_c) / f"{f}.c" for f in functions]
    srcs = [*srcs, *extra_sources]
    out = Path(out_dir) / f"libbm_{precision}.so"
    cmd = shared_command(out, precision, srcs, gen_c)
    res = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if res.returncode != 0:
        lines = res.stderr.strip().splitlines() or [f"exit status {res.returncode}"]
        first = next((ln for ln in lines if "error" in ln), lines[0])
        raise ToolkitError(f"compiling {Path(gen_c).name} ({precision}) failed: {first}")
    return out
