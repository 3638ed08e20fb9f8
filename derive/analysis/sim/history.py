"""A simulation's time history as numbers: CSV and MATLAB ``.mat`` files.

One writer for every simulation output (``python -m derive simulate``,
``analyze --history``, ``figures --history``). The columns (:data:`COLUMNS`)
are the time, the Euler angles (7) and the attitude quaternion, the body
rates, the wheel momentum, the pivot angle and the two commands; each has a
unit in the file's ``units`` (:data:`~derive.analysis.plant.config.UNITS`:
the model is coherent in either system, so no number is converted).

Quaternion: ``q = (q0, q1, q2, q3)``, scalar first, of the body frame
relative to the orbit frame: its rotation matrix ``R(q)`` is ``C_ob =
C_bo^T`` (``v_orbit = R(q) v_body``) with ``C_bo = R_x(psi) R_y(phi)
R_z(theta)`` of :func:`derive.model.kinematics.C_bo` (pitch, then roll, then
yaw; the orbit frame's x is the local vertical, its z the orbit normal), so ``q = q_z(theta) q_y(phi) q_x(psi)`` (Hamilton products). Its sign
follows the angles continuously (``q`` and ``-q`` are one attitude).

* CSV: ``#`` lines (the run, the quaternion's convention, each column's
  meaning), then a header naming each column with its unit, ``t [s]``, then
  the numbers at 17 significant digits (they read back exactly).
* ``.mat`` (``scipy.io.savemat``): a column vector per column under the same
  name, the struct ``units`` and ``description`` with the same field names,
  and the text ``info``.

The law's internal states (``Simulation.xc``) are not written.
"""
from pathlib import Path

import numpy as np

from derive.analysis.plant.config import UNITS
from derive.errors import InputError, OutputError

#: The file formats, by suffix.
FORMATS = ("csv", "mat")

#: ``(name, unit, description)`` of each column; a unit that is a key of
#: :data:`~derive.analysis.plant.config.UNITS` (``momentum``, ``torque``)
#: is the file's unit of that quantity.
COLUMNS = (
    ("t", "s", "time"),
    ("psi", "rad", "yaw psi, Euler angle (7) of C_bo = R_x(psi) R_y(phi) R_z(theta)"),
    ("phi", "rad", "roll phi, Euler angle (7)"),
    ("theta", "rad", "pitch theta, Euler angle (7)"),
    ("q0", "-", "attitude quaternion of the body relative to the orbit frame, scalar part"),
    ("q1", "-", "attitude quaternion, x part"),
    ("q2", "-", "attitude quaternion, y part"),
    ("q3", "-", "attitude quaternion, z part"),
    ("wx", "rad/s", "body rate relative to inertial space, body x (yaw axis)"),
    ("wy", "rad/s", "body rate relative to inertial space, body y (roll axis)"),
    ("wz", "rad/s", "body rate relative to inertial space, body z (pitch axis)"),
    ("h", "momentum", "wheel momentum"),
    ("eta", "rad", "pivot (wheel tilt) angle"),
    ("h_dot", "torque", "wheel torque command (held over each sample of the sampled law)"),
    ("eta_dot", "rad/s", "pivot rate command (0 without the tilt loop)"),
)
NAMES = tuple(c[0] for c in COLUMNS)

#: The quaternion's convention, in one line (written into every file).
QUATERNION = ("q = (q0, q1, q2, q3), scalar first, body relative to the orbit frame "
              "(x local vertical, z orbit normal): "
              "R(q) = C_bo^T with C_bo = R_x(psi) R_y(phi) R_z(theta) (orbit -> body), "
              "q = q_z(theta) q_y(phi) q_x(psi)")


def units(system):
    """``{column: unit}`` in the units ``system`` (``"SI"`` or ``"in-lbf-s"``)."""
    table = UNITS[system]
    return {n: table.get(u, u) for n, u, _ in COLUMNS}


def _product(a, b):
    """Hamilton product of quaternion arrays ``(..., 4)``, scalar first."""
    a0, av = a[..., :1], a[..., 1:]
    b0, bv = b[..., :1], b[..., 1:]
    return np.concatenate([a0 * b0 - np.sum(av * bv, axis=-1, keepdims=True),
                           a0 * bv + b0 * av + np.cross(av, bv)], axis=-1)


def _axis(angle, i):
    """Quaternions ``(N, 4)`` of rotations by ``angle`` about axis ``i``."""
    q = np.zeros(np.shape(angle) + (4,))
    q[..., 0] = np.cos(0.5 * angle)
    q[..., 1 + i] = np.sin(0.5 * angle)
    return q


def quaternion(angles):
    """Attitude quaternions ``(N, 4)`` (:data:`QUATERNION`) of the Euler
    angles ``angles`` ``(N, 3)`` = ``(psi, phi, theta)`` (rad)."""
    a = np.asarray(angles, float)
    psi, phi, theta = a[..., 0], a[..., 1], a[..., 2]
    return _product(_product(_axis(theta, 2), _axis(phi, 1)), _axis(psi, 0))


def table(S):
    """``{column: values (N,)}`` of the Simulation ``S``, in :data:`NAMES` order."""
    x = np.asarray(S.x, float)
    eta_dot = np.zeros(len(S.t)) if S.eta_dot is None else S.eta_dot
    cols = [S.t, x[:, 0], x[:, 1], x[:, 2], *quaternion(x[:, :3]).T, x[:, 3], x[:, 4],
            x[:, 5], x[:, 6], x[:, 7], S.h_dot, eta_dot]
    return {n: np.asarray(v, float).ravel() for n, v in zip(NAMES, cols)}


def check_path(path, what="--out"):
    """``(Path, format)`` of an output file: its suffix ``.csv`` or ``.mat``
    and an existing folder, checked before any simulation.

    Raises
    ------
    InputError
        For another suffix.
    OutputError
        For a folder that does not exist.
    """
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise InputError(f"{what} {path}: unknown file type {path.suffix or '(no suffix)'!r}; "
                         f"the history is written as .csv or .mat")
    if not path.parent.is_dir():
        raise OutputError(f"{what} {path}: the folder {path.parent} does not exist")
    return path, fmt


def info(S, system, title=""):
    """One line on the run: ``title``, the law that flew, the points, the units."""
    head = f"{title}: " if title else ""
    return (f"{head}{S.law_label}, {len(S.t)} points over {S.t[-1]:.6g} s, "
            f"units {system}")


def write(path, S, system, title=""):
    """Write the history of the Simulation ``S`` to ``path`` (CSV or ``.mat``
    by its suffix, :func:`check_path`) in the units ``system``; returns the path.

    Raises
    ------
    InputError, OutputError
        For an unknown suffix, or a file that cannot be written (naming it).
    """
    path, fmt = check_path(path)
    cols, u = table(S), units(system)
    text = info(S, system, title)
    try:
        (_write_csv if fmt == "csv" else _write_mat)(path, cols, u, text)
    except OSError as e:
        raise OutputError(f"cannot write {path}: {e.strerror or e}") from None
    return path


def write_csv(path, comments, header, columns):
    """The CSV of every time history: ``comments`` as ``#`` lines, the
    ``header`` names, then the ``columns`` (equal-length arrays) at 17
    significant digits, so that the numbers read back exactly."""
    lines = [f"# {c}" for c in comments] + [",".join(header)]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
        np.savetxt(f, np.column_stack(columns), fmt="%.17g", delimiter=",")


def _write_csv(path, cols, u, text):
    desc = {n: d for n, _, d in COLUMNS}
    write_csv(path, [text, QUATERNION] + [f"{n} [{u[n]}]: {desc[n]}" for n in NAMES],
              [f"{n} [{u[n]}]" for n in NAMES], [cols[n] for n in NAMES])


def _write_mat(path, cols, u, text):
    from scipy.io import savemat
    desc = {n: d for n, _, d in COLUMNS}
    savemat(path, {**cols, "units": u, "description": desc,
                   "info": f"{text}; {QUATERNION}"}, oned_as="column")


def simulate_to(sc, out, duration=None, law="continuous", points=None, progress=None):
    """``python -m derive simulate``: fly ``sc``'s design (``law``, :data:`LAWS
    <derive.analysis.sim.simulate.LAWS>`) for ``duration`` s (default its
    ``[simulation] duration``) from its ``[simulation] initial_rate`` and
    write the history to ``out`` (:func:`write`); ``points`` output points
    of the continuous law (the sampled law's are its samples). The path and
    the inputs are checked before the run. Returns ``(path, Simulation)``.

    Raises
    ------
    InputError, OutputError, NumericalError
        As :func:`check_path`, :func:`derive.analysis.sim.simulate.simulate`.
    """
    from derive.analysis.sim import simulate
    path, _ = check_path(out)
    if law == "sampled" and points is not None:
        raise InputError("--points: only for --law continuous (the sampled law's history "
                         "is at its samples)")
    if points is not None and not 2 <= points <= simulate.MAX_SAMPLES:
        raise InputError(f"--points must be in [2, {simulate.MAX_SAMPLES}], got {points}")
    simulate.check_inputs(sc, duration)
    kw = {} if points is None else {"n": points}
    S = simulate.simulate(sc, duration=duration, law=law, progress=progress, **kw)
    return write(path, S, sc.units, title=sc.name), S
