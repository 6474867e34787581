"""The input kinds the harness fuzzes: for each, the command that reads it and a generator
of mutated inputs. A new kind (problem TOML, scene.json, path CSV, plan folders) plugs in
as one more ``InputKind`` in ``KINDS``.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Case:
    """One generated input, written under a work folder.

    ``args`` are the command's arguments, ``input_file`` the mutated file (kept for
    failures), ``description`` what was done to it, ``check_output`` None when the
    output of a successful run is valid, else what is wrong with it.
    """

    args: list[str]
    input_file: Path
    description: str
    check_output: Callable[[], str | None]


@dataclass(frozen=True)
class InputKind:
    """An input format: ``module`` is run as ``python -m module args`` (or its
    ``main(args)`` in a forked child); ``make_case(rng, work)`` writes one mutated input
    into the empty folder ``work`` and returns its Case; ``env`` is added to the
    command's environment; ``warm_up`` (``"module:function"``, optional) is called once in
    the fork server before any child is forked, to share costly set-up (it must not
    start threads)."""

    name: str
    module: str
    make_case: Callable[[random.Random, Path], Case]
    env: dict[str, str]
    warm_up: str = ""
