"""Benchmarks of Monte Carlo campaigns (`make bench` picks up ``run()``).

Rows (name, seconds, note): the cost per simulated second of one campaign
run (the flight C in the loop, :func:`derive.campaign.runs.run_one`) and of
Basilisk flying the same closed loop (the paper's case of ``make
validate``, :func:`derive.analysis.sim.validate.fly_basilisk`; left out
when Basilisk is not installed), their ratio (goal at least 20); the
throughput of 2 local workers against 1 (goal at least 1.7 on 2 cores);
the wall time of a 1,000-run campaign of 5,000 s runs at dt = 0.5 s on
every core (goal under a minute).
"""
import dataclasses
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: The paper's case of make validate: its example and sample time.
EXAMPLE, DT = "paper", 0.5
DURATION = 5000.0
#: Simulated seconds Basilisk flies (it is slow; the cost is per second).
BASILISK_SECONDS = 500.0


def _campaign(sc, runs, duration=DURATION):
    """A campaign on ``sc``: the white measurement noise and a dispersed
    wheel momentum and initial roll, so that every run differs."""
    from derive.campaign import spec
    disp = (spec.Dispersion("h", "normal", 0.05, True), spec.Dispersion("phi0", "normal", 1e-3,
                                                                         False))
    noise = (spec.Noise("theta", 1e-4, 5e-5), spec.Noise("phi", 1e-4, 0.0))
    return spec.Campaign(runs=runs, seed=1, duration=duration, settle=duration / 2.5,
                         dispersions=disp, noise=noise, source="bench")


def _sc():
    from derive.analysis.plant import config
    sc = config.example(EXAMPLE)
    if getattr(sc, "dt", DT) != DT:
        sc = dataclasses.replace(sc, dt=DT)
    return sc


def _one_run_cost(sc):
    """Wall seconds per simulated second of one run (median of 5 runs)."""
    import statistics
    from derive.campaign import engine
    job = engine.job(sc, _campaign(sc, 5))
    job.run_one(job.flight, job.campaign, sc, 0)              # load the library
    ts = []
    for i in range(5):
        t = time.perf_counter()
        job.run_one(job.flight, job.campaign, sc, i)
        ts.append(time.perf_counter() - t)
    return statistics.median(ts) / DURATION


def _basilisk_cost(sc):
    """Wall seconds per simulated second of Basilisk flying the closed loop
    of the paper's case of make validate, or None without Basilisk."""
    from derive.analysis.sim import simulate, validate
    try:
        validate._basilisk()
    except Exception:                    # noqa: BLE001  Basilisk missing: the row is left out
        return None
    from generated import casadi_model as cm
    case = validate.Case(EXAMPLE, sc, True, False, DT)
    steps = int(BASILISK_SECONDS / DT)
    t = time.perf_counter()
    validate.fly_basilisk(case, cm.dynamics, sc.p, simulate.initial_state(sc),
                          validate.wheel_inertia(sc), steps)
    return (time.perf_counter() - t) / BASILISK_SECONDS


def _cpu():
    """Processor seconds of this process and its finished children."""
    import resource
    c = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + c.ru_utime + c.ru_stime


def _campaign_times(sc, runs, workers):
    """Wall and processor seconds (this process and its workers) of a campaign."""
    from derive.campaign import engine
    job = engine.job(sc, _campaign(sc, runs))
    with tempfile.TemporaryDirectory() as d:
        engine.prepare(d, job.campaign.fingerprint(sc), False, {})
        t, c = time.perf_counter(), _cpu()
        engine.execute(job, d, workers=workers, progress=None)
        return time.perf_counter() - t, _cpu() - c


def _campaign_time(sc, runs, workers):
    return _campaign_times(sc, runs, workers)[0]


def run():
    from derive.campaign import engine
    sc = _sc()
    rows = []
    one = _one_run_cost(sc)
    rows.append((f"one run of {DURATION:g} s", one * DURATION,
                 f"flight C in the loop, dt = {DT} s, median of 5: "
                 f"{one * 1e6:.2f} us per simulated s"))
    bsk = _basilisk_cost(sc)
    if bsk is None:
        rows.append(("Basilisk: not installed", 0.0, "no ratio (make validate installs bsk)"))
    else:
        rows.append((f"Basilisk, {BASILISK_SECONDS:g} s flown", bsk * BASILISK_SECONDS,
                     f"the paper's closed loop of make validate: {bsk * 1e6:.1f} us per "
                     "simulated s"))
        rows.append(("Basilisk / campaign run, per simulated s", bsk / one,
                     "ratio; goal >= 20"))
    n = 400                     # runs enough that the pool start (~1 s) is small beside them
    (t1, c1), (t2, c2) = (min(_campaign_times(sc, n, w) for _ in range(2)) for w in (1, 2))
    rows.append((f"{n} runs of {DURATION:g} s, 1 worker", t1, f"best of 2; {c1:.2f} s CPU"))
    rows.append((f"{n} runs of {DURATION:g} s, 2 workers", t2, f"best of 2; {c2:.2f} s CPU"))
    rows.append(("throughput 2 workers / 1", t1 / t2, "ratio; goal >= 1.7 on 2 idle cores"))
    w = engine.local_cores()
    rows.append(("1,000 runs of 5,000 s at dt = 0.5 s", _campaign_time(sc, 1000, w),
                 f"{w} workers; goal < 60 s"))
    return rows
