"""The build options that must not break the library's fault handling:
-ffast-math refused, precisions that cannot be mixed at link time, and no
libm call on an angle outside the validity table (beyond the paper)."""
import ctypes
import math

import pytest

from derive.emit.files import C_CONFIG
from derive.model import validity
from derive.target import cases
from support import cbuild
from derive.flight.clib import CLib

EXAMPLES = [cbuild.EXAMPLES / "flight_loop.c", cbuild.EXAMPLES / "spacecraft_sim.c"]


@pytest.mark.parametrize("flag", ["-ffast-math", "-ffinite-math-only"])
def test_fast_math_build_is_refused(tmp_path, flag):
    """With -ffast-math the compiler may delete every isfinite test: the header
    stops such a build with an error that names the option; without the
    option the same source compiles."""
    src = cbuild.GEN_C / "bm_dynamics.c"
    cmd = cbuild.compile_command(tmp_path / "a.o", "float", [src], extra=[flag], link=False)
    res = cbuild.subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    assert res.returncode != 0
    assert "#error" in res.stderr and flag in res.stderr
    cbuild.run(cbuild.compile_command(tmp_path / "b.o", "float", [src], link=False))


@pytest.mark.slow
def test_mixed_precision_does_not_link(tmp_path):
    """A float program against a double library fails to link, naming a
    float symbol; the same program against the float library links."""
    lib = {}
    for prec in cbuild.PRECISIONS:
        objs = []
        for src in cbuild.sources():
            obj = tmp_path / f"{src.stem}_{prec}.o"
            objs.append(cbuild.compile_command(obj, prec, [src], opt="-O0", link=False))
        cbuild.run_all(objs)
        lib[prec] = [c[-1] for c in objs]
    cbuild.run_all([cbuild.compile_command(tmp_path / f"{s.stem}.o", "float", [s], opt="-O0",
                                           link=False) for s in EXAMPLES])
    mains = [tmp_path / f"{s.stem}.o" for s in EXAMPLES]
    mixed = cbuild.subprocess.run([cbuild.CC, *map(str, mains), *map(str, lib["double"]),
                                   "-lm", "-o", str(tmp_path / "mixed")],
                                  capture_output=True, text=True)
    assert mixed.returncode != 0
    assert C_CONFIG.link_name("bm_dynamics", "float") in mixed.stderr or \
        C_CONFIG.link_name("bm_ctrl_init", "float") in mixed.stderr
    cbuild.run([cbuild.CC, *mains, *lib["float"], "-lm", "-o", tmp_path / "same"])


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """The double library built with libm's sine and cosine
    (``-DBM_TRIG_LIBM``; the default build calls none, tests/test_trig.py),
    sin, cos and tan wrapped by a recorder of the largest |argument| (-O0,
    no builtins: every call goes to libm)."""
    out = tmp_path_factory.mktemp("libm_order") / "librec.so"
    wrap = "-Wl,--wrap=sin,--wrap=cos,--wrap=tan"
    cbuild.run(cbuild.compile_command(
        out, "double", [*cbuild.sources(), cbuild.TESTS / "libm_recorder.c"], opt="-O0",
        extra=["-fPIC", "-shared", "-fno-builtin", "-DBM_TRIG_LIBM", wrap]))
    lib = CLib(out, "double")
    lib.lib._cdll.recorder_max_arg.restype = ctypes.c_double
    return lib


def _call(lib, fn, values):
    """Call the C function ``fn`` (a :class:`derive.target.cases.Function`)
    with ``values`` (one list per input); returns the code."""
    args, keep = [], []
    for a, v in zip(fn.inputs, values):
        if a.array:
            arr, ptr = lib.arr(v)
            keep.append(arr)
            args.append(ptr)
        else:
            args.append(lib.real(v[0]))
    for o in fn.outputs:
        arr, ptr = lib.arr(None, o.n)
        keep.append(arr)
        args.append(ptr)
    return getattr(lib.lib, fn.name)(*args)


@pytest.mark.slow
def test_no_libm_call_outside_the_angle_bounds(recorded):
    """Every function, every angle input set to 1e20 (finite, out of the
    table): the call is rejected with BM_ERR_RANGE and no sin, cos or tan
    ever sees an argument beyond the table's largest angle; on the typical
    inputs the recorder does see the calls (it works)."""
    from generated import casadi_model as cm
    header = cbuild.header_text()
    fns = cases.functions(cm.DOCS, set(C_CONFIG.public_functions(header)))
    rec = recorded.lib._cdll
    largest = max(c.value for c in validity.CONSTANTS if c.unit == "rad")
    seen_any = 0.0
    for fn in fns:
        typical = [list(a.values[0]) for a in fn.inputs]
        rec.recorder_reset()
        assert _call(recorded, fn, typical) == cbuild.BM_OK, fn.name
        seen_any = max(seen_any, rec.recorder_max_arg())
        for i, a in enumerate(fn.inputs):
            for j, (elem, _) in enumerate(cm.DOCS[fn.name[3:]]["inputs"][i]["elements"]):
                if cases.angle_bound(elem) is None:
                    continue
                bad = [list(v) for v in typical]
                bad[i][j] = 1e20
                rec.recorder_reset()
                assert _call(recorded, fn, bad) == cbuild.BM_ERR_RANGE, (fn.name, elem)
                assert rec.recorder_max_arg() <= largest * (1 + 1e-12), (fn.name, elem)
    assert 0.0 < seen_any <= largest and math.isfinite(seen_any)
