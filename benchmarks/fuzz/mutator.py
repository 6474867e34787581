"""The one seeded byte/token mutator of the text input kinds (problem TOML, scene.json,
path and trajectory CSV, plan.json), and the byte mutator every kind shares.

``mutate(rng, text, syntax)`` applies one to three mutations drawn by weight from
``MUTATIONS`` to ``text`` and returns the bytes and what was done; ``syntax`` names the
format's separators (``Syntax``) so the bracket mutation and the deep nesting speak the
format. The mutations:

- ``number``: a number literal becomes an extreme value (1e300, nan, inf, 1e400, -0, ...)
- ``token``: a token (string, number, name, punctuation) deleted, duplicated or swapped
- ``line``: a line, or a block of up to 5, deleted or duplicated
- ``grow``: a line repeated 10^3 to 2*10^5 times (row limits, linear reading)
- ``bracket``: a separator of the format deleted or inserted
- ``nesting``: a value wrapped in 100 to 100,000 levels of the format's brackets
- ``name``: a string or name made 100,000 characters long
- ``bytes``: non-UTF-8 bytes, a NUL, truncation or random bytes (``mutate_bytes``)

Every choice comes from ``rng``, so a case is a function of its seed and index.
"""

from __future__ import annotations

import random
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import partial

__all__ = [
    "EXTREME_VALUES",
    "MUTATIONS",
    "Syntax",
    "apply_mutations",
    "mutate",
    "mutate_bytes",
    "mutate_line",
    "splice",
    "line_column",
]

EXTREME_VALUES = (
    "1e300",
    "-1e300",
    "1e400",
    "nan",
    "inf",
    "-inf",
    "-0",
    "0",
    "1e-300",
    "1e6",
    "1e9",
    "4294967297",
    "-1",
    "1e15",
    "0.5",
)
GROW_COUNTS = (1_000, 10_000, 100_001, 200_000)
NESTING_DEPTHS = (100, 1_000, 10_000, 100_000)


@dataclass(frozen=True)
class Syntax:
    """A format's separators (inserted or deleted) and its nesting brackets (open, close)."""

    separators: str
    nesting: tuple[str, str] = ("[", "]")


_TOKEN = re.compile(
    r'"(?:[^"\\\n]|\\.)*"|[A-Za-z_][A-Za-z0-9_.]*|[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|\S'
)
_NUMBER = re.compile(r"(?<![A-Za-z0-9_.])[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_STRING_OR_NAME = re.compile(r'"(?:[^"\\\n]|\\.)*"|(?<![A-Za-z0-9_])[A-Za-z_][A-Za-z0-9_]*')


def splice(text: str, start: int, end: int, new: str) -> str:
    """``text`` with ``text[start:end]`` replaced by ``new``."""
    return text[:start] + new + text[end:]


def line_column(text: str, offset: int) -> str:
    """``line:column`` (1-based) of ``offset`` in ``text``, for a mutation's description."""
    line = text.count("\n", 0, offset) + 1
    return f"{line}:{offset - text.rfind(chr(10), 0, offset)}"


def mutate_number(rng: random.Random, text: str, syntax: Syntax) -> tuple[str, str]:
    """Replace a number literal with an extreme value."""
    found = list(_NUMBER.finditer(text))
    if not found:
        return text, "number: none"
    m = rng.choice(found)
    value = rng.choice(EXTREME_VALUES)
    return splice(text, m.start(), m.end(), value), (
        f"number {m.group()[:20]!r}->{value} @{line_column(text, m.start())}"
    )


def mutate_token(rng: random.Random, text: str, syntax: Syntax) -> tuple[str, str]:
    """Delete, duplicate or swap tokens."""
    tokens = list(_TOKEN.finditer(text))
    if not tokens:
        return text, "token: none"
    m = rng.choice(tokens)
    op = rng.choice(("delete", "duplicate", "swap"))
    where = line_column(text, m.start())
    if op == "delete":
        return splice(text, m.start(), m.end(), ""), f"token delete {m.group()[:20]!r} @{where}"
    if op == "duplicate":
        new = m.group() + rng.choice(("", " ", ",")) + m.group()
        return splice(text, m.start(), m.end(), new), f"token dup {m.group()[:20]!r} @{where}"
    a, b = sorted((m, rng.choice(tokens)), key=lambda t: t.start())
    if a.start() == b.start():
        return text, "token swap: same"
    swapped = text[: a.start()] + b.group() + text[a.end() : b.start()] + a.group()
    return swapped + text[b.end() :], f"token swap {a.group()[:10]!r}<->{b.group()[:10]!r}"


def mutate_line(rng: random.Random, text: str, syntax: Syntax) -> tuple[str, str]:
    """Delete or duplicate a line (or a block of up to 5)."""
    lines = text.split("\n")
    i = rng.randrange(len(lines))
    n = rng.choice((1, 1, 2, 5))
    if rng.random() < 0.5:
        del lines[i : i + n]
        return "\n".join(lines), f"line delete {i + 1}+{n}"
    lines[i:i] = lines[i : i + n]
    return "\n".join(lines), f"line dup {i + 1}+{n}"


def mutate_grow(rng: random.Random, text: str, syntax: Syntax) -> tuple[str, str]:
    """Repeat one line many times (a long file)."""
    lines = text.split("\n")
    i = rng.randrange(len(lines))
    k = rng.choice(GROW_COUNTS)
    lines[i:i] = [lines[i]] * k
    return "\n".join(lines), f"grow line {i + 1} x{k}"


def mutate_bracket(rng: random.Random, text: str, syntax: Syntax) -> tuple[str, str]:
    """Delete or insert one of the format's separators."""
    spots = [i for i, c in enumerate(text) if c in syntax.separators]
    if spots and rng.random() < 0.5:
        i = rng.choice(spots)
        return splice(text, i, i + 1, ""), f"separator delete {text[i]!r} @{line_column(text, i)}"
    i = rng.randrange(len(text) + 1)
    c = rng.choice(syntax.separators)
    return splice(text, i, i, c), f"separator insert {c!r} @{line_column(text, i)}"


def mutate_nesting(rng: random.Random, text: str, syntax: Syntax) -> tuple[str, str]:
    """Wrap a number in many levels of the format's brackets."""
    found = list(_NUMBER.finditer(text))
    if not found:
        return text, "nesting: no number"
    m = rng.choice(found)
    depth = rng.choice(NESTING_DEPTHS)
    o, c = syntax.nesting
    return splice(text, m.start(), m.end(), o * depth + m.group() + c * depth), (
        f"nesting x{depth} @{line_column(text, m.start())}"
    )


def mutate_name(rng: random.Random, text: str, syntax: Syntax) -> tuple[str, str]:
    """Make a string or name 100,000 characters long."""
    found = list(_STRING_OR_NAME.finditer(text))
    if not found:
        return text, "name: none"
    m = rng.choice(found)
    long = "n" * 100_000
    new = f'"{long}"' if m.group().startswith('"') else long
    return splice(text, m.start(), m.end(), new), f"name {m.group()[:20]!r} long"


def mutate_bytes(rng: random.Random, data: bytes) -> tuple[bytes, str]:
    """Byte-level corruption: non-UTF-8 bytes, a NUL, an invalid sequence, truncation."""
    if not data:
        return b"\xff", "bytes: empty -> 0xff"
    i = rng.randrange(len(data))
    op = rng.choice(("high", "nul", "invalid", "truncate", "many"))
    if op == "high":
        return data[:i] + bytes([rng.randrange(0x80, 0x100)]) + data[i + 1 :], f"bytes high @{i}"
    if op == "nul":
        return data[:i] + b"\x00" + data[i:], f"bytes nul @{i}"
    if op == "invalid":
        return data[:i] + b"\xc3\x28\xe2\x82" + data[i:], f"bytes invalid @{i}"
    if op == "truncate":
        return data[:i], f"bytes truncate @{i}"
    out = bytearray(data)
    for _ in range(rng.randint(2, 20)):
        out[rng.randrange(len(out))] = rng.randrange(256)
    return bytes(out), "bytes many random"


TextMutation = Callable[[random.Random, str, Syntax], tuple[str, str]]
MUTATIONS: dict[str, tuple[float, TextMutation | None]] = {
    "number": (6.0, mutate_number),
    "token": (3.0, mutate_token),
    "line": (1.5, mutate_line),
    "grow": (0.5, mutate_grow),
    "bracket": (1.5, mutate_bracket),
    "nesting": (0.5, mutate_nesting),
    "name": (0.5, mutate_name),
    "bytes": (1.0, None),  # applied to the encoded text, last
}


def apply_mutations(
    rng: random.Random,
    text: str,
    table: Mapping[str, tuple[float, Callable[[random.Random, str], tuple[str, str]] | None]],
) -> tuple[bytes, list[str]]:
    """``text`` after one to three mutations drawn by weight from ``table`` (name ->
    (weight, text mutation; None for ``mutate_bytes`` on the encoded text, applied last));
    the encoded result and the mutations' descriptions."""
    names = list(table)
    weights = [table[n][0] for n in names]
    chosen = rng.choices(names, weights, k=rng.choice((1, 1, 1, 2, 3)))
    done: list[str] = []
    for name in chosen:
        fn = table[name][1]
        if fn is not None:
            text, what = fn(rng, text)
            done.append(what)
    data = text.encode("utf-8")
    if None in (table[n][1] for n in chosen):
        data, what = mutate_bytes(rng, data)
        done.append(what)
    return data, done


def mutate(rng: random.Random, text: str, syntax: Syntax) -> tuple[bytes, list[str]]:
    """``text`` after one to three mutations drawn from ``MUTATIONS`` in ``syntax``; their
    descriptions (``apply_mutations``)."""
    table = {
        name: (weight, None if fn is None else partial(fn, syntax=syntax))
        for name, (weight, fn) in MUTATIONS.items()
    }
    return apply_mutations(rng, text, table)
