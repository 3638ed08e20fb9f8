"""Command line: ``python -m derive COMMAND``.

Commands
--------
derive    run the symbolic pipeline and write ``generated/`` (``make derive``)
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
    args = parser.parse_args(argv)
    if args.command == "derive":
        from . import build
        build.build(args.out or build.GENERATED)
        return 0
    return 2


if __name__ == "__main__":
    sys.exit(main())
