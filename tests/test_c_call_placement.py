"""Where the C backend puts the math calls of a checked function (a matter
of speed, never of value): the ``sin`` and ``cos`` calls on inputs alone are
computed together, in the first guard stage that calls one of them, so that
no guard's branch splits them (each call clobbers every floating-point
register, so values the checks keep live are saved around each call); calls
that can raise for a finite argument stay where the guards put them.

A spacecraft-free FunctionSpec first, then the emitted ``bm_dynamics``.
"""
import re
from pathlib import Path

import sympy as sp

from derive.codegen import c_backend, cse
from derive.codegen.spec import Arg, FunctionSpec, Guard, Out
from derive.errors import ErrorCode

ROOT = Path(__file__).resolve().parents[1]
v0, v1, v2, a = sp.symbols("v0 v1 v2 a", real=True)


def spec_with_calls():
    """``f(v[3], a) -> out[2]``: a range guard on every input, a compound
    guard on ``cos(v0)`` (the divisor), ``sin``/``cos`` of ``v0`` and
    ``v1`` and an ``exp`` of ``v2`` in both outputs (so CSE names each)."""
    rng = [Guard(sp.LessThan(sp.Abs(s), 10), ErrorCode.BM_ERR_RANGE, f"|{s}| <= 10")
           for s in (v0, v1, v2, a)]
    singular = Guard(sp.GreaterThan(sp.Abs(sp.cos(v0)), sp.Rational(1, 1000000)),
                     ErrorCode.BM_ERR_SINGULAR, "|cos(v0)| >= 1e-6")
    s0, s1, c1, e2 = sp.sin(v0), sp.sin(v1), sp.cos(v1), sp.exp(v2)
    exprs = (s0 * c1 * e2 / sp.cos(v0) + a * s1,          # each call used twice:
             (s1 - a * s0) * e2 + c1)                      # a temporary of its own
    return FunctionSpec("calls", "A spacecraft-free test function [-].",
                        (Arg("v", (v0, v1, v2), "a vector [-]"),
                         Arg("a", (a,), "a scalar [-]", scalar=True)),
                        (Out("out", (2, 1), exprs, "two values [-]"),),
                        tuple(rng) + (singular,))


def _view():
    spec = spec_with_calls()
    return c_backend.function_view(spec, cse.spec_block(spec))


def _calls(lets, name):
    return [x for x in lets if re.match(rf"BM_{name}\(", x.value)]


def test_sin_and_cos_of_inputs_join_the_stage_of_the_first_call():
    """Every sin and cos of an input is computed in the stage of the
    singularity guard (whose own temporary is cos(v0)), none after it."""
    view = _view()
    stage = [s for s in view.fast_stages if s.code == "BM_ERR_SINGULAR"]
    assert len(stage) == 1, view.fast_stages
    got = {x.value for x in _calls(stage[0].temps, "SIN") + _calls(stage[0].temps, "COS")}
    assert got == {"BM_COS(v0)", "BM_SIN(v0)", "BM_SIN(v1)", "BM_COS(v1)"}, got
    after = _calls(view.temps_after, "SIN") + _calls(view.temps_after, "COS")
    assert after == [], after


def test_a_call_that_can_raise_stays_after_the_guards():
    """exp can overflow for a finite argument: it is not moved before the guard."""
    view = _view()
    assert _calls(view.temps_after, "EXP"), view.temps_after
    assert not any(_calls(s.temps, "EXP") for s in view.fast_stages), view.fast_stages


def test_emitted_dynamics_calls_sin_and_cos_before_the_singularity_guard():
    """In the emitted bm_dynamics (and its general-model twin), after the
    pre-test, every sin and cos comes before the branch of the Euler-angle
    singularity guard."""
    for name in ("bm_dynamics", "bm_dynamics_full"):
        text = (ROOT / "generated" / "c" / f"{name}.c").read_text()
        body = text[text.index(f"\nint {name}("):]
        guard = body.index("return BM_ERR_SINGULAR;")
        calls = [m.start() for m in re.finditer(r"BM_(SIN|COS)\(", body)]
        assert calls and max(calls) < guard, (name, calls, guard)
