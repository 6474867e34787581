"""Error types shared by every stage; scripts turn them into a message on stderr and exit 2.

An error message is one line whatever it quotes: ``str()`` of either type escapes line
breaks and other control characters (a file name or string literal may hold them).
"""

from __future__ import annotations

import re

_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


def one_line(text: str) -> str:
    """``text`` with line breaks and other control characters escaped (``\\n``, ``\\x00``)."""
    return _CONTROL.sub(lambda m: repr(m.group())[1:-1], text)


class InputError(Exception):
    """Bad user input outside OpenSCAD source: a CLI option, a problem-file key, a data file.

    The message names the option, key or file and the offending value.
    """

    def __str__(self) -> str:
        return one_line(super().__str__())


class ScadError(InputError):
    """An error in OpenSCAD source, located by file, 1-based line and column."""

    def __init__(
        self,
        message: str,
        file: str | None = None,
        line: int | None = None,
        column: int | None = None,
    ) -> None:
        self.message = message
        self.file = file
        self.line = line
        self.column = column
        super().__init__(str(self))

    def __str__(self) -> str:
        where = [str(p) for p in (self.file, self.line, self.column) if p is not None]
        return one_line(f"{':'.join(where)}: {self.message}" if where else self.message)
