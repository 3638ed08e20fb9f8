"""Many runs of a campaign: where they run, what is written.

The runs ``0 .. N-1`` are split into chunks of consecutive runs
(:func:`chunk_size`); one task, :func:`run_chunk`, flies a chunk with
:func:`derive.campaign.runs.run_one` and returns its rows and the histories
of the runs below :data:`HISTORY_RUNS`. The tasks run in this process
(one worker), on a local process pool (``workers`` processes) or on an
existing ``dask.distributed`` cluster (``scheduler``): the same function
everywhere, and since run ``i`` draws from its own random stream the table
is the same bits wherever it runs.

What DIR holds (:func:`execute`):

* ``campaign.json``: the campaign's fingerprint
  (:meth:`~derive.campaign.spec.Campaign.fingerprint`); a DIR holding
  another campaign is refused.
* ``chunks/<first>-<last>.parquet`` (and ``.npz``, the chunk's stored
  histories), written as each chunk finishes, to a temporary name then
  renamed: a killed campaign leaves only whole chunks, and ``resume`` flies
  only the runs no chunk holds.
* ``runs.parquet`` (``runs.csv``), ``summary.json`` and the figures
  (:mod:`derive.campaign.outputs`), once every run is done.
"""
import json
import math
import os
import re
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from derive.errors import InputError, OutputError

#: Runs whose histories are stored (the first ones: a fixed subsample).
HISTORY_RUNS = 200
#: Points of the common time grid the stored histories are sampled on.
HISTORY_POINTS = 1001
#: The angles of the stored histories.
ANGLES = ("psi", "phi", "theta")
#: The campaign file of DIR.
CAMPAIGN_FILE = "campaign.json"
_CHUNK = re.compile(r"^(\d+)-(\d+)\.parquet$")


@dataclass(frozen=True)
class Job:
    """What every task needs: the spacecraft, the campaign, the compiled
    closed loop, the function that flies one run and the outcome names
    (:func:`job` builds it from :mod:`derive.campaign.runs`)."""
    sc: object
    campaign: object
    flight: object
    run_one: object
    outcomes: tuple

    @property
    def columns(self):
        """The table's columns: ``run``, the dispersed values, the outcomes."""
        return ("run", *self.campaign.columns(), *self.outcomes)


def job(sc, campaign):
    """The :class:`Job` of ``campaign`` on ``sc``: its closed loop compiled once."""
    from derive.campaign import runs
    return Job(sc, campaign, runs.Flight.build(sc, campaign), runs.run_one, tuple(runs.OUTCOMES))


def chunk_size(runs, workers):
    """Runs per task: about four tasks per worker (cheap scheduling, an even
    end), within [1, 256]."""
    return int(min(256, max(1, runs // (4 * max(1, workers)))))


def plan(runs, size, done=()):
    """The chunks ``(first, last)`` of size ``size`` covering the runs
    ``0 .. runs-1`` that no chunk of ``done`` holds, in run order."""
    free = np.ones(runs, bool)
    for a, b in done:
        free[a:b + 1] = False
    out, i = [], 0
    while i < runs:
        if not free[i]:
            i += 1
            continue
        j = i
        while j + 1 < runs and free[j + 1] and j + 1 - i < size:
            j += 1
        out.append((i, j))
        i = j + 1
    return out


def _grid(duration):
    return np.linspace(0.0, float(duration), HISTORY_POINTS)


def run_chunk(job, first, last):
    """Fly the runs ``first .. last`` of ``job``: returns ``(first, last,
    rows, hist)``, ``rows`` a list of row dicts in run order, ``hist`` the
    stored histories (``{"run": indices, angle: (k, HISTORY_POINTS)}``, the
    angles sampled on the common grid) of the runs below
    :data:`HISTORY_RUNS`, or None."""
    rows, keep, ang = [], [], {a: [] for a in ANGLES}
    grid = _grid(job.campaign.duration)
    for i in range(first, last + 1):
        store = i < HISTORY_RUNS
        row, h = job.run_one(job.flight, job.campaign, job.sc, i, history=store)
        rows.append(row)
        if store and h is not None:
            keep.append(i)
            t = np.asarray(h["t"], float)
            for a in ANGLES:
                ang[a].append(np.interp(grid, t, np.asarray(h[a], float)))
    hist = None
    if keep:
        hist = {"run": np.asarray(keep, np.int64), "t": grid,
                **{a: np.asarray(v) for a, v in ang.items()}}
    return first, last, rows, hist


# ---------------------------------------------------------------------------
# Chunk files
# ---------------------------------------------------------------------------

def _replace(tmp, path):
    os.replace(tmp, path)


def _temp(path):
    return path.with_name(f".{path.name}.tmp{os.getpid()}")


def schema(job):
    """The pyarrow schema of the table: ``run`` and ``code`` int64, the rest float64."""
    import pyarrow as pa
    ints = {"run", "code"}
    return pa.schema([(c, pa.int64() if c in ints else pa.float64()) for c in job.columns])


def table(job, rows):
    """The pyarrow table of ``rows`` (row dicts), columns :attr:`Job.columns`."""
    import pyarrow as pa
    sch = schema(job)
    cols = {}
    for f in sch:
        vals = [r[f.name] for r in rows]
        cols[f.name] = pa.array(vals, type=f.type)
    return pa.Table.from_pydict(cols, schema=sch)


def write_chunk(job, out, result):
    """Write a finished chunk: its histories (``.npz``), then its rows
    (``.parquet``), each to a temporary name then renamed, so that a
    present parquet file is a whole chunk."""
    import pyarrow.parquet as pq
    first, last, rows, hist = result
    d = Path(out) / "chunks"
    stem = f"{first:08d}-{last:08d}"
    try:
        if hist is not None:
            p = d / f"{stem}.npz"
            tmp = _temp(p)
            with open(tmp, "wb") as fh:
                np.savez(fh, **hist)
            _replace(tmp, p)
        p = d / f"{stem}.parquet"
        tmp = _temp(p)
        pq.write_table(table(job, rows), tmp)
        _replace(tmp, p)
    except OSError as e:
        raise OutputError(f"cannot write {p}: {e.strerror or e}") from None


def done_chunks(out):
    """``[(first, last)]`` of the whole chunks in ``out/chunks``, in run order."""
    d = Path(out) / "chunks"
    if not d.is_dir():
        return []
    found = []
    for p in d.iterdir():
        m = _CHUNK.match(p.name)
        if m:
            found.append((int(m.group(1)), int(m.group(2))))
    return sorted(found)


def _clean_temps(out):
    d = Path(out) / "chunks"
    for p in d.glob(".*.tmp*"):
        try:
            p.unlink()
        except OSError:
            pass


# ---------------------------------------------------------------------------
# DIR
# ---------------------------------------------------------------------------

def prepare(out, fingerprint, resume, meta):
    """Make ``out`` a campaign folder for ``fingerprint``: InputError when it
    holds another campaign (or this one without ``resume``), OutputError
    when it cannot be written. Nothing present is removed or changed."""
    out = Path(out)
    path = out / CAMPAIGN_FILE
    if path.is_file():
        try:
            held = json.loads(path.read_text()).get("fingerprint")
        except (OSError, ValueError, AttributeError):
            held = None
        if held != fingerprint:
            raise InputError(f"--out {out}: holds another campaign ({path.name} fingerprint "
                             f"{str(held)[:12]}..., this one {fingerprint[:12]}...); "
                             "choose another --out")
        if not resume:
            raise InputError(f"--out {out}: holds this campaign already "
                             f"({len(done_chunks(out))} chunk(s)); pass --resume to complete it "
                             "or choose another --out")
        return
    if out.exists() and not out.is_dir():
        raise OutputError(f"--out {out}: exists and is not a folder")
    if done_chunks(out):
        raise InputError(f"--out {out}: holds chunks of a campaign without {CAMPAIGN_FILE}; "
                         "choose another --out")
    try:
        (out / "chunks").mkdir(parents=True, exist_ok=True)
        tmp = _temp(path)
        tmp.write_text(json.dumps({"fingerprint": fingerprint, **meta}, indent=2) + "\n")
        _replace(tmp, path)
    except OSError as e:
        raise OutputError(f"--out {out}: cannot write the campaign folder: "
                          f"{e.strerror or e}") from None


# ---------------------------------------------------------------------------
# Where the tasks run
# ---------------------------------------------------------------------------

def local_cores():
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def _in_process(job, chunks):
    for a, b in chunks:
        yield run_chunk(job, a, b)


def _local_pool(job, chunks, workers):
    import concurrent.futures as cf
    import multiprocessing as mp
    ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        futures = [pool.submit(run_chunk, job, a, b) for a, b in chunks]
        try:
            for f in cf.as_completed(futures):
                yield f.result()
        finally:
            for f in futures:
                f.cancel()


_ADDRESS = re.compile(r"^(?:[a-z]+://)?(?:\[[0-9a-fA-F:.]+\]|[A-Za-z0-9_.-]+):\d{1,5}$")


def connect(address, timeout=3.0):
    """A ``distributed.Client`` of the scheduler at ``address``
    (``tcp://HOST:PORT``); InputError naming it when it is not an address or
    cannot be reached within ``timeout`` seconds."""
    if not isinstance(address, str) or not _ADDRESS.match(address):
        raise InputError(f"--scheduler {address}: not a scheduler address; expected "
                         "tcp://HOST:PORT")
    try:
        import distributed
    except ImportError as e:
        raise InputError(f"--scheduler: dask.distributed is not installed ({e})") from None
    import logging
    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    try:
        return distributed.Client(address, timeout=f"{timeout}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError, TypeError) as e:
        msg = " ".join(str(e).split()) or type(e).__name__
        raise InputError(f"--scheduler {address}: cannot reach the scheduler: {msg}") from None


def cluster_threads(client):
    """The worker threads of the cluster (at least 1)."""
    return max(1, sum(client.nthreads().values()))


def _import_error(e):
    """InputError for a cluster whose workers cannot import the toolkit
    (``e`` as the scheduler reports it), else None."""
    text = " ".join(str(e).split())
    if isinstance(e, ImportError) or "ModuleNotFoundError" in text or "ImportError" in text:
        return InputError(f"--scheduler: a worker of the cluster cannot import the toolkit "
                          f"({text}); start the workers where this derive is importable (its "
                          "folder the working directory or on PYTHONPATH)")
    return None


def _cluster(job, chunks, client):
    import distributed
    futures = []
    try:
        remote = client.scatter(job, broadcast=True)
        futures = [client.submit(run_chunk, remote, a, b, pure=False) for a, b in chunks]
        for f in distributed.as_completed(futures, loop=client.loop):
            yield f.result()
    except Exception as e:                 # noqa: BLE001  re-raised unless a worker's import
        err = _import_error(e)
        if err is None:
            raise
        raise err from None
    finally:
        client.cancel(futures)


def results(job, chunks, workers=1, client=None):
    """The chunks' results as they finish: on ``client``'s cluster, in this
    process (``workers`` 1) or on a local pool of ``workers`` processes."""
    if not chunks:
        return iter(())
    if client is not None:
        return _cluster(job, chunks, client)
    if workers <= 1 or len(chunks) == 1:
        return _in_process(job, chunks)
    return _local_pool(job, chunks, min(workers, len(chunks)))


# ---------------------------------------------------------------------------
# Progress
# ---------------------------------------------------------------------------

class Progress:
    """Runs done of the total, runs per second and the time left on
    ``stream``: one line rewritten (``\\r``) on a terminal, else a line per
    tenth of the campaign."""

    def __init__(self, total, done=0, stream=None):
        self.total, self.done, self.start = total, done, done
        self.stream = stream
        self.tty = bool(stream is not None and getattr(stream, "isatty", lambda: False)())
        self.t0 = time.perf_counter()
        self.tenth = (10 * done) // max(1, total)

    def line(self):
        dt = time.perf_counter() - self.t0
        rate = (self.done - self.start) / dt if dt > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else math.nan
        eta = "-" if not math.isfinite(left) else f"{left:.0f} s"
        pct = 100.0 * self.done / max(1, self.total)
        return (f"montecarlo: {self.done}/{self.total} runs ({pct:3.0f} %), "
                f"{rate:.1f} runs/s, ETA {eta}")

    def add(self, n):
        self.done += n
        if self.stream is None:
            return
        if self.tty:
            end = "\n" if self.done >= self.total else ""
            print(f"\r{self.line()}", end=end, file=self.stream, flush=True)
            return
        tenth = (10 * self.done) // max(1, self.total)
        if tenth > self.tenth:
            self.tenth = tenth
            print(self.line(), file=self.stream, flush=True)


# ---------------------------------------------------------------------------
# The campaign
# ---------------------------------------------------------------------------

def execute(job, out, workers=None, client=None, resume=False, progress=sys.stderr):
    """Fly every run of ``job`` not yet in ``out`` and write each chunk as it
    finishes (DIR prepared by :func:`prepare`); returns the chunks flown."""
    workers = local_cores() if workers is None else int(workers)
    if workers < 1:
        raise InputError(f"--workers must be at least 1, got {workers}")
    runs = job.campaign.runs
    slots = cluster_threads(client) if client is not None else workers
    done = done_chunks(out) if resume else []
    _clean_temps(out)
    todo = plan(runs, chunk_size(runs, slots), done)
    bar = Progress(runs, runs - sum(b - a + 1 for a, b in todo), progress)
    for result in results(job, todo, workers, client):
        write_chunk(job, out, result)
        bar.add(result[1] - result[0] + 1)
    return todo


def read_table(job, out):
    """The table of the campaign's runs from ``out``'s chunks, in run order
    (a pyarrow Table; chunks of runs past ``campaign.runs``, left by a
    larger campaign of the same fingerprint, are not read); InputError when
    the chunks do not cover the runs once each."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    runs = job.campaign.runs
    used, nxt = [], 0
    for a, b in done_chunks(out):
        if a >= runs:
            break
        if a != nxt:
            break
        used.append((a, b))
        nxt = b + 1
    if nxt < runs:
        raise InputError(f"--out {out}: the chunks do not cover runs 0..{runs - 1} once each; "
                         "pass --resume to complete the campaign")
    d = Path(out) / "chunks"
    parts = [pq.read_table(d / f"{a:08d}-{b:08d}.parquet", schema=schema(job)) for a, b in used]
    return pa.concat_tables(parts).slice(0, runs)


def read_histories(out, runs=None):
    """The stored histories of ``out``'s chunks (of the runs below ``runs``
    when given): ``(t, {angle: (k, n)}, run indices)``, or None when none is
    stored."""
    d = Path(out) / "chunks"
    files = [p for p in sorted(d.glob("*.npz"))
             if runs is None or int(p.name.split("-")[0]) < runs]
    if not files:
        return None
    parts, ang, t = [], {a: [] for a in ANGLES}, None
    for p in files:
        with np.load(p) as z:
            t = z["t"]
            parts.append(z["run"])
            for a in ANGLES:
                ang[a].append(z[a])
    idx = np.concatenate(parts)
    keep = idx < (idx.max() + 1 if runs is None else runs)
    return t, {a: np.concatenate(v)[keep] for a, v in ang.items()}, idx[keep]
