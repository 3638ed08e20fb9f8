"""``make target`` (beyond the paper): the driver's pieces without the cross
tools, and what ``docs/target.md`` records. The run itself on the emulated
Cortex-M4F and M7, its checks and the freshness of ``docs/target.md``, is
``make target TARGET_ARGS=--check``, CI's own step (``.ci/run``)."""

import pytest

from derive.target import run

ROOT = run.ROOT


def test_missing_tool_is_one_line(tmp_path, monkeypatch, capsys):
    """Without the cross tools on PATH the driver prints one line naming the
    tool and its Debian package, and exits 2 before building anything."""
    monkeypatch.setenv("PATH", str(tmp_path))
    assert run.main([]) == 2
    out = capsys.readouterr()
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and "arm-none-eabi-gcc" in lines[0] and "gcc-arm-none-eabi" in lines[0]
    assert out.out == ""


def test_ulp_distance():
    """Units in the last place across zero and between neighbours (float bits)."""
    one = 0x3F800000
    assert run.ulps(one, one + 3, 32) == 3
    assert run.ulps(0x00000001, 0x80000001, 32) == 2      # +min subnormal to -min subnormal
    assert run.ulps(0x80000000, 0x00000000, 32) == 0      # -0 and +0


def _one_output(y, h, lo, hi, ncall=2, bad=0):
    """A target and a host run of one function, one case, one float output."""
    target = {"out": {("bm_f", "typical"): (0, (y,))}}
    host = {"out": {("bm_f", "typical"): (0, (h,))},
            "bound": {("bm_f", "typical"): (ncall, bad, ((lo, hi),))}}
    return target, host


def test_libm_bound_is_checked_per_output():
    """An output inside the range the host gives with each libm result moved
    by one ulp passes, whatever its distance in ulps; one ulp past either
    end fails, and so does a range whose moved calls were rejected."""
    one = 0x3F800000
    lo, hi = one - 3, one + 5
    for y in (lo, one, hi):
        (diff, bound, fails), = run.within_libm_bound(*_one_output(y, one, lo, hi), 32).values()
        assert fails == [] and bound == 5 and diff == run.ulps(y, one, 32)
    for y in (lo - 1, hi + 1):
        (_, _, fails), = run.within_libm_bound(*_one_output(y, one, lo, hi), 32).values()
        assert len(fails) == 1 and "outside its libm bound" in fails[0]
    (_, _, fails), = run.within_libm_bound(*_one_output(one, one, lo, hi, bad=1), 32).values()
    assert len(fails) == 1 and "incomplete" in fails[0]


def test_libm_bound_covers_every_libm_call():
    """A function that calls a libm function the bound does not move, or
    whose calls the host did not count, is a failure; sqrt (correctly
    rounded) and counted sines are not."""
    host = {"bound": {("bm_f", c): (0, 0, ()) for c in run.cases.CASES}}
    host["bound"][("bm_g", "typical")] = (2, 0, ())
    for c in run.cases.CASES[1:]:
        host["bound"][("bm_g", c)] = (2, 0, ())
    names = {"bm_f", "bm_g"}
    assert run.unbounded_libm({"bm_g": ["sinf", "sqrtf", "memcpy"]}, host, "float", names) == []
    assert len(run.unbounded_libm({"bm_f": ["sinf"]}, host, "float", names)) == 1
    assert "expf" in run.unbounded_libm({"bm_g": ["expf"]}, host, "float", names)[0]


def test_tilt_loop_must_command_the_pivot():
    """The tilt loop's lines (``k rc hdot theta etadot eta``) pass only with
    an accepted init and steps and a pivot command that is not always 0."""
    init = "init 0 3f800000"
    zero, some = "00000000", "3a83126f"
    step = lambda k, rc, e: f"{k} {rc} 3f000000 3ca3d70a {e} 00000000"
    assert run.tilt_active([init, step(0, 0, zero), step(1, 0, some)])
    assert not run.tilt_active([init, step(0, 0, zero), step(1, 0, "80000000")])
    assert not run.tilt_active([init, step(0, -6, some)])
    assert not run.tilt_active(["init -6 00000000", step(0, 0, some)])
    assert not run.tilt_active([init])


@pytest.mark.slow
def test_tilt_loop_gains_are_computed_stable_and_in_the_params():
    """The target's tilt loop flies nonzero gains that the exact analysis
    calls stable for Table I and the loop's law, also at the search's
    margin, and bm_ctrl_params of that loop carries them."""
    from derive.analysis.plant import config
    from derive.analysis.loops import tilt
    from generated import casadi_model as cm
    g = run.cases.tilt_gains()
    assert g["ktp"] != 0.0 or g["ktd"] != 0.0
    sc = config.example("paper")
    design = run.cases.loop_design(sc)
    for f in (1.0, g["margin"]):
        assert tilt.analyze_tilt(sc.plant, design, f * g["ktp"], f * g["ktd"]).stable
    prm = dict(run.cases.ctrl_params(cm.CTRL_TILT_PARAM_NAMES, tilt=g))
    assert {n: prm[n] for n in ("ktp", "ktd", "etadot_max")} == \
        {n: g[n] for n in ("ktp", "ktd", "etadot_max")}
    assert prm["etadot_max"] > 0.0 and prm["k"] == design.k


def _target_row(section, function):
    """The cells of ``function``'s row in the ``section`` table of docs/target.md."""
    text = (ROOT / "docs" / "target.md").read_text()
    body = text[text.index(section):]
    body = body[:body.find("\n## ", 1)] if "\n## " in body[1:] else body
    for line in body.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if cells and cells[0] == f"`{function}`":
            return cells
    raise AssertionError(f"{function} not in {section} of docs/target.md")


def test_flight_step_costs_what_the_law_needs():
    """On the Cortex-M4F in float (make target's table, kept fresh by the
    test above where the cross tools are): bm_ctrl_step at most 180
    instructions and 16 B of stack in the typical case, its parameters
    validated by bm_ctrl_init, not at every sample; the tilt step costs its
    own section more, not a second validation."""
    m4 = "## M4F float"
    step, tilt = _target_row(m4, "bm_ctrl_step"), _target_row(m4, "bm_ctrl_step_tilt")
    init = _target_row(m4, "bm_ctrl_init")
    # columns: code, static, peak typ., peak worst, insn typ., insn worst
    assert int(step[5]) <= 180 and int(step[3]) <= 16, step
    assert int(step[5]) < int(tilt[5]) < int(step[5]) + int(init[5]) // 4, (step, tilt)
