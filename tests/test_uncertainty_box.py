"""The uncertainty box is what ``[uncertainty]`` says (issue 20, item 6):
every parameter of the box -- ``Ixy`` and ``Iyz`` of the general model
too -- is settable there, relative (``Ixy``) or absolute
(``Ixy_absolute``); unset products keep their defaults; ``tune``'s text
and JSON list the box and ``tuned_poles.png`` counts the corners it used.
The truths are written here: the corners enumerated from the file's
numbers, the largest principal moment by numpy."""
import itertools
import json
import tomllib
from importlib import resources
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from derive.analysis.design import tune
from derive.analysis.plant import config
from derive.errors import ConfigError

TRIAL = Path(__file__).resolve().parent / "data" / "trial"


def _trial(name, uncertainty=None):
    data = tomllib.loads((TRIAL / f"{name}.toml").read_text())
    if uncertainty is not None:
        data["uncertainty"] = uncertainty
    return config.from_dict(data, source=f"{name}.toml")


def _largest_principal_moment(sc):
    I = np.array([[sc.Ix, -sc.Ixy, -sc.Ixz], [-sc.Ixy, sc.Iy, -sc.Iyz],
                  [-sc.Ixz, -sc.Iyz, sc.Iz]])
    return float(np.max(np.linalg.eigvalsh(I)))


def test_products_set_in_uncertainty_make_the_corners():
    """Ixy relative (10 %, nominal 0.03) and Iyz absolute 0 on the
    microsatellite: six names, 64 corners, Ixy at 0.03 (1 +- 0.1), Iyz at its
    nominal; the corners equal those enumerated here."""
    sc = _trial("microsat", {"Ixy": 0.1, "Iyz_absolute": 0.0})
    names = ("Ix", "Iy", "Iz", "Ixz", "h", "Ixy")
    assert tune.box_names(sc) == names
    P, H, signs = tune.corners(sc)
    assert len(P) == 64 == 2 ** len(names)
    rel = {"Ix": 0.05, "Iy": 0.05, "Iz": 0.05, "Ixz": 0.20, "h": 0.10, "Ixy": 0.1}
    want = []
    for sg in itertools.product((-1.0, 1.0), repeat=6):
        v = {n: getattr(sc, n) * (1 + s * rel[n]) for n, s in zip(names, sg)}
        want.append([v["Ix"], v["Iy"], v["Iz"], v["Ixy"], v["Ixz"], sc.Iyz, sc.omega_0, 1.0,
                     v["h"]])
    np.testing.assert_allclose(np.column_stack([P, H]), want, rtol=1e-15, atol=0)
    assert tune.box_defaults(sc) == ()


def test_unset_products_keep_their_defaults():
    """Without [uncertainty] the products get the defaults: relative as
    Ixz's for a non-zero nominal (microsatellite), absolute, 1 % of the
    largest principal moment, for a zero one (GEO trial); the text marks them."""
    ms, geo = _trial("microsat"), _trial("geo_negative")
    rel, ab = tune.box_widths(ms)
    assert (rel["Ixy"], rel["Iyz"], ab) == (0.2, 0.2, {})
    rel, ab = tune.box_widths(geo)
    assert "Ixy" not in rel and ab == pytest.approx(
        {"Ixy": 0.01 * _largest_principal_moment(geo), "Iyz": 0.01 * _largest_principal_moment(geo)},
        rel=1e-12)
    assert tune.box_defaults(geo) == ("Ixy", "Iyz")
    text = tune.box_text(rel, ab, tune.box_defaults(geo))
    assert f"Ixy ±{ab['Ixy']:.4g} (absolute, default)" in text
    # an absolute width set in the file replaces the default, and is listed as set
    g5 = _trial("geo_negative", {"Ixy_absolute": 5.0})
    assert tune.box_widths(g5)[1] == pytest.approx({"Ixy": 5.0, "Iyz": ab["Iyz"]}, rel=1e-12)
    assert sorted(set(tune.corners(g5)[0][:, 3])) == [-5.0, 5.0]
    assert tune.box_defaults(g5) == ("Iyz",)


@pytest.mark.parametrize("unc, needle", [
    ({"Iyz": 0.1}, "relative half-width but the nominal Iyz is 0.*Iyz_absolute"),
    ({"Ixy": 0.1, "Ixy_absolute": 0.01}, "give Ixy .relative. or Ixy_absolute .absolute., "
                                         "not both"),
    ({"Ixy_absolute": -1.0}, "Ixy_absolute must be an absolute half-width >= 0"),
    ({"Ixy": 1.5}, "Ixy must be a relative half-width in"),
])
def test_bad_product_widths_are_one_clear_error(unc, needle):
    with pytest.raises(ConfigError, match=needle):
        _trial("geo_negative" if "Iyz" in unc or "Ixy_absolute" in unc else "microsat", unc)


def test_products_on_the_paper_model_are_refused():
    data = tomllib.loads(config.example_path("paper").read_text())
    data["uncertainty"]["Ixy_absolute"] = 0.1
    with pytest.raises(ConfigError, match="general model only"):
        config.from_dict(data, source="p.toml")
    data["uncertainty"]["Ixy_absolute"] = 0.0          # a zero width takes it out: accepted
    assert tune.box_names(config.from_dict(data, source="p.toml")) == tune.BOX


@pytest.mark.slow
def test_tune_lists_the_box_it_used(monkeypatch):
    """tune's text, JSON (box, uncertainty, uncertainty_absolute, corners;
    the schema's parts) and the tuned_poles.png titles give the 64-corner box
    of the file (the sampled re-check is not this test's: stubbed out)."""
    from derive.analysis.report import figures
    from derive.analysis.sim import simulate
    monkeypatch.setattr(simulate, "check_sampled", lambda *a, **k: None)
    sc = _trial("microsat", {"Ixy": 0.1, "Iyz_absolute": 0.0})
    r = tune.tune(sc, budget=tune.MIN_BUDGET, regions=["k+,knut=0"])
    j = json.loads(json.dumps(r.to_json()))
    assert j["box"] == ["Ix", "Iy", "Iz", "Ixz", "h", "Ixy"]
    assert j["corners"] == 64 == len(tune.corners(sc)[0])
    assert j["uncertainty"]["Ixy"] == 0.1 and "Iyz" not in j["uncertainty"]
    assert j["uncertainty_absolute"] == {"Iyz": 0.0}
    schema = json.loads(resources.files("derive").joinpath("schemas", "tune.schema.json")
                        .read_text())["properties"]
    for key in ("box", "uncertainty", "uncertainty_absolute", "corners"):
        jsonschema.validate(j[key], schema[key])
    whole = json.loads(resources.files("derive").joinpath("schemas", "tune.schema.json")
                       .read_text())
    j["sampled_law"] = None                        # stubbed out here; null is in the schema
    assert j["best_baseline"] is None              # no configured design stable: the nulls
    jsonschema.validate(j, whole)
    head = next(ln for ln in tune.format_result(r).splitlines() if "design (worst case" in ln)
    assert "the 64 corners of" in head and "Ixy ±10%" in head and "(default)" not in head
    comparison = figures.tuned_comparison(sc, r)
    top, sup = figures.tuned_poles_titles(r, figures.compared_text(comparison))
    assert "64 corners" in top and "32" not in top and "Ixy ±10%" in sup
    fig = figures.draw_tuned_poles(sc, comparison)
    assert fig.axes[0].get_title() == top and fig._suptitle.get_text() == sup
    figures._plt().close(fig)


def test_the_docs_count_the_corners():
    """The tune page's template computes the corner count (no typed 32)."""
    text = (Path(__file__).resolve().parents[1] / "docs" / "templates" / "tune.md.j2").read_text()
    assert "32 corners" not in text and "{{ t.corners }} corners" in text
