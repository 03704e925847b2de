"""The ``dcg`` command line: one console script, one module per subcommand.

Each module in :mod:`pipeline.commands` exposes ``register(subparsers)``,
which adds its subcommand and sets ``func`` on the parser; heavy imports
happen inside the handlers so ``dcg --help`` stays fast. Errors from bad input
(:class:`dcg.errors.DCGError`) are printed without a traceback, exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from dcg import __version__
from dcg.errors import DCGError

#: Subcommand modules, in the order ``dcg --help`` lists them.
COMMAND_MODULES = (
    "run", "world", "corpus", "train", "evaluate", "ground", "synth",
    "scenario", "chat", "sweep",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dcg",
        description="Distributed Correspondence Graph grounding to GR(1) controllers for Astrobee.")
    parser.add_argument("--version", action="version", version=f"dcg {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(f"pipeline.commands.{name}")
        except ModuleNotFoundError as e:
            if e.name == f"pipeline.commands.{name}":
                continue  # subcommand not installed in this checkout
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except DCGError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
