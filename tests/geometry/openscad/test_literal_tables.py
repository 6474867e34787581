"""Number tables read around the PEG parser (``literal_tables``): the same values bit for
bit as the parser's, the same lines and columns for everything after them, untouched
where ``[`` is an index or inside comments and strings, and a large polyhedron that once
ran out of the parse limit."""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from geometry.errors import ScadError
from geometry.openscad import literal_tables, parse
from geometry.openscad.evaluator import Evaluator, evaluate_source
from geometry.openscad.limits import Budget, Limits
from geometry.openscad.literal_tables import ConstantVector, find_tables


def _bits(value: Any) -> Any:
    """A value with every float as its bits (-0.0, nan and inf compared exactly)."""
    if isinstance(value, tuple):
        return tuple(_bits(v) for v in value)
    return struct.pack("<d", value) if isinstance(value, float) else value


def _values(src: str, fast: bool) -> tuple[list[Any], list[bool]]:
    """The values of ``src``'s top-level assignments, number tables of any size read
    around the parser (``fast``) or none of them, and which were read around it."""
    floor = literal_tables.MIN_NUMBERS
    literal_tables.MIN_NUMBERS = 1 if fast else 10**9
    try:
        statements = parse.parse_source(src, "t.scad")
    finally:
        literal_tables.MIN_NUMBERS = floor
    ev = Evaluator()
    values = [_bits(ev.eval(s.expr, ev.root)) for s in statements]
    return values, [isinstance(s.expr, ConstantVector) for s in statements]


numbers = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.integers(-(10**20), 10**20).map(str),
    st.sampled_from(["0", "-0", "+1", "1.", ".5", "-.5e-3", "1E+5", "2e400", "007", "1e-400"]),
).map(lambda t: t.replace("inf", "1e400"))
gaps = st.sampled_from(["", " ", "\n", "\r\n", "\t ", " /* c, ] [ */ ", " // note ]\n"])


@st.composite
def vectors(draw: Any, depth: int = 0) -> str:
    """A vector literal of numbers (and such vectors) with spaces, newlines and comments
    between its tokens."""
    size = draw(st.integers(0, 4))
    parts = []
    for _ in range(size):
        nested = depth < 3 and draw(st.booleans())
        parts.append(draw(vectors(depth + 1)) if nested else draw(numbers))
    sep = [draw(gaps) + "," + draw(gaps) for _ in range(max(0, size - 1))]
    body = parts[0] if parts else ""
    for s, p in zip(sep, parts[1:], strict=True):
        body += s + p
    return "[" + draw(gaps) + body + draw(gaps) + "]"


@settings(max_examples=300, deadline=None)
@given(tables=st.lists(vectors(), min_size=1, max_size=4))
def test_tables_evaluate_to_the_parsers_values_bit_for_bit(tables: list[str]) -> None:
    # room on the first line for the placeholder: every table with a number is read so
    tables = ["[" + " " * 24 + t[1:] for t in tables]
    src = "".join(f"v{i} = {t};\n" for i, t in enumerate(tables))
    fast, kinds = _values(src, True)
    assert fast == _values(src, False)[0]
    assert kinds == [any(c.isdigit() for c in t) for t in tables]


def _errors_both_ways(
    src: str, run: Callable[[str, str], Any], monkeypatch: pytest.MonkeyPatch
) -> list[str]:
    """The ScadError texts of ``run(src, "t.scad")`` with every table read around the
    parser and with none."""
    errors = []
    for floor in (1, 10**9):
        monkeypatch.setattr(literal_tables, "MIN_NUMBERS", floor)
        parse._memory_cache.clear()
        with pytest.raises(ScadError) as exc:
            run(src, "t.scad")
        errors.append(str(exc.value))
    return errors


def _table(n: int) -> str:
    return "[" + ",\n ".join(f"[{i}.5, -{i}, {i}e-3]" for i in range(n)) + "]"


def test_a_table_becomes_one_constant_and_small_vectors_stay_the_parsers() -> None:
    parse._memory_cache.clear()
    big, small = parse.parse_source(f"a = {_table(30)};\nb = [1, 2, 3];")
    assert isinstance(big.expr, ConstantVector)
    assert big.expr.value[29] == (29.5, -29.0, 0.029)
    assert (big.expr.position.line, big.expr.position.column) == (1, 5)
    assert not isinstance(small.expr, ConstantVector)


@pytest.mark.parametrize(
    "src",
    [
        f"x = [0, 1, 2]; y = x{_table(30)};",  # an index (a syntax error): not a table
        f"y = f(1){_table(30)};",
        f'y = "{_table(30)}";',  # inside a string
        f"/* {_table(30)} */ y = 1;",  # inside a comment
        f"y = [for (i = [0:1]) {_table(30)}];",  # after ``)``: left to the parser
        f"y = [{_table(30)}, true];",  # not numbers only: the inner table alone
    ],
)
def test_indexes_strings_comments_and_mixed_vectors_are_left_as_they_are(src: str) -> None:
    tables = find_tables(src, 10**6)
    if "true" in src:
        assert [src[t.start : t.end] for t in tables] == [_table(30)]
    else:
        assert tables == []


@pytest.mark.parametrize("after", ["\nb = 1 +;\n", "  c = ;", " /* never closed"])
def test_errors_after_a_table_keep_their_line_column_and_message(
    after: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The table's text is replaced by a name and a comment of the same length and lines:
    a syntax error after it reads as without the fast path."""
    src = f"a = {_table(40)};{after}"
    errors = _errors_both_ways(src, parse.parse_source, monkeypatch)
    assert errors[0] == errors[1]
    assert "t.scad:40:" in errors[0] or "t.scad:41:" in errors[0]


def test_a_vector_over_the_elements_limit_keeps_the_evaluators_error() -> None:
    src = f"polyhedron(points = {_table(40)}, faces = [[0, 1, 2]]);"
    budget = Budget(Limits(elements=30))
    parse._memory_cache.clear()
    with pytest.raises(ScadError, match="vector of 31 elements or more") as exc:
        evaluate_source(src, "t.scad", budget=budget)
    assert exc.value.line == 31  # the element over the limit, as the parser's AST says


def test_a_cached_table_over_a_lower_limit_is_refused_where_it_stands() -> None:
    """An AST kept from a run with a larger ``elements`` limit still meets the limit."""
    (stmt,) = parse.parse_source(f"a = {_table(40)};", "t.scad")
    assert isinstance(stmt.expr, ConstantVector)
    ev = Evaluator(Budget(Limits(elements=30)))
    with pytest.raises(ScadError, match="vector of 31 elements or more") as exc:
        ev.eval(stmt.expr, ev.root)
    assert (exc.value.line, exc.value.column) == (1, 5)


def test_an_assert_prints_a_table_as_the_parser_would(monkeypatch: pytest.MonkeyPatch) -> None:
    messages = _errors_both_ways(f"assert(len({_table(30)}) == 3);", evaluate_source, monkeypatch)
    assert messages[0] == messages[1]


def test_a_large_polyhedron_builds_within_the_default_limits() -> None:
    """What an STL-to-SCAD converter writes: 10,242 points and 20,480 faces in 700 KB.
    The PEG parser took ~150 us per character of such tables and ran out of the 60 s
    parse limit; read around it, the same polyhedron."""
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=5, radius=30.0)
    points = ",".join(f"[{x!r},{y!r},{z!r}]" for x, y, z in sphere.vertices.tolist())
    faces = ",".join(f"[{a},{b},{c}]" for a, b, c in sphere.faces.tolist())
    result = evaluate_source(f"polyhedron(points=[{points}], faces=[{faces}]);", "t.scad")
    (node,) = result.nodes
    assert np.array_equal(np.asarray(node.points), sphere.vertices)
    assert np.array_equal(np.asarray(node.faces), sphere.faces)
    assert math.isclose(sphere.volume, 4 / 3 * math.pi * 30.0**3, rel_tol=0.01)


@pytest.mark.parametrize("odd", ["\u00a0", "\f", "\v", "\u2003"])
def test_whitespace_the_grammar_refuses_is_refused_in_a_table_too(
    odd: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Python's ``\\s`` is wider than the grammar's whitespace: a no-break space inside a
    table must stay the parser's syntax error, not be read as a space."""
    src = f"a = {_table(40)[:-1]},{odd}[1, 2, 3]];"
    errors = _errors_both_ways(src, parse.parse_source, monkeypatch)
    assert errors[0] == errors[1]


def _outcome(src: str, fast: bool) -> tuple[str, Any]:
    """What parsing and evaluating ``src``'s assignments gives: their values (as bits) or
    the first error's text."""
    floor = literal_tables.MIN_NUMBERS
    literal_tables.MIN_NUMBERS = 1 if fast else 10**9
    try:
        statements = parse.parse_source(src, "t.scad")
    except ScadError as exc:
        return "error", str(exc)
    finally:
        literal_tables.MIN_NUMBERS = floor
    ev = Evaluator()
    try:  # a statement that is no assignment (a mutation made a module call): its kind
        return "values", [
            _bits(ev.eval(s.expr, ev.root)) if hasattr(s, "expr") else type(s).__name__
            for s in statements
        ]
    except ScadError as exc:
        return "error", str(exc)


def test_mutated_tables_give_the_parsers_outcome() -> None:
    """Tables with characters inserted, deleted or replaced (brackets, commas, signs,
    exponents, comment and string marks, a no-break space, words): the same values or
    the same error, read around the parser or by it (150 seeded cases here; 1,900 gave no
    difference when this was written)."""
    import random

    rng = random.Random(7)
    pieces = [*'[],-.e1 \n/*"a();+0=x{}:', "//", "/*", "*/", " [", "\u00a0", "true", "1e"]
    base = f"a = {_table(25)};\nb = [1, 2, 3];\nc = a[3];\n"
    for _ in range(150):
        s = list(base)
        for _ in range(rng.randint(1, 4)):
            k, op = rng.randrange(len(s)), rng.random()
            if op < 0.4:
                s.insert(k, rng.choice(pieces))
            elif op < 0.7:
                del s[k]
            else:
                s[k] = rng.choice(pieces)
        src = "".join(s)
        assert _outcome(src, True) == _outcome(src, False), src
