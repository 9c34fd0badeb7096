"""The ``lamella`` command line (also ``python -m lamella``)."""

from __future__ import annotations

import argparse
import sys


def _accuracy(_: argparse.Namespace) -> int:
    from lamella.accuracy import report

    print(report())
    return 0


def _demo(_: argparse.Namespace) -> int:
    from lamella.accuracy import report
    from lamella.demo import run

    print(report())
    print()
    return run()


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with its subcommands."""
    parser = argparse.ArgumentParser(
        prog="lamella", description="Thin liquid films with codimensional SPH, in SI units."
    )
    from lamella import __version__

    parser.add_argument("--version", action="version", version=f"lamella {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    accuracy = commands.add_parser(
        "accuracy", help="measure every surface operator on a sphere and a plane"
    )
    accuracy.set_defaults(run=_accuracy)
    demo = commands.add_parser(
        "demo", help="the accuracy report, then a soap bubble ringing in its l = 2 mode"
    )
    demo.set_defaults(run=_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    args = build_parser().parse_args(argv)
    return int(args.run(args))


if __name__ == "__main__":
    sys.exit(main())
