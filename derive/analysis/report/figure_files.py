"""What every figure file needs: matplotlib without a screen, the PNG and
the CSV beside it (the numbers the figure draws, a column per series),
paths shown relative to the working directory, and the timed progress
lines. Used by :mod:`derive.analysis.report.figures` and
:mod:`derive.analysis.report.figures_pointing`; knows no spacecraft."""
import time
import warnings
from pathlib import Path

import numpy as np

from derive.errors import OutputError

#: The figures of ``python -m derive figures`` (its ``--only`` names), in
#: the order they are made (:mod:`derive.analysis.report.figures`).
FIGURE_NAMES = ("fig2", "fig4", "fig5", "fig6", "fig7", "fig8", "tuned", "pointing", "loop")


def plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def display_path(p):
    """``p`` relative to the working directory when below it (no machine paths
    in logs that end up in documents)."""
    import os
    p = Path(p).resolve()
    try:
        return p.relative_to(Path(os.getcwd()).resolve()).as_posix()
    except ValueError:
        return p.as_posix()


class Progress:
    def __init__(self, stream):
        self.stream = stream
        self.t0 = time.perf_counter()

    def __call__(self, msg):
        if self.stream is not None:
            print(f"  [{time.perf_counter() - self.t0:6.1f} s] {msg}", file=self.stream, flush=True)


def save(fig, path, **kw):
    """Write ``fig`` as a PNG at the figures' common resolution and close it;
    OutputError naming the path when it cannot be written (e.g. a full disk)."""
    try:
        with warnings.catch_warnings():
            # matplotlib's note that placing a legend at loc="best" is slow
            # (a machine-load effect, with a source path in it): not for users
            warnings.filterwarnings("ignore", message="Creating legend with loc")
            fig.savefig(path, dpi=130, **kw)
    except OSError as e:
        raise OutputError(f"cannot write {display_path(path)}: {e.strerror or e}") from None
    finally:
        plt().close(fig)
    return path


def save_csv(path, columns):
    """Write the numbers a figure draws as CSV at ``path``: ``columns`` is
    ``[(name, values)]``, one column per drawn series under a header line
    of the names; a shorter column ends in empty cells. OutputError naming
    the path when it cannot be written."""
    cols = [(n, np.ravel(np.asarray(v, float))) for n, v in columns]
    rows = max((v.size for _, v in cols), default=0)
    lines = [",".join(n for n, _ in cols)]
    for i in range(rows):
        lines.append(",".join(f"{v[i]:.10g}" if i < v.size else "" for _, v in cols))
    try:
        Path(path).write_text("\n".join(lines) + "\n")
    except OSError as e:
        raise OutputError(f"cannot write {display_path(path)}: {e.strerror or e}") from None
    return Path(path)


def root_columns(gain, values, roots):
    """CSV columns of a root locus: the gain, then the real and imaginary
    part of each root (``root1_re, root1_im, ...``) at every gain value."""
    roots = np.atleast_2d(roots)
    cols = [(gain, values)]
    for j in range(roots.shape[1]):
        cols += [(f"root{j + 1}_re", roots[:, j].real), (f"root{j + 1}_im", roots[:, j].imag)]
    return cols


def write(fig, out, name, prog, data=None, **kw):
    """Save ``fig`` as ``out / name`` (:func:`save`), and the numbers it
    draws (``data``, see :func:`save_csv`) beside it as ``.csv``; say so."""
    path = save(fig, out / name, **kw)
    shown = [path.name]
    if data is not None:
        shown.append(save_csv(path.with_suffix(".csv"), data).name)
    prog(f"wrote {', '.join(shown)}")
    return path


def run_slug(name):
    """A run's name as a file-name part: ``"k = -0.5"`` -> ``"k_-0.5"``."""
    import re
    return re.sub(r"[^a-z0-9.+-]+", "_", str(name).lower()).strip("_") or "run"


def write_histories(figure, runs, units, fmt, prog):
    """Beside the simulation figure ``figure`` (its path), each run's time
    history (``runs`` = ``[(name, Simulation)]``) as
    ``<figure>_history_<run>.<fmt>`` (:func:`derive.analysis.sim.history.write`,
    ``fmt`` ``"csv"`` or ``"mat"``; nothing when ``fmt`` is None), in the
    units ``units``; returns the paths."""
    from derive.analysis.sim import history
    if fmt is None:
        return []
    figure = Path(figure)
    paths = [history.write(figure.with_name(f"{figure.stem}_history_{run_slug(n)}.{fmt}"), S,
                           units, title=f"{figure.name}, {n}") for n, S in runs]
    prog(f"wrote {', '.join(p.name for p in paths)}")
    return paths


def sim_columns(runs):
    """CSV columns of simulation figures: per run (``[(label, Simulation)]``)
    its time, the three angles (deg) and the wheel torque."""
    cols = []
    for label, S in runs:
        a = np.degrees(S.angles)
        cols += [(f"{label}: t_s", S.t), (f"{label}: psi_deg", a[:, 0]),
                 (f"{label}: phi_deg", a[:, 1]), (f"{label}: theta_deg", a[:, 2]),
                 (f"{label}: h_dot", S.h_dot)]
    return cols
