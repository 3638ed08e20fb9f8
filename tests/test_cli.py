"""`python -m derive analyze | tune`: JSON output, and bad input ending in
one `error:` line naming it, exit status 2, no traceback.

Two cases run in a subprocess, the interpreter's own exit status and
streams (a success with JSON on stdout, a bad option); the others call the
same entry point in this process (``run`` below: the exit status, stdout
and stderr of ``python -m derive``'s ``main``), which costs no interpreter
start.
"""
import contextlib
import io
import json
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

from derive.__main__ import main

ROOT = Path(__file__).resolve().parents[1]


def subprocess_run(*args):
    return subprocess.run([sys.executable, "-m", "derive", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


def run(*args):
    """``python -m derive ARGS`` in this process: ``.returncode``,
    ``.stdout``, ``.stderr`` as :func:`subprocess.run` gives them."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.chdir(ROOT), contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):
        try:
            rc = main(list(args))
        except SystemExit as e:          # argparse exits through SystemExit
            rc = e.code
    return SimpleNamespace(returncode=rc, stdout=out.getvalue(), stderr=err.getvalue())


@pytest.mark.slow
def test_analyze_json():
    r = subprocess_run("analyze", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert isinstance(d["nutation_frequency"], float)
    assert all(len(p) == 2 for p in d["open_loop_poles"])
    pd = d["pd"]
    assert all(len(p) == 2 for p in pd["poles"]) and pd["k_damping_sign"] in (1, -1)
    lo, hi = pd["k_stable_range"]
    assert lo < hi
    nn = d["nutation_network"]
    assert all(len(p) == 2 for p in nn["poles"]) and nn["knut_critical"] > 0


@pytest.mark.slow
def test_analyze_options_change_the_result():
    a = json.loads(run("analyze", "--json", "--k", "1", "--kd", "200").stdout)
    assert a["pd"]["k"] == 1.0 and a["pd"]["kd"] == 200.0 and a["pd"]["stable"]
    assert a["nutation_network"]["kd"] == 200.0


@pytest.mark.slow
def test_analyze_table_and_si_example():
    r = run("analyze", "--config", "derive/analysis/data/si_example.toml")
    assert r.returncode == 0, r.stderr
    assert "N m s" in r.stdout and "critical knut" in r.stdout


GOOD = (ROOT / "derive/analysis/data/paper.toml").read_text()


@pytest.mark.parametrize("text, needle", [
    (GOOD.replace("Ixz = 482.0", "Ixz = 482.0\nIxx = 3.0"), "Ixx"),
    (GOOD.replace("kd = 150.0", ""), "kd"),
    (GOOD.replace("Iy = 16533.0", "Iy = 50000.0"), "triangle"),
    (GOOD.replace("[wheel]", "[wheel\n"), "TOML"),
])
@pytest.mark.slow
def test_bad_config_one_line_error(tmp_path, text, needle):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    r = run("analyze", "--config", str(p))
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and needle in lines[0]
    assert r.stdout == ""


@pytest.mark.slow
def test_bad_option_and_missing_file(tmp_path):
    for args, needle in ((("analyze", "--tau1", "-3"), "tau1"),
                         (("analyze", "--config", str(tmp_path / "none.toml")), "no such file"),
                         (("tune", "--budget", "2", "--quiet"), "budget")):
        r = (subprocess_run if args[1] == "--tau1" else run)(*args)
        assert r.returncode == 2 and "Traceback" not in r.stderr
        assert r.stderr.strip().startswith("error:") and needle in r.stderr


@pytest.mark.slow
def test_tune_json_small_budget():
    r = run("tune", "--json", "--budget", "120", "--quiet")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in ("k", "knut", "tau1", "tau2", "kp", "kd", "worst_case_damping_ratio"):
        assert isinstance(d[key], float)
    assert d["stable_at_all_corners"]
