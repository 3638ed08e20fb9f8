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

from derive.model import closed_loop, euler, kinematics, linearize, rigid_body as model, transfer
from derive.model.symbols import Q, QD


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


def run(stages=None):
    """Run the symbolic pipeline: model -> Euler -> linearization ->
    polynomials -> closed loops. Returns a :class:`Derivation`.

    Stages follow the paper: (1)-(2), (3)-(7), (8)-(13), (14)-(24), (25)-(41)."""
    st = stages or Stages(quiet=True)
    d = Derivation()
    with st("model"):
        d.inertia = model.inertia_matrix()
        d.momentum = model.angular_momentum(sp.symbols("omega_x omega_y omega_z", real=True),
                                            sp.Symbol("h", real=True), sp.Symbol("eta", real=True))
        d.rates_exact = kinematics.body_rate(Q, QD)
        d.rates_small = kinematics.body_rate_small_angle(Q, QD)
    with st("Euler equations"):
        d.residual = euler.euler_residual()
        d.dynamics = euler.dynamics()
    with st("linearization"):
        d.lin = linearize.linearize()
        d.paper_lin, _ = linearize.paper_equations(d.lin)
        d.state_space = d.lin.state_space()
    with st("polynomials"):
        d.P0, _ = transfer.polynomial_matrix(d.lin, eta_value=0)
        d.P, d.g = transfer.polynomial_matrix(d.lin, paper_form=False)
        d.tp = transfer.transfer_polynomials(d.lin)
        d.tp_phys = d.tp.physical()
    with st("closed loops"):
        d.cl_pd = closed_loop.charpoly_pd(d.tp_phys)
        d.cl_nut = closed_loop.charpoly_nutation(d.tp_phys)
        d.cl_pd_eta = closed_loop.charpoly_pd_general(d.P, d.g)
        d.cl_nut_eta = closed_loop.charpoly_nutation_general(d.P, d.g)
        d.cl_comb_eta = closed_loop.charpoly_combined_general(d.P, d.g)
    d.times = dict(st.times)
    return d
