"""simulate flies the sampled law: the emitted controller_step at the flight
sample time with zero-order hold, beside the ideal continuous law; tune
re-checks its design on it."""
import math

import numpy as np
import pytest
import scipy.signal as sig

from derive.errors import InputError
from derive.analysis.plant import config
from derive.analysis.loops import modes
from derive.analysis.sim import simulate
from derive.analysis.design import tune


@pytest.fixture(scope="module")
def paper():
    return config.example("paper")


def test_sampled_decay_within_10_percent_of_the_continuous_prediction(paper):
    """The paper's design flown on the sampled law at dt = 0.5 s."""
    r = simulate.check_sampled(paper, dt=0.5)
    # the prediction: -Re of the nutation eigenvalue of the continuous closed loop
    g = paper.gains()
    A = modes.state_matrix(paper, "combined", **g)
    lam = np.linalg.eigvals(A)
    nut = modes.find(paper, lam, "combined", **g)
    assert r["decay_predicted"] == pytest.approx(-nut.real, rel=1e-6)
    assert r["within_tolerance"] and r["note"] == ""
    assert abs(r["decay_sampled"] - r["decay_predicted"]) <= 0.10 * r["decay_predicted"]
    assert set(r) == set(simulate.SAMPLED_CHECK_KEYS)


def test_sampled_command_is_the_tustin_law_applied_to_the_measurements(paper):
    """Independent truth: the continuous sections of (27), (37) discretised by
    scipy's bilinear map (the network prewarped at omega_pw) and run by
    lfilter on the simulation's own measurements."""
    dt, tau_d, om = 2.0, 1.0, modes.nutation_frequency(paper)
    S = simulate.simulate(paper, duration=400.0, law="sampled", dt=dt, tau_d=tau_d,
                          omega_pw=om)
    assert S.law == "sampled" and S.dt == dt and "sampled law" in S.law_label
    assert np.allclose(np.diff(S.t), dt)
    g = paper.gains()
    theta, phi = S.x[:, 2], S.x[:, 1]
    e = theta + g["k"] * phi
    b, a = sig.bilinear([g["kp"] * tau_d + g["kd"], g["kp"]], [tau_d, 1.0], fs=1.0 / dt)
    fs_pw = om / (2.0 * math.tan(om * dt / 2.0))          # c = 2 fs = om / tan(om dt / 2)
    bn, an = sig.bilinear([g["knut"], 0.0], [g["tau1"] * g["tau2"], g["tau1"] + g["tau2"], 1.0],
                          fs=fs_pw)
    ref = sig.lfilter(b, a, e) + sig.lfilter(bn, an, phi)
    assert np.max(np.abs(S.h_dot - ref)) <= 1e-9 * np.max(np.abs(ref))


def test_sampled_law_tends_to_the_continuous_law(paper):
    C = simulate.simulate(paper, duration=600.0, n=601)
    far = simulate.simulate(paper, duration=600.0, law="sampled", dt=5.0)
    near = simulate.simulate(paper, duration=600.0, law="sampled", dt=0.25)
    assert C.law_label == "continuous law"

    def err(S):
        tc = np.interp(S.t, C.t, C.x[:, 1])
        return np.max(np.abs(S.x[:, 1] - tc))
    assert err(near) < 0.1 * err(far)
    assert err(near) < 1e-2 * np.max(np.abs(C.x[:, 1]))


@pytest.mark.parametrize("kw, needle", [
    ({"law": "discrete"}, "law must be one of"),
    ({"law": "sampled", "dt": 0.0}, "dt"),
    ({"law": "sampled", "dt": 100.0, "omega_pw": 0.1}, "omega_pw"),
    ({"dt": 0.5}, "only for law='sampled'"),
])
def test_bad_sampling_inputs_are_user_errors(paper, kw, needle):
    with pytest.raises(InputError, match=needle):
        simulate.simulate(paper, duration=100.0, **kw)


def test_default_dt_resolves_the_fastest_mode(paper):
    dt = simulate.default_dt(paper)
    period = 2 * math.pi / modes.nutation_frequency(paper)
    assert 0 < dt <= period / 20
    A = modes.state_matrix(paper, "combined", **paper.gains())
    fastest = np.max(np.abs(np.linalg.eigvals(A)))
    assert dt == pytest.approx(2 * math.pi / fastest / 20, rel=1e-6)


@pytest.mark.slow
def test_tune_reports_the_sampled_recheck(paper):
    r = tune.tune(paper, budget=tune.MIN_BUDGET, regions=["k+,knut+"], sampled_dt=0.5)
    d = r.as_dict()
    s = d["sampled_law"]
    assert s["dt"] == 0.5 and s["law"] == "sampled"
    assert s["within_tolerance"] and s["relative_error"] <= 0.10
    assert "kp" in d and "regions" in d and "worst_case_damping_ratio" in d
    assert "Sampled law, dt = 0.5 s" in tune.format_result(r)


def test_simulation_figures_say_which_law_flew(paper):
    from derive.analysis.report import figures
    plt = figures._plt()
    for S, word in ((simulate.simulate(paper, duration=200.0, n=201), "continuous law"),
                    (simulate.simulate(paper, duration=200.0, law="sampled", dt=2.0),
                     "sampled law, dt = 2 s")):
        fig, axs = figures._sim_axes(plt, "t")
        figures._plot_sim(axs, S, "design", paper)
        labels = [ln.get_label() for ax in axs for ln in ax.get_lines()]
        assert labels and all(word in lab for lab in labels), labels
        plt.close(fig)
