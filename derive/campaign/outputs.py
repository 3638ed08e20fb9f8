"""What a finished campaign writes into DIR: the table, its summary, the figures.

* ``runs.parquet`` (``runs.csv``): one row per run, in run order.
* ``summary.json`` (:func:`summary`): the run and failure counts, the seed,
  the 50/95/99.73 % percentiles of every outcome over the runs that ended
  without an error code, the worst runs of each outcome (largest magnitude)
  by index for ``--replay``.
* ``outcomes.png`` (histograms of the outcomes) and ``envelopes.png`` (the
  50/95/99.73 % percentiles over the stored runs of ``|psi|, |phi|,
  |theta|`` against time), each with its ``.csv`` beside it
  (:func:`derive.analysis.report.figure_files.write`).
"""
import json
import math
import os
from pathlib import Path

import numpy as np

from derive.errors import OutputError

#: The percentiles of the summary and of the envelopes, %.
PERCENTILES = (50.0, 95.0, 99.73)
#: Worst runs listed per outcome.
WORST = 5


def _key(p):
    return f"{p:g}"


def _write_text(path, text):
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    except OSError as e:
        raise OutputError(f"cannot write {path}: {e.strerror or e}") from None
    return path


def write_table(tab, out, csv=False):
    """``runs.parquet`` (and ``runs.csv``) of the table ``tab`` in ``out``."""
    import pyarrow.csv as pcsv
    import pyarrow.parquet as pq
    out = Path(out)
    paths = [out / "runs.parquet"]
    tmp = out / f".runs.parquet.tmp{os.getpid()}"
    try:
        pq.write_table(tab, tmp)
        os.replace(tmp, paths[0])
        if csv:
            paths.append(out / "runs.csv")
            tmp = out / f".runs.csv.tmp{os.getpid()}"
            pcsv.write_csv(tab, tmp)
            os.replace(tmp, paths[1])
    except OSError as e:
        raise OutputError(f"cannot write {tmp.name[1:].rsplit('.tmp', 1)[0]} in {out}: "
                          f"{e.strerror or e}") from None
    return paths


def _finite(v):
    return None if not math.isfinite(v) else float(v)


def summary(tab, campaign, outcomes, fingerprint):
    """The summary object of the table ``tab`` (a pyarrow Table)."""
    code = tab.column("code").to_numpy()
    ok = code == 0
    pct, worst = {}, {}
    for name in outcomes:
        if name == "code":
            continue
        v = tab.column(name).to_numpy().astype(float)
        good = v[ok & np.isfinite(v)]
        pct[name] = {_key(p): (_finite(q) if good.size else None)
                     for p, q in zip(PERCENTILES, np.percentile(good, PERCENTILES)
                                     if good.size else [math.nan] * len(PERCENTILES))}
        mag = np.where(np.isfinite(v), np.abs(v), -np.inf)
        order = np.argsort(-mag, kind="stable")[:WORST]
        worst[name] = [{"run": int(tab.column("run")[int(j)].as_py()), "value": float(v[j])}
                       for j in order if math.isfinite(v[j])]
    runs = tab.column("run").to_numpy()
    return {"runs": int(tab.num_rows), "failed": int(np.count_nonzero(~ok)),
            "seed": int(campaign.seed), "duration": float(campaign.duration),
            "settle": float(campaign.settle), "fingerprint": fingerprint,
            "columns": list(campaign.columns()), "percentiles": pct, "worst": worst,
            "failed_runs": [int(r) for r in runs[~ok][:100]]}


def write_summary(obj, out):
    return _write_text(Path(out) / "summary.json", json.dumps(obj, indent=2) + "\n")


def _hist_figure(tab, outcomes):
    from derive.analysis.report import figure_files as ff
    plt = ff.plt()
    names = [n for n in outcomes if n != "code"]
    ncol = 3
    nrow = -(-len(names) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(11, 2.4 * nrow), squeeze=False)
    data = []
    for ax, name in zip(axes.flat, names):
        v = tab.column(name).to_numpy().astype(float)
        v = v[np.isfinite(v)]
        counts, edges = np.histogram(v, bins=30) if v.size else (np.zeros(0), np.zeros(1))
        if v.size:
            ax.stairs(counts, edges, fill=True, alpha=0.7)
        ax.set_title(name, fontsize=9)
        ax.tick_params(labelsize=7)
        data += [(f"{name}_bin_low", edges[:-1]), (f"{name}_bin_high", edges[1:]),
                 (f"{name}_count", counts)]
    for ax in list(axes.flat)[len(names):]:
        ax.set_visible(False)
    fig.suptitle(f"{tab.num_rows} runs: the outcomes", fontsize=10)
    fig.tight_layout()
    return fig, data


def _envelope_figure(hist):
    from derive.analysis.report import figure_files as ff
    plt = ff.plt()
    t, ang, runs = hist
    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    data = [("t_s", t)]
    for ax, name in zip(axes, ("psi", "phi", "theta")):
        a = np.degrees(np.abs(ang[name]))
        env = np.percentile(a, PERCENTILES, axis=0)
        for p, e in zip(PERCENTILES, env):
            ax.plot(t, e, lw=1.0, label=f"{_key(p)} %")
            data.append((f"{name}_abs_p{_key(p)}_deg", e))
        ax.set_ylabel(f"|{name}| (deg)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"percentile envelopes of the attitude over {len(runs)} stored runs",
                 fontsize=10)
    fig.tight_layout()
    return fig, data


def write_figures(tab, hist, outcomes, out, prog=lambda msg: None):
    """``outcomes.png`` and, when histories are stored, ``envelopes.png``,
    each with its ``.csv``; returns the PNG paths."""
    from derive.analysis.report import figure_files as ff
    out = Path(out)
    fig, data = _hist_figure(tab, outcomes)
    paths = [ff.write(fig, out, "outcomes.png", prog, data)]
    if hist is not None:
        fig, data = _envelope_figure(hist)
        paths.append(ff.write(fig, out, "envelopes.png", prog, data))
    return paths
