"""The emit stage: the derivation's functions printed to C and CasADi, and
written to ``generated/`` through the templates (derive once, emit many).

The model functions ((3)-(6), (8)-(10), (19), (22), (31), (41)) are
:class:`~derive.codegen.spec.FunctionSpec` objects
(:func:`derive.emit.functions.model_functions`), the flight law ((25)-(27),
(32), (37)-(38)) a :class:`~derive.codegen.spec.StatefulSpec`
(:func:`derive.emit.controller.stateful_spec`); the backends
(:mod:`derive.codegen.c_backend`, :mod:`derive.codegen.casadi_backend`) turn
them into views, the templates into files.
"""
from pathlib import Path

import sympy as sp

from derive.emit import laws as law_functions
from derive.emit import (controller, function_docs, functions, functions_full, functions_tilt,
                         misra)
from derive.model import registry, validity
from derive.codegen import c_backend, casadi_backend, cse, render
from derive.model.symbols import P_NAMES, PF_NAMES, U_NAMES, X_NAMES, Z_NAMES, ZT_NAMES

COMMAND = "make derive"

#: The C backend's and the CasADi backend's configuration (prefix ``bm_``,
#: ``bm_real``, the error codes of :class:`derive.errors.ErrorCode`, ...),
#: owned by the backends.
C_CONFIG = c_backend.C_CONFIG
CASADI_CONFIG = casadi_backend.CASADI_CONFIG

SIZES = (("BM_NP", len(P_NAMES), "parameters p"), ("BM_NX", len(X_NAMES), "states x"),
         ("BM_NU", len(U_NAMES), "inputs u"), ("BM_NZ", len(Z_NAMES), "linear states z"),
         ("BM_NPF", len(PF_NAMES), "parameters pf of the general model"),
         (functions_tilt.NZT_MACRO, len(ZT_NAMES), "linear states z_t of the wheel-tilt loop"))


def _constants(config=C_CONFIG):
    """``(name, C value, doc)`` of the header's named bounds: the Euler-angle
    singularity and the validity table's ranges (:mod:`derive.model.validity`)."""
    pr = config.printer()
    return [(c.name, pr.expr(sp.Float(c.value, 17)), f"{c.doc} [{c.unit}]")
            for c in validity.CONSTANTS]


def _write_c(env, out, c_views, ctl, common, extra_c=(), config=C_CONFIG, lengths=()):
    """The header, one source per model function, the controller's source and
    the library's README under ``out/c``; returns the paths written.
    ``lengths``: the named output lengths (:func:`derive.emit.functions.named_lengths`)."""
    d = config.template_dir
    extra = list(extra_c) + [ctl.header]
    public = ([v.name for v in c_views] + [v.variant.name for v in c_views if v.variant]
              + config.public_functions("\n".join(extra)))
    header = env.get_template(f"{d}/bias_momentum.h.j2").render(
        title="attitude model of a pitch bias-momentum satellite", functions=c_views,
        sizes=SIZES + tuple(t for t in lengths if t[0] not in {n for n, _, _ in SIZES}),
        extra_declarations=extra, public_functions=public,
        constants=_constants(config), cfg=config, **common)
    written = [render.write(out / "c" / config.header, header)]
    tpl = env.get_template(f"{d}/function.c.j2")
    for v in c_views:
        written.append(render.write(out / "c" / f"{v.name}.c",
                                    tpl.render(fn=v, cfg=config, **common)))
    for name, text in ctl.sources:
        written.append(render.write(out / "c" / name, text))
    written.append(render.write(out / "c" / "README.md", env.get_template(
        f"{d}/README.md.j2").render(
        functions=c_views, errors=config.errors(), ctl=ctl.view, cfg=config,
        prewarp_max=f"{controller.PREWARP_MAX:g}",
        prewarp_min=f"{validity.constant('BM_CTRL_PREWARP_MIN').value:g}",
        misra=misra.DEVIATIONS,
        constants=[(c.name, f"{c.value:.10g}", c.unit, c.doc) for c in validity.CONSTANTS],
        rules=validity.table_rows(),
        sources=sorted([f"{v.name}.c" for v in c_views] + [n for n, _ in ctl.sources]),
        **common)))
    return written


def emit(d, out_dir, extra_c=(), laws=None):
    """Write the C library and the CasADi module for derivation ``d`` into
    ``out_dir`` (normally ``generated/``). Returns the list of paths written
    and the op counts ``{function: (c_ops, casadi_ops)}``. ``laws``
    (:class:`derive.model.registry.Law` descriptors; default: the registered
    laws that are :attr:`~derive.model.registry.Law.generic`) adds each law's
    functions (:mod:`derive.emit.laws`).

    Emits (3)-(6), (8)-(10), (19), (22), (31), (41) and the flight law (25)-(27), (37)-(38)."""
    out = Path(out_dir)
    env = render.environment()
    laws = registry.generic() if laws is None else tuple(laws)
    specs, lengths = functions.named_lengths(functions.model_functions(d)
                                             + functions_full.specs(d)
                                             + functions_tilt.specs(d)
                                             + [f for law in laws
                                                for f in law_functions.specs(law, d.lin_full)])
    common = dict(command=COMMAND, model_hash=d.model_hash())
    blocks = [cse.spec_block(s) for s in specs]
    c_views = [c_backend.function_view(s, b, C_CONFIG) for s, b in zip(specs, blocks)]
    cas = [casadi_backend.function_view(s, b, CASADI_CONFIG) for s, b in zip(specs, blocks)]
    ctl = controller.render(env, common, C_CONFIG, CASADI_CONFIG)
    written = _write_c(env, out, c_views, ctl, common, extra_c, lengths=lengths)
    py = env.get_template(f"{CASADI_CONFIG.template_dir}/casadi_model.py.j2").render(
        title="CasADi functions of the pitch bias-momentum satellite model.",
        functions=cas, p_names=P_NAMES, x_names=X_NAMES, u_names=U_NAMES, z_names=Z_NAMES,
        extra_sections=[ctl.casadi, functions_full.casadi_section(env)],
        extra_names=list(ctl.casadi_names) + ["PF_NAMES"],
        docs=function_docs.literal(specs), cfg=CASADI_CONFIG, **common)
    written.append(render.write(out / "casadi_model.py", py))
    ops = {s.name: (v.ops, c.ops) for s, v, c in zip(specs, c_views, cas)}
    return written, ops
