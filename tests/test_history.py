"""Time histories out as numbers (issue 20, item 13): ``simulate``,
``analyze --history`` and ``figures --history`` write CSV and MATLAB
``.mat`` files of derive.analysis.sim.history.

The quaternion is checked against rotation matrices built here (numpy, and
scipy's own quaternion convention) and against the model's C_bo; the files
are read back (numpy, scipy.io.loadmat) and compared with the Simulation
computed here; units follow the file's ``units``; bad input is one line.
"""
import contextlib
import io
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from scipy.io import loadmat
from scipy.spatial.transform import Rotation

from derive.__main__ import main
from derive.analysis.plant.config import load
from derive.analysis.sim import history, simulate

ROOT = Path(__file__).resolve().parents[1]
MICROSAT = ROOT / "tests/data/trial/microsat.toml"           # SI
GEO_NEG = ROOT / "tests/data/trial/geo_negative.toml"        # SI, solar torque
PAPER = ROOT / "derive/analysis/data/paper.toml"             # in-lbf-s


def _cli(*args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.chdir(ROOT), contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):
        try:
            rc = main([str(a) for a in args])
        except SystemExit as e:          # argparse exits through SystemExit
            rc = e.code
    return rc, out.getvalue(), err.getvalue()


def _frame(axis, a):
    """Frame rotation by ``a`` about ``axis`` (the model's R_x, R_y, R_z)."""
    c, s = np.cos(a), np.sin(a)
    return {0: np.array([[1, 0, 0], [0, c, s], [0, -s, c]]),
            1: np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]]),
            2: np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])}[axis]


def test_quaternion_is_the_body_relative_to_the_orbit_frame():
    rng = np.random.default_rng(1)
    angles = np.column_stack([rng.uniform(-1.5, 1.5, 40), rng.uniform(-1.5, 1.5, 40),
                              rng.uniform(-9.0, 9.0, 40)])          # pitch beyond 2 pi
    q = history.quaternion(angles)
    assert q.shape == (40, 4)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, rtol=0, atol=1e-15)
    from derive.model import kinematics
    from derive.model.symbols import Q
    model_cbo = sp.lambdify(Q, kinematics.C_bo(Q), "numpy")
    for (psi, phi, theta), qi in zip(angles, q):
        C_bo = _frame(0, psi) @ _frame(1, phi) @ _frame(2, theta)      # orbit -> body
        R = Rotation.from_quat(qi, scalar_first=True).as_matrix()     # body -> orbit
        np.testing.assert_allclose(R, C_bo.T, rtol=0, atol=1e-14)
        np.testing.assert_allclose(C_bo, np.asarray(model_cbo(psi, phi, theta), float),
                                   rtol=0, atol=1e-14)
    # scalar first: a pure pitch turn is (cos(theta/2), 0, 0, sin(theta/2))
    np.testing.assert_allclose(history.quaternion([[0.0, 0.0, 0.6]]),
                               [[np.cos(0.3), 0.0, 0.0, np.sin(0.3)]], atol=1e-16)


def _read_csv(path):
    lines = Path(path).read_text().splitlines()
    header = next(ln for ln in lines if not ln.startswith("#"))
    data = np.loadtxt(path, delimiter=",", skiprows=lines.index(header) + 1, ndmin=2)
    return lines, header.split(","), data


@pytest.mark.parametrize("suffix", ["csv", "mat"])
def test_simulate_writes_the_simulation(suffix, tmp_path):
    out = tmp_path / f"run.{suffix}"
    rc, stdout, err = _cli("simulate", "--config", MICROSAT, "--duration", 30, "--points", 61,
                           "--out", out)
    assert rc == 0, err
    assert str(out) in stdout
    S = simulate.simulate(load(MICROSAT), duration=30.0, n=61)
    want = {"t": S.t, "psi": S.x[:, 0], "phi": S.x[:, 1], "theta": S.x[:, 2],
            "wx": S.x[:, 3], "wy": S.x[:, 4], "wz": S.x[:, 5], "h": S.x[:, 6],
            "eta": S.x[:, 7], "h_dot": S.h_dot, "eta_dot": S.eta_dot}
    q = history.quaternion(S.x[:, :3])
    want.update({f"q{i}": q[:, i] for i in range(4)})
    if suffix == "csv":
        lines, names, data = _read_csv(out)
        got = {n.split(" [")[0]: data[:, j] for j, n in enumerate(names)}
        assert any("scalar first" in ln for ln in lines if ln.startswith("#"))
    else:
        m = loadmat(out)
        got = {n: m[n] for n in history.NAMES}
        assert all(v.shape == (61, 1) for v in got.values())
        assert "scalar first" in str(m["info"][0])
    assert sorted(got) == sorted(want)
    for n in want:
        np.testing.assert_array_equal(np.ravel(got[n]), want[n], err_msg=n)


@pytest.mark.parametrize("config, law, has, lacks", [
    (MICROSAT, "sampled", ("N m s", "N m]"), ("in-lbf",)),
    (PAPER, "continuous", ("in-lbf-s", "in-lbf]"), ("N m",)),
])
def test_units_follow_the_file(config, law, has, lacks, tmp_path):
    csv, mat = tmp_path / "a.csv", tmp_path / "a.mat"
    for out in (csv, mat):
        rc, _, err = _cli("simulate", "--config", config, "--duration", 40, "--law", law,
                          "--out", out)
        assert rc == 0, err
    text = csv.read_text()
    header = next(ln for ln in text.splitlines() if not ln.startswith("#"))
    assert header.split(",")[0] == "t [s]"
    assert all(u in header for u in has) and not any(u in text for u in lacks)
    units = loadmat(mat, simplify_cells=True)["units"]
    assert units == history.units(load(config).units)
    assert [f"{n} [{units[n]}]" for n in history.NAMES] == header.split(",")
    assert not any(u in v for v in units.values() for u in lacks)


BAD = [
    (["simulate", "--duration", "10", "--out", "{tmp}/run.txt"], ".txt"),
    (["simulate", "--duration", "10", "--out", "{tmp}/run"], "--out"),
    (["simulate", "--duration", "-5", "--out", "{tmp}/run.csv"], "duration"),
    (["simulate", "--duration", "0", "--out", "{tmp}/run.mat"], "duration"),
    (["simulate", "--duration", "nan", "--out", "{tmp}/run.csv"], "duration"),
    (["simulate", "--duration", "soon", "--out", "{tmp}/run.csv"], "--duration"),
    (["simulate", "--duration", "10", "--out", "{tmp}/no/such/run.csv"], "no/such"),
    (["simulate", "--law", "sampled", "--points", "9", "--out", "{tmp}/r.csv"], "--points"),
    (["simulate", "--points", "1", "--out", "{tmp}/r.csv"], "--points"),
    (["analyze", "--history", "{tmp}/run.xls"], ".xls"),
    (["analyze", "--history", "{tmp}/run.csv"], "torque"),             # paper: no run
    (["figures", "--only", "fig2", "--history", "csv", "--out", "{tmp}/f"], "--history"),
    (["figures", "--history", "xls", "--out", "{tmp}/f"], "--history"),
]


@pytest.mark.parametrize("args, word", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_input_is_one_line(args, word, tmp_path):
    rc, _, err = _cli(*[a.replace("{tmp}", str(tmp_path)) for a in args])
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("error: "), err
    assert word in lines[0]
    assert not list(tmp_path.glob("run*"))


@pytest.mark.slow
def test_analyze_history_is_the_pointing_run(tmp_path):
    cfg = tmp_path / "geo.toml"
    cfg.write_text(GEO_NEG.read_text() + "pointing_duration = 30000.0\n")
    out = tmp_path / "pointing.mat"
    from derive.analysis.report import analyze
    r = analyze.analyze(load(cfg), history=out)
    m = loadmat(out, simplify_cells=True)
    assert m["t"][-1] == pytest.approx(30000.0, rel=1e-12)
    peaks = [r.pointing.axes[a].peak for a in ("psi", "phi", "theta")]
    np.testing.assert_array_equal([np.max(np.abs(m[n])) for n in ("psi", "phi", "theta")],
                                  peaks)
    assert m["units"]["h"] == "N m s"


@pytest.mark.slow
def test_figures_history_beside_the_simulation_figures(paper, paper_result, tmp_path,
                                                      monkeypatch):
    from derive.analysis.report import figures
    import matplotlib.pyplot as plt
    monkeypatch.setattr(figures, "_save", lambda fig, path: plt.close(fig) or path)  # no PNG
    sc = paper.with_overrides(duration=40.0)
    figures.fig6_7_simulations(sc, paper_result, tmp_path, lambda line: None, history="mat")
    k = figures._damping_k(sc, paper_result)
    assert sorted(p.name for p in tmp_path.glob("*_history_*")) == [
        "fig6_sim_pitch_only_history_k_0.mat", "fig7_sim_roll_feedback_history_k_0.mat",
        f"fig7_sim_roll_feedback_history_k_{k:g}.mat"]
    m = loadmat(tmp_path / f"fig7_sim_roll_feedback_history_k_{k:g}.mat", simplify_cells=True)
    S = simulate.simulate(sc, {"k": k, "knut": 0.0})
    np.testing.assert_array_equal(m["theta"], S.x[:, 2])
    assert m["units"]["h_dot"] == "in-lbf"


def test_figures_passes_history(monkeypatch, tmp_path):
    from derive.analysis.report import figures
    seen = {}
    monkeypatch.setattr(figures, "make_figures", lambda sc, **kw: seen.update(kw) or [])
    rc, _, err = _cli("figures", "--only", "fig6", "--history", "csv", "--out", tmp_path)
    assert rc == 0, err
    assert seen["history"] == "csv" and seen["only"] == ["fig6"]
