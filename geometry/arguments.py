"""Command-line parsing whose usage errors are one line, exit 2, like every other bad input.

Shared by the commands (``scripts/``) and the benchmark entry points (``benchmarks/``),
which must not import the commands: ``argparse`` prints the whole usage before its
message, this parser prints ``NAME: error: MESSAGE (see PROG --help)`` alone.
"""

from __future__ import annotations

import argparse
from typing import NoReturn

from geometry.errors import one_line

__all__ = ["EXIT_USAGE", "ArgumentParser", "command_name"]

#: the exit status of a usage error (as of any bad input)
EXIT_USAGE = 2


def command_name(prog: str) -> str:
    """The short name errors start with: ``plan`` for ``python -m scripts.plan`` or
    ``plan.py``."""
    name = prog.split()[-1] if prog.strip() else "command"
    name = name.removesuffix(".py")
    return name.rsplit(".", 1)[-1].rsplit("/", 1)[-1] or "command"


class ArgumentParser(argparse.ArgumentParser):
    """``argparse.ArgumentParser`` whose usage errors are one line on stderr,
    ``NAME: error: MESSAGE (see --help)``, and exit 2, like every other bad input
    (argparse prints the whole usage first)."""

    def error(self, message: str) -> NoReturn:
        """Print the one-line error and exit 2."""
        name = command_name(self.prog)
        self.exit(EXIT_USAGE, f"{name}: error: {one_line(message)} (see {self.prog} --help)\n")
