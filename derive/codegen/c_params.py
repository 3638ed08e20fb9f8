"""The parameters header of one design (``analyze --emit-params``): the
``bm_ctrl_params`` initialiser as C99, rendered by
``templates/c/ctrl_params.h.j2``.

Every value is printed exactly, as the generated headers print their
constants (:meth:`derive.codegen.c_backend.CPrinter.literal`): the shortest
``repr`` that reads back as the double, and for ``-DBM_REAL_FLOAT`` that of
the value rounded to float (:func:`derive.codegen.trig._round`'s rule), so
each precision's build holds the nearest value of its type.
"""
import re
from dataclasses import dataclass
from typing import Tuple

import numpy as np

from derive.codegen import c_backend, render


@dataclass(frozen=True)
class ParamField:
    """One field of the initialiser: its name, the literal of each
    precision, the unit and where the value came from."""
    name: str
    double: str
    float: str
    unit: str
    source: str


@dataclass(frozen=True)
class ParamsView:
    """What the template writes: the file name, the include guard, the
    macro prefix, the model hash of the library, the provenance lines, the
    fields and whether the design needs the tilt step."""
    file: str
    guard: str
    prefix: str
    model_hash: str
    provenance: Tuple[str, ...]
    fields: Tuple[ParamField, ...]
    tilt: bool


def render_params(file_name, values, units, sources, provenance, model_hash, tilt,
                  config=None):
    """The text of the parameters header.

    Parameters
    ----------
    file_name : str
        The header's file name (its include guard follows from it).
    values : dict
        ``{field: value}`` in the order of ``bm_ctrl_params``'s fields.
    units, sources : dict
        ``{field: unit}`` and ``{field: where the value came from}``.
    provenance : sequence of str
        Lines of the header comment (the spacecraft, the design).
    model_hash : str
        The generated library's model hash the values are for.
    tilt : bool
        True when the design needs ``bm_ctrl_step_tilt``.
    """
    cfg = config or c_backend.CConfig()
    pr = cfg.printer()
    fields = tuple(ParamField(n, pr.literal(float(v)), pr.literal(float(np.float32(float(v)))),
                              units[n], sources[n]) for n, v in values.items())
    guard = re.sub(r"\W", "_", file_name).upper()
    guard = guard if re.match(r"[A-Z_]", guard) else "_" + guard
    view = ParamsView(file_name, guard, cfg.macro_prefix, model_hash, tuple(provenance),
                      fields, bool(tilt))
    env = render.environment()
    return env.get_template(f"{cfg.template_dir}/ctrl_params.h.j2").render(p=view, cfg=cfg)
