"""Command line: ``python -m derive COMMAND``.

Commands
--------
derive    run the symbolic pipeline and write ``generated/`` (``make derive``)
analyze   poles, damping, sign of k, exact stability ranges of (31), (41)
tune      gains that maximize the worst-case damping over an uncertainty box
figures   the paper's Figs. 2, 4-8 and the tuned design (``make figures``)
"""
import argparse
import sys
from pathlib import Path


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m derive",
                                     description="Bias-momentum satellite toolkit")
    sub = parser.add_subparsers(dest="command", required=True)
    p_der = sub.add_parser("derive", help="derive the model and write generated/")
    p_der.add_argument("--out", type=Path, default=None,
                       help="output folder (default: generated/ of the repository)")
    from .analysis import cli as analysis_cli
    analysis_cli.add_subcommands(sub)
    args = parser.parse_args(argv)
    if args.command == "derive":
        from . import build
        build.build(args.out or build.GENERATED)
        return 0
    if args.command in ("analyze", "tune", "figures"):
        return analysis_cli.run(args)
    return 2


if __name__ == "__main__":
    sys.exit(main())
