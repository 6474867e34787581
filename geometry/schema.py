"""Options declared once: each field of an options dataclass carries its problem-file key,
unit, check and help text, and everything else is derived from that declaration.

A field is declared with :func:`option`::

    step_size: float = option("step_size_mm", 60.0, Number(0, MAX_LENGTH_MM, lo_open=True),
                              unit="mm", help="longest tree edge (body-point displacement)")

From the declarations come the problem loader's validation and its one-line errors
(:func:`read_section`: the file, the dotted key, what the value must be, the value), the
dataclass's own check on direct construction (:func:`check_fields`, a ``ValueError``
naming the field), the CLI overrides (:func:`parse_override`), the plain tables that
plan.json's ``options`` block holds (:func:`to_table`: problem-file keys, so the block
can be pasted back into a problem file), and the docs table (:func:`docs_rows`).

Checks (each a callable returning the normalised value or raising ``CheckError``, with a
``describe()`` used in errors and docs): :class:`Number` (finite, in a range),
:class:`Integer` (a range, booleans refused), :class:`Choice` (fixed or read from a
registry when checked), :class:`Flag` (true or false), :class:`Vector` (n finite numbers
in a range), :class:`NameOrPoint` (a name or a point), :class:`Names` (a non-empty list
of strings).

It lives on the ground floor (``geometry``) so that every package can declare its
options with it: ``geometry.world_options`` (``[world]``) and the planner's sections.

Limits are explicit: every length is at most ``MAX_LENGTH_MM`` (1 km) and every step or
spacing at least ``MIN_STEP_MM`` (1 um: finer steps would ask for billions of checks),
times at most ``MAX_TIME_S``, counts below ``MAX_COUNT`` (TOML's and int64's range).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import MISSING, dataclass, field, fields
from typing import Any, Protocol

import numpy as np

from geometry.errors import InputError

__all__ = [
    "MAX_LENGTH_MM",
    "MAX_COORDINATE_MM",
    "MIN_STEP_MM",
    "MAX_TIME_S",
    "MAX_COUNT",
    "CheckError",
    "Number",
    "Integer",
    "Choice",
    "Flag",
    "Vector",
    "NameOrPoint",
    "Names",
    "Option",
    "option",
    "declared",
    "check_fields",
    "check_value",
    "read_section",
    "parse_override",
    "parse_setting",
    "to_table",
    "docs_rows",
]

#: the largest length (mm) any option may give: 1 km, far beyond any assembly
MAX_LENGTH_MM = 1e6
#: the largest absolute coordinate (mm) of a position, a bound or a pose
MAX_COORDINATE_MM = 1e6
#: the smallest step or check spacing (mm): 1 um
MIN_STEP_MM = 1e-3
#: the longest time (s) an option may give: about 11.6 days
MAX_TIME_S = 1e6
#: counts and seeds are below this (the range of TOML's integers and of int64)
MAX_COUNT = 2**63
#: metadata key of a declared field
_OPTION = "option"


class CheckError(ValueError):
    """A value refused by a check; the message says what the value must be."""


def _num(x: float) -> str:
    """A bound or default as written in messages and docs: 2**63, 10_000_000, 1e+06, 0.5."""
    if isinstance(x, int) and x >= 2**32 and (x & (x - 1)) == 0:
        return f"2**{x.bit_length() - 1}"
    if isinstance(x, int):
        return f"{x:_}" if abs(x) >= 100_000 else str(x)
    if float(x).is_integer() and abs(x) < 1e6:
        return str(int(x))
    return f"{x:g}"


class Check(Protocol):
    """A value check: normalises a valid value, raises ``CheckError`` otherwise."""

    def __call__(self, value: Any) -> Any:
        """The normalised value (e.g. a float for a TOML integer)."""

    def describe(self) -> str:
        """What a valid value is, e.g. ``a number > 0 and <= 1e+06``."""

    def parse(self, text: str) -> Any:
        """The value of a command-line string (then checked by ``__call__``)."""


@dataclass(frozen=True)
class Number:
    """A finite number in [lo, hi] (``lo_open``: lo itself excluded)."""

    lo: float
    hi: float
    lo_open: bool = False

    def __call__(self, value: Any) -> float:
        """The value as a float, or CheckError."""
        if isinstance(value, bool) or not isinstance(value, int | float | np.integer):
            raise CheckError(self.describe())
        try:
            x = float(value)
        except OverflowError:  # an integer beyond any float
            raise CheckError(self.describe()) from None
        if not math.isfinite(x) or x > self.hi or (x <= self.lo if self.lo_open else x < self.lo):
            raise CheckError(self.describe())
        return x

    def describe(self) -> str:
        """``a number > lo and <= hi`` (or ``>= lo``)."""
        return f"a number {'>' if self.lo_open else '>='} {_num(self.lo)} and <= {_num(self.hi)}"

    def parse(self, text: str) -> float:
        """A command-line number."""
        try:
            return float(text)
        except ValueError:
            raise CheckError(self.describe()) from None


@dataclass(frozen=True)
class Integer:
    """An integer with lo <= value < hi (``hi_open=False``: <= hi); booleans are not
    integers here."""

    lo: int
    hi: int
    hi_open: bool = True

    def __call__(self, value: Any) -> int:
        """The value, or CheckError."""
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise CheckError(self.describe())
        v = int(value)
        if v < self.lo or (v >= self.hi if self.hi_open else v > self.hi):
            raise CheckError(self.describe())
        return v

    def describe(self) -> str:
        """``an integer >= lo and < hi`` (or ``<= hi``)."""
        return f"an integer >= {_num(self.lo)} and {'<' if self.hi_open else '<='} {_num(self.hi)}"

    def parse(self, text: str) -> int:
        """A command-line integer (decimal digits only)."""
        try:
            return int(str(text), 10)
        except ValueError:
            raise CheckError(self.describe()) from None


@dataclass(frozen=True)
class Choice:
    """One of a set of names: a tuple, or a callable giving the names when checked (a
    registry that is filled after the declaration)."""

    names: tuple[str, ...] | Callable[[], Iterable[str]]

    def allowed(self) -> tuple[str, ...]:
        """The names allowed now."""
        return tuple(self.names() if callable(self.names) else self.names)

    def __call__(self, value: Any) -> str:
        """The value, or CheckError."""
        if not isinstance(value, str) or value not in self.allowed():
            raise CheckError(self.describe())
        return value

    def describe(self) -> str:
        """``one of 'a', 'b'``."""
        return "one of " + ", ".join(repr(n) for n in self.allowed())

    def parse(self, text: str) -> str:
        """A command-line name."""
        return str(text)


@dataclass(frozen=True)
class Flag:
    """A boolean (TOML true or false, nothing else)."""

    def __call__(self, value: Any) -> bool:
        """The value, or CheckError."""
        if not isinstance(value, bool | np.bool_):
            raise CheckError(self.describe())
        return bool(value)

    def describe(self) -> str:
        """``true or false``."""
        return "true or false"

    def parse(self, text: str) -> bool:
        """``true`` or ``false`` on the command line."""
        if text not in ("true", "false"):
            raise CheckError(self.describe())
        return text == "true"


@dataclass(frozen=True)
class Vector:
    """A list of ``n`` finite numbers, each in [lo, hi]; normalised to a float array."""

    n: int
    lo: float = -MAX_COORDINATE_MM
    hi: float = MAX_COORDINATE_MM

    def __call__(self, value: Any) -> np.ndarray:
        """The value as an (n,) float array, or CheckError."""
        if isinstance(value, np.ndarray):
            value = value.tolist()
        if (
            not isinstance(value, list | tuple)
            or len(value) != self.n
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
        ):
            raise CheckError(self.describe())
        arr = np.array(value, dtype=np.float64)
        if not np.all(np.isfinite(arr)) or np.any(arr < self.lo) or np.any(arr > self.hi):
            raise CheckError(self.describe())
        return arr

    def describe(self) -> str:
        """``a list of n numbers, each >= lo and <= hi``."""
        return f"a list of {self.n} numbers, each >= {_num(self.lo)} and <= {_num(self.hi)}"

    def parse(self, text: str) -> list[float]:
        """``x,y,z`` on the command line."""
        try:
            return [float(v) for v in text.split(",")]
        except ValueError:
            raise CheckError(self.describe()) from None


@dataclass(frozen=True)
class NameOrPoint:
    """One of ``names``, or a point: a list of ``n`` finite numbers in [lo, hi]
    (normalised to a tuple of floats)."""

    names: tuple[str, ...]
    n: int = 3
    lo: float = -MAX_COORDINATE_MM
    hi: float = MAX_COORDINATE_MM

    def __call__(self, value: Any) -> str | tuple[float, ...]:
        """The name, or the point as a tuple, or CheckError."""
        if isinstance(value, str):
            if value in self.names:
                return value
            raise CheckError(self.describe())
        try:
            point = Vector(self.n, self.lo, self.hi)(value)
        except CheckError:
            raise CheckError(self.describe()) from None
        return tuple(float(c) for c in point)

    def describe(self) -> str:
        """``"a", "b" or a list of n numbers, each ...``."""
        names = ", ".join(f'"{n}"' for n in self.names)
        point = Vector(self.n, self.lo, self.hi).describe()
        return f"{names} or {point}"

    def parse(self, text: str) -> str | list[float]:
        """A name, or ``x,y,z`` on the command line."""
        return text if text in self.names else Vector(self.n, self.lo, self.hi).parse(text)


@dataclass(frozen=True)
class Names:
    """A non-empty list of names (strings); normalised to a tuple."""

    def __call__(self, value: Any) -> tuple[str, ...]:
        """The value as a tuple, or CheckError."""
        if (
            not isinstance(value, list | tuple)
            or not value
            or not all(isinstance(x, str) and x for x in value)
        ):
            raise CheckError(self.describe())
        return tuple(value)

    def describe(self) -> str:
        """``a non-empty list of body names``."""
        return "a non-empty list of body names"

    def parse(self, text: str) -> list[str]:
        """``a,b`` on the command line."""
        return [t for t in text.split(",") if t]


@dataclass(frozen=True)
class Option:
    """A declared field: its problem-file key, check, unit (``""``: none) and help text.

    ``none_means`` says what a None value stands for (a value derived from others, e.g.
    "twice the body radius"); only such fields may be None. A problem file cannot write
    None: leaving the key out keeps the default.
    """

    key: str
    check: Check
    unit: str = ""
    help: str = ""
    none_means: str = ""


def option(
    key: str,
    default: Any,
    check: Check,
    *,
    unit: str = "",
    help: str,
    none_means: str = "",
) -> Any:
    """A dataclass field declared with its problem-file ``key``, ``check``, ``unit`` and
    ``help``; ``none_means`` (required when ``default`` is None) says what None stands for
    and lets the field be None."""
    if default is None and not none_means:
        raise TypeError(f"option {key!r}: a None default needs none_means")
    meta = {_OPTION: Option(key, check, unit, help, none_means)}
    return field(default=default, metadata=meta)


def declared(cls: type) -> Iterator[tuple[str, Option, Any]]:
    """(field name, its Option, its default) of every declared field of dataclass ``cls``,
    in declaration order."""
    for f in fields(cls):
        opt = f.metadata.get(_OPTION)
        if opt is not None:
            yield f.name, opt, (None if f.default is MISSING else f.default)


def check_fields(obj: Any) -> None:
    """Check and normalise every declared field of a dataclass instance (its
    ``__post_init__`` step; frozen instances too): a list becomes an array or a tuple, a
    TOML integer a float where a number is declared. ``ValueError`` naming the field and
    its problem-file key for the first bad value."""
    for name, opt, _ in declared(type(obj)):
        value = getattr(obj, name)
        if value is None and opt.none_means:
            continue
        try:
            normal = opt.check(value)
        except CheckError as e:
            raise ValueError(f"{name} ({opt.key}) must be {e}, got {value!r}") from None
        object.__setattr__(obj, name, normal)


def _keys(cls: type) -> dict[str, tuple[str, Option]]:
    return {opt.key: (name, opt) for name, opt, _ in declared(cls)}


def shown(value: Any) -> str:
    """A value as an error message quotes it: TOML's ``true``/``false`` for booleans,
    else ``repr``."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def check_value(check: Check, value: Any, where: str) -> Any:
    """``check(value)``, or InputError ``{where} must be <what>, got <value>`` (``where``:
    the file and the dotted key, or a command-line flag)."""
    try:
        return check(value)
    except CheckError as e:
        raise InputError(f"{where} must be {e}, got {shown(value)}") from None


def read_section(
    cls: type,
    table: Any,
    src: str,
    section: str,
    extra: Iterable[str] = (),
) -> dict[str, Any]:
    """The constructor keywords of ``cls`` from a problem-file ``table`` (the keys given).

    ``extra`` keys are allowed but left to the caller (a pose in [start] or [goal]).
    InputError, one line naming ``src``, the key and the value: a table that is not a
    table, an unknown key (the allowed ones listed), a value its check refuses.
    """
    keys = _keys(cls)
    allowed = set(keys) | set(extra)
    if not isinstance(table, dict):
        raise InputError(f"{src}: [{section}] must be a table, got {table!r}")
    for k in table:
        if k not in allowed:
            raise InputError(
                f"{src}: unknown key '{section}.{k}' (allowed: {', '.join(sorted(allowed))})"
            )
    return {
        keys[k][0]: check_value(keys[k][1].check, v, f"{src}: {section}.{k}")
        for k, v in table.items()
        if k in keys
    }


def parse_override(cls: type, name: str, text: Any, flag: str) -> Any:
    """A command-line value for field ``name`` of ``cls`` (``flag`` as the user typed it),
    parsed and checked by the field's declaration; InputError naming the flag."""
    opt = next(o for n, o, _ in declared(cls) if n == name)
    return _parse_and_check(opt, text, flag)


def _parse_and_check(opt: Option, text: Any, where: str) -> Any:
    """A command-line string (or a value) parsed and checked; the error quotes the text."""
    try:
        return opt.check(opt.check.parse(text) if isinstance(text, str) else text)
    except CheckError as e:
        raise InputError(f"{where} must be {e}, got {shown(text)}") from None


def parse_setting(sections: Mapping[str, type], text: str, flag: str) -> tuple[str, str, Any]:
    """``SECTION.KEY=VALUE`` as given to ``flag`` (a problem-file key and a command-line
    value): ``(section, field name, checked value)``; InputError naming the flag."""
    key, eq, value = text.partition("=")
    section, dot, name = key.strip().partition(".")
    if not eq or not dot:
        raise InputError(f"{flag} must be SECTION.KEY=VALUE (e.g. planner.seed=3), got {text!r}")
    if section not in sections:
        raise InputError(f"{flag}: unknown section {section!r} (sections: {', '.join(sections)})")
    keys = _keys(sections[section])
    if name not in keys:
        raise InputError(
            f"{flag}: unknown key '{section}.{name}' (allowed: {', '.join(sorted(keys))})"
        )
    field_name, opt = keys[name]
    return section, field_name, _parse_and_check(opt, value.strip(), f"{flag} {section}.{name}")


def _plain(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return [float(x) for x in value]
    if isinstance(value, tuple):
        return list(value)
    return value


def to_table(obj: Any, keep_none: bool = False) -> dict[str, Any]:
    """The declared fields of ``obj`` as a problem-file table (keys as in the file, plain
    values); None values (derived defaults) are left out unless ``keep_none``."""
    out: dict[str, Any] = {}
    for name, opt, _ in declared(type(obj)):
        value = getattr(obj, name)
        if value is not None or keep_none:
            out[opt.key] = _plain(value)
    return out


def _default_text(opt: Option, default: Any) -> str:
    if default is None:
        return opt.none_means
    if isinstance(default, bool):
        return "true" if default else "false"
    if isinstance(default, str):
        return f'"{default}"'
    if isinstance(default, float):
        return f"{default:.6g}"
    return _num(default)


def docs_rows(sections: Mapping[str, type], derived: Mapping[str, str] | None = None) -> list[str]:
    """Markdown table rows (key, unit, default, allowed values, meaning) of every declared
    option of each section's dataclass, with a header; ``derived`` maps
    ``"section.field"`` to the text of a default derived elsewhere (it replaces the
    declared default in the table)."""
    derived = {} if derived is None else derived
    rows = [
        "| key | unit | default | allowed | meaning |",
        "| --- | --- | --- | --- | --- |",
    ]
    for section, cls in sections.items():
        for name, opt, default in declared(cls):
            text = derived.get(f"{section}.{name}") or _default_text(opt, default)
            rows.append(
                f"| `{section}.{opt.key}` | {opt.unit or '—'} | {text} "
                f"| {opt.check.describe()} | {opt.help} |"
            )
    return rows
