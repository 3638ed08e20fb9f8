"""Mode names from eigenvectors (derive.analysis.loops.modes) and the sign of k when
nothing couples nutation to the wheel."""
import dataclasses
import math

import numpy as np
import pytest

from derive.analysis.report import analyze
from derive.analysis.plant import config
from derive.analysis.loops import modes


@pytest.fixture(scope="module")
def paper_result():
    return analyze.analyze(config.example("paper"))


@pytest.fixture(scope="module")
def leo_result():
    return analyze.analyze(config.example("leo_small"))


# --------------------------------------------------------------------------
# participation factors against hand computations
# --------------------------------------------------------------------------

def test_participation_symmetric_2x2_closed_form():
    """A symmetric matrix has orthonormal eigenvectors (cos t, sin t),
    (-sin t, cos t) with tan 2t = 2c / (a - d), and its left eigenvectors are
    the right ones: the participation of state 0 is cos^2 t in the first mode
    and sin^2 t in the second."""
    a, c, d = 3.0, 0.7, 1.0
    t = 0.5 * math.atan2(2 * c, a - d)
    lam_hand = (a + d) / 2 + math.hypot((a - d) / 2, c)   # eigenvalue of (cos t, sin t)
    lam, P = modes.participation([[a, c], [c, d]])
    i = int(np.argmin(np.abs(lam - lam_hand)))
    assert P[0, i] == pytest.approx(math.cos(t) ** 2, abs=1e-12)
    assert P[1, i] == pytest.approx(math.sin(t) ** 2, abs=1e-12)
    assert P[0, 1 - i] == pytest.approx(math.sin(t) ** 2, abs=1e-12)


def test_participation_is_invariant_under_state_scaling():
    """Angles vs rates, inch-pound vs SI: a diagonal change of the state
    units leaves the participation unchanged."""
    rng = np.random.default_rng(3)
    A = rng.normal(size=(6, 6))
    D = np.diag([1e-3, 1.0, 50.0, 2.0, 1e4, 0.1])
    lam, P = modes.participation(A)
    lam2, P2 = modes.participation(D @ A @ np.linalg.inv(D))
    order = [int(np.argmin(np.abs(lam2 - z))) for z in lam]
    assert np.allclose(P2[:, order], P, atol=1e-9)


def _block_diagonal(w_orbit, w_nut, w_pitch, zeta, sigma_net, w_net):
    """Hand-built 8x8 block-diagonal state matrix in the loops' state order
    [psi, phi, theta, psi', phi', theta', xc1, xc2]: two yaw/roll oscillators
    (psi at w_orbit, phi at w_nut), a damped pitch oscillator and a network
    pair, each mode living in its own group only."""
    A = np.zeros((8, 8))
    A[0, 3] = 1.0
    A[3, 0] = -w_orbit**2                         # psi'' = -w_orbit^2 psi
    A[1, 4] = 1.0
    A[4, 1] = -w_nut**2                           # phi'' = -w_nut^2 phi
    A[2, 5] = 1.0
    A[5, 2], A[5, 5] = -w_pitch**2, -2 * zeta * w_pitch
    A[6, 6], A[6, 7], A[7, 6], A[7, 7] = -sigma_net, w_net, -w_net, -sigma_net
    return A


def test_block_diagonal_modes_named_by_their_block():
    w0, wn = 1e-4, 3e-2
    A = _block_diagonal(w0, wn, 0.07, 0.3, 0.02, 0.01)
    lam, P = modes.participation(A)
    G = modes.group_shares(P)
    got = {}
    for z, sh in zip(lam, G):
        assert np.isclose(sh.max(), 1.0, atol=1e-12)        # each mode in one group only
        got[round(abs(z.imag), 6)] = modes.name(z, sh, w0, wn)
    assert got == {round(w0, 6): "orbit-rate", round(wn, 6): "nutation",
                   round(0.07 * math.sqrt(1 - 0.09), 6): "pitch", 0.01: "network"}


def _null(M):
    """Unit vector spanning the (numerical) null space of M, by SVD."""
    return np.linalg.svd(M)[2][-1].conj()


@pytest.mark.parametrize("example, loop", [("leo_small", "pd"), ("leo_small", "nutation"),
                                           ("paper", "pd"), ("paper", "nutation")])
def test_participation_against_null_spaces(example, loop):
    """The shares of :func:`modes.label` against an independent computation:
    right and left eigenvectors as the null spaces (SVD) of A - lambda I and
    its transpose, at each eigenvalue of the closed-loop matrix built from
    the generated linear_model."""
    sc = config.example(example)
    A = modes.state_matrix(sc, loop)
    n = A.shape[0]
    lam = np.linalg.eigvals(A)
    ms = modes.label(sc, lam, loop)
    groups = [list(idx) for idx in modes.GROUPS.values()]
    for z, m in zip(lam, ms):
        v = _null(A - z * np.eye(n))
        w = _null((A - z * np.eye(n)).T)
        p = np.abs(w * v)
        p /= p.sum()
        sh = [p[[i for i in g if i < n]].sum() for g in groups]
        assert np.allclose(m.shares, sh, atol=1e-6)


# --------------------------------------------------------------------------
# the labels analyze prints
# --------------------------------------------------------------------------

def _pairs(modes_list):
    return sorted(modes_list)


@pytest.mark.slow
def test_leo_small_has_exactly_one_nutation_pair(leo_result):
    """leo_small's pitch loop is near the nutation frequency: the frequency
    heuristic called both pairs "nutation"; the eigenvectors tell them apart."""
    for loop in ("pd", "nutation_network"):
        ms = leo_result[loop]["modes"]
        assert ms.count("nutation") == 2, (loop, ms)         # one conjugate pair
        assert ms.count("pitch") == 2 and ms.count("orbit-rate") == 2, (loop, ms)
    assert leo_result["nutation_network"]["modes"].count("network") == 2
    # the nutation pair named is the lightly damped one (the pitch loop is well damped)
    pd = leo_result["pd"]
    z_nut = [z for z, m in zip(pd["damping_ratios"], pd["modes"]) if m == "nutation"]
    z_pitch = [z for z, m in zip(pd["damping_ratios"], pd["modes"]) if m == "pitch"]
    assert max(z_nut) < 0.1 < min(z_pitch)


@pytest.mark.slow
def test_paper_labels(paper_result):
    """The paper's spacecraft: the open loop and (31) keep their labels; in
    (41) the two pairs the heuristic called "pitch/network" are told apart
    (pitch 86 %, network 65 % participation)."""
    r = paper_result
    assert [x["mode"] for x in r["open_loop"]] == ["nutation", "nutation", "orbit-rate",
                                                   "orbit-rate", "rigid (s = 0)",
                                                   "rigid (s = 0)"]
    assert r["pd"]["modes"] == ["pitch", "pitch", "nutation", "nutation",
                                "orbit-rate", "orbit-rate"]
    assert r["nutation_network"]["modes"] == ["pitch", "pitch", "nutation", "nutation",
                                              "network", "network", "orbit-rate",
                                              "orbit-rate"]
    shares = r["nutation_network"]["mode_participation"]
    assert shares[0]["pitch"] > 0.8 and shares[4]["network"] > 0.6
    assert all(math.isclose(sum(s.values()), 1.0, rel_tol=1e-9) for s in shares)
    # the orbit-rate pair of (31) at the design k is the one analyze reports
    assert r["pd"]["orbit_pair"]["pole"] == r["pd"]["poles"][4 if r["pd"]["poles"][4][1] > 0
                                                             else 5]


@pytest.mark.slow
def test_boundary_modes_from_eigenvectors(paper_result):
    """At k = 72.29 the crossing pair is a hybrid (about 53 % yaw/roll, 47 %
    pitch); the frequency heuristic named it by its frequency alone."""
    b = {round(x["k"], 3): x for x in paper_result["pd"]["k_boundaries"] if x["edge"]}
    assert b[0.0]["mode"] == "orbit-rate"
    hi = max(b)
    assert b[hi]["mode"] == "nutation/pitch"
    sc = config.example("paper")
    (m,) = modes.label(sc, [1j * b[hi]["crossing_frequency"]], "pd", k=b[hi]["k"])
    assert 0.5 < m.shares[0] < 0.6 and 0.4 < m.shares[1] < 0.5


def test_nutation_frequency_is_the_open_loop_yaw_roll_pair(paper_result):
    sc = config.example("paper")
    wn = modes.nutation_frequency(sc)
    assert wn == paper_result["nutation_frequency"]
    z = modes.find(sc, modes.open_loop_poles(sc), "open", "nutation")
    assert z.imag == pytest.approx(wn, rel=1e-12)


# --------------------------------------------------------------------------
# Ixz = 0: nothing couples nutation to the wheel (item 8)
# --------------------------------------------------------------------------

@pytest.mark.slow
def test_ixz_zero_says_nothing_couples_nutation():
    sc = dataclasses.replace(config.example("paper"), Ixz=0.0)
    r = analyze.analyze(sc)
    pd = r["pd"]
    assert pd["k_damping_uncoupled"] is True
    assert pd["k_damping_sensitivity"] == [0.0, 0.0] and pd["k_damping_sign"] == 0
    assert "nothing couples nutation to the wheel" in pd["k_damping_reason"]
    text = analyze.format_table(r)
    assert "nothing couples nutation to the wheel" in text
    line = next(x for x in text.splitlines() if "sign of k that damps nutation" in x)
    assert "+0" not in line and "none" in line
    assert "another mode (see the boundaries below) needs the other sign" not in text
    # the paper's spacecraft is coupled (Ixz = 482)
    coupled = analyze.analyze(config.example("paper"))["pd"]
    assert coupled["k_damping_uncoupled"] is False
    assert "nothing couples" not in coupled["k_damping_reason"]


def test_json_keys_kept_and_new_ones_added(paper_result):
    """Every key analyze --json had keeps its place; the new ones are added."""
    r = paper_result
    top = {"spacecraft", "design", "orbit_rate", "nutation_frequency", "nutation_period",
           "nutation_frequency_estimate", "open_loop_poles", "open_loop", "pd",
           "nutation_network", "stability_rule", "paper"}
    pd = {"equation", "kp", "kd", "k", "poles", "damping_ratios", "modes", "stable",
          "orbit_pair", "orbit_pair_on_axis_at_k0", "k_damping_sign",
          "k_damping_sensitivity", "k_damping_sign_small_k_stable", "nutation_pole_at_k0",
          "k_stable_range", "k_stable_range_is_open", "k_stable_intervals", "k_boundaries"}
    nn = {"equation", "knut", "tau1", "tau2", "kp", "kd", "poles", "damping_ratios", "modes",
          "stable", "orbit_pair", "orbit_pair_on_axis_at_knut0", "knut_critical",
          "knut_critical_unbounded", "knut_stable_range", "knut_stable_intervals",
          "knut_boundaries"}
    assert top <= set(r) and pd <= set(r["pd"]) and nn <= set(r["nutation_network"])
    assert {"k_damping_uncoupled", "k_damping_reason", "mode_participation"} <= set(r["pd"])
    assert "mode_participation" in r["nutation_network"]
    assert {"pole", "damping_ratio", "mode"} == set(r["open_loop"][0])
