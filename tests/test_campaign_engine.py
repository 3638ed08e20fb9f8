"""The campaign engine (derive/campaign/engine.py, outputs.py, cli.py): the
same table, bit for bit, from 1 and 2 local workers, from a real dask
scheduler and worker on localhost, and from a killed then resumed campaign;
the summary's percentiles against numpy on the table; a DIR of another
campaign or an unwritable DIR refused with nothing lost; an unreachable
scheduler one error line within seconds.

The engine's tests fly :mod:`tests.support.campaign_stub` (the interface of
:mod:`derive.campaign.runs`, a cheap model); the command's tests (replay,
bad input) fly the real closed loop of a short campaign.
"""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from support import campaign_stub as stub

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(ROOT / "tests")])}


def _fly(job, out, **kw):
    from derive.campaign import engine
    engine.prepare(out, job.campaign.fingerprint(job.sc), kw.pop("resume", False), {})
    engine.execute(job, out, progress=None, **kw)
    return engine.read_table(job, out)


def test_plan_covers_every_run_once_and_skips_done_chunks():
    from derive.campaign import engine
    assert engine.chunk_size(1000, 2) == 125 and engine.chunk_size(3, 2) == 1
    assert engine.chunk_size(10 ** 6, 2) == 256
    p = engine.plan(10, 3, done=[(3, 5)])
    assert p == [(0, 2), (6, 8), (9, 9)]
    cover = sorted(i for a, b in p + [(3, 5)] for i in range(a, b + 1))
    assert cover == list(range(10))


@pytest.mark.slow
def test_one_and_two_local_workers_give_the_same_table(tmp_path):
    job = stub.job(runs=40, seed=11, fail_every=13)
    t1 = _fly(job, tmp_path / "w1", workers=1)
    t2 = _fly(job, tmp_path / "w2", workers=2)
    assert t1.num_rows == 40 and t1.column_names == list(job.columns)
    assert t1.equals(t2)
    assert t1.column("run").to_pylist() == list(range(40))
    # each row is the run's own draw: the stub flown alone gives row 17
    row, _ = stub.run_one(None, job.campaign, None, 17)
    assert {c: t1.column(c)[17].as_py() for c in job.columns} == row


@pytest.mark.slow
def test_summary_percentiles_and_worst_runs_follow_numpy_on_the_table(tmp_path):
    from derive.campaign import outputs
    job = stub.job(runs=40, seed=2, fail_every=7)
    tab = _fly(job, tmp_path / "d", workers=1)
    s = outputs.summary(tab, job.campaign, job.outcomes, "fp")
    code = np.array(tab.column("code").to_pylist())
    assert s["runs"] == 40 and s["failed"] == int(np.sum(code != 0)) == 5
    assert s["failed_runs"] == [6, 13, 20, 27, 34] and s["seed"] == 2
    for name in job.outcomes[:-1]:
        v = np.array(tab.column(name).to_pylist())
        ref = np.percentile(v[code == 0], [50, 95, 99.73])
        got = [s["percentiles"][name][k] for k in ("50", "95", "99.73")]
        assert np.allclose(got, ref, rtol=1e-14, atol=0)
        j = int(np.argmax(np.abs(v)))
        assert s["worst"][name][0] == {"run": j, "value": v[j]}
    assert "code" not in s["percentiles"]


def test_the_table_is_written_as_parquet_and_csv(tmp_path):
    from derive.campaign import outputs
    job = stub.job(runs=12, seed=4)
    out = tmp_path / "d"
    tab = _fly(job, out, workers=1)
    outputs.write_table(tab, out, csv=True)
    import pyarrow.parquet as pq
    assert pq.read_table(out / "runs.parquet").equals(tab)
    lines = (out / "runs.csv").read_text().splitlines()
    assert len(lines) == 13 and lines[0].replace('"', "").split(",") == list(job.columns)
    assert not list(out.rglob(".*tmp*"))


def test_another_campaign_in_dir_is_refused_and_nothing_is_lost(tmp_path):
    from derive.campaign import engine
    from derive.errors import InputError
    job = stub.job(runs=8, seed=1)
    out = tmp_path / "d"
    _fly(job, out, workers=1)
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    other = stub.job(runs=8, seed=2)
    with pytest.raises(InputError, match="another campaign"):
        engine.prepare(out, other.campaign.fingerprint(None), False, {})
    with pytest.raises(InputError, match="another campaign"):
        engine.prepare(out, other.campaign.fingerprint(None), True, {})
    with pytest.raises(InputError, match="--resume"):
        engine.prepare(out, job.campaign.fingerprint(job.sc), False, {})
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


def test_unwritable_dir_is_an_output_error(tmp_path):
    from derive.campaign import engine
    from derive.errors import OutputError
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputError, match="--out"):
        engine.prepare(tmp_path / "file" / "d", "f" * 64, False, {})
    with pytest.raises(OutputError, match="not a folder"):
        engine.prepare(tmp_path / "file", "f" * 64, False, {})
    assert (tmp_path / "file").read_text() == "x"


_DRIVER = """
import sys, time
from support import campaign_stub as stub
from derive.campaign import engine
job = stub.job(runs={runs}, seed=7, duration=400.0)
if sys.argv[2] == "slow":
    run_one = job.run_one
    def slow(*a, **k):
        time.sleep(0.05)
        return run_one(*a, **k)
    import dataclasses
    job = dataclasses.replace(job, run_one=slow)
engine.prepare(sys.argv[1], job.campaign.fingerprint(job.sc), sys.argv[3] == "resume", {{}})
engine.execute(job, sys.argv[1], workers=1, resume=sys.argv[3] == "resume", progress=None)
"""


@pytest.mark.slow
def test_a_killed_campaign_resumed_gives_the_same_table(tmp_path):
    from derive.campaign import engine
    runs = 60
    script = tmp_path / "driver.py"
    script.write_text(_DRIVER.format(runs=runs))
    out = tmp_path / "killed"
    p = subprocess.Popen([sys.executable, str(script), str(out), "slow", "new"], cwd=ROOT,
                         env=ENV)
    try:
        deadline = time.time() + 60
        while not engine.done_chunks(out) and time.time() < deadline and p.poll() is None:
            time.sleep(0.02)
        p.send_signal(signal.SIGKILL)
    finally:
        p.wait()
    first = engine.done_chunks(out)
    assert 1 <= len(first) < len(engine.plan(runs, engine.chunk_size(runs, 1)))
    kept = {c: (out / "chunks" / f"{c[0]:08d}-{c[1]:08d}.parquet").read_bytes() for c in first}
    subprocess.run([sys.executable, str(script), str(out), "fast", "resume"], cwd=ROOT, env=ENV,
                   check=True)
    job = stub.job(runs=runs, seed=7, duration=400.0)
    assert all((out / "chunks" / f"{a:08d}-{b:08d}.parquet").read_bytes() == v
               for (a, b), v in kept.items())
    assert engine.read_table(job, out).equals(_fly(job, tmp_path / "whole", workers=1))


@pytest.fixture
def dask_cluster(tmp_path):
    """A dask scheduler and one worker (one thread) on localhost, as
    subprocesses importing this checkout; yields the scheduler's address."""
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    sfile = tmp_path / "scheduler.json"
    procs = [subprocess.Popen(dask + ["--scheduler-file", str(sfile), "--host", "127.0.0.1",
                                      "--port", "0", "--no-dashboard"],
                              cwd=ROOT, env=ENV, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)]
    try:
        deadline = time.time() + 60
        while not sfile.is_file() and time.time() < deadline:
            time.sleep(0.1)
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file", str(sfile),
             "--nworkers", "1", "--nthreads", "1", "--no-dashboard", "--no-nanny",
             "--local-directory", str(tmp_path / "worker")],
            cwd=ROOT, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        yield json.loads(sfile.read_text())["address"]
    finally:
        for p in reversed(procs):       # this test's own processes, by their ids
            p.kill()
            p.wait()


@pytest.mark.slow
def test_a_dask_cluster_gives_the_same_table(tmp_path, dask_cluster):
    from derive.campaign import engine
    client = engine.connect(dask_cluster, timeout=30.0)
    try:
        client.wait_for_workers(1, timeout=60)
        job = stub.job(runs=30, seed=9, fail_every=11)
        t = _fly(job, tmp_path / "dask", client=client)
    finally:
        client.close()
    assert t.equals(_fly(job, tmp_path / "local", workers=1))


# ---------------------------------------------------------------------------
# The command, on the real closed loop of a short campaign
# ---------------------------------------------------------------------------

MC = """
[montecarlo]
runs = 24
seed = 5
duration = 300.0
settle = 100.0

[montecarlo.dispersion]
h = {{ sigma = 0.05, relative = true }}
phi0 = {{ sigma = {phi0} }}
{extra}
[montecarlo.noise]
theta = {{ sigma = 1e-4, bias_sigma = 5e-5 }}
"""


def _config(tmp, name="mc.toml", phi0="1e-3", extra=""):
    text = (ROOT / "tests" / "data" / "trial" / "geo_negative.toml").read_text()
    p = Path(tmp) / name
    p.write_text(text + MC.format(phi0=phi0, extra=extra))
    return p


def _main(argv, capsys):
    from derive.__main__ import main
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def test_a_campaign_that_disperses_nothing_is_refused(tmp_path, capsys):
    """A file without dispersions or noise would fly the same run N times:
    one line saying so (and what flies one run), exit 2, no folder made."""
    cfg = tmp_path / "plain.toml"
    cfg.write_text((ROOT / "tests" / "data" / "trial" / "geo_negative.toml").read_text())
    rc, out, err = _main(["montecarlo", "--config", cfg, "--out", tmp_path / "mc"], capsys)
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and "every run would be the same" in lines[0], err
    assert not (tmp_path / "mc").exists()


@pytest.fixture(scope="module")
def campaign_dir(tmp_path_factory):
    """A 24-run campaign flown by the command on 2 local workers."""
    from derive.__main__ import main
    tmp = tmp_path_factory.mktemp("mc")
    cfg = _config(tmp)
    out = tmp / "out"
    assert main(["montecarlo", "--config", str(cfg), "--out", str(out), "--workers", "2",
                 "--csv"]) == 0
    return cfg, out


def _files(d):
    return {p: p.read_bytes() for p in Path(d).rglob("*") if p.is_file()}


@pytest.mark.slow
def test_the_command_writes_the_table_summary_and_figures(campaign_dir, capsys):
    import pyarrow.parquet as pq
    from derive.campaign import runs
    cfg, out = campaign_dir
    tab = pq.read_table(out / "runs.parquet")
    assert tab.column_names == ["run", "h", "phi0", *runs.OUTCOMES]
    assert tab.column("run").to_pylist() == list(range(24))
    for name in ("runs.csv", "summary.json", "outcomes.png", "outcomes.csv", "envelopes.png",
                 "envelopes.csv", "campaign.json"):
        assert (out / name).is_file(), name
    from derive.campaign import engine
    env = (out / "envelopes.csv").read_text().splitlines()
    assert len(env) == 1 + engine.HISTORY_POINTS and env[0].startswith("t_s,psi_abs_p50_deg")
    s = json.loads((out / "summary.json").read_text())
    assert s["runs"] == 24 and s["seed"] == 5 and s["failed"] == 0
    v = np.array(tab.column("phi_end").to_pylist())
    assert s["percentiles"]["phi_end"]["95"] == pytest.approx(np.percentile(v, 95), rel=1e-14)
    import jsonschema
    from importlib import resources
    schema = json.loads(resources.files("derive").joinpath("schemas", "montecarlo.schema.json")
                        .read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    jsonschema.Draft202012Validator(schema).validate(s)
    # --resume of the finished campaign flies nothing and prints the same object
    rc, text, err = _main(["montecarlo", "--config", cfg, "--out", out, "--resume", "--json"],
                          capsys)
    assert rc == 0 and json.loads(text) == s and "runs/s" not in err


@pytest.mark.slow
def test_replay_of_the_worst_run_reproduces_its_row(campaign_dir, capsys, tmp_path):
    import pyarrow.parquet as pq
    cfg, out = campaign_dir
    s = json.loads((out / "summary.json").read_text())
    worst = s["worst"]["phi_peak"][0]["run"]
    rc, text, _ = _main(["montecarlo", "--config", cfg, "--replay", worst, "--out", tmp_path,
                         "--json"], capsys)
    assert rc == 0
    tab = pq.read_table(out / "runs.parquet")
    assert json.loads(text) == {c: tab.column(c)[worst].as_py() for c in tab.column_names}
    hist = (tmp_path / f"replay_{worst}.csv").read_text().splitlines()
    assert hist[1] == "t,psi,phi,theta" and len(hist) > 20
    assert float(hist[-1].split(",")[0]) == pytest.approx(300.0, abs=10.0)


@pytest.mark.slow
def test_resume_completes_a_campaign_with_its_chunks_kept(campaign_dir, capsys, tmp_path):
    import shutil
    import pyarrow.parquet as pq
    cfg, out = campaign_dir
    part = tmp_path / "part"
    shutil.copytree(out, part)
    chunks = sorted((part / "chunks").glob("*.parquet"))
    for p in chunks[1:]:
        p.unlink()
    (part / "runs.parquet").unlink()
    kept = chunks[0].read_bytes()
    rc, _, _ = _main(["montecarlo", "--config", cfg, "--out", part, "--workers", "1",
                      "--resume"], capsys)
    assert rc == 0 and chunks[0].read_bytes() == kept
    whole = pq.read_table(out / "runs.parquet")
    assert pq.read_table(part / "runs.parquet").equals(whole)
    # the run count is not part of the fingerprint: a campaign grows with --resume --runs
    small = tmp_path / "small"
    assert _main(["montecarlo", "--config", cfg, "--out", small, "--runs", 10, "--workers",
                  1], capsys)[0] == 0
    assert pq.read_table(small / "runs.parquet").equals(whole.slice(0, 10))
    assert _main(["montecarlo", "--config", cfg, "--out", small, "--resume", "--workers", 1],
                 capsys)[0] == 0
    assert pq.read_table(small / "runs.parquet").equals(whole)


@pytest.mark.parametrize("case", ["negative sigma", "unknown parameter", "runs 0",
                                  "unreachable scheduler", "unwritable DIR",
                                  "another campaign", "this campaign without --resume"])
def test_bad_input_is_one_error_line_and_loses_nothing(case, campaign_dir, capsys, tmp_path,
                                                      monkeypatch):
    from derive.campaign import engine
    monkeypatch.setattr(engine.connect, "__defaults__", (0.5,))     # the wait for a scheduler
    cfg, out = campaign_dir
    before = _files(out)
    argv = ["montecarlo", "--config", cfg, "--out", tmp_path / "new"]
    match = {"negative sigma": "sigma", "unknown parameter": "foo", "runs 0": "runs",
             "unreachable scheduler": "--scheduler", "unwritable DIR": "--out",
             "another campaign": "another campaign", "this campaign without --resume":
             "--resume"}[case]
    if case == "negative sigma":
        argv[2] = _config(tmp_path, phi0="-1e-3")
    elif case == "unknown parameter":
        argv[2] = _config(tmp_path, extra="foo = { sigma = 1.0 }\n")
    elif case == "runs 0":
        argv += ["--runs", "0"]
    elif case == "unreachable scheduler":
        argv += ["--scheduler", "tcp://127.0.0.1:9"]
    elif case == "unwritable DIR":
        (tmp_path / "file").write_text("x")
        argv[4] = tmp_path / "file" / "d"
    else:
        argv[4] = out
        if case == "another campaign":
            argv += ["--seed", "6", "--resume"]
    t = time.perf_counter()
    rc, text, err = _main(argv, capsys)
    assert rc == 2 and text == ""
    assert len(err.splitlines()) == 1 and err.startswith("error: ") and match in err, err
    assert time.perf_counter() - t < 10.0
    assert _files(out) == before
    assert not (tmp_path / "new").exists()


def test_the_docs_campaign_flies_the_bundled_geo_solar_case():
    import tomllib
    docs = tomllib.loads((ROOT / "docs" / "montecarlo_geo_solar.toml").read_text())
    bundled = tomllib.loads((ROOT / "derive" / "analysis" / "data" / "geo_solar.toml")
                            .read_text())
    assert "montecarlo" in docs and {k: v for k, v in docs.items() if k != "montecarlo"} == bundled


def test_progress_is_a_line_per_tenth_or_one_line_rewritten_on_a_terminal():
    import io
    from derive.campaign import engine
    s = io.StringIO()
    bar = engine.Progress(100, 0, s)
    for _ in range(50):
        bar.add(2)
    lines = s.getvalue().splitlines()
    assert len(lines) == 10 and lines[-1].startswith("montecarlo: 100/100 runs (100 %)")
    assert all("runs/s, ETA" in ln for ln in lines)

    class Tty(io.StringIO):
        def isatty(self):
            return True
    t = Tty()
    bar = engine.Progress(10, 4, t)
    for _ in range(6):
        bar.add(1)
    text = t.getvalue()
    assert text.count("\r") == 6 and text.count("\n") == 1
    assert text.split("\r")[-1].startswith("montecarlo: 10/10 runs (100 %)")


def test_the_campaign_dependencies_are_declared_and_its_package_shipped():
    import re
    import tomllib
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    deps = {re.match(r"[A-Za-z0-9_.-]+", r).group(0).lower() for r in
            project["project"]["dependencies"]}
    assert {"dask", "distributed", "pyarrow"} <= deps
    assert "derive.campaign" in project["tool"]["setuptools"]["packages"]
