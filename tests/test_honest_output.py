"""What the tools print says what was computed (issue 20, items 2-5, 7, 10).

Each check has an independent truth beside it: the roots of the generated
characteristic polynomial in floating point (numpy), finite differences in
a gain, the division checked by numpy, the figure's own text objects. The
inputs are the trial spacecraft of ``tests/data/trial/`` and the bundled
examples; the spacecraft on which nothing couples nutation to the wheel is
the microsatellite with ``Ixz = Ixy = Iyz = 0``, written here from the
trial file.
"""
import dataclasses
import json
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from derive.analysis.plant import config
from derive.analysis.design import regions, tune, tune_pointing
from derive.analysis.report import analyze, figures, pointing
from derive.analysis.report import figures_pointing as fp
from derive.analysis.loops import modes
from derive.analysis.plant.types import Design
from derive.errors import ConfigError
from test_cli import run

TRIAL = Path(__file__).resolve().parent / "data" / "trial"
#: Unit labels of each system, as printed (a word boundary before "N m").
IMPERIAL = re.compile(r"in-lbf|lbf|\binch")
SI = re.compile(r"\bN m\b|\bkg m\b")


def _uncoupled_file(tmp_path):
    """The microsatellite with every product of inertia zero."""
    text = (TRIAL / "microsat_ixz0.toml").read_text()
    text = re.sub(r"(?m)^(Ixy|Iyz) = .*$", r"\1 = 0.0", text)
    p = tmp_path / "microsat_no_products.toml"
    p.write_text(text)
    return p


@pytest.fixture(scope="module")
def uncoupled(tmp_path_factory):
    return config.load(_uncoupled_file(tmp_path_factory.mktemp("unc")))


@pytest.fixture(scope="module")
def microsat_result():
    """``analyze`` of the trial microsatellite (SI, every product, gravity gradient)."""
    return analyze.analyze(config.load(TRIAL / "microsat.toml"))


def _roots(cm, sc, k, knut):
    """Roots of the generated charpoly_combined_full (floating point, numpy)."""
    d = sc.design
    c = cm.charpoly_combined_full(sc.pf, sc.h, sc.eta, d.kp, d.kd, k, knut, d.tau1, d.tau2)
    return np.roots(np.asarray(c, float).ravel())


def _nutation(roots, w):
    up = roots[roots.imag > 0]
    return up[np.argmin(np.abs(up.imag - w))]


# --------------------------------------------------------------------------
# Item 4: tune agrees with analyze on what couples nutation to the wheel
# --------------------------------------------------------------------------

@pytest.mark.slow
def test_uncoupled_is_what_the_roots_say(cm, uncoupled):
    """With Ixz = Ixy = Iyz = 0, k moves no root (finite difference 0), and
    analyze and tune both say so; with the trial file's Iyz != 0 (Ixz = 0)
    k moves the nutation root, at the rate analyze prints, and neither does."""
    coupled = config.load(TRIAL / "microsat_ixz0.toml")
    for sc, moves in ((uncoupled, False), (coupled, True)):
        w = modes.nutation_frequency(sc)
        dk = 1e-3
        z = [_nutation(_roots(cm, sc, k, 0.0), w) for k in (-dk, dk)]
        rate = (z[1].real - z[0].real) / (2 * dk)
        pd = analyze.pd_loop(sc, w)
        assert pd.damping.uncoupled is (not moves)
        assert (regions.uncoupled(sc) is None) is moves
        if moves:
            assert rate == pytest.approx(pd.damping.sensitivity.real, rel=1e-3)
            assert abs(rate) > 1e-5
        else:
            assert abs(rate) < 1e-12


def test_tune_refuses_the_uncoupled_spacecraft_in_one_line(tmp_path):
    r = run("tune", "--config", str(_uncoupled_file(tmp_path)), "--quiet", "--budget", "100")
    assert r.returncode == 2 and r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: tune: nothing couples nutation")


@pytest.fixture(scope="module")
def not_certified(paper):
    """tune of the paper's spacecraft in the region where no design is stable."""
    return tune.tune(paper, budget=100, regions=["k-,knut=0"])


def test_a_result_without_a_certified_design_says_so(not_certified, monkeypatch):
    r = not_certified
    assert not r.certified and not r.stable_at_all_corners
    text = tune.format_result(r)
    assert text.startswith("NO CERTIFIED DESIGN") and "% apart" not in text
    assert "Sampled law: not compared: no certified design" in text
    monkeypatch.setattr(tune, "tune", lambda *a, **kw: r)
    out = run("tune", "--quiet")
    assert out.returncode == tune.NOT_CERTIFIED_STATUS == 1
    assert out.stdout.startswith("NO CERTIFIED DESIGN")
    j = json.loads(run("tune", "--quiet", "--json").stdout)
    assert j["certified"] is False and _schema_errors("tune", j) == []


def _schema_errors(name, d):
    import jsonschema
    from importlib import resources
    schema = json.loads(resources.files("derive").joinpath("schemas", f"{name}.schema.json")
                        .read_text())
    return [f"{'/'.join(map(str, e.path))}: {e.message}"
            for e in jsonschema.Draft202012Validator(schema).iter_errors(d)]


@pytest.mark.slow
def test_the_uncoupled_analysis_follows_the_schema(tmp_path):
    """Its JSON has the nulls of a marginal loop (no time constant, no stable
    range, unbounded gains) where the schema allows them."""
    r = run("analyze", "--config", str(_uncoupled_file(tmp_path)), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["pd"]["k_stable_range"] is None and d["pointing"]["slowest_mode"]["marginal"]
    assert _schema_errors("analyze", d) == []


def test_a_marginal_mode_is_marginal_and_its_gain_unbounded(cm, uncoupled):
    """The closed loop keeps the undamped nutation pair (numpy roots: on the
    axis to rounding, at the open-loop frequency): the verdict says marginal,
    the gains at nutation through it are unbounded; a zero numerator stays 0."""
    w = modes.nutation_frequency(uncoupled)
    d = uncoupled.design
    z = _nutation(_roots(cm, uncoupled, d.k, d.knut), w)
    assert abs(z.real) < 1e-12 * abs(z) and z.imag == pytest.approx(w, rel=1e-9)
    sec = pointing.pointing_section(uncoupled)
    assert sec.slowest_mode["mode"] == "nutation" and sec.slowest_mode["marginal"]
    (verdict,) = sec.verdict["text"]
    assert "is marginal" in verdict and "1/s grows" not in verdict
    G = np.array([[np.inf if v is None else v for v in row] for row in sec.gain_at_nutation])
    assert np.all(np.isinf(G[:, :2])) and G[0, 2] == 0 and np.isfinite(G[2, 2])
    text = "\n".join(pointing.format_lines(sec, uncoupled.unit_labels))
    assert "unbounded" in text and "e+1" not in text.split("at nutation")[1].split("\n")[0]


# --------------------------------------------------------------------------
# Items 5, 7: the rule text and the header say what was found and used
# --------------------------------------------------------------------------

@pytest.mark.slow
def test_the_rule_says_what_the_division_found(cm, microsat_result, paper_result, paper):
    """Whether s^2 + omega_0^2 divides the loop at zero gain, from the
    numpy roots of the generated polynomial, is what the rule text says."""
    for r, sc in ((microsat_result, config.load(TRIAL / "microsat.toml")),
                  (paper_result, paper)):
        near = np.min(np.abs(_roots(cm, sc, 0.0, 0.0) - 1j * sc.omega_0)) / sc.omega_0
        on = bool(near < 1e-9)
        assert r.pd.orbit_pair_on_axis_at_gain0 is on
        assert r.network.orbit_pair_on_axis_at_gain0 is on
        assert ("so 0 is an open end of the range" in r.stability_rule) is on
        assert ("does not divide" in r.stability_rule) is (not on)
        assert r.to_json()["stability_rule"] == r.stability_rule
    assert not microsat_result.pd.orbit_pair_on_axis_at_gain0


def test_the_header_and_json_show_the_products_and_the_gravity_gradient(microsat_result):
    pl = microsat_result.plant
    sp = microsat_result.to_json()["spacecraft"]
    assert (sp["Ixy"], sp["Iyz"], sp["gravity_gradient"]) == (0.03, -0.02, True)
    assert (pl.Ixy, pl.Iyz, pl.gravity_gradient) == (0.03, -0.02, True)
    head = "\n".join(analyze.format_table(microsat_result).splitlines()[:3])
    assert "Ixy 0.03" in head and "Iyz -0.02" in head and "gravity gradient on" in head


# --------------------------------------------------------------------------
# Item 3: every printed unit follows the file's units
# --------------------------------------------------------------------------

@pytest.fixture(scope="module")
def si_tune():
    """tune --objective pointing on the SI example, one region (its text
    is the same in every region; one with a network, where a design meets
    the pointing constraints at this budget)."""
    return tune.tune(config.example("si_example"), budget=100, regions=["k+,knut+"],
                     objective="pointing")


def _figure_texts(sc, tmp, monkeypatch):
    """Every text drawn in fig2 and fig8 (quick) of ``sc``, read from the
    figures as they are saved."""
    import matplotlib.figure
    import matplotlib.text
    texts, save = [], matplotlib.figure.Figure.savefig

    def keep(fig, *a, **kw):
        texts.extend(t.get_text() for t in fig.findobj(matplotlib.text.Text))
        return save(fig, *a, **kw)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", keep)
    figures.make_figures(sc, out=tmp, only=["fig2", "fig8"], quick=True, stream=None)
    monkeypatch.undo()
    return "\n".join(texts)


@pytest.mark.slow
def test_no_unit_of_the_other_system(microsat_result, paper_result, paper, si_tune, tmp_path,
                                     monkeypatch):
    """analyze (text and JSON), tune --objective pointing (text and JSON) and
    the figures' text on an SI file show no imperial unit, on the paper's
    in-lbf-s file no SI unit; each shows its own (the test can see them)."""
    si = config.example("si_example")
    imp = tune.tune(paper, budget=100, regions=["k+,knut+"], objective="pointing")
    for sc_r, tr, sc, own, other in (
            (microsat_result, si_tune, si, SI, IMPERIAL),
            (paper_result, imp, paper, IMPERIAL, SI)):
        outs = [analyze.format_table(sc_r), json.dumps(sc_r.to_json()),
                tune.format_result(tr), json.dumps(tr.to_json(), default=str),
                _figure_texts(sc, tmp_path / sc.units, monkeypatch)]
        for o in outs:
            assert not other.findall(o), other.findall(o)[:3]
        assert all(own.search(o) for o in (outs[0], outs[2], outs[4]))


# --------------------------------------------------------------------------
# Item 2: the pointing figures are of the spacecraft given
# --------------------------------------------------------------------------

@pytest.mark.slow
def test_pointing_figures_of_a_spacecraft_without_torque(tmp_path, monkeypatch):
    """A spacecraft of one's own without a torque gets its own Bode figure,
    no simulation, and a line saying so (the paper's default keeps its solar
    example: test_figures_pointing)."""
    sc = config.load(TRIAL / "microsat.toml")
    sp, where = fp.pointing_spacecraft(sc)
    assert sp is sc and "no simulation" in where
    d = Design.of(sc.design)
    cheap = [fp.PointingDesign("configured", d, "C0", ""),
             fp.PointingDesign("other", dataclasses.replace(d, k=3 * d.k), "C3", "")]
    monkeypatch.setattr(fp, "pointing_designs", lambda *a, **kw: cheap)
    said = []
    paths = fp.pointing_figures(sc, tmp_path, said.append, quick=True)
    assert [Path(p).name for p in paths] == ["pointing_bode.png"]
    assert any("pointing_simulation.png not written" in m for m in said)
    assert not (tmp_path / "pointing_simulation.png").exists()


# --------------------------------------------------------------------------
# Item 10: the smaller ones
# --------------------------------------------------------------------------

def test_time_spans_in_the_unit_that_fits():
    z = complex(2.874e-4, 0.208)             # e-folding time 3.48e3 s
    line = analyze._mode_line("slowest mode", z, "nutation")
    assert "3.48e+03 s (58 minutes)" in line and "years" not in line
    assert pointing.span_text(1.49e7) == "1.49e+07 s (172 days)"
    assert pointing.span_text(4.7e8).endswith("(14.9 years)")
    assert pointing.span_text(30.0) == "30 s"


def test_a_growing_mode_has_no_time_constant():
    keys = {"worst_case_damping_ratio_with_orbit_pair": -1e-4,
            "nominal_damping_ratio_with_orbit_pair": -1e-4,
            "orbit_pair": {"worst_case_damping_ratio": -1e-4, "slowest_time_constant": None},
            "orbit_pair_at_rest": {"damping_ratio": -6.2e-5, "time_constant": None}}
    text = "\n".join(tune_pointing._pointing_lines(keys, {}))
    assert "- s" not in text and text.count("none (it grows)") == 2


def test_figures_help_names_every_figure():
    r = run("figures", "--help")
    assert r.returncode == 0
    assert ",".join(figures.NAMES) in re.sub(r"\s+", "", r.stdout)


@pytest.mark.slow
def test_the_comparison_names_no_paper_for_a_users_file(si_tune):
    text = tune.format_result(si_tune)
    assert "(paper)" not in text and "Compared with the configured designs" in text


@pytest.mark.slow
def test_tuned_figures_say_when_no_configured_design_is_drawn(si_tune):
    r = si_tune
    R = np.array([-0.1 + 0.2j, -0.1 - 0.2j])
    d = figures.TunedComparison(r, [("tuned", r.design, r.worst_case_damping_ratio, "C3")],
                                [R], 0.3)
    fig = figures.draw_tuned_poles(config.example("si_example"), d)
    try:
        title = fig._suptitle.get_text()
        assert "none drawn" in title and "vs configured" not in title
    finally:
        figures._plt().close(fig)


def test_fig4_labels_of_one_root_do_not_overlap(uncoupled):
    """At Ixz = Ixy = Iyz = 0 k = -1 and k = +1 give the same root: one label."""
    w = modes.nutation_frequency(uncoupled)
    res = SimpleNamespace(pd=analyze.pd_loop(uncoupled, w), nutation_frequency=w)
    d = figures.k_locus(uncoupled, res, n=400)
    assert d.markers[0][1] == d.markers[1][1]
    fig = figures.draw_k_locus(uncoupled, d)
    try:
        notes = [(a.get_text(), a.xy, a.xyann) for a in fig.axes[1].texts]
        assert len(notes) == len({(xy, off) for _, xy, off in notes}) == 1
        assert "-1" in notes[0][0] and "+1" in notes[0][0]
    finally:
        figures._plt().close(fig)


def test_the_empty_file_error_names_the_optional_products(tmp_path):
    p = tmp_path / "empty.toml"
    p.write_text("")
    with pytest.raises(ConfigError) as e:
        config.load(p)
    msg = str(e.value)
    assert "missing table [inertia] (with Ix, Iy, Iz, Ixz; optional Ixy = 0, Iyz = 0)" in msg
