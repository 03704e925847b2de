"""The ``dcg`` command line: one console script, one module per subcommand.

Each module in :mod:`pipeline.commands` exposes ``register(subparsers)``,
which adds its subcommand and sets ``func`` on the parser; heavy imports
happen inside the handlers so ``dcg --help`` stays fast. Errors from bad input
(:class:`dcg.errors.DCGError`) are printed without a traceback, exit status 2.

The subcommands that take ``--set KEY=VALUE`` (train, evaluate, scenario,
run, sweep) also take Hydra-style positional overrides, ``dcg train
configs/default.yaml model.C=0.5``, applied after the ``--set`` ones; anything
else left over is refused with the subcommand's own usage line.

The long-running subcommands (``PROGRESS_COMMANDS``: train, evaluate, run,
scenario, sweep and every corpus action) print a progress line on stderr for
each stage that takes over a second (:mod:`pipeline.harness.progress`); each
of them takes ``--quiet``, which turns the lines off, as ``--json`` does.

Any other exception is a bug or an input not yet checked where it is read:
:func:`report_unexpected` prints one line (what failed, where, what to do),
writes the full traceback to a log file (``$DCG_LOG_DIR``, else
``~/.cache/dcg/logs``, else the temporary directory) whose path it prints,
and ``dcg`` exits 2. It is a safety net; every input has its own check.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import sys

from dcg import __version__
from dcg.errors import DCGError
from pipeline.commands import PROGRESS_COMMANDS, add_quiet, install_signal_handlers, progress_reporting

#: Subcommand modules, in the order ``dcg --help`` lists them.
COMMAND_MODULES = (
    "run", "world", "corpus", "train", "evaluate", "ground", "synth",
    "scenario", "chat", "sweep", "ui",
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
    for name in PROGRESS_COMMANDS:
        if name in sub.choices:
            add_quiet(sub.choices[name])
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
        if action is None or name not in action.choices:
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
    install_signal_handlers()  # SIGTERM unwinds as SIGINT does (exit 143; SIGINT 130)
    parser = build_parser()
    args = parse_args(parser, argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        if args.command not in PROGRESS_COMMANDS:
            return int(args.func(args) or 0)
        with progress_reporting(subcommand_parser(parser, args).prog, args):
            return int(args.func(args) or 0)
    except DCGError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except Exception as e:       # the last resort: never a traceback on the terminal
        return report_unexpected(e, subcommand_parser(parser, args).prog,
                                 sys.argv[1:] if argv is None else argv)


#: Where :func:`report_unexpected` writes tracebacks (first writable wins).
LOG_DIR_ENV = "DCG_LOG_DIR"


def _log_dirs() -> list[str]:
    import tempfile

    cache = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    dirs = [os.environ.get(LOG_DIR_ENV, ""), os.path.join(cache, "dcg", "logs"),
            os.path.join(tempfile.gettempdir(), "dcg-logs")]
    return [d for d in dirs if d]


def _where(error: BaseException) -> str:
    """The file, key or source line an unexpected error is about, as far as it says."""
    import traceback

    parts = []
    if isinstance(error, OSError) and error.filename:
        parts.append(f"file {error.filename}")
    elif isinstance(error, KeyError) and error.args:
        parts.append(f"key {error.args[0]!r}")
    frames = [f for f in traceback.extract_tb(error.__traceback__)
              if "site-packages" not in f.filename and "/lib/python" not in f.filename]
    if frames:
        f = frames[-1]
        parts.append(f"in {os.path.relpath(f.filename) if not f.filename.startswith('<') else f.filename}"
                     f":{f.lineno} ({f.name})")
    return "; ".join(parts)


def report_unexpected(error: Exception, command: str, argv: list[str]) -> int:
    """One line on stderr for an unexpected exception, the full traceback in a log file; exit 2.

    ``command`` is what was running (``dcg world show``), ``argv`` its arguments (logged)."""
    import time
    import traceback

    text = "".join(traceback.format_exception(error))
    header = (f"dcg {__version__}, python {sys.version.split()[0]}, {time.strftime('%Y-%m-%d %H:%M:%S')}\n"
              f"command: dcg {' '.join(argv)}\n\n")
    log = None
    name = f"dcg-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}.log"
    for folder in _log_dirs():
        try:
            os.makedirs(folder, exist_ok=True)
            path = os.path.join(folder, name)
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(header + text)
            log = path
            break
        except OSError:
            continue
    message = " ".join(str(error).split())
    if len(message) > 300:
        message = message[:297] + "..."
    where = _where(error)
    print(f"error: {command} failed unexpectedly: {type(error).__name__}"
          + (f": {message}" if message else "") + (f" [{where}]" if where else "")
          + ". This is a bug or an input dcg does not check yet; "
          + (f"the full traceback is in {log}: please report it with that file"
             if log else f"no log could be written (set {LOG_DIR_ENV} to a writable folder)"),
          file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
