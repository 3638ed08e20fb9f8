"""No traceback, ever: every command, for any file and flag value, ends in its
normal output or in one line ``error: ...`` naming the input, exit status 2
(Ctrl-C: one line, 130). The table runs in process through
``derive.__main__.main`` (a traceback there is an exception the test sees);
a few cases that need a real process (closed pipe, full disk, Ctrl-C) run
as one."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from derive.__main__ import main

ROOT = Path(__file__).resolve().parents[1]
PAPER = (ROOT / "derive" / "analysis" / "data" / "paper.toml").read_text()


def _file(tmp_path, edit, name="sc.toml"):
    p = tmp_path / name
    p.write_text(edit(PAPER))
    return str(p)


def _sub(old, new):
    return lambda t: t.replace(old, new)


# (arguments, a word the one error line must contain); "{f}" is a spacecraft
# file made with the edit in FILE_EDITS under the same id.
BAD = {
    "tau2-tiny": (["analyze", "--tau2", "1e-300"], "tau2"),
    "tau1-huge": (["analyze", "--tau1", "1e300"], "tau1"),
    "tau1-negative": (["analyze", "--tau1", "-3"], "tau1"),
    "tau1-zero": (["analyze", "--tau1", "0"], "tau1"),
    "h-huge": (["analyze", "--h", "1e300"], "h"),
    "h-zero": (["analyze", "--h", "0"], "h"),
    "kp-huge": (["analyze", "--kp", "1e20"], "kp"),
    "kd-huge": (["analyze", "--kd", "-1e9"], "kd"),
    "k-huge": (["analyze", "--k", "1e5"], "k"),
    "knut-huge": (["analyze", "--knut", "-1e11"], "knut"),
    "eta-100": (["analyze", "--eta", "100"], "eta"),
    "eta-nan": (["analyze", "--eta", "nan"], "eta"),
    "kp-inf": (["analyze", "--kp", "inf"], "kp"),
    "kp-text": (["analyze", "--kp", "abc"], "--kp"),
    "unknown-option": (["analyze", "--frobnicate"], "--frobnicate"),
    "unknown-command": (["frobnicate"], "frobnicate"),
    "no-command": ([], "command"),
    "missing-file": (["analyze", "--config", "no/such/file.toml"], "no such file"),
    "folder-as-file": (["analyze", "--config", "derive"], "derive"),
    "omega-huge": (["analyze", "--config", "{f}"], "omega_0"),
    "omega-tiny": (["analyze", "--config", "{f}"], "omega_0"),
    "omega-zero": (["analyze", "--config", "{f}"], "omega_0"),
    "inertia-huge": (["analyze", "--config", "{f}"], "Ix"),
    "inertia-nonpd": (["analyze", "--config", "{f}"], "positive definite"),
    "inertia-triangle": (["analyze", "--config", "{f}"], "triangle"),
    "inertia-text": (["analyze", "--config", "{f}"], "Iy"),
    "kp-file-huge": (["analyze", "--config", "{f}"], "kp"),
    "duration-huge": (["analyze", "--config", "{f}"], "duration"),
    "duration-zero": (["analyze", "--config", "{f}"], "duration"),
    "bad-toml": (["analyze", "--config", "{f}"], "TOML"),
    "unknown-key": (["analyze", "--config", "{f}"], "Ixx"),
    "missing-table": (["analyze", "--config", "{f}"], "[pd]"),
    "bad-units": (["analyze", "--config", "{f}"], "units"),
    "uncertainty-1": (["analyze", "--config", "{f}"], "uncertainty"),
    "rate-list": (["analyze", "--config", "{f}"], "initial_rate"),
    "two-orbits": (["analyze", "--config", "{f}"], "omega_0"),
    "tune-budget": (["tune", "--budget", "2", "--quiet"], "budget"),
    "tune-tau-huge": (["tune", "--tau1", "1e300", "--quiet"], "tau1"),
    "tune-config": (["tune", "--config", "no/such.toml", "--quiet"], "no such file"),
    "figures-config": (["figures", "--config", "{f}", "--only", "fig2"], "omega_0"),
    "figures-only": (["figures", "--only", "fig99", "--out", "{tmp}/figs"], "fig99"),
    "derive-out-file": (["derive", "--out", "{tmp}/afile"], "afile"),
    "derive-out-below-file": (["derive", "--out", "{tmp}/afile/sub"], "afile"),
    "figures-out-file": (["figures", "--out", "{tmp}/afile", "--only", "fig2"], "afile"),
    "figures-rate-big": (["figures", "--config", "{f}", "--only", "fig6", "--out", "{tmp}/f"],
                         "initial_rate"),
    "tune-seed": (["tune", "--seed", "-1", "--quiet"], "seed"),
    "tune-kp0-pd": (["tune", "--kp", "0", "--tune-pd", "--quiet"], "kp"),
    "tune-budget-text": (["tune", "--budget", "many", "--quiet"], "--budget"),
    "tune-objective": (["tune", "--objective", "pointng", "--quiet"], "--objective"),
    "tune-metric-alone": (["tune", "--pointing-metric", "error", "--quiet"], "--pointing-metric"),
    "tune-metric-bad": (["tune", "--objective", "pointing", "--pointing-metric", "speed",
                         "--quiet"], "--pointing-metric"),
    "tune-tilt-nutation": (["tune", "--tilt", "--quiet"], "--tilt"),
    "tune-error-no-torque": (["tune", "--objective", "pointing", "--pointing-metric", "error",
                              "--quiet"], "torque"),
}
FILE_EDITS = {
    "omega-huge": _sub("omega_0 = 7.2722e-5", "omega_0 = 1e300"),
    "omega-tiny": _sub("omega_0 = 7.2722e-5", "omega_0 = 1e-300"),
    "omega-zero": _sub("omega_0 = 7.2722e-5", "omega_0 = 0.0"),
    "inertia-huge": _sub("Ix = 17581.0", "Ix = 1e300"),
    "inertia-nonpd": _sub("Ixz = 482.0", "Ixz = 9000.0"),
    "inertia-triangle": _sub("Iy = 16533.0", "Iy = 30000.0"),
    "inertia-text": _sub("Iy = 16533.0", 'Iy = "big"'),
    "kp-file-huge": lambda t: t.replace("[pd]", "[pd]\n").replace("kp = 20.0", "kp = 1e20"),
    "duration-huge": _sub("duration = 6000.0", "duration = 1e9"),
    "duration-zero": _sub("duration = 6000.0", "duration = 0.0"),
    "bad-toml": lambda t: t + "\nnonsense = [",
    "unknown-key": _sub("Ixz = 482.0", "Ixz = 482.0\nIxx = 1.0"),
    "missing-table": _sub("[pd]", "[pdx]"),
    "bad-units": _sub('units = "in-lbf-s"', 'units = "furlongs"'),
    "uncertainty-1": lambda t: t + "\n[uncertainty]\nIx = 1.5\n",
    "rate-list": _sub("initial_rate = [1.0e-4, 0.0, 0.0]", "initial_rate = [1.0, 2.0]"),
    "two-orbits": _sub("omega_0 = 7.2722e-5", "omega_0 = 7.2722e-5\nperiod = 86164.0"),
    "figures-config": _sub("omega_0 = 7.2722e-5", "omega_0 = -1.0"),
    "figures-rate-big": _sub("initial_rate = [1.0e-4, 0.0, 0.0]", "initial_rate = [0.05, 0.0, 0.0]"),
}


def _args(case, tmp_path):
    args, word = BAD[case]
    (tmp_path / "afile").write_text("x")
    f = _file(tmp_path, FILE_EDITS[case]) if case in FILE_EDITS else None
    return [a.replace("{f}", f or "").replace("{tmp}", str(tmp_path)) for a in args], word


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_ends_in_one_line(case, tmp_path, capsys):
    args, word = _args(case, tmp_path)
    try:
        rc = main(args)
    except SystemExit as e:          # argparse exits through SystemExit
        rc = e.code
    out = capsys.readouterr()
    lines = out.err.rstrip().splitlines()
    assert rc == 2, (case, out.err)
    errors = [ln for ln in lines if ln.startswith("error: ")]
    # one error line, last; anything before it is a progress line of long work
    assert len(errors) == 1 and lines[-1] == errors[0], (case, out.err)
    assert all(ln.startswith("  [") for ln in lines[:-1]), (case, out.err)
    assert word in errors[0], (case, errors[0])
    assert "Traceback" not in out.err


GOOD = [
    ["analyze"], ["analyze", "--json"], ["analyze", "--k", "-1"], ["analyze", "--k", "0"],
    ["analyze", "--knut", "-1e4"], ["analyze", "--knut", "0"], ["analyze", "--h", "-475"],
    ["analyze", "--eta", "0.3"], ["analyze", "--eta", "-1"], ["analyze", "--kp", "1e-300"],
    ["analyze", "--tau2", "1e-6"], ["analyze", "--tau1", "1e6", "--tau2", "1e6"],
    ["analyze", "--kp", "1e6"], ["analyze", "--kd", "1e8"], ["analyze", "--h", "1e5"],
    ["analyze", "--h", "1e-9"], ["analyze", "--k", "1e4"], ["analyze", "--knut", "1e10"],
    ["analyze", "--knut=-1e10"], ["analyze", "--kp", "0", "--kd", "0"],
    ["analyze", "--config", "derive/analysis/data/si_example.toml"],
    ["analyze", "--config", "derive/analysis/data/leo_small.toml", "--json"],
]


@pytest.mark.slow
@pytest.mark.parametrize("args", GOOD, ids=[" ".join(a) for a in GOOD])
def test_good_input_runs(args, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    assert main(args) == 0
    out = capsys.readouterr()
    assert "error" not in out.err and "Traceback" not in out.err
    if "--json" in args:
        json.loads(out.out)
    else:
        assert out.out.strip()


def _proc(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "derive", *args], cwd=ROOT,
                            stderr=subprocess.PIPE, text=True, **kw)


@pytest.mark.slow
def test_full_disk_is_one_line():
    with open("/dev/full", "w") as full:
        p = _proc("analyze", stdout=full)
        _, err = p.communicate(timeout=120)
    assert p.returncode == 2 and err.count("\n") == 1 and err.startswith("error: ")
    assert "standard output" in err


@pytest.mark.slow
def test_closed_pipe_is_quiet():
    p = _proc("analyze", stdout=subprocess.PIPE)
    p.stdout.readline()
    p.stdout.close()
    _, err = p.communicate(timeout=120)
    assert p.returncode == 0 and "Traceback" not in err and "Exception" not in err


@pytest.mark.slow
def test_ctrl_c_is_one_line_exit_130():
    # Ctrl-C as at a terminal: a job started in the background of a
    # non-interactive shell inherits SIGINT ignored, and so would the tool
    p = _proc("tune", "--budget", "200000", stdout=subprocess.DEVNULL,
              preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    t0 = time.monotonic()
    while time.monotonic() - t0 < 60:          # wait for the search to start
        line = p.stderr.readline()
        if "generation" in line or "tune:" in line:
            break
    os.kill(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130
    assert err.strip().splitlines()[-1] == "error: interrupted" and "Traceback" not in err
