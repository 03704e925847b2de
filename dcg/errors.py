"""User-facing errors.

Every error a user can cause (a bad file, key, word or command) is a
:class:`DCGError`. Its message names the file, line or key and says what to do;
the CLI prints it without a traceback and exits with status 2.
"""

from __future__ import annotations

from dataclasses import dataclass


class DCGError(Exception):
    """Base class of the errors that come from bad input, not from a bug."""


@dataclass(frozen=True)
class Problem:
    """One problem found in a file: where it is and what is wrong."""

    path: str
    line: int | None
    message: str

    def __str__(self) -> str:
        where = self.path if self.line is None else f"{self.path}:{self.line}"
        return f"{where}: {self.message}"


class ProblemsError(DCGError):
    """Several problems in one input, all reported at once."""

    def __init__(self, problems: list[Problem], summary: str = ""):
        self.problems = list(problems)
        head = summary or f"{len(self.problems)} problem(s)"
        super().__init__(head + "\n" + "\n".join(f"  {p}" for p in self.problems))


class SymbolSyntaxError(DCGError):
    """A symbol or grounding set that does not follow the canonical text form."""


class TreeSyntaxError(DCGError):
    """A bracketed phrase tree that cannot be read."""


class WorldError(DCGError):
    """A world file that is malformed or inconsistent."""


class CorpusError(ProblemsError):
    """A corpus file with one or more invalid examples."""


class ConfigError(DCGError):
    """A config file or override with an unknown key or a wrong type."""


class ModelError(DCGError):
    """A model directory that is missing, damaged or incompatible."""
