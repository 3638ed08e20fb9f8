"""The JSON contracts: ``derive/schemas/analyze.schema.json`` and
``tune.schema.json`` (shipped in the package) validate the outputs of
``analyze --json`` on every bundled example and of ``tune --json`` (the
damping and the pointing objectives, at a small budget: the keys do not
depend on it); a required key removed or a type changed fails the
validation."""
import copy
import json
from importlib import resources

import jsonschema
import pytest

from pathlib import Path

from derive.analysis.plant import config
from test_cli import run

#: The microsatellite of the first-design trial (issue 20): products of
#: inertia, no stable configured design, no critical gain: its outputs carry
#: the nulls (its tune JSON: tests/test_uncertainty_box.py).
TRIAL = Path(__file__).resolve().parent / "data" / "trial"


def _schema(name):
    return json.loads(resources.files("derive").joinpath("schemas", name).read_text())


@pytest.fixture(scope="module")
def analyze_outputs():
    out = {}
    files = {ex: config.example_path(ex) for ex in config.EXAMPLES}
    files["microsat"] = TRIAL / "microsat.toml"
    for ex, path in files.items():
        r = run("analyze", "--config", str(path), "--json")
        assert r.returncode == 0, r.stderr
        out[ex] = json.loads(r.stdout)
    return out


def test_schemas_are_valid_draft_2020_12():
    for name in ("analyze.schema.json", "tune.schema.json"):
        jsonschema.Draft202012Validator.check_schema(_schema(name))


@pytest.mark.slow
def test_analyze_outputs_follow_the_schema(analyze_outputs):
    v = jsonschema.Draft202012Validator(_schema("analyze.schema.json"))
    for ex, d in analyze_outputs.items():
        errors = [f"{'/'.join(map(str, e.path))}: {e.message}" for e in v.iter_errors(d)]
        assert not errors, (ex, errors[:5])


@pytest.mark.slow
def test_the_schema_rejects_a_missing_key_or_a_changed_type(analyze_outputs):
    v = jsonschema.Draft202012Validator(_schema("analyze.schema.json"))
    d = copy.deepcopy(analyze_outputs["paper"])
    del d["pd"]["k_stable_range"]
    assert not v.is_valid(d)
    d = copy.deepcopy(analyze_outputs["paper"])
    d["nutation_frequency"] = "0.0278"
    assert not v.is_valid(d)


@pytest.mark.slow
@pytest.mark.parametrize("args", [("--config", "paper"),
                                  ("--config", "geo_solar", "--objective", "pointing")])
def test_tune_outputs_follow_the_schema(args):
    args = [str(config.example_path(a)) if a in config.EXAMPLES else
            str(TRIAL / f"{a}.toml") if (TRIAL / f"{a}.toml").exists() else a for a in args]
    r = run("tune", *args, "--budget", "120", "--json")     # the keys of any budget
    assert r.returncode == 0, r.stderr
    v = jsonschema.Draft202012Validator(_schema("tune.schema.json"))
    errors = [f"{'/'.join(map(str, e.path))}: {e.message}" for e in v.iter_errors(json.loads(r.stdout))]
    assert not errors, errors[:5]
