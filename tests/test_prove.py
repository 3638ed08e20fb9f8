"""``make prove`` (prove/run.py): Frama-C EVA on the generated C library.

* the harnesses' input ranges are the validity table's (one-input rules
  give intervals and unions; omega_pw, bounded only through omega_pw dt,
  its projection over dt's range), and every model function the header
  declares gets a harness (the list is read from what is emitted), its
  struct-argument variant too, and the controller's harness drives init,
  both steps (also from any memory within the step's bound) and reset;
* without frama-c, ``make prove`` prints one line naming frama-c-base and
  fails;
* with frama-c, a run finds no unexplained alarm and ``docs/prove.md``
  holds the table it writes (run times aside): ``make prove
  PROVE_ARGS=--check``, CI's step (``.ci/run``); here, that the check
  compares the right lines.
"""
import importlib.util
import os
import re
import shutil
import subprocess

import pytest

from derive.model import validity
from support import cbuild as cb

_spec = importlib.util.spec_from_file_location("prove_run", cb.ROOT / "prove" / "run.py")
prove = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(prove)


def _value(name):
    return validity.constant(name).value


@pytest.mark.slow
def test_ranges_are_the_validity_tables():
    model = prove.ranges(("model",))
    assert model["Ix"] == [(_value("BM_I_MIN"), _value("BM_I_MAX"))]
    assert model["Ixz"] == [(-_value("BM_I_MAX"), _value("BM_I_MAX"))]
    state = prove.ranges(("state",))
    assert state["phi"] == [(-_value("BM_ANGLE_MAX"), _value("BM_ANGLE_MAX"))]
    assert prove.ranges(("measurement",))["phi"] == [(-_value("BM_MEAS_MAX"),
                                                       _value("BM_MEAS_MAX"))]
    ctrl = prove.ranges(("controller",))
    assert ctrl["tau_d"] == [(0.0, 0.0), (_value("BM_TAU_MIN"), _value("BM_TAU_MAX"))]
    lo = _value("BM_CTRL_PREWARP_MIN") / _value("BM_DT_MAX")
    hi = _value("BM_CTRL_PREWARP_MAX") / _value("BM_DT_MIN")
    (zero, (a, b)) = ctrl["omega_pw"]
    assert zero == (0.0, 0.0)
    assert a == pytest.approx(lo, rel=1e-12) and b == pytest.approx(hi, rel=1e-12)


@pytest.mark.slow
def test_every_declared_function_gets_a_harness(tmp_path):
    header = (cb.GEN_C / "bias_momentum.h").read_text()
    declared = set(re.findall(r"^int (bm_\w+)\(", header, re.M))
    env = prove.jinja2.Environment(loader=prove.jinja2.FileSystemLoader(str(prove.HERE)),
                                   undefined=prove.jinja2.StrictUndefined, trim_blocks=True,
                                   lstrip_blocks=True)
    jobs = prove.jobs(env, tmp_path)
    analysed = {fn for fn, _, _, _ in jobs}
    model = {f for f in declared if not f.startswith("bm_ctrl_")}
    # a struct-argument variant bm_<fn>_s is a NULL test and a call of bm_<fn>
    variants = {f for f in model if re.search(r"^int " + f + r"\([^)]*_args \*", header, re.M)}
    assert variants and variants <= analysed
    assert all(f[:-len("_s")] in analysed for f in variants)
    assert model <= analysed and any(f.startswith("bm_ctrl") for f in analysed)
    s_text = (tmp_path / "harness_bm_charpoly_nutation_s_float.c").read_text()
    assert "bm_charpoly_nutation_s(p, &a, coeffs)" in s_text and "a.knut = " in s_text
    ctrl = (tmp_path / "harness_bm_ctrl_double.c").read_text()
    for call in ("bm_ctrl_init(", "bm_ctrl_step_tilt(", "bm_ctrl_step(", "bm_ctrl_reset("):
        assert call in ctrl
    assert "Frama_C_double_interval(-BM_CTRL_MEM_MAX, BM_CTRL_MEM_MAX)" in ctrl
    assert {p for _, p, _, _ in jobs} == {"double", "float"}
    text = (tmp_path / "harness_bm_dynamics_double.c").read_text()
    assert text.count("Frama_C_double_interval(") == 18   # p (5), x (8), u (5)


@pytest.mark.slow
def test_make_prove_without_frama_c(tmp_path):
    make = shutil.which("make")
    if make is None:
        pytest.skip("make not installed")
    for tool in ("make", "sed", "sh"):      # a PATH with what the Makefile uses, no frama-c
        os.symlink(shutil.which(tool), tmp_path / tool)
    res = subprocess.run([str(tmp_path / "make"), "-s", "-C", str(cb.ROOT), "prove"],
                         capture_output=True, text=True, env=dict(os.environ, PATH=str(tmp_path)))
    lines = res.stdout.strip().splitlines()
    assert res.returncode != 0 and len(lines) == 1 and "frama-c-base" in lines[0], (
        res.stdout + res.stderr)


def test_check_compares_the_table_without_run_times():
    """``make prove`` in CI runs ``--check`` (the whole analysis, CI's own
    step): the table is stale when any alarm count changes, not when the run
    times do."""
    doc = (cb.ROOT / "docs" / "prove.md").read_text()
    retimed = re.sub(r"\| \d+\.\d \|$", "| 99.9 |", doc, flags=re.M)
    assert retimed != doc and prove.alarm_table(retimed) == prove.alarm_table(doc)
    recounted = doc.replace("| 0 | 0 |", "| 1 | 0 |", 1)
    assert recounted != doc and prove.alarm_table(recounted) != prove.alarm_table(doc)
    reasoned = doc.replace("interval artefact", "artefact", 1)
    assert reasoned != doc and prove.alarm_table(reasoned) != prove.alarm_table(doc)
