"""The report's section "Disturbance responses" (beyond the paper): the
closed-loop transfer functions from the external torques ``Tx, Ty, Tz`` to
``psi, phi, theta`` of (31), (41) and the combined law
(:mod:`derive.model.disturbance`), their structure, the exact DC gains, and
their values at Table I with the paper's gains (k = +1, the damping sign,
and k = -1, as the paper runs it) and the configured design of the bundled
``paper.toml``: at DC, at the orbit rate (where a torque fixed in inertial
space acts) and at the nutation frequency. Every number is computed here,
from the symbolic polynomials in exact arithmetic."""
from typing import NamedTuple

import sympy as sp

from derive.model import closed_loop, disturbance, numeric, paper
from derive.model.symbols import eta, h, k, knut, s, w0

class DesignCase(NamedTuple):
    """One design of the section's tables: a label, its law
    (:data:`derive.model.laws.LAWS`) and its gains (``numeric.SYMBOLS`` names)."""
    label: str
    law: str
    gains: dict


def _cases():
    """The designs: the paper's PD gains with the roll weight k = +1 and
    k = -1 ((31)), the paper's network alone ((41), k = 0) and the paper's
    combined design (its k, as ``paper.toml`` configures it)."""
    net = dict(paper.PAPER_NETWORK)
    pd = dict(paper.PAPER_GAINS)
    kn = float(net["knut"])
    return [DesignCase("(31), k = +1", "pd", {**pd, "k": 1}),
            DesignCase("(31), k = -1", "pd", {**pd, "k": -1}),
            DesignCase(f"(41), K_nut = {kn:g}", "nutation", {**pd, **net}),
            DesignCase(f"combined, k = {float(paper.PAPER_K):g}, K_nut = {kn:g} (paper.toml)",
                       "combined", {**pd, "k": paper.PAPER_K, **net})]


def _degree(coeffs):
    """Degree in s of an ascending coefficient list (exact zero test, from
    the top coefficient down); ``None`` for the zero polynomial."""
    for n in range(len(coeffs) - 1, -1, -1):
        if sp.expand(coeffs[n]) != 0:
            return n
    return None


def _structure(d):
    """Per law: the denominator's degree and the 3 x 3 numerator degrees
    (``-`` for a numerator that vanishes identically)."""
    rows = []
    for name, label in (("pd", "(31)"), ("nutation", "(41)"), ("combined", "combined")):
        dp = d.dist[name]
        degs = [[_degree(dp.num[i][j]) for j in range(3)] for i in range(3)]
        cells = [", ".join("-" if g is None else str(g) for g in row) for row in degs]
        rows.append((label, _degree(dp.den), cells))
    return rows


def _dc(d):
    """The exact DC gains: the combined law's for any eta (trigonometric
    identities applied), at eta = 0, and whether (31) and (41) have the
    combined law's at K_nut = 0 and at k = 0."""
    pyth = {sp.sin(eta)**2: 1 - sp.cos(eta)**2}
    G = disturbance.dc_gains(d.dist["combined"])
    same = {}
    for name, sub in (("pd", {knut: 0}), ("nutation", {k: 0})):
        o = d.dist[name]
        c = d.dist["combined"]
        same[name] = all(sp.expand(o.num[i][j][0] * c.den[0].xreplace(sub)
                                   - c.num[i][j][0].xreplace(sub) * o.den[0]) == 0
                         for i in range(3) for j in range(3))
    G = G.applyfunc(lambda e: sp.factor(sp.expand(e.subs(pyth))))
    G0 = G.subs(eta, 0).applyfunc(sp.factor)
    return G, G0, same


def _at(coeffs, z):
    """The polynomial of ascending exact ``coeffs`` at ``z`` (exact)."""
    return sp.expand(sum(c * z**n for n, c in enumerate(coeffs)))


def _gains(den, num, omega):
    """``|num_ij / den|`` at ``s = j omega`` (``omega = 0``: DC) from exact
    ascending coefficients, as floats; ``inf`` where the denominator vanishes."""
    z = sp.I * omega
    dv = _at(den, z)
    out = []
    for i in range(3):
        row = []
        for j in range(3):
            nv = _at(num[i][j], z)
            row.append(float("inf") if dv == 0 else abs(complex(nv) / complex(dv)))
        out.append(row)
    return out


def _orbit_pair(dp, vals):
    """The closed-loop root nearest ``j omega_0`` and its damping ratio."""
    cl = sum(c * s**n for n, c in enumerate(dp.den))
    roots = numeric.roots(cl.xreplace(vals), {})
    r = complex(closed_loop.orbit_root(roots, float(vals[w0])))
    return r, -r.real / abs(r)


def _case_rows(d, case, om_nut):
    vals = numeric.substitution({**paper.TABLE_I_PARAMETERS, "eta": 0, **case.gains})
    dp = d.dist[case.law].special_case(vals)       # exact numbers
    freqs = (0, vals[w0], numeric.rational(om_nut))
    tables = [_gains(dp.den, dp.num, f) for f in freqs]
    g = lambda v: "inf" if v == float("inf") else f"{v:.4g}"
    rows = []
    for i, a in enumerate(("psi", "phi", "theta")):
        rows.append([a] + [" / ".join(g(t[i][j]) for t in tables) for j in range(3)])
    root, zeta = _orbit_pair(dp, vals)
    peak = lambda t: max(t[i][j] for i in (0, 1) for j in range(3))    # roll and yaw
    ratio = peak(tables[1]) / peak(tables[0]) if peak(tables[0]) else float("inf")
    return dict(label=case.label, rows=rows, root=numeric.fmt_complex(root, 4),
                zeta=f"{zeta:.4g}", stable=root.real < 0, values=tables,
                resonance=g(ratio))


def section(d, env):
    """The rendered section (``templates/report/disturbance.md.j2``)."""
    vals = numeric.substitution(paper.TABLE_I_PARAMETERS)
    om_nut = closed_loop.nutation_frequency(numeric.roots(d.tp_phys.Gamma,
                                                          paper.TABLE_I_PARAMETERS))
    G, G0, same = _dc(d)
    cases = [_case_rows(d, c, om_nut) for c in _cases()]
    hw0 = float(1 / (vals[h] * vals[w0]))
    return env.get_template("report/disturbance.md.j2").render(
        structure=_structure(d), dc=sp.latex(G), dc0=sp.latex(G0), same=same,
        cases=cases, omega_0=f"{float(vals[w0]):.6g}", omega_nut=f"{om_nut:.6g}",
        inv_h_w0=f"{hw0:.4g}", yaw_dc=sp.latex(G0[0, 0]),
        yaw_dc_value=f"{float(G0[0, 0].xreplace(vals)):.4g}")
