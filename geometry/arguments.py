"""Command-line parsing whose usage errors are one line, exit 2, like every other bad input.

Shared by the commands (``scripts/``) and the benchmark entry points (``benchmarks/``),
which must not import the commands: ``argparse`` prints the whole usage before its
message, this parser prints ``NAME: error: MESSAGE (see PROG --help)`` alone.
"""

from __future__ import annotations

import argparse
from typing import NoReturn

from geometry.errors import InputError, one_line

__all__ = ["EXIT_USAGE", "MAX_SEEDS", "ArgumentParser", "command_name", "parse_seeds"]

#: the exit status of a usage error (as of any bad input)
EXIT_USAGE = 2
#: the most seeds a benchmark's --seeds may name
MAX_SEEDS = 10_000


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


def parse_seeds(text: str, option: str = "--seeds") -> list[int]:
    """``a-b`` (inclusive) or ``a,b,c`` into seeds >= 0, at most ``MAX_SEEDS`` of them
    (counted before the list is made); InputError naming ``option`` otherwise."""
    try:
        if "-" in text:
            a, b = (int(x) for x in text.split("-", 1))
            if b - a + 1 > MAX_SEEDS:
                raise InputError(f"{option}: {text!r} names over {MAX_SEEDS:,} seeds")
            seeds = list(range(a, b + 1))
        else:
            seeds = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise InputError(f"{option}: expected a-b or a,b,c, got {text!r}") from None
    if not seeds or len(seeds) > MAX_SEEDS or min(seeds) < 0:
        raise InputError(f"{option}: {text!r} gives no seeds, a negative one or too many")
    return seeds
