"""The values and scopes of OpenSCAD 2021.01 inside the interpreter.

``None`` is ``undef``; numbers are ``float``; ``bool``; ``str``; vectors are ``tuple``;
``Range``; ``FunctionValue``. A ``Scope`` holds variables, functions and modules, with a
lexical parent and a dynamic one for ``$`` variables. Also here: OpenSCAD's conversion to
bool, its ``==``, how it prints values (``echo``, ``str()``), what ``for`` iterates over,
and its string-literal escapes.
"""

from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from geometry.openscad.limits import Limits, limit_text

MAX_RANGE_VALUES = Limits().elements  # the default of the ``elements`` limit

Value = Any
Args = list[tuple[str | None, Value, Any]]  # call arguments: (name or None, value, AST node)


@dataclass(frozen=True)
class Range:
    """An OpenSCAD range ``[begin : step : end]`` (end inclusive, with float tolerance)."""

    begin: float
    step: float
    end: float

    def count(self) -> int:
        """Number of values, as OpenSCAD 2021.01's ``RangeType::numValues``."""
        b, s, e = self.begin, self.step, self.end
        if math.isnan(b) or math.isnan(e) or math.isnan(s):
            return 0
        if (s < 0 and b < e) or (s >= 0 and b > e):
            return 0
        if b == e or math.isinf(s):
            return 1
        if math.isinf(b) or math.isinf(e) or s == 0:
            return sys.maxsize
        steps = math.nextafter((e - b) / s, math.inf)
        if math.isinf(steps):  # e - b or its quotient beyond the floats: count exactly
            return int((Fraction(e) - Fraction(b)) / Fraction(s)) + 1
        return int(steps) + 1

    def values(self, limit: int = MAX_RANGE_VALUES) -> list[float]:
        """The values ``begin + step * i``; ValueError if there are more than ``limit``."""
        n = self.count()
        if n > limit:
            shown = "infinitely many" if n == sys.maxsize else _count_text(n)
            raise ValueError(
                limit_text(f"range has too many elements ({shown})", "elements", limit)
            )
        return [self.begin + self.step * i for i in range(n)]


def _count_text(n: int) -> str:
    """``n`` with thousands separators, or about ``d.dde+X`` from 10^15 on (a range over
    the whole float line counts 600-digit numbers of values)."""
    if n < 10**15:
        return f"{n:,}"
    digits = str(n)
    return f"about {digits[0]}.{digits[1:3]}e+{len(digits) - 1}"


@dataclass(frozen=True, eq=False)
class FunctionValue:
    """A function literal ``function(params) body`` closed over its defining scope."""

    params: tuple[Any, ...]
    body: Any
    scope: Scope


@dataclass(frozen=True)
class UserModule:
    """A ``module`` declaration and the scope it was declared in."""

    decl: Any
    scope: Scope


@dataclass(frozen=True)
class UserFunction:
    """A ``function`` declaration and the scope it was declared in."""

    decl: Any
    scope: Scope


@dataclass(frozen=True)
class ModuleContext:
    """What ``children()`` sees: the child statements of the instance and their scope."""

    children: tuple[Any, ...]
    scope: Scope


class Scope:
    """One OpenSCAD scope: variables, functions, modules.

    ``parent`` is the lexical parent (normal variables, functions, modules); ``dyn`` the
    dynamic parent for ``$`` variables (the caller, for module and function bodies);
    ``uses`` the scopes of files imported with ``use`` (file scopes only).

    Lookups skip the scopes that cannot hold the name, so that they cost the number of
    scopes that define something rather than the nesting depth (nested blocks are mostly
    empty scopes): ``var_up``/``dyn_up`` are the next scopes on the lexical and the ``$``
    chain that are not ``final`` and empty, ``def_up`` the next lexical one with
    definitions or uses, ``ctx_up`` the next with a module context. They are taken when
    the scope is made; that is sound because a scope's definitions and module context are
    complete before any scope below it is made, and ``final`` is set only once its
    variables are (see ``Evaluator``).
    """

    __slots__ = (
        "vars",
        "funcs",
        "mods",
        "parent",
        "dyn",
        "ctx",
        "uses",
        "final",
        "var_up",
        "dyn_up",
        "def_up",
        "ctx_up",
    )

    def __init__(self, parent: Scope | None = None, dyn: Scope | None = None) -> None:
        self.vars: dict[str, Value] = {}
        self.funcs: dict[str, UserFunction] = {}
        self.mods: dict[str, UserModule] = {}
        self.parent = parent
        self.dyn = dyn
        self.ctx: ModuleContext | None = None
        self.uses: list[Scope] = []
        self.final = False
        up = dyn if dyn is not None else parent
        self.var_up = parent if parent is None or not parent._skippable() else parent.var_up
        self.dyn_up = up if up is None or not up._skippable() else up.dyn_up
        self.def_up = (
            parent
            if parent is None or parent.funcs or parent.mods or parent.uses
            else parent.def_up
        )
        self.ctx_up = parent if parent is None or parent.ctx is not None else parent.ctx_up

    def _skippable(self) -> bool:
        return self.final and not self.vars


MISSING = object()  # what a lookup returns for a name no scope defines (undef is None)


def lookup_var(scope: Scope, name: str) -> Value:
    """The value of variable ``name`` seen from ``scope`` (``$`` names on the dynamic
    chain, others on the lexical one), or ``MISSING``."""
    s: Scope | None = scope
    if name.startswith("$"):
        while s is not None:
            v = s.vars.get(name, MISSING)
            if v is not MISSING:
                return v
            s = s.dyn_up
        return MISSING
    while s is not None:
        v = s.vars.get(name, MISSING)
        if v is not MISSING:
            return v
        s = s.var_up
    return MISSING


def lookup_def(scope: Scope, name: str, kind: str) -> Any:
    """The user function (``kind`` "funcs") or module ("mods") ``name`` seen from
    ``scope``, looked up in each scope and the files it ``use``s; None if undefined."""
    s: Scope | None = scope
    while s is not None:
        table = s.funcs if kind == "funcs" else s.mods
        found = table.get(name)
        if found is not None:
            return found
        for used in s.uses:
            found = (used.funcs if kind == "funcs" else used.mods).get(name)
            if found is not None:
                return found
        s = s.def_up
    return None


def truthy(v: Value) -> bool:
    """OpenSCAD's conversion to bool."""
    if v is None:
        return False
    if type(v) is bool:
        return v
    if type(v) is float:
        return v != 0.0
    if isinstance(v, (str, tuple)):
        return len(v) > 0
    return True


def values_equal(a: Value, b: Value) -> bool:
    """OpenSCAD ``==``: same type and value, vectors element by element."""
    if type(a) is not type(b):
        return False
    if type(a) is tuple:
        return len(a) == len(b) and all(values_equal(x, y) for x, y in zip(a, b, strict=True))
    return a == b


def format_number(x: float) -> str:
    """A number as OpenSCAD 2021.01 prints it (6 significant digits, ``1e-7`` style)."""
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if x == 0.0:
        return "0"
    text = f"{x:.6g}"
    if "e" in text:
        mantissa, exponent = text.split("e")
        sign = exponent[0]
        digits = exponent[1:].lstrip("0") or "0"
        text = f"{mantissa}e{sign}{digits}"
    return text


def quote(s: str) -> str:
    """A string as OpenSCAD 2021.01 echoes it: in double quotes, unescaped."""
    return f'"{s}"'  # OpenSCAD 2021.01 echoes strings in quotes, unescaped


def value_repr(v: Value) -> str:
    """A value as ``echo`` shows it (strings quoted)."""
    if isinstance(v, str):
        return quote(v)
    return value_str(v)


def value_str(v: Value) -> str:
    """A value as ``str()`` converts it (a top-level string unquoted)."""
    if v is None:
        return "undef"
    if type(v) is bool:
        return "true" if v else "false"
    if type(v) is float:
        return format_number(v)
    if isinstance(v, str):
        return v
    if type(v) is tuple:
        return "[" + ", ".join(value_repr(x) for x in v) + "]"
    if isinstance(v, Range):
        parts = (format_number(v.begin), format_number(v.step), format_number(v.end))
        return "[{} : {} : {}]".format(*parts)
    if isinstance(v, FunctionValue):
        return "function(" + ", ".join(p.name.name for p in v.params) + ")"
    return str(v)


def type_name(v: Value) -> str:
    """The OpenSCAD type of a value, for messages: undef, bool, number, string, ..."""
    if v is None:
        return "undef"
    if type(v) is bool:
        return "bool"
    if type(v) is float:
        return "number"
    if isinstance(v, str):
        return "string"
    if type(v) is tuple:
        return "vector"
    if isinstance(v, Range):
        return "range"
    return "function"


def iter_values(v: Value, limit: int = MAX_RANGE_VALUES) -> list[Value]:
    """What ``for`` iterates over: a range's values, a vector's elements, a string's
    characters, nothing for undef, else the value itself once. ValueError for a range of
    more than ``limit`` values."""
    if type(v) is tuple:
        return list(v)
    if isinstance(v, Range):
        return v.values(limit)
    if isinstance(v, str):
        return list(v)
    if v is None:
        return []
    return [v]


_ESCAPE_RE = re.compile(r"\\(x[0-7][0-9a-fA-F]|u[0-9a-fA-F]{4}|U[0-9a-fA-F]{6}|.)", re.S)
_SIMPLE_ESCAPES = {"n": "\n", "t": "\t", "r": "\r", "\\": "\\", '"': '"', "'": "'"}


def unescape(raw: str) -> str:
    """OpenSCAD string-literal escapes (``\\n \\t \\r \\\\ \\" \\xNN \\uNNNN \\UNNNNNN``)."""
    if "\\" not in raw:
        return raw

    def repl(m: re.Match[str]) -> str:
        code = m.group(1)
        if code in _SIMPLE_ESCAPES:
            return _SIMPLE_ESCAPES[code]
        if code[0] in "xuU" and len(code) > 1:
            return chr(int(code[1:], 16))
        return "\\" + code

    return _ESCAPE_RE.sub(repl, raw)
