"""The emit stage: the derivation's functions printed to C and CasADi, and
written to ``generated/`` through the templates (derive once, emit many)."""
from pathlib import Path

import sympy as sp

from derive.emit import controller, function_docs, functions, functions_full
from derive.model import validity
from derive.codegen import printers, render
from derive.model.symbols import P_NAMES, PF_NAMES, U_NAMES, X_NAMES, Z_NAMES

COMMAND = "make derive"

MATH = (("BM_SIN", "sin"), ("BM_COS", "cos"), ("BM_TAN", "tan"), ("BM_SQRT", "sqrt"),
        ("BM_FABS", "fabs"), ("BM_EXP", "exp"), ("BM_LOG", "log"), ("BM_POW", "pow"),
        ("BM_ATAN2", "atan2"))

#: Error codes of the C API: (name, value, meaning).
ERRORS = (
    ("BM_OK", 0, "success"),
    ("BM_ERR_NULL", -1, "a pointer argument is NULL"),
    ("BM_ERR_NONFINITE", -2, "an input is NaN or infinite"),
    ("BM_ERR_INERTIA", -3, "inertia not positive definite, or principal moments break "
                           "the triangle inequality"),
    ("BM_ERR_SINGULAR", -4, "Euler-angle kinematic singularity, |cos(phi)| < BM_COS_PHI_MIN"),
    ("BM_ERR_OVERFLOW", -5, "a result is not finite (overflow): inputs out of range"),
    ("BM_ERR_PARAM", -6, "an invalid controller parameter"),
    ("BM_ERR_RANGE", -7, "an input outside its documented range (the BM_*_MIN/MAX bounds)"),
)

SIZES = (("BM_NP", len(P_NAMES), "parameters p"), ("BM_NX", len(X_NAMES), "states x"),
         ("BM_NU", len(U_NAMES), "inputs u"), ("BM_NZ", len(Z_NAMES), "linear states z"),
         ("BM_NPF", len(PF_NAMES), "parameters pf of the general model"))


def _c_view(pc):
    """Add the layout-ready fields the C templates loop over."""
    codes = ["BM_ERR_NULL", "BM_ERR_NONFINITE"] + sorted({g[1] for g in pc.guards}) + [
        "BM_ERR_OVERFLOW"]
    return dict(
        name=pc.name, doc_lines=_wrap(pc.doc), params=pc.params, arg_docs=pc.arg_docs,
        ops=pc.ops, outputs=pc.outputs, output_names=[o for o, _ in pc.outputs],
        clear_params=[f"bm_real *{o}" for o, _ in pc.outputs],
        null_check=" || ".join(f"({n} == NULL)" for n in pc.arrays_in + [o for o, _ in pc.outputs]),
        array_checks=list(zip(pc.arrays_in, pc.array_sizes_in)),
        scalars_in=pc.scalars_in,
        unpack=pc.unpack, guards=pc.guards, temps=pc.temps, assigns=pc.assigns,
        guard_temps=pc.guard_temps,
        error_list=", ".join(codes))


def _constants():
    """``(name, C value, doc)`` of the header's named bounds: the Euler-angle
    singularity and the validity table's ranges (:mod:`derive.model.validity`)."""
    out = [(functions.COS_PHI_MIN_NAME, printers.print_c(sp.Float(functions.COS_PHI_MIN), {}),
            "smallest |cos(phi)| the Euler-angle rates accept")]
    out += [(c.name, printers.print_c(sp.Float(c.value, 17), {}), f"{c.doc} [{c.unit}]")
            for c in validity.CONSTANTS]
    return out


def _wrap(text, width=84):
    words, lines, cur = text.split(), [], ""
    for w in words:
        if cur and len(cur) + 1 + len(w) > width:
            lines.append(cur)
            cur = w
        else:
            cur = f"{cur} {w}" if cur else w
    return lines + [cur]


def emit(d, out_dir, extra_c=()):
    """Write the C library and the CasADi module for derivation ``d`` into
    ``out_dir`` (normally ``generated/``). Returns the list of paths written
    and the op counts ``{function: (c_ops, casadi_ops)}``.

    Emits (3)-(6), (8)-(10), (19), (22), (31), (41) and the flight law (25)-(27), (37)-(38)."""
    out = Path(out_dir)
    env = render.environment()
    specs = functions.model_functions(d) + functions_full.specs(d)
    common = dict(command=COMMAND, model_hash=d.model_hash())
    blocks = [printers.cse_block(s.all_exprs(), [g.condition for g in s.guards]) for s in specs]
    c_views = [_c_view(render.print_c_function(s, b)) for s, b in zip(specs, blocks)]
    cas = [render.print_casadi_function(s, b) for s, b in zip(specs, blocks)]
    written = []
    ctl = controller.render(env, common)
    header = env.get_template("c/bias_momentum.h.j2").render(
        title="attitude model of a pitch bias-momentum satellite", functions=c_views,
        math_float=[(m, f + "f") for m, f in MATH], math_double=list(MATH),
        sizes=SIZES, errors=ERRORS, extra_declarations=list(extra_c) + [ctl.header],
        constants=_constants(), **common)
    written.append(render.write(out / "c" / "bias_momentum.h", header))
    tpl = env.get_template("c/function.c.j2")
    for v in c_views:
        written.append(render.write(out / "c" / f"{v['name']}.c", tpl.render(fn=v, **common)))
    for name, text in ctl.sources:
        written.append(render.write(out / "c" / name, text))
    written.append(render.write(out / "c" / "README.md", env.get_template("c/README.md.j2").render(
        functions=c_views, errors=ERRORS, ctl=ctl.view,
        constants=[(c.name, f"{c.value:.10g}", c.unit, c.doc) for c in validity.CONSTANTS],
        rules=validity.table_rows(),
        sources=sorted([f"{v['name']}.c" for v in c_views] + [n for n, _ in ctl.sources]),
        **common)))
    py = env.get_template("casadi/casadi_model.py.j2").render(
        title="CasADi functions of the pitch bias-momentum satellite model.",
        functions=cas, p_names=repr(list(P_NAMES)), x_names=repr(list(X_NAMES)),
        u_names=repr(list(U_NAMES)), z_names=repr(list(Z_NAMES)),
        extra_sections=[ctl.casadi, functions_full.casadi_section(env)],
        extra_names=list(ctl.casadi_names) + ["PF_NAMES"],
        docs=function_docs.literal(specs), **common)
    written.append(render.write(out / "casadi_model.py", py))
    ops = {s.name: (v["ops"], c.ops) for s, v, c in zip(specs, c_views, cas)}
    return written, ops
