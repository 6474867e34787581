"""Error types shared by every stage; scripts turn them into a message on stderr and exit 2."""

from __future__ import annotations


class InputError(Exception):
    """Bad user input outside OpenSCAD source: a CLI option, a problem-file key, a data file.

    The message names the option, key or file and the offending value.
    """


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
        return f"{':'.join(where)}: {self.message}" if where else self.message
