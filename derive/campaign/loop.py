"""The C loop of a campaign's runs (``templates/c/montecarlo_loop.c.j2``)
and what it is given: its rendered source and the bytes of the C it is
compiled with, the flight controller's parameters of a spacecraft, the RK4
substeps per sample and the sample count of a run."""
import math
from pathlib import Path

from generated import casadi_model as cm

from derive.analysis.plant import environment
from derive.analysis.sim import simulate
from derive.codegen import render
from derive.codegen.c_header import GEN_C
from derive.errors import ConfigError

#: The loop's settings, in the order of the C harness's ``settings[]``.
SETTINGS = ("dt", "substeps", "tilt", "forced", "h_min", "h_max", "eta_nominal", "eta_max",
            "theta_ref")
#: The template of the C loop.
TEMPLATE = "c/montecarlo_loop.c.j2"
#: RK4 steps per sample at least (internal step dt / 10 or finer) ...
SUBSTEPS_MIN = 10
#: ... and per shortest period of the loop (the nutation or the fastest
#: closed-loop pole, :func:`derive.analysis.sim.simulate.default_dt`).
RK4_STEPS_PER_PERIOD = 400
#: The bm_ctrl_params fields (derive/codegen/c_header reads the header).
PARAM_NAMES = tuple(cm.CTRL_TILT_PARAM_NAMES)

#: The checkout's templates folder, searched after the package ``derive.templates``
#: (an editable install may map that package to another checkout's folder).
CHECKOUT_TEMPLATES = Path(__file__).resolve().parents[2] / "templates"


def render_loop():
    """The C source of the loop, rendered from :data:`TEMPLATE`."""
    env = render.environment(render.TEMPLATES, CHECKOUT_TEMPLATES)
    return env.get_template(TEMPLATE).render(
        settings=SETTINGS, env_names=environment.ENV_NAMES)


def c_sources(gen_c=GEN_C):
    """The bytes of the C a campaign flies: ``generated/c`` (sources and
    header, sorted by name) and the rendered loop."""
    files = sorted([*Path(gen_c).glob("*.c"), *Path(gen_c).glob("*.h")])
    return [f.read_bytes() for f in files] + [render_loop().encode("utf-8")]


def flight_parameters(sc):
    """``{name: value}`` of ``bm_ctrl_params`` (:data:`PARAM_NAMES`) as
    flown for ``sc``: :func:`~derive.analysis.sim.simulate.sampling_parameters`
    (the file's ``[controller]`` values, else the defaults), the tilt gains
    and the pivot rate limit."""
    prm = dict(zip(cm.CTRL_PARAM_NAMES, simulate.sampling_parameters(sc)))
    tilt = simulate.tilt_gains(sc)
    if tilt is not None:
        prm = dict(zip(PARAM_NAMES, simulate.tilt_parameters(sc, list(prm.values()), tilt)))
    prm.update({n: float(getattr(sc, n)) for n in ("ktp", "ktd")})
    prm.setdefault("etadot_max", float(sc.etadot_max))
    return prm


def substeps(sc, dt):
    """RK4 steps per sample of ``dt``: :data:`SUBSTEPS_MIN` at least, and
    :data:`RK4_STEPS_PER_PERIOD` per shortest period of the nominal loop
    (``default_dt / DT_PER_PERIOD``)."""
    fastest_period = simulate.default_dt(sc) / simulate.DT_PER_PERIOD
    return max(SUBSTEPS_MIN, math.ceil(RK4_STEPS_PER_PERIOD * dt / fastest_period))


def samples(duration, dt):
    """Samples after ``t = 0`` of a run: ``ceil(duration / dt)``, as
    :func:`~derive.analysis.sim.simulate.simulate_sampled`."""
    return int(math.ceil(duration / dt - 1e-9))


def check_samples(sc, campaign):
    """ConfigError when the nominal run of ``campaign`` (a
    :class:`~derive.campaign.spec.Campaign`) has more than
    :data:`~derive.analysis.sim.simulate.MAX_SAMPLES` samples."""
    dt = flight_parameters(sc)["dt"]
    n = samples(campaign.duration, dt)
    if n > simulate.MAX_SAMPLES:
        raise ConfigError(f"{sc.source}: [montecarlo] duration / dt = "
                               f"{campaign.duration:g} / {dt:g} s is {n} samples, more than "
                               f"{simulate.MAX_SAMPLES}: a shorter duration or a longer dt")
