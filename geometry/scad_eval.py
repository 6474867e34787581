"""OpenSCAD 2021.01 semantics: an AST from ``geometry.scad_parse`` → the CSG tree of
``geometry.csg``.

Public entry points: ``evaluate_file(path)`` and ``evaluate_source(text, ...)``, both
returning an ``EvalResult``. Values inside the interpreter: ``None`` is ``undef``; numbers
are ``float``; ``bool``; ``str``; vectors are ``tuple``; ``Range``; ``FunctionValue``.

Deliberate departures from OpenSCAD (which warns and carries on): an unknown variable,
function, module or named argument, a missing include/use file, a wrong argument type for
a geometry builtin, and runaway recursion are ``ScadError``s, because silently missing
geometry would make a motion planner unsafe. Expressions may compute ``inf`` and ``nan``
as OpenSCAD's do (``echo(1/0)``), but a number that reaches geometry (a size, radius,
point, transform, angle, twist, scale, colour, ``$fn``/``$fa``/``$fs``) must be finite,
and lengths and coordinates within ``scad_limits.MAX_COORDINATE``: else a ScadError at
the statement. Every resource the evaluation uses counts against a
``scad_limits.Budget`` (time, CSG nodes, vector sizes, call depth, fragments).
"""

from __future__ import annotations

import math
import os
import re
import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from openscad_parser.ast import nodes as ast

from geometry import csg
from geometry.colors import to_rgba
from geometry.errors import ScadError
from geometry.scad_limits import Budget, Limits, Where, count_text, limit_text, run_deep
from geometry.scad_parse import parse_file, parse_source, read_source

MAX_RANGE_VALUES = Limits().elements  # the default of the ``elements`` limit
GRID_FINE = 0.00000095367431640625
F_MINIMUM = 0.01

Value = Any


# ---- values --------------------------------------------------------------------------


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
        return int(steps) + 1

    def values(self, limit: int = MAX_RANGE_VALUES) -> list[float]:
        """The values ``begin + step * i``; ValueError if there are more than ``limit``."""
        n = self.count()
        if n > limit:
            shown = "infinitely many" if n == sys.maxsize else f"{n:,}"
            raise ValueError(
                limit_text(f"range has too many elements ({shown})", "elements", limit)
            )
        return [self.begin + self.step * i for i in range(n)]


@dataclass(frozen=True, eq=False)
class FunctionValue:
    """A function literal ``function(params) body`` closed over its defining scope."""

    params: tuple[Any, ...]
    body: Any
    scope: Scope


@dataclass(frozen=True)
class EvalResult:
    """Top-level geometry nodes in source order, every .scad file read, echo lines."""

    nodes: tuple[csg.Node, ...]
    files: tuple[Path, ...]
    echoes: tuple[str, ...]


@dataclass(frozen=True)
class _UserModule:
    decl: Any
    scope: Scope


@dataclass(frozen=True)
class _UserFunction:
    decl: Any
    scope: Scope


@dataclass(frozen=True)
class _ModuleCtx:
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
        self.funcs: dict[str, _UserFunction] = {}
        self.mods: dict[str, _UserModule] = {}
        self.parent = parent
        self.dyn = dyn
        self.ctx: _ModuleCtx | None = None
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


_MISSING = object()


def _lookup_var(scope: Scope, name: str) -> Value:
    s: Scope | None = scope
    if name.startswith("$"):
        while s is not None:
            v = s.vars.get(name, _MISSING)
            if v is not _MISSING:
                return v
            s = s.dyn_up
        return _MISSING
    while s is not None:
        v = s.vars.get(name, _MISSING)
        if v is not _MISSING:
            return v
        s = s.var_up
    return _MISSING


def _lookup_def(scope: Scope, name: str, kind: str) -> Any:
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


# ---- degree trigonometry (OpenSCAD 2021.01 degree_trig.cc) --------------------------

_SQRT1_2 = 0.70710678118654752440
_SQRT3_4 = 0.86602540378443864676
_SQRT3 = math.sqrt(3.0)


def _normalize_degrees(x: float) -> float:
    if 0.0 <= x < 360.0:
        return x
    if -360.0 <= x < 360.0:
        return x + 360.0
    x = math.fmod(x, 360.0)
    return x + 360.0 if x < 0.0 else x


def sin_degrees(x: float) -> float:
    """sin of x degrees, exact at multiples of 30 and 45 degrees (as OpenSCAD)."""
    if not math.isfinite(x):
        return math.nan
    x = _normalize_degrees(x)
    oppose = x >= 180.0
    if oppose:
        x -= 180.0
    if x > 90.0:
        x = 180.0 - x
    if x < 45.0:
        x = 0.5 if x == 30.0 else math.sin(math.radians(x))
    elif x == 45.0:
        x = _SQRT1_2
    elif x == 60.0:
        x = _SQRT3_4
    else:
        x = math.cos(math.radians(90.0 - x))
    return -x if oppose else x


def cos_degrees(x: float) -> float:
    """cos of x degrees, exact at multiples of 30 and 45 degrees (as OpenSCAD)."""
    if not math.isfinite(x):
        return math.nan
    x = _normalize_degrees(x)
    oppose = x >= 180.0
    if oppose:
        x -= 180.0
    if x > 90.0:
        x = 180.0 - x
        oppose = not oppose
    if x > 45.0:
        x = 0.5 if x == 60.0 else math.sin(math.radians(90.0 - x))
    elif x == 45.0:
        x = _SQRT1_2
    elif x == 30.0:
        x = _SQRT3_4
    else:
        x = math.cos(math.radians(x))
    return -x if oppose else x


def tan_degrees(x: float) -> float:
    """tan of x degrees, exact at multiples of 30 and 45 degrees (±inf at 90 and 270)."""
    if not math.isfinite(x):
        return math.nan
    x = _normalize_degrees(x)
    from_270 = x == 270.0
    if x >= 180.0:
        x -= 180.0  # period 180
    sign = 1.0
    if x > 90.0:
        x, sign = 180.0 - x, -1.0
    if from_270:
        return -math.inf
    special = {0.0: 0.0, 30.0: _SQRT3 / 3.0, 45.0: 1.0, 60.0: _SQRT3, 90.0: math.inf}
    y = special.get(x)
    return sign * (math.tan(math.radians(x)) if y is None else y)


def get_fragments_from_r(r: float, fn: float, fs: float, fa: float) -> int:
    """OpenSCAD 2021.01 ``Calc::get_fragments_from_r``."""
    if r < GRID_FINE:
        return 3
    if fn > 0.0:
        return int(fn) if fn >= 3 else 3
    return int(math.ceil(max(min(360.0 / fa, r * 2 * math.pi / fs), 5)))


# ---- value helpers -------------------------------------------------------------------


def _is_num(v: Value) -> bool:
    return type(v) is float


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


def _quote(s: str) -> str:
    return f'"{s}"'  # OpenSCAD 2021.01 echoes strings in quotes, unescaped


def value_repr(v: Value) -> str:
    """A value as ``echo`` shows it (strings quoted)."""
    if isinstance(v, str):
        return _quote(v)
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


def _type_name(v: Value) -> str:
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


# ---- arithmetic ----------------------------------------------------------------------


def _elementwise(a: tuple, b: tuple, op: Callable[[Value, Value], Value]) -> tuple:
    return tuple(op(x, y) for x, y in zip(a, b, strict=False))


def op_add(a: Value, b: Value) -> Value:
    """``a + b`` (numbers, or vectors element by element, truncated to the shorter)."""
    if type(a) is float and type(b) is float:
        return a + b
    if type(a) is tuple and type(b) is tuple:
        return _elementwise(a, b, op_add)
    return None


def op_sub(a: Value, b: Value) -> Value:
    """``a - b``."""
    if type(a) is float and type(b) is float:
        return a - b
    if type(a) is tuple and type(b) is tuple:
        return _elementwise(a, b, op_sub)
    return None


def op_neg(a: Value) -> Value:
    """``-a``."""
    if type(a) is float:
        return -a
    if type(a) is tuple:
        return tuple(op_neg(x) for x in a)
    return None


def _scale_vec(vec: tuple, k: float) -> tuple:
    return tuple(op_mul(x, k) for x in vec)


def _dot(a: tuple, b: tuple) -> Value:
    if len(a) != len(b) or not all(type(x) is float for x in a + b):
        return None
    total = 0.0
    for x, y in zip(a, b, strict=True):
        total += x * y
    return total


def _mat_vec(m: tuple, v: tuple) -> Value:
    rows = [_dot(row, v) if type(row) is tuple else None for row in m]
    return None if any(r is None for r in rows) else tuple(rows)


def _vec_mat(v: tuple, m: tuple) -> Value:
    if len(v) != len(m) or not all(type(row) is tuple for row in m):
        return None
    columns = list(zip(*m, strict=False))
    if any(len(row) != len(columns) for row in m):
        return None
    out = [_dot(v, tuple(col)) for col in columns]
    return None if any(x is None for x in out) else tuple(out)


def _mat_mat(a: tuple, b: tuple) -> Value:
    rows = [_vec_mat(row, b) if type(row) is tuple else None for row in a]
    return None if any(r is None for r in rows) else tuple(rows)


def op_mul(a: Value, b: Value) -> Value:
    """``a * b``: numbers, vector·scalar, dot product, matrix·vector, matrix·matrix."""
    ta, tb = type(a), type(b)
    if ta is float and tb is float:
        return a * b
    if ta is tuple and tb is float:
        return _scale_vec(a, b)
    if ta is float and tb is tuple:
        return tuple(op_mul(a, x) for x in b)
    if ta is tuple and tb is tuple and a and b:
        first_a, first_b = type(a[0]), type(b[0])
        if first_a is float and first_b is float:
            return _dot(a, b)
        if first_a is tuple and first_b is float:
            return _mat_vec(a, b)
        if first_a is float and first_b is tuple:
            return _vec_mat(a, b)
        if first_a is tuple and first_b is tuple:
            return _mat_mat(a, b)
    return None


def _fdiv(a: float, b: float) -> float:
    if b != 0.0:
        return a / b
    if a == 0.0 or math.isnan(a):
        return math.nan
    return math.copysign(math.inf, a) * math.copysign(1.0, b)


def op_div(a: Value, b: Value) -> Value:
    """``a / b`` (IEEE: x/0 is ±inf, 0/0 nan); vector/number and number/vector too."""
    ta, tb = type(a), type(b)
    if ta is float and tb is float:
        return _fdiv(a, b)
    if ta is tuple and tb is float:
        return tuple(op_div(x, b) for x in a)
    if ta is float and tb is tuple:
        return tuple(op_div(a, x) for x in b)
    return None


def op_mod(a: Value, b: Value) -> Value:
    """``a % b`` (C fmod: the sign of a)."""
    if type(a) is float and type(b) is float:
        if b == 0.0 or math.isinf(a) or math.isnan(a) or math.isnan(b):
            return math.nan
        return math.fmod(a, b)
    return None


def op_pow(a: Value, b: Value) -> Value:
    """``a ^ b`` (C pow)."""
    if type(a) is float and type(b) is float:
        return _pow(a, b)
    return None


def _pow(a: float, b: float) -> float:
    try:
        return math.pow(a, b)
    except ValueError:
        return math.nan
    except OverflowError:
        return math.inf if a > 0 or float(b).is_integer() and int(b) % 2 == 0 else -math.inf


def _compare(a: Value, b: Value, op: Callable[[Any, Any], bool]) -> Value:
    if (type(a) is float and type(b) is float) or (isinstance(a, str) and isinstance(b, str)):
        return op(a, b)
    if type(a) is bool and type(b) is bool:
        return op(a, b)
    if type(a) is tuple and type(b) is tuple:
        for x, y in zip(a, b, strict=False):  # lexicographic, as OpenSCAD 2021.01
            if not values_equal(x, y):
                return _compare(x, y, op)
        return op(len(a), len(b))
    return None


_BINARY_OPS: dict[type, Callable[[Value, Value], Value]] = {
    ast.AdditionOp: op_add,
    ast.SubtractionOp: op_sub,
    ast.MultiplicationOp: op_mul,
    ast.DivisionOp: op_div,
    ast.ModuloOp: op_mod,
    ast.ExponentOp: op_pow,
    ast.LessThanOp: lambda a, b: _compare(a, b, lambda x, y: x < y),
    ast.LessThanOrEqualOp: lambda a, b: _compare(a, b, lambda x, y: x <= y),
    ast.GreaterThanOp: lambda a, b: _compare(a, b, lambda x, y: x > y),
    ast.GreaterThanOrEqualOp: lambda a, b: _compare(a, b, lambda x, y: x >= y),
    ast.EqualityOp: values_equal,
    ast.InequalityOp: lambda a, b: not values_equal(a, b),
}


# ---- matrices ------------------------------------------------------------------------

IDENTITY: csg.Matrix4 = (
    (1.0, 0.0, 0.0, 0.0),
    (0.0, 1.0, 0.0, 0.0),
    (0.0, 0.0, 1.0, 0.0),
    (0.0, 0.0, 0.0, 1.0),
)


def _matrix_from_3x3(m: Sequence[Sequence[float]]) -> csg.Matrix4:
    return tuple((float(m[i][0]), float(m[i][1]), float(m[i][2]), 0.0) for i in range(3)) + (
        (0.0, 0.0, 0.0, 1.0),
    )


def translation_matrix(x: float, y: float, z: float) -> csg.Matrix4:
    """4x4 translation."""
    return ((1.0, 0.0, 0.0, x), (0.0, 1.0, 0.0, y), (0.0, 0.0, 1.0, z), (0.0, 0.0, 0.0, 1.0))


def scale_matrix(x: float, y: float, z: float) -> csg.Matrix4:
    """4x4 scale."""
    return ((x, 0.0, 0.0, 0.0), (0.0, y, 0.0, 0.0), (0.0, 0.0, z, 0.0), (0.0, 0.0, 0.0, 1.0))


def euler_matrix(angles: Sequence[float]) -> csg.Matrix4:
    """``rotate([ax, ay, az])`` = Rz·Ry·Rx, built as OpenSCAD 2021.01 does."""
    sx, sy, sz, cx, cy, cz = 0.0, 0.0, 0.0, 1.0, 1.0, 1.0
    if len(angles) >= 3:
        sz, cz = sin_degrees(angles[2]), cos_degrees(angles[2])
    if len(angles) >= 2:
        sy, cy = sin_degrees(angles[1]), cos_degrees(angles[1])
    if len(angles) >= 1:
        sx, cx = sin_degrees(angles[0]), cos_degrees(angles[0])
    return _matrix_from_3x3(
        (
            (cy * cz, cz * sx * sy - cx * sz, cx * cz * sy + sx * sz),
            (cy * sz, cx * cz + sx * sy * sz, -cz * sx + cx * sy * sz),
            (-sy, cy * sx, cx * cy),
        )
    )


def _rescaled(x: float, y: float, z: float) -> tuple[float, float, float]:
    """(x, y, z) divided by its largest magnitude when squaring it would overflow or
    underflow (a direction of any finite size); unchanged otherwise, for OpenSCAD's
    exact rounding."""
    k = max(abs(x), abs(y), abs(z))
    if 1e-150 < k < 1e150 or k == 0.0 or not math.isfinite(k):
        return x, y, z
    return x / k, y / k, z / k


def axis_angle_matrix(a: float, axis: Sequence[float]) -> csg.Matrix4:
    """``rotate(a, v)``: a degrees about axis v (OpenSCAD's ``angle_axis_degrees``)."""
    x, y, z = _rescaled(*(float(c) for c in axis))
    n2 = x * x + y * y + z * z
    if n2 <= 0:
        return IDENTITY
    n = math.sqrt(n2)
    x, y, z = x / n, y / n, z / n
    s, c = sin_degrees(a), cos_degrees(a)
    m = x * x + y * y + z * z
    k = (1 - c) / m
    cxv = (x * k, y * k, z * k)
    ax = (x, y, z)
    rows = [[cxv[i] * ax[j] + (c if i == j else 0.0) for j in range(3)] for i in range(3)]
    ks = s / math.sqrt(m)
    sxv = (x * ks, y * ks, z * ks)
    rows[0][1] -= sxv[2]
    rows[0][2] += sxv[1]
    rows[1][0] += sxv[2]
    rows[1][2] -= sxv[0]
    rows[2][0] -= sxv[1]
    rows[2][1] += sxv[0]
    return _matrix_from_3x3(rows)


def mirror_matrix(x: float, y: float, z: float) -> csg.Matrix4:
    """``mirror(v)``: reflection through the plane with normal v (OpenSCAD 2021.01)."""
    x, y, z = _rescaled(x, y, z)
    if x != 0.0 or y != 0.0 or z != 0.0:
        sn = 1.0 / math.sqrt(x * x + y * y + z * z)
        x, y, z = x * sn, y * sn, z * sn
    return (
        (1 - 2 * x * x, -2 * y * x, -2 * z * x, 0.0),
        (-2 * x * y, 1 - 2 * y * y, -2 * z * y, 0.0),
        (-2 * x * z, -2 * y * z, 1 - 2 * z * z, 0.0),
        (0.0, 0.0, 0.0, 1.0),
    )


# ---- the evaluator -------------------------------------------------------------------


def _src(node: Any) -> csg.SourceRef | None:
    pos = getattr(node, "position", None)
    if pos is None:
        return None
    return csg.SourceRef(str(pos.origin), int(pos.line), int(pos.column))


def _where(node: Any) -> Where:
    pos = getattr(node, "position", None)
    if pos is None:
        return (None, None, None)
    return (str(pos.origin), int(pos.line), int(pos.column))


def _error(message: str, node: Any) -> ScadError:
    return ScadError(message, *_where(node))


def _shown_name(name: str, keep: int = 60) -> str:
    """A file name short enough for a one-line message."""
    return name if len(name) <= keep else f"{name[:keep]}... ({len(name):,} characters)"


Args = list[tuple[str | None, Value, Any]]

_UNSUPPORTED_MODULES = frozenset(
    {
        "import",
        "surface",
        "text",
        "offset",
        "minkowski",
        "resize",
        "parent_module",
        "import_stl",
        "import_dxf",
        "import_off",
        "dxf_linear_extrude",
        "dxf_rotate_extrude",
    }
)
_UNSUPPORTED_FUNCTIONS = frozenset(
    {
        "rands",
        "search",
        "parent_module",
        "dxf_dim",
        "dxf_cross",
        "import",
        "textmetrics",
        "fontmetrics",
    }
)


def _root_scope() -> Scope:
    root = Scope()
    root.vars.update(
        {
            "PI": math.pi,
            "$fn": 0.0,
            "$fa": 12.0,
            "$fs": 2.0,
            "$t": 0.0,
            "$preview": False,
            "$vpr": (55.0, 0.0, 25.0),
            "$vpt": (0.0, 0.0, 0.0),
            "$vpd": 140.0,
            "$vpf": 22.5,
            "$parent_modules": 0.0,
        }
    )
    return root


class Evaluator:
    """One evaluation of an OpenSCAD program (collects files read, echoes, show-only root)."""

    def __init__(self, budget: Budget | None = None) -> None:
        self.budget = Budget() if budget is None else budget
        self.limits = self.budget.limits
        self.files: list[Path] = []
        self.echoes: list[str] = []
        self.root = _root_scope()
        self.depth = 0
        self.show_only: list[csg.Node] | None = None
        self._used: dict[Path, Scope] = {}
        self._expr_dispatch = self._make_expr_dispatch()
        self._stmt_dispatch = self._make_stmt_dispatch()

    # -- files, include, use ------------------------------------------------------------

    def _note_file(self, path: Path) -> None:
        resolved = path.resolve()
        if resolved not in self.files:
            self.files.append(resolved)

    def _find_library_file(self, name: str, base_dir: Path, node: Any, kind: str) -> Path:
        candidates = [base_dir / name]
        for entry in os.environ.get("OPENSCADPATH", "").split(os.pathsep):
            if entry:
                candidates.append(Path(os.path.expandvars(entry)) / name)
        for candidate in candidates:
            try:
                if candidate.is_file():
                    return candidate
            except OSError:  # e.g. a name too long for the file system: not found there
                continue
        searched = ", ".join(str(c.parent) for c in candidates)
        raise _error(f"{kind} file '{_shown_name(name)}' not found (searched {searched})", node)

    def _load_file(self, path: Path) -> tuple[Any, ...]:
        text = read_source(path)
        self._note_file(path)
        return parse_file(path, text, self.budget)

    def expand_includes(
        self, stmts: Sequence[Any], base_dir: Path, chain: tuple[Path, ...]
    ) -> list[Any]:
        """Statements with every ``include <f>`` replaced by f's statements (recursively)."""
        out: list[Any] = []
        for st in stmts:
            if isinstance(st, ast.IncludeStatement):
                path = self._find_library_file(st.filepath.val, base_dir, st, "include")
                key = path.resolve()
                if key in chain:
                    raise _error(f"include cycle: '{st.filepath.val}' includes itself", st)
                sub = self._load_file(path)
                out.extend(self.expand_includes(sub, path.parent, chain + (key,)))
            else:
                out.append(st)
        return out

    def _use_scope(self, st: Any, base_dir: Path) -> Scope:
        path = self._find_library_file(st.filepath.val, base_dir, st, "use")
        key = path.resolve()
        cached = self._used.get(key)
        if cached is not None:
            return cached
        scope = Scope(parent=self.root)
        self._used[key] = scope
        stmts = self.expand_includes(self._load_file(path), path.parent, (key,))
        self.setup_file_scope(stmts, scope, path.parent)
        self._hoist(stmts, scope)
        self._assign_all(stmts, scope)
        return scope

    def setup_file_scope(self, stmts: Sequence[Any], scope: Scope, base_dir: Path) -> None:
        """Import the modules and functions of every ``use``d file into a file scope."""
        for st in stmts:
            if isinstance(st, ast.UseStatement):
                used = self._use_scope(st, base_dir)
                if used not in scope.uses:
                    scope.uses.append(used)

    def run_program(
        self, stmts: Sequence[Any], base_dir: Path, chain: tuple[Path, ...]
    ) -> tuple[csg.Node, ...]:
        """Evaluate a whole file's statements; the top-level geometry nodes."""
        stmts = self.expand_includes(stmts, base_dir, chain)
        top = Scope(parent=self.root)
        self.setup_file_scope(stmts, top, base_dir)
        nodes = self.run_block(stmts, top)
        if self.show_only is not None:
            nodes = self.show_only
        return tuple(nodes)

    # -- blocks -------------------------------------------------------------------------

    def _hoist(self, stmts: Sequence[Any], scope: Scope) -> None:
        for st in stmts:
            if isinstance(st, ast.FunctionDeclaration):
                scope.funcs[st.name.name] = _UserFunction(st, scope)
            elif isinstance(st, ast.ModuleDeclaration):
                scope.mods[st.name.name] = _UserModule(st, scope)

    def _assign_all(self, stmts: Sequence[Any], scope: Scope) -> None:
        """OpenSCAD assignment semantics: each name once, at its first position, with the
        expression of its last assignment; evaluated in order."""
        order: dict[str, Any] = {}
        for st in stmts:
            if isinstance(st, ast.Assignment):
                order[st.name.name] = st.expr  # keeps the first position, last expression
        if not order:
            return
        for name, expr in order.items():
            scope.vars[name] = self.eval(expr, scope)

    def run_block(self, stmts: Sequence[Any], scope: Scope) -> list[csg.Node]:
        """Hoist definitions, run assignments, then instantiate the statements in order."""
        self._hoist(stmts, scope)
        self._assign_all(stmts, scope)
        scope.final = True  # no variable is added to a block after its assignments
        nodes: list[csg.Node] = []
        dispatch = self._stmt_dispatch
        for st in stmts:
            handler = dispatch.get(type(st))
            if handler is not None:
                nodes.extend(self._counted(handler(st, scope), st))
            elif not isinstance(
                st,
                (ast.Assignment, ast.FunctionDeclaration, ast.ModuleDeclaration, ast.UseStatement),
            ):
                raise _error(f"unsupported statement {type(st).__name__}", st)
        return nodes

    def _child_block(self, stmts: Sequence[Any], scope: Scope) -> list[csg.Node]:
        return self.run_block(stmts, Scope(parent=scope)) if stmts else []

    # -- statements ---------------------------------------------------------------------

    def _make_stmt_dispatch(self) -> dict[type, Callable[[Any, Scope], list[csg.Node]]]:
        return {
            ast.ModularCall: self._stmt_call,
            ast.ModularFor: self._stmt_for,
            ast.ModularIntersectionFor: self._stmt_intersection_for,
            ast.ModularLet: self._stmt_let,
            ast.ModularEcho: self._stmt_echo,
            ast.ModularAssert: self._stmt_assert,
            ast.ModularIf: self._stmt_if,
            ast.ModularIfElse: self._stmt_if,
            ast.ModularModifierShowOnly: self._stmt_show_only,
            ast.ModularModifierHighlight: self._stmt_highlight,
            ast.ModularModifierBackground: self._stmt_background,
            ast.ModularModifierDisable: self._stmt_disable,
        }

    def instantiate(self, st: Any, scope: Scope) -> list[csg.Node]:
        """The nodes one module-instantiation statement produces."""
        handler = self._stmt_dispatch.get(type(st))
        if handler is None:
            return []
        return self._counted(handler(st, scope), st)

    def _counted(self, nodes: list[csg.Node], st: Any) -> list[csg.Node]:
        """``nodes``, counted against the node limit; the clock checked now and then."""
        budget = self.budget
        if nodes:
            budget.add_nodes(len(nodes), st, _where)
        if budget.due():
            budget.check_time("evaluating", _where(st))
        return nodes

    def tick(self, node: Any) -> None:
        """A unit of evaluation work at ``node``: the time limit is checked now and then."""
        if self.budget.due():
            self.budget.check_time("evaluating", _where(node))

    def _loop_scopes(self, assignments: Sequence[Any], scope: Scope) -> Iterator[Scope]:
        """Nested iteration over ``for (a = ..., b = ...)``: one scope per combination."""
        if not assignments:
            yield scope
            return
        first, rest = assignments[0], assignments[1:]
        name = first.name.name
        try:
            values = iter_values(self.eval(first.expr, scope), self.limits.elements)
        except ValueError as exc:
            raise _error(str(exc), first) from None
        for value in values:
            self.tick(first)
            inner = Scope(parent=scope)
            inner.vars[name] = value
            inner.final = True
            yield from self._loop_scopes(rest, inner)

    def _stmt_for(self, st: Any, scope: Scope) -> list[csg.Node]:
        children: list[csg.Node] = []
        for inner in self._loop_scopes(st.assignments, scope):
            children.extend(self._child_block(st.body, inner))
        return [csg.Group(tuple(children), src=_src(st))]

    def _stmt_intersection_for(self, st: Any, scope: Scope) -> list[csg.Node]:
        parts: list[csg.Node] = []
        for inner in self._loop_scopes(st.assignments, scope):
            nodes = self._child_block(st.body, inner)
            parts.append(nodes[0] if len(nodes) == 1 else csg.Group(tuple(nodes), src=_src(st)))
        return [csg.Boolean("intersection", tuple(parts), src=_src(st))]

    def _stmt_let(self, st: Any, scope: Scope) -> list[csg.Node]:
        inner = self._sequential_scope(st.assignments, scope)
        return [csg.Group(tuple(self._child_block(st.children, inner)), src=_src(st))]

    def _stmt_echo(self, st: Any, scope: Scope) -> list[csg.Node]:
        self.echo(self.eval_args(st.arguments, scope))
        if not st.children:
            return []
        return [csg.Group(tuple(self._child_block(st.children, scope)), src=_src(st))]

    def _stmt_assert(self, st: Any, scope: Scope) -> list[csg.Node]:
        self.check_assert(st, self.eval_args(st.arguments, scope))
        if not st.children:
            return []
        return [csg.Group(tuple(self._child_block(st.children, scope)), src=_src(st))]

    def _stmt_if(self, st: Any, scope: Scope) -> list[csg.Node]:
        if truthy(self.eval(st.condition, scope)):
            branch = st.true_branch
        elif isinstance(st, ast.ModularIfElse):
            branch = st.false_branch
        else:
            return []
        if not isinstance(branch, list):
            branch = [branch]
        return [csg.Group(tuple(self._child_block(branch, scope)), src=_src(st))]

    def _stmt_show_only(self, st: Any, scope: Scope) -> list[csg.Node]:
        nodes = self.instantiate(st.child, scope)
        if self.show_only is None:
            self.show_only = list(nodes)
        return nodes

    def _stmt_highlight(self, st: Any, scope: Scope) -> list[csg.Node]:
        return self.instantiate(st.child, scope)

    def _stmt_background(self, st: Any, scope: Scope) -> list[csg.Node]:
        self.instantiate(st.child, scope)  # evaluated (echo, assert), but not geometry
        return []

    def _stmt_disable(self, st: Any, scope: Scope) -> list[csg.Node]:
        return []

    def _stmt_call(self, st: Any, scope: Scope) -> list[csg.Node]:
        name = st.name.name
        if name == "children":
            return self._children(st, scope)
        if name == "assign" and _lookup_def(scope, name, "mods") is None:
            return self._assign(st, scope)
        user = _lookup_def(scope, name, "mods")
        if user is not None:
            return [self.call_user_module(user, st, scope)]
        builtin = BUILTIN_MODULES.get(name)
        if builtin is not None:
            return self._call_builtin_module(builtin, st, scope)
        if name in _UNSUPPORTED_MODULES:
            raise _error(
                f"unsupported construct '{name}()': not implemented by this interpreter", st
            )
        raise _error(f"unknown module '{name}'", st)

    def _assign(self, st: Any, scope: Scope) -> list[csg.Node]:
        """Deprecated ``assign(a = ..., b = ...) children``: all evaluated in the caller."""
        inner = Scope(parent=scope)
        for name, value, node in self.eval_args(st.arguments, scope):
            if name is None:
                raise _error("assign(): arguments must be named", node)
            inner.vars[name] = value
        return [csg.Group(tuple(self._child_block(st.children, inner)), src=_src(st))]

    def call_user_module(self, user: _UserModule, st: Any, scope: Scope) -> csg.Node:
        """Instantiate a user module: bind arguments, run its body, wrap in a Group."""
        name = st.name.name
        args = self.eval_args(st.arguments, scope)
        params = Scope(parent=user.scope, dyn=scope)
        self.bind_params(user.decl.parameters, args, params, user.scope, f"module '{name}'")
        count = sum(1 for c in st.children if type(c) in self._stmt_dispatch)
        params.vars["$children"] = float(count)
        params.ctx = _ModuleCtx(tuple(st.children), scope)
        params.final = True
        self._enter(st, name)
        try:
            nodes = self.run_block(user.decl.children, Scope(parent=params))
        except RecursionError:
            raise self._too_deep(st, name) from None
        finally:
            self.depth -= 1
        return csg.Group(tuple(nodes), module=name, src=_src(st))

    def _enter(self, node: Any, name: str) -> None:
        self.depth += 1
        self.tick(node)
        if self.depth > self.limits.calls:
            self.depth -= 1
            what = (
                f"recursion too deep: more than {self.limits.calls:,} nested module/"
                f"function calls (calling '{name}')"
            )
            raise _error(limit_text(what, "calls", self.limits.calls), node)

    def _too_deep(self, node: Any, name: str) -> ScadError:
        """The error for Python's own stack running out inside a call of ``name``."""
        return _error(
            f"recursion too deep: the interpreter's stack ran out {self.depth:,} calls deep "
            f"(calling '{name}')",
            node,
        )

    def _children(self, st: Any, scope: Scope) -> list[csg.Node]:
        s: Scope | None = scope
        while s is not None and s.ctx is None:
            s = s.ctx_up
        if s is None or s.ctx is None:
            return []
        ctx = s.ctx
        args = self.eval_args(st.arguments, scope)
        if any(name is not None and not name.startswith("$") for name, _, _ in args):
            raise _error("children() takes only an index argument", st)
        positional = [v for name, v, _ in args if name is None]
        child_scope = Scope(parent=ctx.scope, dyn=scope)
        stmts = list(ctx.children)
        self._hoist(stmts, child_scope)
        self._assign_all(stmts, child_scope)
        insts = [c for c in stmts if type(c) in self._stmt_dispatch]
        if not positional:
            nodes: list[csg.Node] = []
            for c in insts:
                nodes.extend(self.instantiate(c, child_scope))
            return [csg.Group(tuple(nodes), src=_src(st))]
        index = positional[0]
        if type(index) is float:
            return self._child_at(insts, index, child_scope, st)
        if type(index) is tuple or isinstance(index, Range):
            nodes = []
            try:
                indices = iter_values(index, self.limits.elements)
            except ValueError as exc:
                raise _error(str(exc), st) from None
            for i in indices:
                nodes.extend(self._child_at(insts, i, child_scope, st))
            return [csg.Group(tuple(nodes), src=_src(st))]
        raise _error(f"children(): bad index {value_repr(index)}", st)

    def _child_at(self, insts: list[Any], index: Value, scope: Scope, st: Any) -> list[csg.Node]:
        if type(index) is not float or not (0 <= index < len(insts)):
            raise _error(
                f"children({value_repr(index)}): index out of range "
                f"(this instance has {len(insts)} children)",
                st,
            )
        return self.instantiate(insts[int(index)], scope)

    def _call_builtin_module(self, builtin: BuiltinModule, st: Any, scope: Scope) -> list[csg.Node]:
        args = self.eval_args(st.arguments, scope)
        inner = Scope(parent=scope)
        values = bind_builtin(builtin, args, inner, st)
        if not builtin.children and any(type(c) in self._stmt_dispatch for c in st.children):
            raise _error(f"{builtin.name}() does not take children", st)
        nodes = builtin.handler(self, st, inner, values)
        for node in nodes:
            problem = csg.number_problem(node)
            if problem is not None:
                raise _error(f"{builtin.name}(): {problem}", st)
        return nodes

    def child_nodes(self, st: Any, scope: Scope) -> tuple[csg.Node, ...]:
        """The nodes of a builtin module instance's children (in their own block scope)."""
        return tuple(self._child_block(st.children, scope))

    # -- arguments ----------------------------------------------------------------------

    def eval_args(self, arguments: Sequence[Any], scope: Scope) -> Args:
        """Evaluate call arguments: (name or None, value, AST node) each."""
        out: Args = []
        for arg in arguments:
            if isinstance(arg, ast.NamedArgument):
                out.append((arg.name.name, self.eval(arg.expr, scope), arg))
            else:
                out.append((None, self.eval(arg.expr, scope), arg))
        return out

    def bind_params(
        self, params: Sequence[Any], args: Args, target: Scope, def_scope: Scope, what: str
    ) -> None:
        """Bind positional, named and ``$`` arguments; defaults in the definition scope."""
        names = [p.name.name for p in params]
        given: set[str] = set()
        position = 0
        for name, value, node in args:
            if name is None:
                if position >= len(names):
                    raise _error(f"{what}: too many arguments (takes {len(names)})", node)
                target.vars[names[position]] = value
                given.add(names[position])
                position += 1
            elif name.startswith("$") or name in names:
                target.vars[name] = value
                given.add(name)
            else:
                raise _error(f"{what}: unknown argument '{name}'", node)
        for p in params:
            pname = p.name.name
            if pname not in given:
                target.vars[pname] = None if p.default is None else self.eval(p.default, def_scope)

    # -- echo / assert ------------------------------------------------------------------

    def echo(self, args: Args) -> None:
        """Record (and print to stderr) an ``ECHO:`` line."""
        parts = [value_repr(v) if n is None else f"{n} = {value_repr(v)}" for n, v, _ in args]
        line = "ECHO: " + ", ".join(parts)
        self.echoes.append(line)
        print(line, file=sys.stderr)

    def check_assert(self, node: Any, args: Args) -> None:
        """``assert(condition, message)``: ScadError at the assert when the condition fails."""
        cond = next((v for n, v, _ in args if n in (None, "condition")), None)
        message = next((v for n, v, _ in args[1:] if n in (None, "message")), None)
        if not truthy(cond):
            text = str(node.arguments[0].expr) if node.arguments else ""
            detail = f": {value_str(message)}" if message is not None else ""
            raise _error(f"assertion '{text}' failed{detail}", node)

    # -- expressions --------------------------------------------------------------------

    def eval(self, e: Any, scope: Scope) -> Value:
        """Evaluate an expression in a scope."""
        handler = self._expr_dispatch.get(type(e))
        if handler is None:
            raise _error(f"unsupported expression {type(e).__name__}", e)
        return handler(e, scope)

    def _make_expr_dispatch(self) -> dict[type, Callable[[Any, Scope], Value]]:
        table: dict[type, Callable[[Any, Scope], Value]] = {
            ast.NumberLiteral: lambda e, s: float(e.val),
            ast.StringLiteral: lambda e, s: unescape(e.val),
            ast.BooleanLiteral: lambda e, s: bool(e.val),
            ast.UndefinedLiteral: lambda e, s: None,
            ast.Identifier: self._eval_identifier,
            ast.UnaryMinusOp: lambda e, s: op_neg(self.eval(e.expr, s)),
            ast.LogicalNotOp: lambda e, s: not truthy(self.eval(e.expr, s)),
            ast.LogicalAndOp: lambda e, s: (
                truthy(self.eval(e.left, s)) and truthy(self.eval(e.right, s))
            ),
            ast.LogicalOrOp: lambda e, s: (
                truthy(self.eval(e.left, s)) or truthy(self.eval(e.right, s))
            ),
            ast.TernaryOp: self._eval_ternary,
            ast.RangeLiteral: self._eval_range,
            ast.ListComprehension: self._eval_vector,
            ast.PrimaryCall: self._eval_call,
            ast.PrimaryIndex: self._eval_index,
            ast.PrimaryMember: self._eval_member,
            ast.LetOp: lambda e, s: self.eval(e.body, self._sequential_scope(e.assignments, s)),
            ast.EchoOp: self._eval_echo,
            ast.AssertOp: self._eval_assert,
            ast.FunctionLiteral: lambda e, s: FunctionValue(tuple(e.parameters), e.body, s),
        }
        for cls, fn in _BINARY_OPS.items():
            table[cls] = self._binary(fn)
        for cls in (
            ast.BitwiseAndOp,
            ast.BitwiseOrOp,
            ast.BitwiseNotOp,
            ast.BitwiseShiftLeftOp,
            ast.BitwiseShiftRightOp,
            ast.RenderExpression,
        ):
            table[cls] = self._unsupported_expr
        return table

    def _binary(self, fn: Callable[[Value, Value], Value]) -> Callable[[Any, Scope], Value]:
        def run(e: Any, s: Scope) -> Value:
            return fn(self.eval(e.left, s), self.eval(e.right, s))

        return run

    def _unsupported_expr(self, e: Any, scope: Scope) -> Value:
        raise _error(f"unsupported construct: {type(e).__name__} is not OpenSCAD 2021.01", e)

    def _eval_identifier(self, e: Any, scope: Scope) -> Value:
        value = _lookup_var(scope, e.name)
        if value is _MISSING:
            raise _error(f"unknown variable '{e.name}'", e)
        return value

    def _eval_ternary(self, e: Any, scope: Scope) -> Value:
        branch = e.true_expr if truthy(self.eval(e.condition, scope)) else e.false_expr
        return self.eval(branch, scope)

    def _eval_range(self, e: Any, scope: Scope) -> Value:
        begin, end = self.eval(e.start, scope), self.eval(e.end, scope)
        step = 1.0 if e.implicit_step else self.eval(e.step, scope)
        if not (type(begin) is float and type(end) is float and type(step) is float):
            raise _error("range bounds and step must be numbers", e)
        if e.implicit_step and begin > end:
            begin, end = end, begin  # OpenSCAD 2021.01 (deprecated form) swaps them
        return Range(begin, step, end)

    def _eval_echo(self, e: Any, scope: Scope) -> Value:
        self.echo(self.eval_args(e.arguments, scope))
        return None if e.body is None else self.eval(e.body, scope)

    def _eval_assert(self, e: Any, scope: Scope) -> Value:
        self.check_assert(e, self.eval_args(e.arguments, scope))
        return None if e.body is None else self.eval(e.body, scope)

    def _sequential_scope(self, assignments: Sequence[Any], scope: Scope) -> Scope:
        inner = Scope(parent=scope)
        for a in assignments:
            inner.vars[a.name.name] = self.eval(a.expr, inner)
        return inner

    def _eval_index(self, e: Any, scope: Scope) -> Value:
        base, index = self.eval(e.left, scope), self.eval(e.index, scope)
        if isinstance(base, Range):  # OpenSCAD: [begin, step, end]
            base = (base.begin, base.step, base.end)
        if type(index) is not float or not isinstance(base, (tuple, str)):
            return None
        if math.isnan(index) or not (0 <= index < len(base)):
            return None
        return base[int(index)]

    def _eval_member(self, e: Any, scope: Scope) -> Value:
        base = self.eval(e.left, scope)
        index = {"x": 0, "y": 1, "z": 2}.get(e.member.name)
        if index is None or type(base) is not tuple or index >= len(base):
            return None
        return base[index]

    # -- vectors and list comprehensions ------------------------------------------------

    def _eval_vector(self, e: Any, scope: Scope) -> Value:
        out: list[Value] = []
        for element in e.elements:
            self._element(element, scope, out)
        if len(out) > self.limits.elements:
            raise self.too_long(e, "vector", len(out))
        return tuple(out)

    def too_long(self, node: Any, what: str, size: int) -> ScadError:
        """The error for a vector or string of ``size`` elements, over the limit."""
        return _error(
            limit_text(f"{what} of {size:,} elements or more", "elements", self.limits.elements),
            node,
        )

    def _element(self, el: Any, scope: Scope, out: list[Value]) -> None:
        t = type(el)
        if t is ast.ListCompFor:
            for inner in self._loop_scopes(el.assignments, scope):
                self._element(el.body, inner, out)
        elif t is ast.ListCompIf:
            if truthy(self.eval(el.condition, scope)):
                self._element(el.true_expr, scope, out)
        elif t is ast.ListCompIfElse:
            branch = el.true_expr if truthy(self.eval(el.condition, scope)) else el.false_expr
            self._element(branch, scope, out)
        elif t is ast.ListCompLet:
            self._element(el.body, self._sequential_scope(el.assignments, scope), out)
        elif t is ast.ListCompEach:
            self._each(el, scope, out)
        elif t is ast.ListCompCFor:
            self._c_for(el, scope, out)
        else:
            if len(out) >= self.limits.elements:
                raise self.too_long(el, "vector", len(out) + 1)
            out.append(self.eval(el, scope))

    def _each(self, el: Any, scope: Scope, out: list[Value]) -> None:
        if isinstance(el.body, ast.VectorElement):
            self._element(el.body, scope, out)
            return
        value = self.eval(el.body, scope)
        try:
            out.extend(iter_values(value, self.limits.elements) if value is not None else [None])
        except ValueError as exc:
            raise _error(str(exc), el) from None
        if len(out) > self.limits.elements:
            raise self.too_long(el, "vector", len(out))

    def _c_for(self, el: Any, scope: Scope, out: list[Value]) -> None:
        current = self._sequential_scope(el.inits, scope)
        for _ in range(self.limits.elements + 1):
            self.tick(el)
            if not truthy(self.eval(el.condition, current)):
                return
            self._element(el.body, current, out)
            nxt = Scope(parent=scope)
            nxt.vars.update(current.vars)
            for a in el.incrs:
                nxt.vars[a.name.name] = self.eval(a.expr, current)
            current = nxt
        what = "C-style for loop runs too many times"
        raise _error(limit_text(what, "elements", self.limits.elements), el)

    # -- function calls -----------------------------------------------------------------

    def _eval_call(self, e: Any, scope: Scope) -> Value:
        left = e.left
        if isinstance(left, ast.Identifier):
            name = left.name
            user = _lookup_def(scope, name, "funcs")
            if user is not None:
                args = self.eval_args(e.arguments, scope)
                return self.call_function(
                    user.decl.parameters, user.decl.expr, user.scope, args, scope, e, name
                )
            builtin = BUILTIN_FUNCTIONS.get(name)
            if builtin is not None:
                return builtin(self, self.eval_args(e.arguments, scope), e)
            value = _lookup_var(scope, name)
            if value is _MISSING:
                if name in _UNSUPPORTED_FUNCTIONS:
                    raise _error(f"unsupported function '{name}()'", e)
                raise _error(f"unknown function '{name}'", e)
        else:
            name = str(left)
            value = self.eval(left, scope)
        if not isinstance(value, FunctionValue):
            raise _error(f"'{name}' is not a function", e)
        args = self.eval_args(e.arguments, scope)
        return self.call_function(value.params, value.body, value.scope, args, scope, e, name)

    def call_function(
        self,
        params: Sequence[Any],
        body: Any,
        def_scope: Scope,
        args: Args,
        caller: Scope,
        node: Any,
        name: str,
    ) -> Value:
        """Call a user function or function literal."""
        fscope = Scope(parent=def_scope, dyn=caller)
        self.bind_params(params, args, fscope, def_scope, f"function '{name}'")
        fscope.final = True
        self._enter(node, name)
        try:
            return self.eval(body, fscope)
        except RecursionError:
            raise self._too_deep(node, name) from None
        finally:
            self.depth -= 1


# ---- builtin modules -----------------------------------------------------------------


@dataclass(frozen=True)
class BuiltinModule:
    """A builtin module: positional parameter names, named-only ones, handler."""

    name: str
    positional: tuple[str, ...]
    named: tuple[str, ...]
    handler: Callable[[Evaluator, Any, Scope, dict[str, Value]], list[csg.Node]]
    children: bool = True


def bind_builtin(builtin: BuiltinModule, args: Args, inner: Scope, st: Any) -> dict[str, Value]:
    """Bind a builtin module's arguments; ``$`` ones go into the instance scope."""
    values: dict[str, Value] = {}
    position = 0
    allowed = set(builtin.positional) | set(builtin.named)
    for name, value, node in args:
        if name is None:
            if position >= len(builtin.positional):
                raise _error(f"{builtin.name}(): too many positional arguments", node)
            values[builtin.positional[position]] = value
            position += 1
        elif name.startswith("$"):
            inner.vars[name] = value
        elif name in allowed:
            values[name] = value
        else:
            raise _error(f"{builtin.name}(): unknown argument '{name}'", node)
    return values


def _arg_error(st: Any, what: str, expected: str, value: Value) -> ScadError:
    return _error(
        f"{st.name.name}(): {what} must be {expected}, got {_type_name(value)} {value_repr(value)}",
        st,
    )


def _number(st: Any, values: dict[str, Value], name: str, default: float | None) -> Any:
    v = values.get(name)
    if v is None:
        return default
    if type(v) is not float:
        raise _arg_error(st, name, "a number", v)
    return v


def _flag(st: Any, values: dict[str, Value], name: str) -> bool:
    v = values.get(name)
    if v is None:
        return False
    if type(v) is not bool:
        raise _arg_error(st, name, "true or false", v)
    return v


def _numbers(st: Any, what: str, v: Value, sizes: tuple[int, ...]) -> tuple[float, ...]:
    if type(v) is not tuple or len(v) not in sizes or not all(type(x) is float for x in v):
        sizes_text = " or ".join(str(n) for n in sizes)
        raise _arg_error(st, what, f"a vector of {sizes_text} numbers", v)
    return v


def _vec3(
    st: Any, values: dict[str, Value], name: str, fill: float, scalar: bool = False
) -> tuple[float, float, float] | None:
    v = values.get(name)
    if v is None:
        return None
    if scalar and type(v) is float:
        return (v, v, v)
    nums = _numbers(st, name, v, (2, 3))
    return (nums[0], nums[1], nums[2] if len(nums) == 3 else fill)


def _special(scope: Scope, st: Any, name: str) -> float:
    v = _lookup_var(scope, name)
    if type(v) is not float:
        raise _error(f"{name} must be a number, got {value_repr(v)}", st)
    if not math.isfinite(v):
        raise _error(f"{st.name.name}(): {name} = {format_number(v)} is not a finite number", st)
    return v


def _fn_fa_fs(scope: Scope, st: Any) -> tuple[float, float, float]:
    fn = _special(scope, st, "$fn")
    fa = max(_special(scope, st, "$fa"), F_MINIMUM)
    fs = max(_special(scope, st, "$fs"), F_MINIMUM)
    return fn, fa, fs


def _fragments(ev: Evaluator, scope: Scope, st: Any, r: float) -> int:
    fn, fa, fs = _fn_fa_fs(scope, st)
    if not math.isfinite(r):
        return 3  # the size check of the node reports it
    n = get_fragments_from_r(r, fn, fs, fa)
    limit = ev.limits.fragments
    if n > limit:
        what = f"{st.name.name}(): {count_text(n)} fragments per circle (from $fn, $fa, $fs)"
        raise _error(limit_text(what, "fragments", limit), st)
    return n


def _radius(
    st: Any, values: dict[str, Value], r_name: str, d_name: str, default: float | None
) -> float | None:
    d = _number(st, values, d_name, None)
    if d is not None:
        return d / 2.0
    return _number(st, values, r_name, default)


def _cube(ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    size = values.get("size")
    if size is None:
        dims = (1.0, 1.0, 1.0)
    elif type(size) is float:
        dims = (size, size, size)
    else:
        dims = _numbers(st, "size", size, (3,))
    return [csg.Cube(tuple(dims), _flag(st, values, "center"), src=_src(st))]


def _sphere(ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    r = _radius(st, values, "r", "d", 1.0)
    return [csg.Sphere(r, _fragments(ev, scope, st, r), src=_src(st))]


def _cylinder(ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    h = _number(st, values, "h", 1.0)
    r = _radius(st, values, "r", "d", None)
    r1 = _radius(st, values, "r1", "d1", None)
    r2 = _radius(st, values, "r2", "d2", None)
    base = 1.0 if r is None else r
    r1 = base if r1 is None else r1
    r2 = base if r2 is None else r2
    frags = _fragments(ev, scope, st, max(r1, r2))
    return [csg.Cylinder(h, r1, r2, frags, _flag(st, values, "center"), src=_src(st))]


def _point_list(st: Any, v: Value, dims: tuple[int, ...], what: str) -> tuple:
    if type(v) is not tuple:
        raise _arg_error(st, what, "a vector of points", v)
    return tuple(_numbers(st, f"{what} element", p, dims) for p in v)


def _index_lists(st: Any, v: Value, what: str) -> tuple[tuple[int, ...], ...]:
    if type(v) is not tuple:
        raise _arg_error(st, what, "a vector of index vectors", v)
    out = []
    for item in v:
        if type(item) is not tuple or not all(type(i) is float and i.is_integer() for i in item):
            raise _arg_error(st, f"{what} element", "a vector of integer indices", item)
        out.append(tuple(int(i) for i in item))
    return tuple(out)


def _polygon(ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    points = _point_list(st, values.get("points"), (2,), "points")
    paths = values.get("paths")
    index_paths = None if paths is None else _index_lists(st, paths, "paths")
    return [csg.Polygon(points, index_paths, src=_src(st))]


def _polyhedron(ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    points = _point_list(st, values.get("points"), (3,), "points")
    faces = values.get("faces")
    if faces is None:
        faces = values.get("triangles")
    return [csg.Polyhedron(points, _index_lists(st, faces, "faces"), src=_src(st))]


def _square(ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    size = values.get("size")
    if size is None:
        dims = (1.0, 1.0)
    elif type(size) is float:
        dims = (size, size)
    else:
        dims = _numbers(st, "size", size, (2,))
    return [csg.Square(tuple(dims), _flag(st, values, "center"), src=_src(st))]


def _circle(ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    r = _radius(st, values, "r", "d", 1.0)
    return [csg.Circle(r, _fragments(ev, scope, st, r), src=_src(st))]


def _transform(ev: Evaluator, st: Any, scope: Scope, matrix: csg.Matrix4) -> list[csg.Node]:
    return [csg.Transform(matrix, ev.child_nodes(st, scope), src=_src(st))]


def _translate(ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    v = _vec3(st, values, "v", 0.0)
    return _transform(ev, st, scope, IDENTITY if v is None else translation_matrix(*v))


def _rotate(ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    a = values.get("a")
    if a is None:
        matrix = IDENTITY
    elif type(a) is tuple:
        matrix = euler_matrix(_numbers(st, "a", a, (0, 1, 2, 3)))
    elif type(a) is float:
        axis = _vec3(st, values, "v", 0.0) or (0.0, 0.0, 1.0)
        matrix = axis_angle_matrix(a, axis)
    else:
        raise _arg_error(st, "a", "a number or a vector", a)
    return _transform(ev, st, scope, matrix)


def _scale(ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    v = _vec3(st, values, "v", 1.0, scalar=True)
    return _transform(ev, st, scope, IDENTITY if v is None else scale_matrix(*v))


def _mirror(ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    v = _vec3(st, values, "v", 0.0) or (1.0, 0.0, 0.0)
    return _transform(ev, st, scope, mirror_matrix(*v))


def _multmatrix(ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    m = values.get("m")
    if m is None:
        return _transform(ev, st, scope, IDENTITY)
    if type(m) is not tuple or len(m) not in (3, 4):
        raise _arg_error(st, "m", "a 3x4 or 4x4 matrix", m)
    rows = [list(row) for row in IDENTITY]
    for i, row in enumerate(m):
        for j, x in enumerate(_numbers(st, "m row", row, (3, 4))):
            rows[i][j] = x
    matrix = tuple(tuple(row) for row in rows)
    return _transform(ev, st, scope, matrix)


def _color(ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    c = values.get("c")
    alpha = _number(st, values, "alpha", None)
    children = ev.child_nodes(st, scope)
    if c is None and alpha is None:
        return [csg.Group(children, src=_src(st))]
    if c is None:
        c = (-1.0, -1.0, -1.0)
    if isinstance(c, str):
        try:
            rgba = to_rgba(c, alpha)
        except ValueError:
            raise _error(f"color(): unknown colour name {_quote(_shown_name(c))}", st) from None
    elif type(c) is tuple:
        rgba = to_rgba(_numbers(st, "c", c, (0, 1, 2, 3, 4)), alpha)
    else:
        raise _arg_error(st, "c", "a colour name or an RGB(A) vector", c)
    return [csg.Color(rgba, children, src=_src(st))]


def _boolean(op: str) -> Callable[[Evaluator, Any, Scope, dict[str, Value]], list[csg.Node]]:
    def run(ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
        return [csg.Boolean(op, ev.child_nodes(st, scope), src=_src(st))]

    return run


def _hull(ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    return [csg.Hull(ev.child_nodes(st, scope), src=_src(st))]


def _group(ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    return [csg.Group(ev.child_nodes(st, scope), src=_src(st))]


def _linear_extrude(
    ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]
) -> list[csg.Node]:
    if values.get("file") is not None:
        raise _error("unsupported construct: linear_extrude(file=...) (DXF import)", st)
    height = max(_number(st, values, "height", 100.0), 0.0)
    twist = _number(st, values, "twist", 0.0)
    slices_value = _number(st, values, "slices", None)
    if slices_value is not None and not math.isfinite(slices_value):
        raise _error(f"linear_extrude(): slices = {format_number(slices_value)} is not finite", st)
    slices = None if slices_value is None else max(int(slices_value), 1)
    if slices is not None and slices > ev.limits.fragments:
        what = f"linear_extrude(): {count_text(slices)} slices"
        raise _error(limit_text(what, "fragments", ev.limits.fragments), st)
    scale_value = values.get("scale")
    if scale_value is None:
        scale = (1.0, 1.0)
    elif type(scale_value) is float:
        scale = (scale_value, scale_value)
    else:
        nums = _numbers(st, "scale", scale_value, (2,))
        scale = (nums[0], nums[1])
    fn, fa, fs = _fn_fa_fs(scope, st)
    return [
        csg.LinearExtrude(
            height,
            ev.child_nodes(st, scope),
            twist=twist,
            slices=slices,
            scale=scale,
            center=_flag(st, values, "center"),
            fn=fn,
            fa=fa,
            fs=fs,
            src=_src(st),
        )
    ]


def _rotate_extrude(
    ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]
) -> list[csg.Node]:
    if values.get("file") is not None:
        raise _error("unsupported construct: rotate_extrude(file=...) (DXF import)", st)
    angle = _number(st, values, "angle", 360.0)
    if math.isfinite(angle) and (angle <= -360.0 or angle > 360.0):
        angle = 360.0  # OpenSCAD's rule; a non-finite angle is refused by the node check
    fn, fa, fs = _fn_fa_fs(scope, st)
    return [
        csg.RotateExtrude(ev.child_nodes(st, scope), angle=angle, fn=fn, fa=fa, fs=fs, src=_src(st))
    ]


def _projection(ev: Evaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    return [csg.Projection(ev.child_nodes(st, scope), _flag(st, values, "cut"), src=_src(st))]


def _make_builtin_modules() -> dict[str, BuiltinModule]:
    specs: list[BuiltinModule] = [
        BuiltinModule("cube", ("size", "center"), (), _cube, children=False),
        BuiltinModule("sphere", ("r",), ("d",), _sphere, children=False),
        BuiltinModule(
            "cylinder",
            ("h", "r1", "r2", "center"),
            ("r", "d", "d1", "d2"),
            _cylinder,
            children=False,
        ),
        BuiltinModule(
            "polyhedron",
            ("points", "faces", "convexity"),
            ("triangles",),
            _polyhedron,
            children=False,
        ),
        BuiltinModule("square", ("size", "center"), (), _square, children=False),
        BuiltinModule("circle", ("r",), ("d",), _circle, children=False),
        BuiltinModule("polygon", ("points", "paths", "convexity"), (), _polygon, children=False),
        BuiltinModule("translate", ("v",), (), _translate),
        BuiltinModule("rotate", ("a", "v"), (), _rotate),
        BuiltinModule("scale", ("v",), (), _scale),
        BuiltinModule("mirror", ("v",), (), _mirror),
        BuiltinModule("multmatrix", ("m",), (), _multmatrix),
        BuiltinModule("color", ("c", "alpha"), (), _color),
        BuiltinModule("union", (), (), _boolean("union")),
        BuiltinModule("difference", (), (), _boolean("difference")),
        BuiltinModule("intersection", (), (), _boolean("intersection")),
        BuiltinModule("hull", (), (), _hull),
        BuiltinModule("render", ("convexity",), (), _group),
        BuiltinModule("group", (), (), _group),
        BuiltinModule(
            "linear_extrude",
            ("height",),
            ("center", "convexity", "twist", "slices", "scale", "file", "layer", "origin"),
            _linear_extrude,
        ),
        BuiltinModule(
            "rotate_extrude", (), ("angle", "convexity", "file", "layer", "origin"), _rotate_extrude
        ),
        BuiltinModule("projection", ("cut",), ("convexity",), _projection),
    ]
    return {spec.name: spec for spec in specs}


# ---- builtin functions ---------------------------------------------------------------

BuiltinFunction = Callable[[Evaluator, Args, Any], Value]


def _positional(args: Args, name: str, node: Any) -> list[Value]:
    for arg_name, _, arg_node in args:
        if arg_name is not None:
            raise _error(f"{name}(): unexpected named argument '{arg_name}'", arg_node)
    return [v for _, v, _ in args]


def _math1(fn: Callable[[float], float], name: str) -> BuiltinFunction:
    def run(ev: Evaluator, args: Args, node: Any) -> Value:
        values = _positional(args, name, node)
        if len(values) != 1 or type(values[0]) is not float:
            return None
        try:
            return float(fn(values[0]))
        except (ValueError, OverflowError):
            return math.nan

    return run


def _round(x: float) -> float:
    if not math.isfinite(x):
        return x
    a = abs(x)
    r = math.floor(a)
    if a - r >= 0.5:
        r += 1
    return math.copysign(float(r), x)


def _sqrt(x: float) -> float:
    return math.sqrt(x) if x >= 0 else math.nan


def _ln(x: float) -> float:
    if x == 0:
        return -math.inf
    return math.log(x) if x > 0 else math.nan


def _exp(x: float) -> float:
    try:
        return math.exp(x)
    except OverflowError:
        return math.inf


def _sign(x: float) -> float:
    return 1.0 if x > 0 else -1.0 if x < 0 else 0.0


def _asin(x: float) -> float:
    return math.degrees(math.asin(x)) if -1 <= x <= 1 else math.nan


def _acos(x: float) -> float:
    return math.degrees(math.acos(x)) if -1 <= x <= 1 else math.nan


def _fn_log(ev: Evaluator, args: Args, node: Any) -> Value:
    values = _positional(args, "log", node)
    if not values or not all(type(v) is float for v in values):
        return None
    if len(values) == 1:
        return math.log10(values[0]) if values[0] > 0 else _ln(values[0])
    if len(values) == 2:
        return _fdiv(_ln(values[1]), _ln(values[0]))
    return None


def _fn_pow(ev: Evaluator, args: Args, node: Any) -> Value:
    values = _positional(args, "pow", node)
    if len(values) == 2:
        return op_pow(values[0], values[1])
    return None


def _fn_atan2(ev: Evaluator, args: Args, node: Any) -> Value:
    values = _positional(args, "atan2", node)
    if len(values) == 2 and all(type(v) is float for v in values):
        return math.degrees(math.atan2(values[0], values[1]))
    return None


def _min_max(pick: Callable[..., float], name: str) -> BuiltinFunction:
    def run(ev: Evaluator, args: Args, node: Any) -> Value:
        values = _positional(args, name, node)
        if len(values) == 1 and type(values[0]) is tuple:
            values = [v for v in values[0] if type(v) is float]  # OpenSCAD skips the rest
        if not values or not all(type(v) is float for v in values):
            return None
        return pick(values)

    return run


def _fn_len(ev: Evaluator, args: Args, node: Any) -> Value:
    values = _positional(args, "len", node)
    if len(values) == 1 and isinstance(values[0], (tuple, str)):
        return float(len(values[0]))
    return None


def _fn_concat(ev: Evaluator, args: Args, node: Any) -> Value:
    out: list[Value] = []
    for v in _positional(args, "concat", node):
        if type(v) is tuple:
            out.extend(v)
        else:
            out.append(v)
        if len(out) > ev.limits.elements:
            raise ev.too_long(node, "concat() result", len(out))
    return tuple(out)


def _fn_norm(ev: Evaluator, args: Args, node: Any) -> Value:
    values = _positional(args, "norm", node)
    if len(values) != 1 or type(values[0]) is not tuple:
        return None
    if not all(type(x) is float for x in values[0]):
        return None
    return math.sqrt(sum(x * x for x in values[0]))


def _fn_cross(ev: Evaluator, args: Args, node: Any) -> Value:
    values = _positional(args, "cross", node)
    if len(values) != 2 or not all(type(v) is tuple for v in values):
        return None
    a, b = values
    if len(a) == len(b) == 2:  # OpenSCAD reads 2D operands with toDouble (non-numbers: 0)
        x0, y0, x1, y1 = (v if type(v) is float else 0.0 for v in a + b)
        return x0 * y1 - y0 * x1
    if len(a) != 3 or len(b) != 3 or not all(type(x) is float for x in a + b):
        return None
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _fn_str(ev: Evaluator, args: Args, node: Any) -> Value:
    text = "".join(value_str(v) for v in _positional(args, "str", node))
    if len(text) > ev.limits.elements:
        raise ev.too_long(node, "str() result", len(text))
    return text


def _fn_chr(ev: Evaluator, args: Args, node: Any) -> Value:
    out = []
    for v in _positional(args, "chr", node):
        try:
            codes = iter_values(v, ev.limits.elements) if not isinstance(v, str) else []
        except ValueError as exc:
            raise _error(f"chr(): {exc}", node) from None
        for x in codes:
            if type(x) is float and 0 < x < 0x110000:
                out.append(chr(int(x)))
    return "".join(out)


def _fn_ord(ev: Evaluator, args: Args, node: Any) -> Value:
    values = _positional(args, "ord", node)
    if len(values) == 1 and isinstance(values[0], str) and values[0]:
        return float(ord(values[0][0]))
    return None


def _fn_lookup(ev: Evaluator, args: Args, node: Any) -> Value:
    values = _positional(args, "lookup", node)
    if len(values) != 2 or type(values[0]) is not float or type(values[1]) is not tuple:
        return None
    key, table = values
    if not math.isfinite(key):
        return None  # OpenSCAD 2021.01: undef (with a warning)
    rows = [
        r
        for r in table
        if type(r) is tuple and len(r) >= 2 and type(r[0]) is float and type(r[1]) is float
    ]
    if not rows:
        return None
    # OpenSCAD 2021.01's scan, which also gives its results for nan keys in the table
    low_p, low_v = rows[0][0], rows[0][1]
    high_p, high_v = low_p, low_v
    for r in rows[1:]:
        this_p, this_v = r[0], r[1]
        if this_p <= key and (this_p > low_p or low_p > key):
            low_p, low_v = this_p, this_v
        if this_p >= key and (this_p < high_p or high_p < key):
            high_p, high_v = this_p, this_v
    if key <= low_p:
        return high_v
    if key >= high_p:
        return low_v
    f = _fdiv(key - low_p, high_p - low_p)
    return high_v * f + low_v * (1 - f)


def _type_test(check: Callable[[Value], bool], name: str) -> BuiltinFunction:
    def run(ev: Evaluator, args: Args, node: Any) -> Value:
        values = _positional(args, name, node)
        return len(values) == 1 and check(values[0])

    return run


def _fn_version(ev: Evaluator, args: Args, node: Any) -> Value:
    return (2021.0, 1.0, 0.0)


def _fn_version_num(ev: Evaluator, args: Args, node: Any) -> Value:
    return 20210100.0


def _make_builtin_functions() -> dict[str, BuiltinFunction]:
    table: dict[str, BuiltinFunction] = {
        "abs": _math1(abs, "abs"),
        "sign": _math1(_sign, "sign"),
        "floor": _math1(lambda x: float(math.floor(x)) if math.isfinite(x) else x, "floor"),
        "ceil": _math1(lambda x: float(math.ceil(x)) if math.isfinite(x) else x, "ceil"),
        "round": _math1(_round, "round"),
        "sqrt": _math1(_sqrt, "sqrt"),
        "exp": _math1(_exp, "exp"),
        "ln": _math1(_ln, "ln"),
        "sin": _math1(sin_degrees, "sin"),
        "cos": _math1(cos_degrees, "cos"),
        "tan": _math1(tan_degrees, "tan"),
        "asin": _math1(_asin, "asin"),
        "acos": _math1(_acos, "acos"),
        "atan": _math1(lambda x: math.degrees(math.atan(x)), "atan"),
        "atan2": _fn_atan2,
        "pow": _fn_pow,
        "log": _fn_log,
        "min": _min_max(min, "min"),
        "max": _min_max(max, "max"),
        "len": _fn_len,
        "concat": _fn_concat,
        "norm": _fn_norm,
        "cross": _fn_cross,
        "str": _fn_str,
        "chr": _fn_chr,
        "ord": _fn_ord,
        "lookup": _fn_lookup,
        "is_undef": _type_test(lambda v: v is None, "is_undef"),
        "is_num": _type_test(lambda v: type(v) is float and not math.isnan(v), "is_num"),
        "is_bool": _type_test(lambda v: type(v) is bool, "is_bool"),
        "is_string": _type_test(lambda v: isinstance(v, str), "is_string"),
        "is_list": _type_test(lambda v: type(v) is tuple, "is_list"),
        "is_function": _type_test(lambda v: isinstance(v, FunctionValue), "is_function"),
        "version": _fn_version,
        "version_num": _fn_version_num,
    }
    return table


BUILTIN_MODULES = _make_builtin_modules()
BUILTIN_FUNCTIONS = _make_builtin_functions()


# ---- public API ----------------------------------------------------------------------


def _run(action: Callable[[Evaluator], tuple[csg.Node, ...]], budget: Budget | None) -> EvalResult:
    evaluator = Evaluator(budget)
    try:
        nodes = run_deep(evaluator.budget, lambda: action(evaluator))
    except RecursionError:
        raise ScadError("recursion too deep (expression nesting)") from None
    return EvalResult(nodes, tuple(evaluator.files), tuple(evaluator.echoes))


def evaluate_file(path: str | Path, budget: Budget | None = None) -> EvalResult:
    """Evaluate an OpenSCAD file: its top-level CSG nodes, the files read, the echoes.

    ``budget`` (default: a new one with the limits of the environment) is what the
    evaluation may spend; pass the same one to the mesh builder to share it.
    """
    path = Path(path)

    def action(ev: Evaluator) -> tuple[csg.Node, ...]:
        stmts = ev._load_file(path)
        return ev.run_program(stmts, path.parent, (path.resolve(),))

    return _run(action, budget)


def evaluate_source(
    text: str,
    filename: str = "<string>",
    base_dir: str | Path | None = None,
    budget: Budget | None = None,
) -> EvalResult:
    """Evaluate OpenSCAD source text; includes/uses resolve against ``base_dir`` (default:
    the folder of ``filename``, or the current folder). ``budget`` as for evaluate_file."""
    if base_dir is None:
        base_dir = Path(filename).parent if not filename.startswith("<") else Path.cwd()
    base = Path(base_dir)

    def action(ev: Evaluator) -> tuple[csg.Node, ...]:
        stmts = parse_source(text, filename, ev.budget)
        return ev.run_program(stmts, base, ())

    return _run(action, budget)
