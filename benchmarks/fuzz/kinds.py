"""The input kinds the harness fuzzes: for each, the command that reads it and a generator
of mutated inputs: ``.scad`` (``benchmarks.fuzz.scad``) and the kinds of
``benchmarks.fuzz.files`` (problem TOML, scene.json, path and trajectory CSV, plan.json,
plan folders rendered). A new kind plugs in as one more ``InputKind``.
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
    output of a successful run is valid, else what is wrong with it; ``located`` tells
    whether a one-line error locates the problem (None: ``file:line:col``, as for
    OpenSCAD input).
    """

    args: list[str]
    input_file: Path
    description: str
    check_output: Callable[[], str | None]
    located: Callable[[str], bool] | None = None


@dataclass(frozen=True)
class InputKind:
    """An input format: ``module`` is run as ``python -m module args`` (or its
    ``main(args)`` in a forked child); ``make_case(rng, work)`` writes one mutated input
    into the empty folder ``work`` and returns its Case; ``env`` is added to the
    command's environment; ``warm_up`` (``"module:function"``, optional) is called once in
    the fork server before any child is forked, to share costly set-up (it must not
    start threads); ``ok_codes`` are the exit codes that are results (verify's 1: not
    certified; plan's 3: no path within the time limit), their output checked;
    ``seconds`` the default wall-clock limit per case."""

    name: str
    module: str
    make_case: Callable[[random.Random, Path], Case]
    env: dict[str, str]
    warm_up: str = ""
    ok_codes: tuple[int, ...] = (0,)
    seconds: float = 10.0
