"""The codegen backends on their own: a tiny spacecraft-free FunctionSpec
printed by the C and the CasADi backend, compiled and evaluated, against
an independent evaluation with :mod:`math`; the configuration dataclass
changes the prefix and the real type; the error-code Enum is the header's;
the saturation is an expression; no C or CasADi syntax outside the backends."""
import ast
import ctypes
import math
import re
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from support import cbuild
from derive.codegen import c_backend, casadi_backend, cse, render
from derive.codegen.spec import MATH_FUNCTIONS, Arg, Clip, FunctionSpec, Guard, Out
from derive.errors import ErrorCode
from derive.emit import controller

ROOT = Path(__file__).resolve().parents[1]
v0, v1, a = sp.symbols("v0 v1 a", real=True)

#: The values of the C API's error codes, as documented (the independent truth).
DOCUMENTED_CODES = {"BM_OK": 0, "BM_ERR_NULL": -1, "BM_ERR_NONFINITE": -2,
                    "BM_ERR_INERTIA": -3, "BM_ERR_SINGULAR": -4, "BM_ERR_OVERFLOW": -5,
                    "BM_ERR_PARAM": -6, "BM_ERR_RANGE": -7}


def tiny_spec():
    """``tiny(v[2], a) -> out[3]``: every printer path (a math call, a
    rational, an integer power, a square root, an inverse, atan2), guarded by
    ``a > 0``."""
    exprs = (sp.sin(v0) * a + v1**2 / 3,
             sp.sqrt(v0**2 + 1) / a + sp.Abs(v1) * sp.cos(v0),
             sp.atan2(v1, a) + sp.exp(-v0) * sp.log(a + 2) + sp.tan(v0 / 4))
    return FunctionSpec(
        "tiny", "A spacecraft-free test function [-].",
        (Arg("v", (v0, v1), "a vector [-]"), Arg("a", (a,), "a positive scalar [-]",
                                                    scalar=True)),
        (Out("out", (3, 1), exprs, "three values [-]"),),
        (Guard(sp.StrictGreaterThan(a, 0), ErrorCode.BM_ERR_RANGE, "a > 0"),))


def truth(v, av):
    """The tiny function in plain :mod:`math` (written independently)."""
    x, y = v
    return [math.sin(x) * av + y * y / 3,
            math.sqrt(x * x + 1) / av + abs(y) * math.cos(x),
            math.atan2(y, av) + math.exp(-x) * math.log(av + 2) + math.tan(x / 4)]


def render_c(folder, config):
    """Header and source of the tiny function under ``folder``."""
    spec = tiny_spec()
    view = c_backend.function_view(spec, cse.spec_block(spec), config)
    env = render.environment()
    common = dict(command="test", model_hash="0")
    header = env.get_template("c/bias_momentum.h.j2").render(
        title="test", functions=[view], sizes=[], constants=[], extra_declarations=[],
        public_functions=[view.name], cfg=config, **common)
    render.write(Path(folder) / config.header, header)
    src = render.write(Path(folder) / f"{view.name}.c", env.get_template(
        "c/function.c.j2").render(fn=view, cfg=config, **common))
    return src, header


def load_c(folder, config, precision):
    src, _ = render_c(folder, config)
    extra = [f"-I{folder}"] + ([f"-D{config.macro_prefix}REAL_FLOAT"]
                               if precision == "float" else [])
    out = Path(folder) / f"lib_{precision}.so"
    cbuild.run(cbuild.compile_command(out, "double", [str(src)],
                                      extra=["-fPIC", "-shared", *extra]))
    lib = ctypes.CDLL(str(out))
    real = ctypes.c_float if precision == "float" else ctypes.c_double
    fn = getattr(lib, config.link_name(config.prefix + "tiny", precision))
    fn.restype = ctypes.c_int

    def call(v, av):
        vin = (real * 2)(*v)
        out = (real * 3)()
        rc = fn(vin, real(av), out)
        return rc, [float(o) for o in out]
    return call


def _io(name, rows, elements):
    return {"name": name, "shape": (rows, 1), "doc": "[-]",
            "elements": tuple((e, "-") for e in elements)}


TINY_DOCS = {"tiny": {"description": " ".join(["a long description, wrapped"] * 12),
                      "inputs": (_io("v", 2, ("v0", "v1")), _io("a", 1, ("a",))),
                      "outputs": (_io("out", 3, ("o0", "o1", "o2")),)}}


def load_casadi(cfg=casadi_backend.CasadiConfig()):
    spec = tiny_spec()
    view = casadi_backend.function_view(spec, cse.spec_block(spec), cfg)
    text = render.environment().get_template("casadi/casadi_model.py.j2").render(
        title="test", functions=[view], p_names=(), x_names=(), u_names=(), z_names=(),
        extra_sections=[], extra_names=[], docs=repr(TINY_DOCS), cfg=cfg, command="test",
        model_hash="0")
    namespace = {}
    exec(compile(text, "tiny_casadi.py", "exec"), namespace)
    assert f"import casadi as {cfg.module}\n" in text and f"{cfg.module}.SX.sym(" in text
    return namespace["tiny"]


POINTS = [((0.3, -1.2), 0.7), ((-2.0, 0.5), 3.0), ((1.0, 0.0), 1e-3)]


def test_both_backends_evaluate_the_spec(tmp_path):
    c_tiny = load_c(tmp_path, c_backend.CConfig(), "double")
    cas_tiny = load_casadi()
    for v, av in POINTS:
        rc, c_out = c_tiny(v, av)
        cas_out = np.asarray(cas_tiny(v, av)).ravel()
        assert rc == 0
        np.testing.assert_allclose(c_out, truth(v, av), rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(cas_out, truth(v, av), rtol=1e-13, atol=1e-15)


def test_casadi_config_names_the_module():
    cfg = casadi_backend.CasadiConfig(module="cas", line_width=60)
    tiny = load_casadi(cfg)
    v, av = POINTS[1]
    np.testing.assert_allclose(np.asarray(tiny(v, av)).ravel(), truth(v, av), rtol=1e-13)
    assert max(len(line) for line in tiny.__doc__.splitlines()) <= 60


def test_c_guard_returns_the_enum_code_and_zeros(tmp_path):
    c_tiny = load_c(tmp_path, c_backend.CConfig(), "double")
    rc, out = c_tiny((0.3, 0.1), -1.0)
    assert rc == DOCUMENTED_CODES["BM_ERR_RANGE"] == ErrorCode.BM_ERR_RANGE
    assert out == [0.0, 0.0, 0.0]
    rc, out = c_tiny((math.nan, 0.1), 1.0)
    assert rc == DOCUMENTED_CODES["BM_ERR_NONFINITE"] and out == [0.0, 0.0, 0.0]


def test_config_changes_prefix_and_real_type(tmp_path):
    cfg = c_backend.CConfig(prefix="xx_", real="xx_real", header="xx_model.h")
    src, header = render_c(tmp_path / "src", cfg)
    assert "typedef double xx_real;" in header and "typedef float xx_real;" in header
    assert "#define XX_R(lit) (lit)" in header and "#ifndef XX_MODEL_H" in header
    assert "int xx_tiny(const xx_real v[2], xx_real a, xx_real out[3]);" in header
    text = src.read_text()
    assert '#include "xx_model.h"' in text and "XX_SIN(" in text
    assert "bm_" not in text.replace("BM_ERR", "").replace("BM_OK", "")
    for precision, tol in (("double", 1e-13), ("float", 1e-5)):
        call = load_c(tmp_path / precision, cfg, precision)
        rc, out = call(*POINTS[0])
        assert rc == 0
        np.testing.assert_allclose(out, truth(*POINTS[0]), rtol=tol)


def test_float_build_calls_float_math(tmp_path):
    _, header = render_c(tmp_path, c_backend.CConfig())
    float_part = header.split("#ifdef BM_REAL_FLOAT")[1].split("#else")[0]
    for _, fn in MATH_FUNCTIONS:
        assert f"#define BM_{fn.upper()} {fn}f\n" in float_part


def test_math_map_is_the_one_table():
    """The C macros, the header and the CasADi calls all come from
    MATH_FUNCTIONS: a changed table changes every one of them."""
    x = sp.Symbol("x")
    table = MATH_FUNCTIONS + (("asin", "asin"),)
    c_cfg = c_backend.CConfig(math=table)
    cas_cfg = casadi_backend.CasadiConfig(math=table)
    assert c_cfg.printer().expr(sp.asin(x)) == "BM_ASIN(x)"
    assert c_cfg.printer().expr(sp.Abs(x)) == "BM_FABS(x)"
    assert cas_cfg.printer().expr(sp.asin(x)) == "ca.asin(x)"
    assert cas_cfg.printer().expr(sp.Abs(x)) == "ca.fabs(x)"
    assert ("BM_ASIN", "asinf") in c_cfg.math_macros("float")
    with pytest.raises(NotImplementedError):
        casadi_backend.CasadiConfig().printer().expr(sp.asin(x))


def test_enum_matches_the_header():
    text = (ROOT / "generated" / "c" / "bias_momentum.h").read_text()
    header = {m.group(1): int(m.group(2))
              for m in re.finditer(r"#define (BM_(?:OK|ERR_\w+)) \((-?\d+)\)", text)}
    assert header == {e.name: e.value for e in ErrorCode} == DOCUMENTED_CODES
    for e in ErrorCode:
        assert f"#define {e.name} ({e.value}) /* {e.meaning} */" in text


def test_saturation_is_an_expression():
    """The step's clip comes from the spec's Clip: another limit changes the
    C and the CasADi step alike."""
    spec = controller.stateful_spec()
    y, m = controller.HDOT_LIN, controller.hdot_max
    wide = spec.__class__(**{**spec.__dict__, "saturation": Clip(y, -2 * m, m)})
    views = controller.views(wide)
    assert views["c"].clip.lower == "-BM_R(2.0)*prm->hdot_max"
    assert views["c"].clip.upper == "prm->hdot_max"
    assert views["casadi"].saturation == "ca.fmin(ca.fmax(hdot_lin, -2*hdot_max), hdot_max)"
    assert Clip(sp.Float(5.0), -1, 1) == 1 and Clip(sp.Float(-5.0), -1, 1) == -1
    with pytest.raises(ValueError):
        c_backend.clip_view(y, sp.Min(y, m), {}, c_backend.CPrinter())


#: C and CasADi syntax that only the backends (derive/codegen/) and the
#: templates may write, as text in a Python string (a docstring's prose
#: arrow ``a -> b`` is not member access; using CasADi, as the analysis
#: does, is not writing it).
SYNTAX = [r"\w->[\w{]", r"(?<![.\w])isfinite\(", r"== NULL", r"\bbm_real\b", r"\bBM_R\(",
          r"^BM_(?:OK|ERR_\w+)$", r"\bca\.\w+\(", r"\w\[\w*\]\s*=",
          r"\bconst \w+ \w+ ="]


def _docstrings(tree):
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                out.add(id(body[0].value))
    return out


def _text(node):
    """A string constant, or an f-string with ``{}`` for each field."""
    if isinstance(node, ast.JoinedStr):
        return "".join(v.value if isinstance(v, ast.Constant) else "{}" for v in node.values)
    return node.value


def _strings(path):
    """(line, text) of every string of a module (f-strings as one text with
    ``{}`` fields), docstrings left out."""
    tree = ast.parse(path.read_text())
    skip = _docstrings(tree)
    parts = {id(v) for n in ast.walk(tree) if isinstance(n, ast.JoinedStr) for v in n.values}
    return [(n.lineno, _text(n)) for n in ast.walk(tree)
            if (isinstance(n, ast.JoinedStr) or (isinstance(n, ast.Constant)
                                                 and isinstance(n.value, str)))
            and id(n) not in skip and id(n) not in parts]


def scan(root):
    """``path:line: text`` of every string under ``root/derive`` outside
    ``derive/codegen/`` that writes C or CasADi syntax."""
    bad = []
    for path in sorted((root / "derive").rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        if rel.startswith("derive/codegen/"):
            continue
        bad += [f"{rel}:{n}: {s!r}" for n, s in _strings(path)
                if any(re.search(p, s) for p in SYNTAX)]
    return bad


@pytest.mark.slow
def test_no_c_or_casadi_syntax_outside_the_backends():
    bad = scan(ROOT)
    assert not bad, "C or CasADi syntax outside derive/codegen/:\n" + "\n".join(bad)
