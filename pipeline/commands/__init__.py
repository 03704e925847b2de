"""The ``dcg`` subcommands, one module each (see :mod:`pipeline.cli`)."""

from __future__ import annotations

import argparse
import contextlib
import re

_ROLE = re.compile(r":[a-z]+:`~?([^`]+)`")     # :mod:`pipeline.control.session` -> pipeline.control.session
_LITERAL = re.compile(r"``([^`]+)``")          # ``--json`` -> --json


def plain_text(doc: str | None) -> str:
    """A module docstring as plain text for ``--help``: RST roles and literals unmarked."""
    return _LITERAL.sub(r"\1", _ROLE.sub(r"\1", doc or "")).strip()


#: Where ``--set KEY=VALUE`` collects its overrides (``args.overrides``); :mod:`pipeline.cli` gives
#: every subcommand that has it the Hydra-style positional form too (``dcg train model.C=0.5``).
OVERRIDES = "overrides"


def add_overrides(p: argparse.ArgumentParser, help: str | None = None) -> None:
    """The repeatable ``--set KEY=VALUE`` option of a config-driven subcommand (train, evaluate,
    scenario, run, sweep), into ``args.overrides`` in the order given."""
    p.add_argument("--set", dest=OVERRIDES, action="append", default=[], metavar="KEY=VALUE", help=help)


#: The subcommands whose slow stages print progress lines on stderr (:mod:`pipeline.harness.progress`);
#: :mod:`pipeline.cli` gives each of them (and every ``corpus`` action) ``--quiet``, which turns them off
#: as ``--json`` does.
PROGRESS_COMMANDS = ("train", "evaluate", "run", "scenario", "sweep", "corpus")


def add_quiet(p: argparse.ArgumentParser) -> None:
    """``--quiet`` (no progress lines) on ``p`` and on each of its own subcommands, unless one
    already has a ``--quiet`` of its own (``dcg train --quiet`` also prints only the model directory)."""
    for action in p._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in set(action.choices.values()):
                add_quiet(child)
            return
    if not any("--quiet" in a.option_strings for a in p._actions):
        p.add_argument("--quiet", action="store_true", help="print no progress lines on stderr")


def progress_reporting(command: str, args: argparse.Namespace) -> contextlib.AbstractContextManager[None]:
    """Progress lines on stderr for the stages of ``command`` (``dcg corpus validate``), silent
    with ``--quiet`` or ``--json``."""
    from pipeline.harness import progress

    quiet = bool(getattr(args, "quiet", False) or getattr(args, "json", False))
    return progress.reporting(command, enabled=not quiet)


def install_signal_handlers() -> None:
    """SIGTERM unwinds a command as SIGINT does, exit status 143 (SIGINT: 130); see
    :mod:`pipeline.harness.interrupts`. Called once by :func:`pipeline.cli.main`."""
    from pipeline.harness import interrupts

    interrupts.install()


def output_file(text: str) -> str:
    """argparse ``type`` of an output-file option (``-o``, ``--plot``): refused at once, exit 2,
    when it is a directory, under a file, or cannot be created (:func:`dcg.readers.check_output_file`)."""
    from dcg.readers import OutputPathError, check_output_file

    try:
        check_output_file(text, "output file")
    except OutputPathError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return text


def output_dir(text: str) -> str:
    """argparse ``type`` of an output-directory option (``--run-dir``, ``OUT_DIR``): refused at once,
    exit 2, when it is a file, under a file, or cannot be created."""
    from dcg.readers import OutputPathError, check_output_dir

    try:
        check_output_dir(text, "output directory")
    except OutputPathError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return text
