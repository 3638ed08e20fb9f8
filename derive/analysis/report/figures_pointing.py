"""The pointing figures (beyond the paper): how far the designs point off
under the environmental torques.

* ``pointing_bode.png`` -- the closed-loop disturbance Bode magnitude of yaw
  ``psi`` and roll ``phi`` per unit torque from ``Tx``, ``Ty``, ``Tz`` for
  three designs: the configured one, the tuned one (``tune --objective
  pointing``, computed here) and the tilt-loop one (the configured design
  plus the tilt gains :func:`derive.analysis.loops.tilt.choose` finds), with the
  orbit rate ``omega_0`` and the open-loop nutation frequency
  (:func:`derive.analysis.loops.modes.nutation_frequency`, the one definition)
  marked. The first two come from the emitted ``disturbance_polynomials``
  (:func:`derive.analysis.loops.pointing_tf.disturbance_response`); the tilt
  design's from the tilt-state model ``linear_model_tilt`` closed by
  :func:`derive.model.laws.close_loop_tilt` (:func:`tilt_response`).
* ``pointing_simulation.png`` -- the nonlinear simulation
  (:func:`derive.analysis.sim.simulate.simulate`, environmental torques from
  :mod:`derive.analysis.plant.environment`) of the three designs over several
  orbits from rest in the orbit frame: yaw, roll, pitch and the tilt design's pivot
  angle, with the momentum's drift ``|T| t / h`` under the in-plane part of
  the inertially fixed torque drawn for reference (an internal torque, the
  wheel's or the pivot's, cannot turn the total momentum). The tilt design's
  nutation bursts are its loop's: closed about the configured pivot, the
  nutation mode is unstable once the pivot tilts past a deviation the panel
  marks (:func:`unstable_pivot`), and decays again when it swings back; the
  runs are sampled finely enough to draw the nutation unaliased
  (:func:`output_points`).

The simulation needs a torque. The paper's own example (the built-in
default) keeps the environment off: both figures are then drawn for the
bundled ``geo_solar`` example, the same Table I spacecraft at GEO under a
solar torque, and say so. Any other spacecraft is drawn as itself: without a
configured torque its Bode figure (per unit torque, no torque needed) is
written and the simulation is not, and the progress lines say so.
"""
import dataclasses
import math

import numpy as np

from derive.analysis.plant import config
from derive.analysis.plant import environment
from derive.analysis.loops import modes
from derive.analysis.loops import pointing_tf
from derive.analysis.sim import simulate
from derive.analysis.loops import tilt
from derive.analysis.design import tune
from derive.analysis.plant.types import Design
from derive.errors import NumericalError
from derive.model import laws

#: Bundled example the pointing figures fall back on when the configured
#: spacecraft has no environmental torque.
FALLBACK_EXAMPLE = "geo_solar"
#: Orbits simulated (``quick``: :data:`QUICK_ORBITS`).
ORBITS = 5
QUICK_ORBITS = 1
#: Colours of the three designs, in the order of :func:`pointing_designs`.
COLOURS = ("C0", "C3", "C2")
TORQUE_STYLES = {"Tx": "-", "Ty": ":", "Tz": "--"}


@dataclasses.dataclass(frozen=True)
class PointingDesign:
    """One design of the pointing figures: ``name`` (legend), ``design``
    (:class:`~derive.analysis.plant.types.Design`, tilt gains included),
    ``colour`` and ``note`` (how it was computed)."""
    name: str
    design: Design
    colour: str
    note: str


def pointing_spacecraft(sc):
    """``(spacecraft, note)``: ``sc`` when its environment has a torque
    (:func:`derive.analysis.plant.environment.configured`) or when it is not
    the built-in paper example (then without a torque: ``note`` says the
    simulation is not drawn), else the bundled :data:`FALLBACK_EXAMPLE`, the
    paper's spacecraft under a solar torque (``note`` says which was used)."""
    if environment.configured(sc.plant):
        return sc, f"{sc.name} (configured environment)"
    if sc.source != config.example("paper").source:
        return sc, (f"{sc.name} (no environmental torque configured: gains per unit torque; "
                    "no simulation)")
    ex = config.example(FALLBACK_EXAMPLE)
    return ex, (f"{ex.name} (example {FALLBACK_EXAMPLE}: the configured spacecraft has no "
                "environmental torque)")


def pointing_designs(sc, budget, stream=None, prog=print):
    """The three designs: the configured one (tilt loop off), the tuned one
    (``tune --objective pointing`` at ``budget``; left out, and the configured
    one's note says so, when no design meets that objective's constraints)
    and the configured one with the tilt gains of
    :func:`derive.analysis.loops.tilt.choose` (computed)."""
    base = dataclasses.replace(Design.of(sc.design), ktp=0.0, ktd=0.0)
    tuned = _tuned_design(sc, budget, stream, prog)
    prog("pointing: choosing the tilt gains")
    ch = tilt.choose(sc.plant, base)
    tl = dataclasses.replace(base, ktp=ch.ktp, ktd=ch.ktd)
    tnote = (f"K_tp = {ch.ktp:.4g} 1/s, K_td = {ch.ktd:.4g} (tilt.choose): orbit-pair "
             f"damping {ch.with_tilt.zeta_orbit:.3g} (without {ch.without.zeta_orbit:.3g})"
             if tl.tilt else "tilt.choose found no tilt gains meeting its rule (gains 0)")
    return [PointingDesign("configured", base, COLOURS[0],
                           f"k = {base.k:g}, K_nut = {base.knut:g}")] + tuned + [
            PointingDesign("tilt loop", tl, COLOURS[2], tnote)]


def _tuned_design(sc, budget, stream, prog):
    """``[PointingDesign]`` of ``tune --objective pointing`` at ``budget``
    (marked when not certified), or ``[]`` when nothing couples nutation to
    the wheel (:func:`derive.analysis.design.regions.uncoupled`: no gain to
    tune; said on the progress lines)."""
    from derive.analysis.design import regions
    why = regions.uncoupled(sc)
    if why is not None:
        prog(f"pointing: no tuned design: {why}")
        return []
    prog(f"pointing: tune --objective pointing, budget {budget} (progress below)")
    try:
        r = tune.tune(sc, budget=budget, objective="pointing", progress=stream)
    except NumericalError as e:          # no design meets the constraints: said, not drawn
        prog(f"pointing: no tuned design drawn: {e}")
        return []
    prog(f"pointing: tuned ({r.seconds:.1f} s)")
    mark = "" if r.certified else " (NOT certified: not stable at every corner)"
    return [PointingDesign("tuned (pointing)" + mark, r.design, COLOURS[1],
                           f"k = {r.design.k:.4g}, K_nut = {r.design.knut:.4g}")]


# --------------------------------------------------------------------------
# Frequency responses
# --------------------------------------------------------------------------

def frequency_grid(omega_0, omega_nut, n=1500):
    """Frequencies (rad/s, ascending) from ``omega_0 / 30`` to ``30
    omega_nut``, ``omega_0`` and ``omega_nut`` themselves included and the
    orbit-rate resonance resolved (points at ``omega_0 (1 +- 10^-8 .. 0.3)``)."""
    w = np.logspace(math.log10(omega_0) - 1.5, math.log10(omega_nut) + 1.5, n)
    near = omega_0 * np.geomspace(1e-8, 0.3, 120)
    return np.unique(np.r_[w, omega_0 + near, omega_0 - near, omega_0, omega_nut])


def tilt_response(plant, design, w):
    """``G(j w)`` (n, 3, 3) from ``(Tx, Ty, Tz)`` to ``(psi, phi, theta)`` of
    the combined law plus the tilt loop on the tilt-state model
    (``linear_model_tilt``, ``_full`` for a general plant), closed by
    :func:`derive.model.laws.close_loop_tilt`. Beyond the paper."""
    from generated import casadi_model as cm
    fn, p = ((cm.linear_model_tilt_full, plant.pf) if plant.general
             else (cm.linear_model_tilt, plant.p))
    A, B, _ = (np.asarray(v, float) for v in fn([float(v) for v in p], float(plant.h),
                                                 float(plant.eta)))
    d = Design.of(design)
    real = laws.realisation("combined", **{n: d[n] for n in laws.GAIN_NAMES})
    zn = list(cm.Z_NAMES)
    eye = np.eye(A.shape[0])
    Cy = eye[[zn.index("theta"), zn.index("phi")]]
    Cyd = eye[[zn.index("theta_dot"), zn.index("phi_dot")]]
    Acl, _, _ = laws.close_loop_tilt(A, B, real, laws.tilt_realisation(d.ktp, d.ktd), Cy, Cyd)
    u = list(cm.U_NAMES)
    Bd = np.zeros((Acl.shape[0], 3))
    Bd[:A.shape[0]] = B[:, [u.index("Tx"), u.index("Ty"), u.index("Tz")]]
    s = 1j * np.asarray(w, float)
    M = s[:, None, None] * np.eye(Acl.shape[0])[None] - Acl[None]
    X = np.linalg.solve(M, np.broadcast_to(Bd.astype(complex), (s.size,) + Bd.shape))
    return X[:, [zn.index(n) for n in pointing_tf.OUTPUTS], :]


def response(plant, design, w):
    """``G(j w)`` (n, 3, 3) of ``design``: the tilt loop's
    (:func:`tilt_response`) when its tilt gains are on, else
    :func:`derive.analysis.loops.pointing_tf.disturbance_response`'s."""
    d = Design.of(design)
    if d.tilt:
        return tilt_response(plant, d, w)
    return pointing_tf.disturbance_response(plant, d).at(np.asarray(w, float))


@dataclasses.dataclass
class BodeData:
    """What ``pointing_bode.png`` shows: frequencies ``w``, ``G[name]`` (n, 3,
    3) per design, the marked ``omega_0`` and ``omega_nut``."""
    w: np.ndarray
    G: dict
    omega_0: float
    omega_nut: float


def bode_data(sc, designs, n=1500):
    """The :class:`BodeData` of ``designs`` (:class:`PointingDesign`) on ``sc``'s plant."""
    w0, wn = float(sc.omega_0), float(modes.nutation_frequency(sc.plant))
    w = frequency_grid(w0, wn, n)
    return BodeData(w, {d.name: response(sc.plant, d.design, w) for d in designs}, w0, wn)


def draw_bode(sc, designs, data, where):
    """``pointing_bode.png``'s figure: yaw and roll panels, a line per design
    and torque (label ``"<design>: <torque>"``), the two marked frequencies."""
    from derive.analysis.report.figure_files import plt as _plt
    plt = _plt()
    ul = sc.unit_labels["torque"]
    fig, axs = plt.subplots(2, 1, figsize=(11, 8), sharex=True)
    for ax, (i, ang) in zip(axs, ((0, "yaw psi"), (1, "roll phi"))):
        for d in designs:
            for j, tq in enumerate(pointing_tf.INPUTS):
                ax.loglog(data.w, np.abs(data.G[d.name][:, i, j]), TORQUE_STYLES[tq],
                          color=d.colour, lw=1.0 if tq != "Ty" else 0.8,
                          label=f"{d.name}: {tq}")
        for f, lab in ((data.omega_0, f"orbit rate omega_0 = {data.omega_0:.4e} rad/s"),
                       (data.omega_nut, f"nutation {data.omega_nut:.4e} rad/s")):
            ax.axvline(f, color="0.4", ls="-.", lw=0.8, label=lab)
        ax.set_ylabel(f"|{ang} / T| (rad per {ul})")
        ax.grid(True, which="both", lw=0.3)
    axs[-1].set_xlabel("frequency (rad/s)")
    g0 = "; ".join(f"{d.name} {np.abs(data.G[d.name][data.w == data.omega_0][0, :2]).max():.3g}"
                   for d in designs)
    axs[0].set_title(f"largest |yaw, roll / T| at omega_0: {g0}", fontsize=8)
    fig.suptitle("Disturbance response (linear closed loop), solid Tx, dotted Ty, dashed Tz\n"
                 f"{where}\n" + "\n".join(f"{d.name}: {d.note}" for d in designs), fontsize=8)
    fig.tight_layout(rect=(0, 0, 0.76, 1))
    fig.legend(*axs[0].get_legend_handles_labels(), loc="center right", fontsize=7,
               frameon=False)
    return fig


# --------------------------------------------------------------------------
# Nonlinear simulation
# --------------------------------------------------------------------------

#: Output points per period of the open-loop nutation in the simulations
#: (at least): a coarser output draws the nutation aliased, as a burst of
#: jagged high-frequency lines, and misses the pivot's stop between points.
POINTS_PER_NUTATION = 4


def output_points(sc, duration, n):
    """Output points of a run of ``duration``: ``n``, or more so that the
    nutation period holds :data:`POINTS_PER_NUTATION` of them."""
    period = 2 * math.pi / float(modes.nutation_frequency(sc.plant))
    return max(int(n), int(math.ceil(POINTS_PER_NUTATION * duration / period)) + 1)


def unstable_pivot(sc, design, n=200):
    """Where the tilt design's loop, closed about the configured pivot
    ``eta_0``, has a mode other than the orbit-rate pair in the right
    half-plane when the pivot is tilted: ``(lo, hi)``, the pivot deviations
    (rad) nearest 0 on each side within the stop ``+-eta_max`` at which the
    tilt-state model at ``eta_0 + deviation`` (the generated ``charpoly_tilt``,
    nominal plant) has such a root, bisected to 1e-4 of ``eta_max``; None on a
    side where there is none. Beyond the paper: the law's gains are fixed
    while the tilted wheel changes the coupling of nutation to it, so a
    nutation burst in the runs starts where the pivot passes one of them."""
    from derive.analysis.loops import loops, locus
    from derive.model import closed_loop
    d = Design.of(design)
    p = sc.pf if sc.general else sc.p
    gains = [d[g] for g in laws.GAIN_NAMES] + [d.ktp, d.ktd]

    def bad(dev):
        C = loops.tilt_any(np.array([p], float), sc.h, sc.eta + np.atleast_1d(dev), *gains)
        R = locus.batch_roots(C)
        R = np.where(closed_loop.in_orbit_band(R, sc.omega_0), -1.0, R)
        return np.any(R.real > 0, axis=1)

    out = []
    for side in (-1.0, 1.0):
        dev = side * sc.eta_max * np.linspace(0.0, 1.0, n + 1)
        hit = np.nonzero(bad(dev))[0]
        if hit.size == 0 or hit[0] == 0:
            out.append(None if hit.size == 0 else 0.0)
            continue
        a, b = dev[hit[0] - 1], dev[hit[0]]
        while abs(b - a) > 1e-4 * sc.eta_max:
            m = 0.5 * (a + b)
            a, b = (a, m) if bad(m)[0] else (m, b)
        out.append(float(b))
    return tuple(out)


def simulations(sc, designs, orbits, prog, n=3001):
    """The nonlinear runs of ``designs`` over ``orbits`` orbits from rest in
    the orbit frame, under ``sc``'s environment, at :func:`output_points`
    (at least ``n``): a Simulation each, or the one-line message of the
    :class:`~derive.errors.NumericalError` that stopped it (the figure says so)."""
    T = orbits * 2 * math.pi / sc.omega_0
    n = output_points(sc, T, n)
    runs = []
    for d in designs:
        prog(f"pointing: simulating {d.name} over {orbits:g} orbits ({T:.6g} s)")
        try:
            runs.append(simulate.simulate(sc, d.design, duration=T, n=n,
                                          initial_rate=(0.0, 0.0, 0.0), progress=prog))
        except NumericalError as e:          # said on the figure, not hidden
            prog(f"pointing: {d.name}: {e}")
            runs.append(str(e))
    return runs


def momentum_drift(sc, t):
    """``|T_in-plane| t / |h|`` (rad): the angle the total momentum turns
    through under the in-plane part of the inertially fixed torque (it is
    fixed in inertial space, so nothing internal averages it out)."""
    ti = np.asarray(sc.plant.inertial_torque, float)
    return math.hypot(ti[0], ti[1]) * np.asarray(t, float) / abs(sc.h)


def draw_simulation(sc, designs, runs, where):
    """``pointing_simulation.png``'s figure: yaw, roll, pitch (deg) of every
    design and the tilt design's pivot deviation (deg), time in orbits."""
    from derive.analysis.report.figure_files import plt as _plt
    plt = _plt()
    fig, axs = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    period = 2 * math.pi / sc.omega_0
    failed = [f"{d.name}: not drawn, {S.split(' (')[0]}" for d, S in zip(designs, runs)
              if isinstance(S, str)]
    for d, S in zip(designs, runs):
        if isinstance(S, str):
            continue
        a = np.degrees(S.angles)
        orb = S.t / period
        for i, ax in enumerate(axs[:3]):
            ax.plot(orb, a[:, i], color=d.colour, lw=0.9,
                    label=f"{d.name}: peak {np.abs(a[:, i]).max():.3g} deg")
        if d.design.tilt:
            _draw_pivot(axs[3], sc, d, S, period)
    t = np.linspace(0.0, max(S.t[-1] for S in runs if not isinstance(S, str)), 400)
    drift = np.degrees(momentum_drift(sc, t))
    for ax, lab in zip(axs[:2], ("yaw psi (deg)", "roll phi (deg)")):
        ax.plot(t / period, drift, "k:", lw=0.8,
                label=f"momentum drifts: |T| t / h ({drift[-1]:.3g} deg at the end)")
        ax.plot(t / period, -drift, "k:", lw=0.8)
        ax.set_ylabel(lab)
        ax.legend(fontsize=7, loc="upper left")
        ax.grid(True, lw=0.3)
    axs[2].set_ylabel("pitch theta (deg)")
    ks = ", ".join(f"{d.name} {d.design.k:.3g}" for d in designs)
    axs[2].set_title(f"pitch: the law (25) holds theta + k phi near 0 (k: {ks})", fontsize=8)
    for ax in axs[2:]:
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="upper left")
        ax.grid(True, lw=0.3)
    axs[3].set_ylabel("pivot deviation (deg)")
    axs[3].set_xlabel("time (orbits)")
    ti = sc.plant.inertial_torque
    fig.suptitle(f"Nonlinear simulation from rest in the orbit frame, inertially fixed torque "
                 f"({ti[0]:.4g}, {ti[1]:.4g}, {ti[2]:.4g}) {sc.unit_labels['torque']}\n{where}"
                 + "".join(f"\n{m}" for m in failed), fontsize=8)
    fig.tight_layout()
    return fig


def _draw_pivot(ax, sc, d, S, period):
    """The tilt design's pivot panel: its deviation, the stop (dashed) and
    where its loop's nutation turns unstable (dotted, :func:`unstable_pivot`)."""
    ax.plot(S.t / period, np.degrees(S.x[:, 7] - sc.eta), color=d.colour, lw=0.9,
            label=f"{d.name}: pivot eta - eta_0")
    lim = np.degrees(S.pivot_stop.eta_max)
    for v in (lim, -lim):
        ax.axhline(v, color="0.4", ls="--", lw=0.8)
    stop = (f"; at the stop from t = {S.pivot_stop.first / period:.3g} orbits"
            if S.pivot_stop.hit else "")
    edges = [e for e in unstable_pivot(sc, d.design) if e is not None]
    for e in edges:
        ax.axhline(np.degrees(e), color=d.colour, ls=":", lw=1.0)
    why = ("nutation unstable beyond " + " and ".join(f"{np.degrees(e):+.3g}" for e in edges)
           + " deg (dotted; the loop's poles at the tilted pivot, linear model): the bursts"
           if edges else "no mode but the orbit pair unstable within the stop (linear model)")
    ax.set_title(f"pivot stop +-{lim:.3g} deg (dashed){stop}\n{why}; "
                 f"an output every {S.t[1] - S.t[0]:.3g} s", fontsize=8)


def pointing_figures(sc, out, prog, quick=False, stream=None, history=None):
    """Write ``pointing_bode.png`` and ``pointing_simulation.png``; returns
    their paths (:func:`pointing_spacecraft` picks the spacecraft); with
    ``history`` (``"csv"``, ``"mat"``) the runs' histories beside
    (:func:`~derive.analysis.report.figure_files.write_histories`)."""
    from derive.analysis.report.figure_files import (sim_columns as _sim_columns,
                                                     write as _write, write_histories)
    sp, where = pointing_spacecraft(sc)
    prog(f"pointing: {where}")
    designs = pointing_designs(sp, 300 if quick else 6000, stream, prog)
    data = bode_data(sp, designs, 400 if quick else 1500)
    p1 = _write(draw_bode(sp, designs, data, where), out, "pointing_bode.png", prog,
                data=bode_columns(designs, data))
    if not environment.configured(sp.plant):
        prog(f"pointing: pointing_simulation.png not written: {sp.name} configures no "
             "environmental torque ([environment] torque, inertial_torque or solar_torque)")
        return [p1]
    runs = simulations(sp, designs, QUICK_ORBITS if quick else ORBITS, prog,
                       n=801 if quick else 3001)
    flown = [(d.name, S) for d, S in zip(designs, runs) if not isinstance(S, str)]
    p2 = _write(draw_simulation(sp, designs, runs, where), out, "pointing_simulation.png", prog,
                data=_sim_columns(flown))
    write_histories(p2, flown, sp.units, history, prog)
    return [p1, p2]


def bode_columns(designs, data):
    """CSV columns of ``pointing_bode.png``: the frequency, then ``|angle / T|``
    of each design, yaw and roll, torque ``Tx, Ty, Tz`` (the drawn lines)."""
    cols = [("omega_rad_s", data.w)]
    for d in designs:
        for i, ang in ((0, "psi"), (1, "phi")):
            for j, tq in enumerate(pointing_tf.INPUTS):
                cols.append((f"{d.name}: |{ang}/{tq}|", np.abs(data.G[d.name][:, i, j])))
    return cols
