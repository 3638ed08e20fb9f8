"""Subcommands ``analyze``, ``tune``, ``figures`` and ``simulate`` of ``python -m derive``.

Bad user input (a config file, an option value, an output path) ends with
one line ``error: ...`` naming the bad input on stderr and exit status 2,
never a traceback (:func:`run`). An input the rules accept but that is most
likely a slip (:mod:`derive.analysis.sim.plausibility`) gives one line
``warning: FILE: ...`` each on stderr, once per run (:func:`warn`);
``--strict`` makes them an error.
never a traceback (:func:`run`). ``tune`` exits 2 too when nothing couples
nutation to the wheel (no gain to tune), and 1 when it found no design
certified at every corner of the box (the best found is printed, marked).
"""
import json
import math
import sys
from pathlib import Path

from derive.errors import InputError, OutputError, ToolkitError

OVERRIDES = ("kp", "kd", "k", "knut", "tau1", "tau2", "h", "eta")


def _common(p):
    p.add_argument("--config", type=Path, default=None, metavar="FILE",
                   help="spacecraft TOML file (default: the paper's values)")
    for name, help_ in (("kp", "proportional gain KP (27)"), ("kd", "derivative gain KD (27)"),
                        ("k", "roll weighting k (25)"), ("knut", "nutation network gain (37)"),
                        ("tau1", "network time constant tau1 (s)"),
                        ("tau2", "network time constant tau2 (s)"),
                        ("h", "wheel momentum h"), ("eta", "pivot angle eta (rad)")):
        p.add_argument(f"--{name}", type=float, default=None, help=help_)


def add_strict(p):
    """The option ``--strict`` of a subcommand that reads a spacecraft."""
    p.add_argument("--strict", action="store_true",
                   help="make every warning (an implausible orbit, a frequency above a fifth "
                        "of the sample time's Nyquist frequency, a saturated wheel command) "
                        "an error: one line, exit status 2")


def warn(args, lines):
    """Print each warning of ``lines`` once per run on stderr as ``warning:
    LINE``; with ``--strict`` raise them instead as one
    :class:`~derive.errors.InputError` (one line, exit status 2)."""
    done = vars(args).setdefault("_warned", set())
    lines = [ln for ln in lines if ln not in done]
    if lines and getattr(args, "strict", False):
        raise InputError(f"{'; '.join(lines)} (--strict: a warning is an error)")
    for ln in lines:
        done.add(ln)
        print(f"warning: {ln}", file=sys.stderr, flush=True)


def _checked(args, sc):
    """``sc``, its warnings (:func:`derive.analysis.sim.plausibility.check`) given."""
    from derive.analysis.sim import plausibility
    warn(args, plausibility.check(sc))
    return sc


def add_subcommands(sub):
    """Register ``analyze``, ``tune``, ``figures``, ``simulate`` on an argparse subparsers object."""
    from derive.analysis.report.figure_files import FIGURE_NAMES
    a = sub.add_parser("analyze", help="poles, damping, sign of k, exact stability ranges")
    _common(a)
    add_strict(a)
    a.add_argument("--json", action="store_true", help="print a JSON object")
    a.add_argument("--history", type=Path, default=None, metavar="FILE",
                   help="write the pointing section's nonlinear run to FILE (.csv or .mat)")
    a.add_argument("--emit-params", type=Path, default=None, metavar="FILE.h",
                   help="also write the bm_ctrl_params initialiser of this design (C99, "
                        "the values of [controller] or their defaults) to FILE.h")
    t = sub.add_parser("tune", help="gains maximizing the worst-case damping over the box",
                       epilog="exit status: 0 the reported design is certified at every corner "
                              "of the box; 1 no design was certified (the best found is "
                              "printed, marked NOT certified); 2 bad input, or nothing couples "
                              "nutation to the wheel (no gain acts)")
    _common(t)
    add_strict(t)
    t.add_argument("--budget", type=int, default=6000,
                   help="designs evaluated per sign region, each at every corner of the box or until "
                        "it cannot win (default 6000, at least 100)")
    t.add_argument("--seed", type=int, default=0, help="seed of the search (default 0)")
    t.add_argument("--tune-pd", action="store_true", help="also tune KP and KD")
    t.add_argument("--json", action="store_true", help="print a JSON object")
    t.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    t.add_argument("--objective", default="nutation", metavar="{nutation,pointing}",
                   help="what to optimise: nutation (default) = the worst-case damping ratio, "
                        "the orbit-rate pair excepted; pointing = beyond the paper, see "
                        "--pointing-metric")
    t.add_argument("--pointing-metric", default=None, metavar="{damping,error}",
                   help="with --objective pointing: damping (default) = maximise the "
                        "worst-case damping ratio of every pole, the orbit-rate pair included; "
                        "error = minimise the worst-case roll/yaw error under the [environment] "
                        "torques (|G(0) T_const| + |G(j omega_0) T_periodic| per axis)")
    t.add_argument("--tilt", action="store_true",
                   help="with --objective pointing: close the wheel-tilt loop eta_dot = "
                        "ktp phi + ktd phi' and search ktp, ktd too (beyond the paper)")
    f = sub.add_parser("figures", help="the paper's Figs. 2, 4-8 and the tuned design (PNG)")
    f.add_argument("--config", type=Path, default=None, metavar="FILE",
                   help="spacecraft TOML file (default: the paper's values)")
    f.add_argument("--out", type=Path, default=None,
                   help="output folder (default: ./figures in the working directory)")
    f.add_argument("--only", default=None,
                   help="comma-separated subset of " + ",".join(FIGURE_NAMES))
    f.add_argument("--quick", action="store_true",
                   help="fewer sweep points and a small tuning budget")
    f.add_argument("--history", choices=("csv", "mat"), default=None,
                   help="also write each simulation figure's runs as "
                        "<figure>_history_<run>.csv or .mat")
    add_strict(f)
    _simulate_parser(sub)


def _simulate_parser(sub):
    s = sub.add_parser("simulate", help="fly the design and write its time history "
                                        "(CSV or MATLAB .mat)")
    _common(s)
    s.add_argument("--duration", type=float, default=None, metavar="S",
                   help="seconds (default: the file's [simulation] duration)")
    s.add_argument("--out", type=Path, required=True, metavar="FILE",
                   help="output file: .csv or .mat (by its suffix)")
    s.add_argument("--law", choices=("continuous", "sampled"), default="continuous",
                   help="the paper's ideal law (default) or the emitted sampled flight law")
    s.add_argument("--points", type=int, default=None, metavar="N",
                   help="output points of the continuous law (default 2001)")
    add_strict(s)


def _clean(o):
    """JSON-safe: non-finite floats -> None, numpy scalars -> Python."""
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if hasattr(o, "item") and not isinstance(o, (str, bytes)):
        o = o.item()
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def _spacecraft(args):
    from derive.analysis.plant.config import load
    sc = load(args.config)
    kw = {n: getattr(args, n, None) for n in OVERRIDES}
    return sc.with_overrides(**kw)


def _result(record, as_json, text):
    """Print a typed result: its JSON (``record.to_json()``) or ``text(record)``."""
    emit(json.dumps(_clean(record.to_json()), indent=2, allow_nan=False) if as_json
          else text(record))
    return 0


def _analyze(args):
    from derive.analysis.report import analyze
    def progress(line):
        print(line, file=sys.stderr, flush=True)
    sc = _checked(args, _spacecraft(args))
    if args.emit_params is not None:
        _emit_params(sc, args.emit_params)
    return _result(analyze.analyze(sc, progress=progress, history=args.history),
                   args.json, analyze.format_table)


def _emit_params(sc, path):
    """Write the parameters header of ``sc``'s design to ``path`` (before
    the analysis: a parameter the flight code rejects stops the command)."""
    from derive.codegen import render
    from derive.analysis.report import flight_params
    render.write(path, flight_params.params_header(sc, path))
    print(f"analyze: wrote {path} (bm_ctrl_params of this design)", file=sys.stderr,
          flush=True)


def _tune(args):
    from derive.analysis.design import tune
    from derive.analysis.sim import plausibility
    sc = _checked(args, _spacecraft(args))
    r = tune.tune(sc, budget=args.budget, seed=args.seed, tune_pd=args.tune_pd,
                  progress=None if args.quiet else sys.stderr, objective=args.objective,
                  pointing_metric=args.pointing_metric, tilt=args.tilt)
    warn(args, plausibility.saturation_warnings(sc, r.sampled_law, "the tuned design"))
    _result(r, args.json, tune.format_result)
    return 0 if r.certified else tune.NOT_CERTIFIED_STATUS


def _figures(args):
    from derive.analysis.report import figures
    from derive.analysis.plant.config import load
    sc = _checked(args, load(args.config))
    only = None if args.only is None else [x.strip() for x in args.only.split(",") if x.strip()]
    unknown = sorted(set(only or ()) - set(figures.NAMES))
    if unknown:
        raise InputError(f"--only: unknown figure(s) {', '.join(unknown)}; choose from "
                         f"{', '.join(figures.NAMES)}")
    paths = figures.make_figures(sc, out=args.out, only=only, quick=args.quick, stream=sys.stderr,
                                 history=args.history)
    emit("\n".join(figures.display_path(p) for p in paths))
    return 0


def _simulate(args):
    from derive.analysis.sim import history, plausibility
    sc = _checked(args, _spacecraft(args))
    path, S = history.simulate_to(sc, args.out, args.duration, args.law, args.points,
                                  lambda ln: print(ln, file=sys.stderr, flush=True))
    warn(args, plausibility.saturation_warnings(sc, S))
    emit(f"wrote {path}: {history.info(S, sc.units)}")
    return 0


def emit(text):
    """Print the command's result and flush it here, so that a full disk or a
    closed pipe is met inside :func:`run` (not at interpreter exit)."""
    try:
        print(text)
        sys.stdout.flush()
    except BrokenPipeError:
        raise
    except OSError as e:
        raise OutputError(f"cannot write the output to standard output: {e.strerror or e}") \
            from None


def run(args):
    """Run a parsed subcommand; returns the exit status.

    The project's own errors (:class:`derive.errors.ToolkitError`: bad input,
    an output that cannot be written, a computation that cannot be done for
    these numbers) end in one line ``error: ...`` and status 2; anything else
    is a bug and keeps its traceback."""
    fn = {"analyze": _analyze, "tune": _tune, "figures": _figures,
          "simulate": _simulate}[args.command]
    try:
        return fn(args)
    except ToolkitError as e:
        return fail(e)
    except BrokenPipeError:          # output piped into e.g. `head`
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


def fail(e):
    """Print ``error: <message>`` as one line on stderr; return 2."""
    msg = " ".join(str(e).split())
    try:
        print(f"error: {msg}", file=sys.stderr)
    except OSError:
        pass
    return 2
