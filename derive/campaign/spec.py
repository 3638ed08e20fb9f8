"""The ``[montecarlo]`` table of a spacecraft file: a campaign's runs, seed,
duration, the dispersed parameters and the measurement noise, validated.

The table (kept raw by :mod:`derive.analysis.plant.config` as
``sc.montecarlo``)::

    [montecarlo]
    runs = 1000              # default 100
    seed = 1                 # default 0
    duration = 5000.0        # s; default [simulation] duration
    settle = 2000.0          # s, statistics over [settle, duration]; default duration / 2

    [montecarlo.dispersion]  # normal (sigma) or uniform (half_width); relative: a fraction
    Ix = { sigma = 0.03, relative = true }     # of the nominal
    phi0 = { sigma = 1e-3 }

    [montecarlo.noise]       # rad per controller sample; bias_sigma: a constant bias per run
    theta = { sigma = 1e-4, bias_sigma = 5e-5 }

A dispersed value is the nominal plus the drawn deviation: the plant's
(``Ix`` ... ``eta``), the design's gains, the flight controller's parameters
(``dt`` ... ``etadot_max``, their nominal the flown value of
:func:`derive.analysis.sim.simulate.sampling_parameters`), the environment's
torques (``solar_torque`` scales the inertially fixed torque, its nominal
the magnitude), or an initial deviation from rest in the orbit frame
(``psi0, phi0, theta0`` in rad, ``wx0, wy0, wz0`` in rad/s, nominal 0).
Every problem raises :class:`~derive.errors.ConfigError`, one line naming
the file, the key and what is accepted.
"""
import hashlib
import json
import math
from dataclasses import asdict, dataclass

from derive.campaign import loop
from derive.errors import ConfigError

#: The plant's dispersible values (attributes of the spacecraft).
PLANT = ("Ix", "Iy", "Iz", "Ixy", "Ixz", "Iyz", "h", "eta")
#: The design's gains (the flight controller's parameters of the same names).
GAINS = ("kp", "kd", "k", "knut", "tau1", "tau2", "ktp", "ktd")
#: The flight controller's other parameters (``bm_ctrl_params``).
CONTROLLER = ("dt", "tau_d", "hdot_max", "omega_pw", "etadot_max")
#: The environment's torques: the inertially fixed torque's magnitude, the
#: constant body torque's and the inertially fixed torque's components.
TORQUES = ("solar_torque", "torque_x", "torque_y", "torque_z",
           "inertial_torque_x", "inertial_torque_y", "inertial_torque_z")
#: Initial deviations from rest in the orbit frame: angles (rad), then the
#: body rate relative to the orbit frame (rad/s).
INITIAL = ("psi0", "phi0", "theta0", "wx0", "wy0", "wz0")
#: Every dispersible name.
PARAMETERS = PLANT + GAINS + CONTROLLER + TORQUES + INITIAL
#: The measured angles that can carry noise.
SIGNALS = ("theta", "phi")
#: Keys of the tables.
TOP_KEYS = ("runs", "seed", "duration", "settle", "dispersion", "noise")
DISPERSION_KEYS = ("sigma", "half_width", "relative")
NOISE_KEYS = ("sigma", "bias_sigma")
#: Defaults of a table (or a file) that leaves them out.
DEFAULT_RUNS = 100
DEFAULT_SEED = 0
#: ``settle`` by default: this fraction of the duration.
DEFAULT_SETTLE_FRACTION = 0.5


@dataclass(frozen=True)
class Dispersion:
    """One entry of ``[montecarlo.dispersion]``: ``kind`` "normal" (width
    = sigma) or "uniform" (width = half_width), ``relative``: the width a
    fraction of the nominal."""
    name: str
    kind: str
    width: float
    relative: bool


@dataclass(frozen=True)
class Noise:
    """One entry of ``[montecarlo.noise]``: white Gaussian ``sigma`` (rad)
    per controller sample on the measured ``signal``, and a constant bias
    per run drawn with ``bias_sigma`` (rad; 0: none)."""
    signal: str
    sigma: float
    bias_sigma: float


@dataclass(frozen=True)
class Campaign:
    """A validated campaign: ``runs`` runs of ``duration`` s each, run
    ``i`` drawing from ``SeedSequence(seed, spawn_key=(i,))``; statistics
    over ``[settle, duration]``; ``dispersions`` and ``noise`` in the file's
    order; ``source`` the file."""
    runs: int
    seed: int
    duration: float
    settle: float
    dispersions: tuple
    noise: tuple
    source: str

    def columns(self):
        """The dispersed names, in the file's order (the table's columns)."""
        return tuple(d.name for d in self.dispersions)

    def fingerprint(self, sc):
        """Hex digest (SHA-256) of everything that decides a row: the
        campaign (but ``runs``, which decides how many rows, not what is in
        one, and ``source``), the spacecraft's plant, design, flight
        controller and limits, and the C the runs fly (``generated/c`` and
        the loop's template). Another fingerprint: another campaign."""
        camp = {k: v for k, v in asdict(self).items() if k not in ("runs", "source")}
        parts = [json.dumps(camp, sort_keys=True, default=repr),
                 *(repr(getattr(sc, n)) for n in ("plant", "design", "pivot", "controller",
                                                  "wheel_limits"))]
        digest = hashlib.sha256()
        for p in parts:
            digest.update(p.encode("utf-8") + b"\0")
        for blob in loop.c_sources():
            digest.update(blob + b"\0")
        return digest.hexdigest()


def _where(sc, key):
    return f"{sc.source}: [montecarlo]" + (f" {key}" if key else "")


def _number(sc, key, v, integer=False):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or (integer and
                                                                   not isinstance(v, int)):
        kind = "an integer" if integer else "a number"
        raise ConfigError(f"{_where(sc, key)} must be {kind}, got {v!r}")
    if not integer and not math.isfinite(v):
        raise ConfigError(f"{_where(sc, key)} must be finite, got {v!r}")
    return v if integer else float(v)


def _table(sc, key, v, keys, check=True):
    if not isinstance(v, dict):
        raise ConfigError(f"{_where(sc, key)} must be a table (keys {', '.join(keys)}), "
                          f"got {v!r}")
    for k in (v if check else ()):
        if k not in keys:
            raise ConfigError(f"{_where(sc, key)}: unknown key {k!r}; expected one of "
                              f"{', '.join(keys)}")
    return v


def _dispersion(sc, name, v):
    key = f"dispersion.{name}"
    if name not in PARAMETERS:
        raise ConfigError(f"{_where(sc, 'dispersion')}: unknown parameter {name!r}; "
                          f"accepted: {', '.join(PARAMETERS)}")
    v = _table(sc, key, v, DISPERSION_KEYS)
    given = [k for k in ("sigma", "half_width") if k in v]
    if len(given) != 1:
        raise ConfigError(f"{_where(sc, key)} needs exactly one of sigma (normal) or "
                          f"half_width (uniform), got {', '.join(given) or 'neither'}")
    width = _number(sc, f"{key}.{given[0]}", v[given[0]])
    if width < 0:
        raise ConfigError(f"{_where(sc, key)}.{given[0]} must be >= 0, got {width!r}")
    relative = v.get("relative", False)
    if not isinstance(relative, bool):
        raise ConfigError(f"{_where(sc, key)}.relative must be true or false, got "
                          f"{relative!r}")
    if relative and nominal(sc, name) == 0:
        raise ConfigError(f"{_where(sc, key)}: relative = true needs a nonzero nominal, "
                          f"and {name} is 0 here; give an absolute width")
    if name == "solar_torque" and nominal(sc, name) == 0:
        raise ConfigError(f"{_where(sc, key)}: the file has no inertially fixed torque to "
                          "scale (give [environment] solar_torque and solar_direction)")
    return Dispersion(name, "normal" if given[0] == "sigma" else "uniform", width, relative)


def _noise(sc, signal, v):
    key = f"noise.{signal}"
    if signal not in SIGNALS:
        raise ConfigError(f"{_where(sc, 'noise')}: unknown signal {signal!r}; measured: "
                          f"{', '.join(SIGNALS)}")
    v = _table(sc, key, v, NOISE_KEYS)
    vals = {k: _number(sc, f"{key}.{k}", v.get(k, 0.0)) for k in NOISE_KEYS}
    for k, x in vals.items():
        if x < 0:
            raise ConfigError(f"{_where(sc, key)}.{k} must be >= 0 (rad), got {x!r}")
    return Noise(signal, vals["sigma"], vals["bias_sigma"])


def nominal(sc, name):
    """The nominal value of a dispersible ``name`` for ``sc`` (the flown
    controller parameter for :data:`CONTROLLER`; 0 for :data:`INITIAL`)."""
    if name in PLANT or name in GAINS:
        return float(getattr(sc, name))
    if name in CONTROLLER:
        return float(loop.flight_parameters(sc)[name])
    if name == "solar_torque":
        return math.sqrt(sum(float(v) ** 2 for v in sc.inertial_torque))
    if name.startswith("torque_"):
        return float(sc.torque["xyz".index(name[-1])])
    if name.startswith("inertial_torque_"):
        return float(sc.inertial_torque["xyz".index(name[-1])])
    return 0.0


def _scalars(sc, tab, runs, seed, duration):
    runs = _number(sc, "runs", tab.get("runs", DEFAULT_RUNS) if runs is None else runs, True)
    if runs < 1:
        raise ConfigError(f"{_where(sc, 'runs')} must be at least 1, got {runs}")
    seed = _number(sc, "seed", tab.get("seed", DEFAULT_SEED) if seed is None else seed, True)
    if seed < 0:
        raise ConfigError(f"{_where(sc, 'seed')} must be >= 0, got {seed}")
    duration = _number(sc, "duration", tab.get("duration", sc.duration)
                       if duration is None else duration)
    if duration <= 0:
        raise ConfigError(f"{_where(sc, 'duration')} must be > 0 s, got {duration!r}")
    settle = _number(sc, "settle", tab.get("settle", DEFAULT_SETTLE_FRACTION * duration))
    if not 0 <= settle < duration:
        raise ConfigError(f"{_where(sc, 'settle')} must be in [0, duration = {duration:g}) s, "
                          f"got {settle!r}")
    return runs, seed, duration, settle


def load(sc, runs=None, seed=None, duration=None):
    """The :class:`Campaign` of ``sc``'s ``[montecarlo]`` table (defaults
    when the file has none); ``runs``, ``seed``, ``duration`` given (the
    command line's) replace the file's.

    Raises
    ------
    ConfigError
        One line naming the file, the key and the accepted names or range.
    """
    tab = sc.montecarlo or {}
    _table(sc, "", tab, TOP_KEYS)
    runs, seed, duration, settle = _scalars(sc, tab, runs, seed, duration)
    disp = _table(sc, "dispersion", tab.get("dispersion", {}), PARAMETERS, check=False)
    dispersions = tuple(_dispersion(sc, n, v) for n, v in disp.items())
    names = {d.name for d in dispersions}
    if "solar_torque" in names and names & {f"inertial_torque_{a}" for a in "xyz"}:
        raise ConfigError(f"{_where(sc, 'dispersion')}: give solar_torque or "
                          "inertial_torque_x|y|z, not both")
    noise = _table(sc, "noise", tab.get("noise", {}), SIGNALS, check=False)
    camp = Campaign(runs, seed, duration, settle, dispersions,
                    tuple(_noise(sc, s, v) for s, v in noise.items()), str(sc.source))
    loop.check_samples(sc, camp)
    return camp
