"""Command line: ``python -m derive COMMAND``.

Commands
--------
derive    run the symbolic pipeline and write ``generated/`` (``make derive``);
          ``derive --check`` writes nothing and reports stale files (exit 1)
analyze   poles, damping, sign of k, exact stability ranges of (31), (41)
tune      gains that maximize the worst-case damping over an uncertainty box
figures   the paper's Figs. 2, 4-8 and the tuned design (``make figures``)
simulate  fly the design and write its time history (CSV or MATLAB .mat)
montecarlo a Monte Carlo campaign of the flight C in the loop (local or dask)
"""
import argparse
import os
import re
import sys
from pathlib import Path

# The tools' matrices are small (companion matrices of degree 6-10, batched):
# BLAS threads only contend for them (tune takes 1.7 times the processor time
# and 1.3 times the wall time with them on 2 cores). Set before NumPy loads;
# a value the user set is kept.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


class _Parser(argparse.ArgumentParser):
    """argparse with the toolkit's error format: one line ``error: ...``
    naming the bad option, exit status 2 (``--help`` still prints usage)."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        # a negative number in exponent form (--knut -1e4) is a value, not an option
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")

    def error(self, message):
        self.exit(2, f"error: {self.prog.split()[-1]}: {message} (see --help)\n")


def main(argv=None):
    """Run ``python -m derive``; returns the exit status (130 on Ctrl-C)."""
    try:
        return _main(argv)
    except KeyboardInterrupt:
        try:
            print("error: interrupted", file=sys.stderr)
        except OSError:
            pass
        return 130


def _main(argv):
    parser = _Parser(prog="python -m derive", description="Bias-momentum satellite toolkit")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    p_der = sub.add_parser("derive", help="derive the model and write generated/")
    p_der.add_argument("--out", type=Path, default=None,
                       help="output folder (default: generated/ of the repository)")
    p_der.add_argument("--check", action="store_true",
                       help="write nothing: regenerate into a temporary folder and report "
                            "the files of the output folder that are stale (exit status 1)")
    from derive.analysis import cli as analysis_cli
    analysis_cli.add_subcommands(sub)
    from derive.campaign import cli as campaign_cli
    campaign_cli.add_subcommand(sub)
    args = parser.parse_args(argv)
    if args.command == "derive":
        from derive.emit import build
        from derive.analysis.cli import fail
        from derive.errors import ToolkitError
        try:
            if args.check:
                return build.check(args.out or build.GENERATED)
            build.build(args.out or build.GENERATED)    # checks the folder first
        except ToolkitError as e:
            return fail(e)
        return 0
    if args.command in ("analyze", "tune", "figures", "simulate"):
        return analysis_cli.run(args)
    if args.command == "montecarlo":
        return campaign_cli.run(args)
    return 2


if __name__ == "__main__":
    sys.exit(main())
