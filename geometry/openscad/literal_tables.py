"""Large vectors of plain number literals (a polyhedron's points and faces, a table of
coordinates) read without the PEG parser.

openscad-parser's Arpeggio grammar descends a dozen precedence rules for every number of
an expression, about 150 us per character of a number table: a 2.9 MB polyhedron of
41,000 points and 82,000 faces (what an STL-to-SCAD converter writes) ran out of the 60 s
parse limit a quarter of the way in. ``find_tables`` finds, token by token (a whole
vector of numbers, or of such vectors, in one regular-expression match), every maximal
vector literal that holds only number literals (decimal, an optional sign, an exponent)
and nested such vectors, with at least ``MIN_NUMBERS`` numbers, outside comments and
strings and where a vector literal starts (not an index ``a[...]``: the token before it
is no name, number, string, closing bracket or parenthesis). ``blank`` replaces each with
one placeholder name and a block comment of spaces, keeping every newline, so the rest of
the source keeps its lines and columns (syntax errors are located as before); the AST
builder turns the placeholder into a ``ConstantVector`` holding the values, which the
evaluator returns as they are. The values are the evaluator's own: ``float`` of each
literal (the builder's ``NumberLiteral``), negated exactly like a unary minus, in tuples
like ``[...]``'s.

A vector longer than the ``elements`` limit is left to the parser (and its located error).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from openscad_parser.ast import Primary

__all__ = [
    "MIN_NUMBERS",
    "ConstantVector",
    "Table",
    "blank",
    "find_tables",
    "placeholder_prefix",
]

#: a vector literal with fewer numbers goes through the parser as it is
MIN_NUMBERS = 64
#: tokens scanned between two looks at the deadline
_CHECK_EVERY = 1 << 14

_TOKEN = re.compile(
    r"(?P<skip>[ \t\n\r]+|//[^\n]*|/\*.*?(?:\*/|\Z))"  # the grammar's whitespace, comments
    r'|(?P<str>"(?:[^"\\]|\\.)*"?)'
    r"|(?P<num>[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?(?![A-Za-z0-9_$.]))"
    r"|(?P<open>\[)|(?P<close>\])|(?P<paren>\))|(?P<comma>,)"
    r"|(?P<word>[A-Za-z0-9_$.]+)"
    r"|(?P<other>.)",
    re.S,
)
_NUMBER_TEXT = r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?"
#: a number literal (findall's group 1) and a vector of numbers with only spaces between
#: (what follows each number is then a space, a comma or ``]``: no look-ahead needed)
_NUMBER = re.compile(rf"({_NUMBER_TEXT})")
_WS = r"[ \t\n\r]*"  # Arpeggio's whitespace (not Python's \s: a no-break space is an error)
_FLAT = re.compile(rf"\[{_WS}{_NUMBER_TEXT}(?:{_WS},{_WS}{_NUMBER_TEXT})*{_WS}\]")
_FLAT2 = re.compile(rf"\[{_WS}{_FLAT.pattern}(?:{_WS},{_WS}{_FLAT.pattern})*{_WS}\]")
_NOT_NEWLINE = re.compile(r"[^\n]")
#: tokens after which ``[`` is an index or a syntax error, not a vector literal (after ``)``
#: too: a vector literal after ``let(...)`` or ``for (...)`` is left to the parser)
_NOT_BEFORE = frozenset(("num", "str", "close", "paren", "word"))


@dataclass(frozen=True)
class Table:
    """A vector literal of numbers at ``start``..``end`` (offsets) of the source: its
    ``value`` (nested tuples of floats) and its longest vector's length."""

    start: int
    end: int
    value: tuple[Any, ...]
    longest: int


@dataclass
class ConstantVector(Primary):  # type: ignore[misc]
    """A vector literal of numbers read by ``find_tables``: ``value`` as the evaluator
    makes it, ``longest`` its longest vector's length (for the ``elements`` limit)."""

    value: tuple[Any, ...]
    longest: int

    def __str__(self) -> str:
        """The source as the library prints a vector literal: ``[1, 2.5, -3]``."""
        return _text(self.value)

    def build_scope(self, parent_scope: Any) -> None:
        """A leaf: nothing below it has a scope."""


def _text(value: Any) -> str:
    if isinstance(value, tuple):
        return "[" + ", ".join(_text(v) for v in value) + "]"
    s = str(value)
    return s[:-2] if "e" not in s and s.endswith(".0") else s


class _Frame:
    """One open ``[`` of a candidate: its start, items, and complete candidates inside."""

    __slots__ = ("start", "items", "numbers", "longest", "done", "expect")

    def __init__(self, start: int) -> None:
        self.start = start
        self.items: list[Any] = []
        self.numbers = 0
        self.longest = 0
        self.done: list[Table] = []  # complete vectors inside, kept if this one fails
        self.expect = True  # an element (or ``]``) may come next, not a comma


def find_tables(
    text: str, max_elements: int, check: Callable[[int], None] | None = None
) -> list[Table]:
    """Every maximal vector literal of ``text`` with only numbers (and such vectors) in
    it, at least ``MIN_NUMBERS`` numbers and no vector over ``max_elements`` elements, in
    source order. ``check(offset)`` is called every few thousand tokens (it may raise:
    the deadline)."""
    found: list[Table] = []
    stack: list[_Frame] = []
    last = "other"  # kind of the last significant token outside a candidate
    pos, count, size = 0, 0, len(text)
    while pos < size:
        m = _TOKEN.match(text, pos)
        assert m is not None  # the last alternative matches any character
        pos = m.end()
        count += 1
        if check is not None and count % _CHECK_EVERY == 0:
            check(m.start())
        kind = m.lastgroup
        if kind == "skip":
            continue
        top = stack[-1] if stack else None
        if kind == "open" and (top.expect if top else last not in _NOT_BEFORE):
            frame = _Frame(m.start())
            stack.append(frame)
            quick = _FLAT2.match(text, m.start()) or _FLAT.match(text, m.start())
            if quick is None:
                continue
            _read_quick(frame, quick.group())
            pos = quick.end()
            if _closed(stack, pos, max_elements, found):
                last = "close"
        elif top is None:
            last = kind or "other"
        elif kind == "num" and top.expect:
            top.items.append(float(m.group()))
            top.numbers += 1
            top.expect = False
        elif kind == "comma" and not top.expect:
            top.expect = True
        elif kind == "close" and (not top.expect or not top.items):
            if _closed(stack, pos, max_elements, found):
                last = "close"
        else:  # not a plain number vector: the complete vectors inside stand alone (a
            # ``[`` here follows a number or a ``]``: an index, not a vector literal)
            _abandon(stack, found)
            last = kind or "other"
    _abandon(stack, found)  # unclosed at the end: the parser reports it
    found.sort(key=lambda t: t.start)
    return found


def _read_quick(frame: _Frame, source: str) -> None:
    """Fill ``frame`` from ``source``: a vector of numbers, or a vector of such vectors
    (``_FLAT``, ``_FLAT2``; a polyhedron's points and faces in one regular expression
    each rather than a token at a time)."""
    numbers = list(map(float, _NUMBER.findall(source, 1)))
    frame.numbers = len(numbers)
    rows = _FLAT.findall(source, 1)
    if not rows:  # numbers only
        frame.items = numbers
        return
    values, at = [], 0
    for row in rows:  # a row of n numbers has n - 1 commas (``_FLAT``: nothing else)
        n = row.count(",") + 1
        values.append(tuple(numbers[at : at + n]))
        at += n
    frame.items = values
    frame.longest = max(map(len, values))


def _closed(stack: list[_Frame], end: int, max_elements: int, found: list[Table]) -> bool:
    """Close the innermost open vector (its ``]`` ends at ``end``): into its parent, or
    into ``found`` when it is outermost and large enough. True when no candidate is open
    any more."""
    top = stack.pop()
    table = Table(top.start, end, tuple(top.items), max(top.longest, len(top.items)))
    if table.longest > max_elements:  # the parser gives its error for the whole candidate
        stack.append(top)
        _abandon(stack, found)
        return True
    if not stack:
        found.extend([table] if top.numbers >= MIN_NUMBERS else top.done)
        return True
    parent = stack[-1]
    parent.items.append(table.value)
    parent.numbers += top.numbers
    parent.longest = max(parent.longest, table.longest)
    parent.expect = False
    parent.done.extend([table] if top.numbers >= MIN_NUMBERS else top.done)
    return False


def _abandon(stack: list[_Frame], found: list[Table]) -> None:
    """The open candidates are not tables: keep the complete ones inside them."""
    for frame in stack:
        found.extend(frame.done)
    stack.clear()


def blank(text: str, tables: list[Table], prefix: str) -> tuple[str, dict[str, Table]]:
    """``text`` with each table replaced by a placeholder name ``<prefix><k>`` and a block
    comment of spaces, every newline kept (every other character keeps its line and
    column; the parser skips one comment in one regular-expression match, spaces one by
    one), and the tables by name. A table with no room for its name and the comment's
    ends is left as it is."""
    out: list[str] = []
    names: dict[str, Table] = {}
    pos = 0
    for k, t in enumerate(tables):
        name = f"{prefix}{k}"
        filled = _fill(text[t.start : t.end], name)
        if filled is None:
            continue
        out.append(text[pos : t.start])
        out.append(filled)
        names[name] = t
        pos = t.end
    out.append(text[pos:])
    return "".join(out), names


def _fill(chunk: str, name: str) -> str | None:
    """``chunk`` as ``name/* ... */`` with spaces and the chunk's newlines in the comment
    (the name on the first line piece that holds it and ``/*``, ``*/`` on the last two
    characters of a line after it), or None when it does not fit."""
    at = start = 0
    for piece in chunk.split("\n"):
        if len(piece) >= len(name) + 2:
            at = start
            break
        start += len(piece) + 1
    else:
        return None
    opened = at + len(name) + 2
    end = len(chunk) - 2
    while end >= opened and "\n" in chunk[end : end + 2]:
        end -= 1
    if end < opened:
        return None
    spaces = _NOT_NEWLINE.sub(" ", chunk)
    return spaces[:at] + name + "/*" + spaces[opened:end] + "*/" + spaces[end + 2 :]


def placeholder_prefix(text: str) -> str:
    """A name prefix that occurs nowhere in ``text``."""
    prefix = "_scad_table_"
    while prefix in text:
        prefix = "_" + prefix
    return prefix
