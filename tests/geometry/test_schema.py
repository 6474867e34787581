"""Options declared once: the checks, the declarations, and what is derived from them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from geometry.errors import InputError
from geometry.schema import (
    MAX_COUNT,
    CheckError,
    Choice,
    Flag,
    Integer,
    NameOrPoint,
    Names,
    Number,
    Vector,
    check_fields,
    declared,
    docs_rows,
    option,
    parse_override,
    parse_setting,
    read_section,
    to_table,
)


@pytest.mark.parametrize(
    "check, good, normal",
    [
        (Number(0.0, 10.0), 3, 3.0),
        (Number(0.0, 10.0), 0.0, 0.0),
        (Number(0.0, 10.0), np.int64(4), 4.0),
        (Integer(0, 5), 4, 4),
        (Integer(0, 5), np.int32(0), 0),
        (Choice(("a", "b")), "b", "b"),
        (Flag(), True, True),
        (Flag(), np.bool_(False), False),
        (Vector(2), [1, 2.5], None),
        (Names(), ["case", "shaft"], ("case", "shaft")),
        (NameOrPoint(("bbox", "origin")), "origin", "origin"),
        (NameOrPoint(("bbox",)), [1, 2, 3.5], (1.0, 2.0, 3.5)),
    ],
)
def test_checks_accept_and_normalise(check, good, normal) -> None:  # noqa: ANN001
    out = check(good)
    if normal is None:
        assert isinstance(out, np.ndarray) and out.dtype == np.float64
    else:
        assert out == normal and type(out) is type(normal)


@pytest.mark.parametrize(
    "check, bad",
    [
        (Number(0.0, 10.0, lo_open=True), 0.0),
        (Number(0.0, 10.0), -1e-12),
        (Number(0.0, 10.0), 10.000001),
        (Number(0.0, 1e6), 1e300),
        (Number(0.0, 1e6), math.nan),
        (Number(0.0, 1e6), math.inf),
        (Number(0.0, 1e6), 10**400),  # beyond any float: refused, not an OverflowError
        (Number(0.0, 1e6), True),  # booleans are not numbers
        (Number(0.0, 1e6), "1"),
        (Integer(0, MAX_COUNT), -1),
        (Integer(0, MAX_COUNT), 2**63),
        (Integer(0, MAX_COUNT), 2**70),
        (Integer(0, MAX_COUNT), 1e32),
        (Integer(0, MAX_COUNT), 3.0),
        (Integer(0, MAX_COUNT), False),
        (Choice(("a", "b")), "c"),
        (Choice(("a", "b")), 1),
        (Flag(), 1),
        (Flag(), "true"),
        (Vector(3), [1, 2]),
        (Vector(3), [1, 2, True]),
        (Vector(3), [1, 2, math.nan]),
        (Vector(3), [1, 2, 2e6]),
        (Vector(3), "1,2,3"),
        (Names(), []),
        (Names(), ["a", ""]),
        (Names(), "case"),
        (NameOrPoint(("bbox",)), "centre"),
        (NameOrPoint(("bbox",)), [1, 2]),
        (NameOrPoint(("bbox",)), [1, 2, math.inf]),
        (NameOrPoint(("bbox",)), True),
    ],
)
def test_checks_refuse(check, bad) -> None:  # noqa: ANN001
    with pytest.raises(CheckError) as e:
        check(bad)
    assert str(e.value) == check.describe()


def test_descriptions_state_the_range() -> None:
    assert Integer(0, MAX_COUNT).describe() == "an integer >= 0 and < 2**63"
    assert Number(0.0, 1e6, lo_open=True).describe() == "a number > 0 and <= 1e+06"
    assert Number(0.001, 1.0).describe() == "a number >= 0.001 and <= 1"
    assert Choice(lambda: ("x", "y")).describe() == "one of 'x', 'y'"


def test_a_choice_reads_its_names_when_checked() -> None:
    names = ["a"]
    check = Choice(lambda: names)
    with pytest.raises(CheckError):
        check("b")
    names.append("b")  # a registry filled later
    assert check("b") == "b"


@dataclass(frozen=True)
class Demo:
    """A small options dataclass declared with ``option``."""

    size: float = option("size_mm", 2.0, Number(0.0, 100.0, lo_open=True), unit="mm", help="size")
    count: int = option("count", 3, Integer(1, 10), help="how many")
    kind: str = option("kind", "a", Choice(("a", "b")), help="which")
    on: bool = option("on", True, Flag(), help="switch")
    reach: float | None = option(
        "reach_mm", None, Number(0.0, 100.0), unit="mm", help="reach", none_means="the size"
    )
    not_an_option: int = 7

    def __post_init__(self) -> None:
        check_fields(self)


def test_declared_fields_in_order() -> None:
    names = [(n, o.key) for n, o, _ in declared(Demo)]
    assert names == [
        ("size", "size_mm"),
        ("count", "count"),
        ("kind", "kind"),
        ("on", "on"),
        ("reach", "reach_mm"),
    ]


def test_direct_construction_is_checked_and_normalised() -> None:
    d = Demo(size=5, reach=None)
    assert d.size == 5.0 and type(d.size) is float  # normalised by the declaration
    with pytest.raises(ValueError, match=r"size \(size_mm\) must be a number > 0"):
        Demo(size=0)
    with pytest.raises(ValueError, match=r"count \(count\) must be an integer >= 1 and < 10"):
        Demo(count=10)
    with pytest.raises(ValueError, match="kind"):
        Demo(kind=None)  # None only where the declaration says what it means


def test_a_none_default_needs_its_meaning() -> None:
    with pytest.raises(TypeError, match="none_means"):
        option("x", None, Number(0, 1), help="x")


def test_read_section_names_file_key_and_value() -> None:
    kw = read_section(Demo, {"size_mm": 4, "on": False}, "p.toml", "demo")
    assert kw == {"size": 4.0, "on": False}
    for table, words in (
        ({"size": 1}, ["p.toml: unknown key 'demo.size'", "allowed: count, kind, on"]),
        ({"size_mm": True}, ["p.toml: demo.size_mm must be a number > 0", "got true"]),
        ({"count": 1.5}, ["p.toml: demo.count must be an integer", "got 1.5"]),
        ({"on": 1}, ["demo.on must be true or false, got 1"]),
        ([1], ["[demo] must be a table"]),
    ):
        with pytest.raises(InputError) as e:
            read_section(Demo, table, "p.toml", "demo")
        for w in words:
            assert w in str(e.value)
        assert "\n" not in str(e.value)
    # extra keys are the caller's
    assert read_section(Demo, {"pose": [1]}, "p.toml", "demo", extra=("pose",)) == {}


def test_command_line_values() -> None:
    assert parse_override(Demo, "size", "2.5", "--size") == 2.5
    assert parse_override(Demo, "on", "false", "--on") is False
    with pytest.raises(InputError, match=r"^--count must be an integer >= 1 and < 10, got '0'$"):
        parse_override(Demo, "count", "0", "--count")
    with pytest.raises(InputError, match="--size must be a number"):
        parse_override(Demo, "size", "big", "--size")
    sections = {"demo": Demo}
    assert parse_setting(sections, "demo.kind=b", "--set") == ("demo", "kind", "b")
    assert parse_setting(sections, " demo.size_mm = 7 ", "--set") == ("demo", "size", 7.0)
    for text, word in (
        ("demo.kind", "SECTION.KEY=VALUE"),
        ("kind=b", "SECTION.KEY=VALUE"),
        ("other.kind=b", "unknown section 'other'"),
        ("demo.size=1", "unknown key 'demo.size'"),
        ("demo.kind=c", "--set demo.kind must be one of 'a', 'b', got 'c'"),
    ):
        with pytest.raises(InputError, match=word):
            parse_setting(sections, text, "--set")


def test_to_table_gives_problem_file_keys() -> None:
    assert to_table(Demo(reach=3.0)) == {
        "size_mm": 2.0,
        "count": 3,
        "kind": "a",
        "on": True,
        "reach_mm": 3.0,
    }
    assert "reach_mm" not in to_table(Demo())  # TOML has no null: left out
    assert to_table(Demo(), keep_none=True)["reach_mm"] is None
    # a table read back gives the same options
    assert Demo(**read_section(Demo, to_table(Demo(count=9)), "x", "demo")) == Demo(count=9)


def test_docs_rows() -> None:
    rows = docs_rows({"demo": Demo})
    assert rows[0].startswith("| key | unit | default |")
    assert "| `demo.size_mm` | mm | 2 | a number > 0 and <= 100 | size |" in rows
    assert "| `demo.reach_mm` | mm | the size | a number >= 0 and <= 100 | reach |" in rows
    assert "| `demo.on` | — | true | true or false | switch |" in rows
    assert len(rows) == 2 + 5
