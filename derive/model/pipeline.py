"""The derivation, stage by stage, in the paper's order, with wall times.

``run()`` returns a :class:`Derivation` holding every expression the emitters
and the report need; ``python -m derive derive`` (``make derive``) runs it and
writes ``generated/``.
"""
import hashlib
import sys
import time
from dataclasses import dataclass, field
from typing import Dict

import sympy as sp

from derive.model import (closed_loop, disturbance, euler, kinematics, laws, linearize,
                          polynomials, rigid_body as model, tilt, transfer)
from derive.model import registry
from derive.model.registry import closed_loop as law_loops
from derive.model.symbols import PAPER_CASE, Q, QD


@dataclass
class Derivation:
    """All derived expressions (SymPy), keyed by what the paper calls them.

    Fields hold (1)-(7), (8)-(10), (14)-(24), (31), (41)."""
    inertia: sp.Matrix = None
    momentum: sp.Matrix = None
    residual: sp.Matrix = None          # (4)-(6), = 0
    rates_exact: sp.Matrix = None       # w(q, q') exact
    rates_small: sp.Matrix = None       # (7)
    dynamics: sp.Matrix = None          # x' = f(x, u)
    lin: linearize.LinearModel = None   # (8)-(10)
    paper_lin: sp.Matrix = None         # (8)-(10) in p1..p4
    P0: sp.Matrix = None                # (14)-(16)
    P: sp.Matrix = None                 # Laplace form at any eta
    g: sp.Matrix = None
    tp: transfer.TransferPolynomials = None       # in p1..p4
    tp_phys: transfer.TransferPolynomials = None  # in physical parameters
    state_space: tuple = None           # A, B, c
    cl_pd: sp.Expr = None               # (31)
    cl_nut: sp.Expr = None              # (41)
    cl_pd_eta: sp.Expr = None
    cl_nut_eta: sp.Expr = None
    cl_comb_eta: sp.Expr = None
    cl_coeffs: dict = None              # registered law -> coefficients (descending s) on lin
    # the general model: full inertia tensor, gravity gradient;
    # every field above is its special case Ixy = Iyz = gg = 0 (PAPER_CASE)
    inertia_full: sp.Matrix = None
    residual_full: sp.Matrix = None     # general (4)-(6), = 0
    residual_full_raw: sp.Matrix = None  # the same, unexpanded: (3) in w, w'
    dynamics_full: sp.Matrix = None
    lin_full: linearize.LinearModel = None
    state_space_full: tuple = None
    P_full: sp.Matrix = None
    g_full: sp.Matrix = None
    cl_comb_full: list = None           # coefficients, descending s, unexpanded
    # closed-loop responses to the external torques (beyond the paper)
    dist: dict = None                   # law name -> DisturbancePolynomials (paper's)
    dist_full: disturbance.DisturbancePolynomials = None   # combined law, unexpanded
    # the wheel-tilt loop (beyond the paper): the tilt deviation as a state,
    # derived in general; the paper's fields by PAPER_CASE
    state_space_tilt_full: tuple = None  # A_t (7x7), B_t (7x5), c_t (7)
    state_space_tilt: tuple = None
    cl_tilt_full: list = None           # 10 coefficients, descending s, unexpanded
    cl_tilt: list = None                # the paper's (on lin), unexpanded
    times: Dict[str, float] = field(default_factory=dict)

    def model_hash(self):
        """SHA-256 (first 16 hex digits) of the nonlinear model's expressions:
        stamps every generated file, so a changed model shows in the diff."""
        text = sp.srepr(self.dynamics)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


class Stages:
    """Prints each stage with its wall time (to stderr by default)."""

    def __init__(self, stream=None, quiet=False):
        self.stream = stream or sys.stderr
        self.quiet = quiet
        self.times = {}

    def __call__(self, name):
        stages = self

        class _Stage:
            def __enter__(self):
                self.t = time.perf_counter()
                if not stages.quiet:
                    print(f"  {name:<18}", end="", file=stages.stream, flush=True)

            def __exit__(self, *exc):
                dt = time.perf_counter() - self.t
                stages.times[name] = dt
                if not stages.quiet and exc[0] is None:
                    print(f"{dt:7.2f} s", file=stages.stream, flush=True)
                return False
        return _Stage()


def paper_case(expr):
    """``expr`` (an expression or matrix of the general model) at
    ``Ixy = Iyz = gg = 0``: the paper's model."""
    return expr.xreplace(PAPER_CASE)


def _euler_stage(d):
    """(3)-(6) derived once, in general; the paper's by substitution."""
    raw = euler.euler_residual(expand=False, general=True)
    d.residual_full_raw = raw
    d.residual_full = raw.applyfunc(polynomials.expand)
    d.residual = paper_case(d.residual_full).applyfunc(sp.expand)
    d.dynamics_full = euler.dynamics(residual=raw)
    d.dynamics = euler.dynamics(residual=paper_case(raw))


def _linear_stage(d):
    """(8)-(10) linearized once, in general; the paper's by substitution."""
    d.lin_full = linearize.linearize(
        linearize.implicit_equations(general=True, expand=False, residual=d.residual_full_raw),
        general=True)
    d.lin = d.lin_full.special_case(PAPER_CASE)
    d.paper_lin, _ = linearize.paper_equations(d.lin)
    d.state_space = d.lin.state_space()
    d.state_space_full = d.lin_full.state_space_adjugate()


def _disturbance_stage(d):
    """The closed-loop torque responses (beyond the paper): the combined
    law's in general (``P_full``, unexpanded coefficients), and the paper's
    laws (31), (41) and the combined one on the paper's ``P, g`` (themselves
    the general ones at ``PAPER_CASE``; cheaper than expanding the general
    numerators at ``PAPER_CASE``), denominators expanded."""
    d.dist_full = disturbance.disturbance_polynomials(d.P_full, d.g_full, d.lin_full.G)
    d.dist = {name: disturbance.disturbance_polynomials(d.P, d.g, d.lin.G, name).expanded_den()
              for name in laws.LAWS}
def _tilt_stage(d):
    """The wheel-tilt loop (beyond the paper): the tilt-state model and the
    characteristic polynomial of the combined law plus the tilt loop, derived
    once for the general model; the paper's by substitution."""
    d.state_space_tilt_full = tilt.tilt_state_space(d.state_space_full)
    d.state_space_tilt = tilt.tilt_state_space(d.state_space)   # of PAPER_CASE's (8)-(10)
    d.cl_tilt_full = law_loops.charpoly_coefficients(registry.get("tilt"), d.lin_full)
    d.cl_tilt = d.cl_coeffs["tilt"]


def run(stages=None):
    """Run the symbolic pipeline: model -> Euler -> linearization ->
    polynomials -> closed loops -> disturbance responses. Returns a :class:`Derivation`.

    Stages follow the paper: (1)-(2), (3)-(7), (8)-(13), (14)-(24), (25)-(41).
    Euler's equation and the linearization are derived once for the general
    model (full inertia tensor, gravity gradient); the paper's expressions are
    its special case ``Ixy = Iyz = gg = 0``."""
    st = stages or Stages(quiet=True)
    d = Derivation()
    with st("model"):
        d.inertia = model.inertia_matrix()
        d.inertia_full = model.inertia_full()
        d.momentum = model.angular_momentum(sp.symbols("omega_x omega_y omega_z", real=True),
                                            sp.Symbol("h", real=True), sp.Symbol("eta", real=True))
        d.rates_exact = kinematics.body_rate(Q, QD)
        d.rates_small = kinematics.body_rate_small_angle(Q, QD)
    with st("Euler equations"):
        _euler_stage(d)
    with st("linearization"):
        _linear_stage(d)
    with st("polynomials"):
        d.P_full, d.g_full = transfer.polynomial_matrix(d.lin_full, paper_form=False)
        d.P0, _ = transfer.polynomial_matrix(d.lin, eta_value=0)
        d.P, d.g = paper_case(d.P_full), paper_case(d.g_full)
        d.tp = transfer.transfer_polynomials(d.lin)
        d.tp_phys = d.tp.physical()
    with st("closed loops"):
        d.cl_pd = closed_loop.charpoly_pd(d.tp_phys)
        d.cl_nut = closed_loop.charpoly_nutation(d.tp_phys)
        # every law closed around the linear model by one bordered determinant
        # (its coefficients unexpanded), the paper's model and the general one
        d.cl_coeffs = {n: law_loops.charpoly_coefficients(registry.get(n), d.lin)
                       for n in registry.names()}
        d.cl_pd_eta, d.cl_nut_eta, d.cl_comb_eta = (
            closed_loop.as_polynomial(d.cl_coeffs[n]) for n in laws.LAWS)
        d.cl_comb_full = law_loops.charpoly_coefficients(registry.get("combined"), d.lin_full)
        _tilt_stage(d)
    with st("disturbances"):
        _disturbance_stage(d)
    d.times = dict(st.times)
    return d
