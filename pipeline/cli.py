"""The ``dcg`` command line: one console script, one module per subcommand.

Each module in :mod:`pipeline.commands` exposes ``register(subparsers)``,
which adds its subcommand and sets ``func`` on the parser; heavy imports
happen inside the handlers so ``dcg --help`` stays fast. Errors from bad input
(:class:`dcg.errors.DCGError`) are printed without a traceback, exit status 2.

The subcommands that take ``--set KEY=VALUE`` (train, evaluate, scenario,
run, sweep) also take Hydra-style positional overrides, ``dcg train
configs/default.yaml model.C=0.5``, applied after the ``--set`` ones; anything
else left over is refused with the subcommand's own usage line.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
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
    for command in sub.choices.values():
        _add_positional_overrides(command)
    return parser


#: A Hydra-style override: a dotted key, "=", a value (``model.C=0.5``, ``trial.seed=1``).
_OVERRIDE = re.compile(r"[A-Za-z_][\w-]*(\.[\w-]+)*=")
_POSITIONAL_OVERRIDES = "positional_overrides"


def looks_like_override(text: str) -> bool:
    return bool(_OVERRIDE.match(text))


def _add_positional_overrides(command: argparse.ArgumentParser) -> None:
    """``KEY=VALUE`` positionals beside ``--set KEY=VALUE`` for a subcommand that has ``--set``."""
    if not any(a.dest == "overrides" for a in command._actions):
        return
    command.add_argument(_POSITIONAL_OVERRIDES, nargs="*", default=[], metavar="KEY=VALUE",
                         help="an override as with --set, Hydra style (e.g. model.C=0.5); "
                              "applied after the --set ones")


def subcommand_parser(parser: argparse.ArgumentParser, args: argparse.Namespace) -> argparse.ArgumentParser:
    """The (sub)subcommand parser that ``args`` were parsed by (``dcg corpus stats`` -> its parser)."""
    while True:
        action = next((a for a in parser._actions if isinstance(a, argparse._SubParsersAction)), None)
        name = getattr(args, action.dest, None) if action is not None else None
        if name not in (action.choices if action is not None else {}):
            return parser
        parser = action.choices[name]


def _take_overrides(command: argparse.ArgumentParser, args: argparse.Namespace, extras: list[str]) -> None:
    """Move Hydra-style ``KEY=VALUE`` arguments into ``args.overrides``; refuse anything else
    left over with the subcommand's own usage line."""
    extras = list(getattr(args, _POSITIONAL_OVERRIDES, [])) + list(extras)
    if hasattr(args, _POSITIONAL_OVERRIDES):
        delattr(args, _POSITIONAL_OVERRIDES)
    if not hasattr(args, "overrides"):
        if extras:
            command.error(f"unrecognized arguments: {' '.join(extras)}")
        return
    moved = []
    # a file positional that took an override (``dcg train model.C=0.5``): the override moves
    # over, and an optional file falls back to its default (or to a file named after it)
    for action in command._actions:
        value = getattr(args, action.dest, None)
        if action.option_strings or action.dest == "overrides" or not isinstance(value, str):
            continue
        if looks_like_override(value) and not os.path.exists(value):
            if action.nargs != "?":
                command.error(f"{value!r} looks like a KEY=VALUE override; the "
                              f"{action.metavar or action.dest} argument must come first")
            moved.append(value)
            rest = [e for e in extras if not looks_like_override(e)]
            if rest and not rest[0].startswith("-"):
                extras.remove(rest[0])
                setattr(args, action.dest, rest[0])
            else:
                setattr(args, action.dest, action.default)
    bad = [e for e in extras if not looks_like_override(e)]
    if bad:
        hint = "" if all(b.startswith("-") for b in bad) else \
            " (an override looks like KEY=VALUE, e.g. model.C=0.5, or --set KEY=VALUE)"
        command.error(f"unrecognized arguments: {' '.join(bad)}{hint}")
    args.overrides = list(args.overrides) + moved + extras


def parse_args(parser: argparse.ArgumentParser, argv: list[str] | None = None) -> argparse.Namespace:
    """``parser.parse_args`` with Hydra-style overrides moved into ``args.overrides`` and
    leftovers refused by the subcommand's parser (its usage line, not the top-level one)."""
    args, extras = parser.parse_known_args(argv)
    if getattr(args, "func", None):
        _take_overrides(subcommand_parser(parser, args), args, extras)
    elif extras:
        parser.error(f"unrecognized arguments: {' '.join(extras)}")
    return args


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parse_args(parser, argv)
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
