"""Errors raised for bad GR(1) specifications."""

from __future__ import annotations

from dcg.errors import DCGError


class SpecError(DCGError):
    """A GR(1) specification that cannot be read or is not well-formed.

    The message names the file and line (``file:line``), the section
    (e.g. ``[SYS_TRANS]``) and, where relevant, the offending variable.
    """

    def __init__(self, message: str, *, source: str = "<memory>", line: int | None = None,
                 section: str | None = None, variable: str | None = None):
        self.source = source
        self.line = line
        self.section = section
        self.variable = variable
        where = source if line is None else f"{source}:{line}"
        if section:
            where += f": section {section}"
        super().__init__(f"{where}: {message}")


class SynthesisError(DCGError):
    """Misuse of a synthesised controller (e.g. inputs that violate the assumptions)."""
