"""Subcommand ``montecarlo`` of ``python -m derive``: a Monte Carlo campaign.

``montecarlo --config FILE [--runs N] [--seed S] --out DIR [--workers W |
--scheduler ADDRESS] [--resume] [--json] [--csv]`` flies the campaign of the
file's ``[montecarlo]`` table (:mod:`derive.campaign.engine`) and writes its
table, summary and figures (:mod:`derive.campaign.outputs`);
``--replay I`` flies run I alone and writes its whole time history. Bad
input ends as in :mod:`derive.analysis.cli`: one line ``error: ...``, exit
status 2.
"""
import json
import sys
from pathlib import Path

from derive.errors import InputError, OutputError, ToolkitError
from derive.analysis.cli import emit


def add_subcommand(sub):
    """Register ``montecarlo`` on an argparse subparsers object."""
    m = sub.add_parser("montecarlo", help="a Monte Carlo campaign of the flight C in the loop "
                                          "(local processes or a dask cluster)")
    m.add_argument("--config", type=Path, required=True, metavar="FILE",
                   help="spacecraft TOML file with a [montecarlo] table")
    m.add_argument("--runs", type=int, default=None, metavar="N",
                   help="runs (default: the file's [montecarlo] runs)")
    m.add_argument("--seed", type=int, default=None, metavar="S",
                   help="seed of the campaign (default: the file's [montecarlo] seed)")
    m.add_argument("--duration", type=float, default=None, metavar="S",
                   help="seconds of simulated time per run (default: the file's)")
    m.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="the campaign's folder (chunks, runs.parquet, summary.json, figures)")
    where = m.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, metavar="W",
                       help="local worker processes (default: every core; 1 runs in this "
                            "process)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="run on the dask.distributed cluster of this scheduler "
                            "(tcp://HOST:PORT)")
    m.add_argument("--resume", action="store_true",
                   help="complete the campaign held in DIR (its chunks are kept)")
    m.add_argument("--replay", type=int, default=None, metavar="I",
                   help="fly run I alone, write its time history to DIR/replay_I.csv and "
                        "print its row")
    m.add_argument("--json", action="store_true", help="print summary.json's object (with "
                                                       "--replay: the row)")
    m.add_argument("--csv", action="store_true", help="also write DIR/runs.csv")


def _load(args):
    from derive.analysis.plant.config import load
    from derive.campaign import spec
    sc = load(args.config)
    campaign = spec.load(sc, runs=args.runs, seed=args.seed, duration=args.duration)
    if campaign.runs < 1:
        raise InputError(f"--runs must be at least 1, got {campaign.runs}")
    if not campaign.dispersions and not campaign.noise:
        raise InputError(f"{sc.source}: every run would be the same: [montecarlo] disperses "
                         "nothing and adds no noise (give [montecarlo.dispersion] or "
                         "[montecarlo.noise]; python -m derive simulate flies one run)")
    return sc, campaign


def _unit(name, units):
    """The unit of an outcome column in the file's ``units``."""
    if name == "hdot_peak":
        return units["torque"]
    return "-" if name == "saturated_fraction" else "rad"


def format_summary(s, paths, units):
    """The summary as text: counts, the percentiles table (each outcome's
    unit in the file's ``units``, :data:`derive.analysis.plant.config.UNITS`), the files."""
    pcts = list(next(iter(s["percentiles"].values()), {}).keys())
    lines = [f"montecarlo: {s['runs']} runs, {s['failed']} failed (code != 0), seed {s['seed']}",
             f"  {'outcome':<20}{'unit':<8}" + "".join(f"{p + ' %':>14}" for p in pcts)]
    for name, row in s["percentiles"].items():
        lines.append(f"  {name:<20}{_unit(name, units):<8}" + "".join(
            f"{'-' if v is None else format(v, '.6g'):>14}" for v in row.values()))
    worst = s["worst"].get("phi_peak") or next(iter(s["worst"].values()), [])
    if worst:
        lines.append(f"  worst phi_peak: run {worst[0]['run']} (--replay {worst[0]['run']})")
    lines.append("wrote " + ", ".join(p.name for p in paths))
    return "\n".join(lines)


def campaign(args):
    """Fly the campaign of ``args`` into ``args.out`` and print its summary."""
    from derive.campaign import engine, outputs
    sc, camp = _load(args)
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be at least 1, got {args.workers}")
    fp = camp.fingerprint(sc)
    client = engine.connect(args.scheduler) if args.scheduler else None
    try:
        engine.prepare(args.out, fp, args.resume, {"runs": camp.runs, "seed": camp.seed,
                                                   "source": str(camp.source)})
        job = engine.job(sc, camp)
        engine.execute(job, args.out, args.workers, client, args.resume)
    finally:
        if client is not None:
            client.close()
    tab = engine.read_table(job, args.out)
    paths = outputs.write_table(tab, args.out, args.csv)
    s = outputs.summary(tab, camp, job.outcomes, fp)
    paths.append(outputs.write_summary(s, args.out))
    paths += outputs.write_figures(tab, engine.read_histories(args.out, camp.runs), job.outcomes, args.out)
    emit(json.dumps(s, indent=2) if args.json else format_summary(s, paths, sc.unit_labels))
    return 0


def _write_history(path, hist, i, seed):
    from derive.analysis.sim import history
    from derive.campaign import runs
    names = list(runs.HISTORY)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        history.write_csv(tmp, [f"montecarlo --replay {i} --seed {seed}: run {i}'s history at "
                                "the controller's sample instants (angles in rad)"],
                          names, [hist[n] for n in names])
        tmp.replace(path)
    except OSError as e:
        raise OutputError(f"cannot write {path}: {e.strerror or e}") from None
    return path


def replay(args):
    """Fly run ``args.replay`` alone: its history to DIR/replay_I.csv, its
    row printed (exactly the row of the campaign's table)."""
    from derive.campaign import engine
    sc, camp = _load(args)
    i = args.replay
    if not 0 <= i < camp.runs:
        raise InputError(f"--replay must be a run of the campaign, 0 to {camp.runs - 1}, "
                         f"got {i}")
    job = engine.job(sc, camp)
    row, hist = job.run_one(job.flight, camp, sc, i, history=True)
    row = {c: int(row[c]) if c in ("run", "code") else float(row[c]) for c in job.columns}
    path = _write_history(Path(args.out) / f"replay_{i}.csv", hist, i, camp.seed)
    print(f"montecarlo: wrote {path.name}", file=sys.stderr, flush=True)
    emit(json.dumps(row, indent=2) if args.json else
          "\n".join(f"{k} = {v!r}" for k, v in row.items()))
    return 0


def run(args):
    """Run ``montecarlo``; returns the exit status (2 and one ``error:``
    line for the toolkit's errors, as :func:`derive.analysis.cli.run`)."""
    from derive.analysis.cli import fail
    try:
        return replay(args) if args.replay is not None else campaign(args)
    except ToolkitError as e:
        return fail(e)
    except BrokenPipeError:
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
