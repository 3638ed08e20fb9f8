"""Table I's nutation and orbit-rate roots of Gamma (22) and Delta (19), from
the generated transfer polynomials at the paper's values (JSON)."""
import json

import numpy as np

from derive.analysis.plant import config
from generated import casadi_model as m

sc = config.load()                                      # the paper's Table I spacecraft
p = [sc.Ix, sc.Iy, sc.Iz, sc.Ixz, sc.omega_0]
delta, _, _, gamma = (np.asarray(v).ravel() for v in m.transfer_polynomials(p, sc.h))
roots = {name: sorted({round(abs(r.imag), 15) for r in np.roots(c) if r.imag > 0}, reverse=True)
         for name, c in (("Gamma", gamma), ("Delta", delta))}
print(json.dumps(roots))
