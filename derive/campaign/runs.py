"""One run of a Monte Carlo campaign, flown with the flight C in the loop.

The closed loop is C (``templates/c/montecarlo_loop.c.j2``, rendered and
compiled with ``generated/c`` once per campaign by :meth:`Flight.build`):
``bm_dynamics_full`` (3)-(6) of the general spacecraft integrated by
classical RK4 at the fixed internal step ``dt / substeps``
(:func:`~derive.campaign.loop.substeps`: at least :data:`~derive.campaign.loop.SUBSTEPS_MIN` per sample and
:data:`~derive.campaign.loop.RK4_STEPS_PER_PERIOD` per shortest period of the loop), the external
torque the environment's ``T_body(t, q)``
(the emitted ``bm_env_torque``, :mod:`derive.model.torque`), the flight controller
``bm_ctrl_step`` (``bm_ctrl_step_tilt`` for a tilt design) every ``dt`` on
the true pitch and roll plus the run's measurement errors, its clipped
command held over ``[t_k, t_k + dt)``, the wheel's momentum limits and the
pivot's stop applied at every RK4 stage (as
:func:`derive.analysis.sim.simulate.wheel_rate` and ``pivot_rate``; a
dispersed ``eta`` is the pivot's initial angle, its stop stays about the
nominal one). A C error code ends the run; it is the row's ``code`` (a
non-physical inertia drawn: ``BM_ERR_INERTIA`` at the first step).

A stop switches the plant's right-hand side inside an RK4 step; there the
fixed step is first-order accurate (tests/test_campaign_run.py measures
5e-3 of the peak angle at 10 steps a sample against CVODES), elsewhere
fourth-order (1e-8).

Run ``i`` draws from ``default_rng(SeedSequence(seed, spawn_key=(i,)))``:
first one deviation per dispersion in the file's order (normal: ``sigma``
times a standard normal; uniform: ``half_width`` times a uniform on
``[-1, 1)``; relative widths times ``|nominal|``), then one standard normal
per noise entry times its ``bias_sigma``, then the ``(n + 1, len(noise))``
standard normals times the ``sigma`` of each entry (the white noise at the
``n + 1`` samples). A row is so the same bits wherever it is computed.
"""
import ctypes
import hashlib
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from derive.analysis.plant import environment
from derive.analysis.sim import simulate
from derive.campaign import loop, spec
from derive.errors import ErrorCode
from derive.flight import build, clib

#: The outcomes of a run (a row's columns after ``run`` and the dispersed values).
OUTCOMES = ("psi_std", "phi_std", "theta_std", "psi_peak", "phi_peak", "theta_peak",
            "psi_end", "phi_end", "theta_end", "hdot_peak", "saturated_fraction", "code")
#: A run's history: arrays at the sample instants.
HISTORY = ("t", "psi", "phi", "theta")
#: The bm_ctrl_params fields.
PARAM_NAMES = loop.PARAM_NAMES
SETTINGS = loop.SETTINGS

_LOADED = {}


class Flight:
    """The compiled closed loop of a campaign (:meth:`build`): the shared
    object's bytes and hash, loaded lazily once per process (so it pickles
    to a worker), and the campaign's nominal flight parameters, nominal
    values of the dispersed names and RK4 substeps per sample."""

    def __init__(self, library, digest, prm, nominal, n_sub, tilt):
        self.library, self.digest = library, digest
        self.prm, self.nominal, self.substeps, self.tilt = prm, nominal, n_sub, tilt

    @classmethod
    def build(cls, sc, campaign):
        """Render and compile the loop with ``generated/c`` (strict flags,
        :func:`derive.flight.build.shared_library`), cached by the hash of
        the sources and flags in the temporary folder."""
        blobs = loop.c_sources() + [" ".join(build.STRICT).encode()]
        digest = hashlib.sha256(b"\0".join(blobs)).hexdigest()
        lib = _compiled(digest)
        prm = loop.flight_parameters(sc)
        nominal = {n: spec.nominal(sc, n) for n in campaign.columns()}
        tilt = bool(sc.design.tilt) or any(n in ("ktp", "ktd") for n in campaign.columns())
        return cls(lib.read_bytes(), digest, prm, nominal, loop.substeps(sc, prm["dt"]), tilt)

    def clib(self):
        """The loaded :class:`derive.flight.clib.CLib` (this process's one)."""
        if self.digest not in _LOADED:
            path = _library_path(self.digest)
            if not path.exists() or path.read_bytes() != self.library:
                _write_atomic(path, self.library)
            lib = clib.CLib(path)
            real = ctypes.POINTER(ctypes.c_double)
            lib.lib.mc_fly.argtypes = [ctypes.POINTER(lib.Params), real, real, real, real,
                                       real, ctypes.c_long, real, real, real,
                                       ctypes.POINTER(ctypes.c_long)]
            lib.lib.mc_fly.restype = ctypes.c_int
            _LOADED[self.digest] = lib
        return _LOADED[self.digest]


def _library_path(digest):
    return Path(tempfile.gettempdir()) / f"derive-campaign-{digest[:20]}" / "libbm_double.so"


def _write_atomic(path, data):
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".so")
    with os.fdopen(fd, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


def _compiled(digest):
    """The shared object of ``digest``, compiled unless already there."""
    path = _library_path(digest)
    if path.exists():
        return path
    path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=path.parent) as tmp:
        src = Path(tmp) / "montecarlo_loop.c"
        src.write_text(loop.render_loop(), encoding="utf-8")
        out = build.shared_library(tmp, "double", extra_sources=[src])
        os.replace(out, path)
    return path


def draw(rng, campaign, nominal):
    """The drawn values ``{name: value}`` of the dispersions, in order."""
    out = {}
    for d in campaign.dispersions:
        scale = d.width * (abs(nominal[d.name]) if d.relative else 1.0)
        z = rng.standard_normal() if d.kind == "normal" else rng.uniform(-1.0, 1.0)
        out[d.name] = nominal[d.name] + scale * float(z)
    return out


def measurement_errors(rng, campaign, n):
    """``(n + 1, 2)`` errors added to the measured theta and phi: each
    noise entry's bias (drawn first, one per entry) plus its white noise."""
    noise = campaign.noise
    bias = rng.standard_normal(len(noise)) * np.array([e.bias_sigma for e in noise])
    white = rng.standard_normal((n + 1, len(noise))) * np.array([e.sigma for e in noise])
    meas = np.zeros((n + 1, 2))
    for j, e in enumerate(noise):
        meas[:, spec.SIGNALS.index(e.signal)] += bias[j] + white[:, j]
    return meas


def _env(sc, v):
    """The environment vector (ENV_NAMES) under the drawn torques ``v``."""
    env = environment.env_vector(sc.plant).copy()
    if "solar_torque" in v:
        env[3:6] *= v["solar_torque"] / math.sqrt(float(np.sum(env[3:6] ** 2)))
    for j, a in enumerate("xyz"):
        env[j] = v.get(f"torque_{a}", env[j])
        env[3 + j] = v.get(f"inertial_torque_{a}", env[3 + j])
    return env


def loop_inputs(flight, campaign, sc, v):
    """``(prm, pf, env, settings, x0, n)`` of a run with the drawn values ``v``."""
    prm = {**flight.prm, **{n: v[n] for n in spec.GAINS + spec.CONTROLLER if n in v}}
    plant = {n: v.get(n, float(getattr(sc, n))) for n in spec.PLANT}
    pf = np.array([plant["Ix"], plant["Iy"], plant["Iz"], plant["Ixy"], plant["Ixz"],
                   plant["Iyz"], sc.omega_0, sc.plant.gg], float)
    env = _env(sc, v)
    rate = [v.get(n, 0.0) for n in ("wx0", "wy0", "wz0")]
    x0 = simulate.initial_state(sc, rate, [v.get(n, 0.0) for n in ("psi0", "phi0", "theta0")])
    x0[6], x0[7] = plant["h"], plant["eta"]
    dt = prm["dt"]
    n = loop.samples(campaign.duration, dt) if dt > 0 and math.isfinite(dt) else 0
    limits = simulate.actuator_limits(sc) or [math.inf, -math.inf, math.inf]
    setting = {"dt": dt, "substeps": flight.substeps, "tilt": float(flight.tilt),
               "forced": float(np.any(env[:6] != 0)), "h_min": limits[1], "h_max": limits[2],
               "eta_nominal": float(sc.eta), "eta_max": float(sc.eta_max), "theta_ref": 0.0}
    return prm, pf, env, np.array([setting[s] for s in SETTINGS], float), x0, n


def fly(flight, prm, pf, env, settings, x0, meas, n):
    """Call the C loop; ``(code, angles (done, 3), commands (done, 2), x_end)``."""
    lib = flight.clib()
    arr = [np.ascontiguousarray(a, dtype=np.float64) for a in (pf, env, settings, x0, meas)]
    angles, cmd, x_end = np.zeros((n + 1, 3)), np.zeros((n + 1, 2)), np.zeros(8)
    done = ctypes.c_long(0)
    ptr = [a.ctypes.data_as(ctypes.POINTER(ctypes.c_double)) for a in (*arr, angles, cmd, x_end)]
    params = lib.params(**{k: prm[k] for k in PARAM_NAMES})
    code = lib.lib.mc_fly(ctypes.byref(params), *ptr[:5], n, *ptr[5:], ctypes.byref(done))
    k = done.value
    return int(code), angles[:k], cmd[:k], x_end


def outcomes(campaign, dt, hdot_max, code, angles, cmd, x_end):
    """The :data:`OUTCOMES` of a run: std and peak of each angle over the
    samples in ``[settle, duration]``, the state at the last sample, the
    peak and saturated fraction of the wheel command over all samples. A run
    a code ended early gives those of the samples it recorded (NaN where it
    recorded none)."""
    t = dt * np.arange(len(angles))
    win = angles[t >= campaign.settle - 1e-9 * dt]
    out = {}
    for j, name in enumerate(("psi", "phi", "theta")):
        col = win[:, j]
        out[f"{name}_std"] = float(np.std(col)) if col.size else math.nan
        out[f"{name}_peak"] = float(np.max(np.abs(col))) if col.size else math.nan
    for j, name in enumerate(("psi", "phi", "theta")):
        out[f"{name}_end"] = float(x_end[j]) if len(angles) else math.nan
    hd = np.abs(cmd[:, 0])
    out["hdot_peak"] = float(np.max(hd)) if hd.size else math.nan
    out["saturated_fraction"] = (float(np.mean(hd >= hdot_max * (1.0 - simulate.STOP_TOL)))
                                 if hd.size else math.nan)
    out["code"] = int(code)
    return {k: out[k] for k in OUTCOMES}


def run_one(flight, campaign, sc, i, history=False):
    """Run ``i`` of the campaign: ``(row, hist)``.

    ``row`` = ``{"run": i, <each dispersed value as drawn>, <OUTCOMES>}``
    (floats; ``code`` an int, 0 or the C error code that ended the run);
    ``hist`` = ``{name: array}`` of :data:`HISTORY` at the samples recorded
    when ``history``, else None. The draws are the module docstring's.
    """
    rng = np.random.default_rng(np.random.SeedSequence(campaign.seed, spawn_key=(int(i),)))
    v = draw(rng, campaign, flight.nominal)
    prm, pf, env, settings, x0, n = loop_inputs(flight, campaign, sc, v)
    if n > simulate.MAX_SAMPLES:
        code = int(ErrorCode.BM_ERR_RANGE)
        angles, cmd, x_end = np.zeros((0, 3)), np.zeros((0, 2)), x0
    else:
        meas = measurement_errors(rng, campaign, n)
        code, angles, cmd, x_end = fly(flight, prm, pf, env, settings, x0, meas, n)
    row = {"run": int(i), **{k: float(x) for k, x in v.items()},
           **outcomes(campaign, prm["dt"], prm["hdot_max"], code, angles, cmd, x_end)}
    hist = None
    if history:
        hist = {"t": prm["dt"] * np.arange(len(angles)), "psi": angles[:, 0].copy(),
                "phi": angles[:, 1].copy(), "theta": angles[:, 2].copy()}
    return row, hist
