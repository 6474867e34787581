"""OpenSCAD 2021.01's builtin functions: maths (in degrees where OpenSCAD is), ``min``/
``max``, ``len``, ``concat``, ``norm``, ``cross``, ``str``, ``chr``, ``ord``, ``lookup``,
the type tests and ``version``.

A builtin gets the evaluator (only what ``FunctionEvaluator`` names), the evaluated
arguments and the call's AST node; like OpenSCAD's, it returns ``undef`` (None) for
arguments it does not apply to.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Protocol

from geometry.errors import ScadError
from geometry.openscad.limits import Limits
from geometry.openscad.operators import fdiv, op_pow
from geometry.openscad.positions import error_at
from geometry.openscad.transforms import cos_degrees, sin_degrees, tan_degrees
from geometry.openscad.values import Args, FunctionValue, Value, iter_values, value_str

UNSUPPORTED_FUNCTIONS = frozenset(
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


class FunctionEvaluator(Protocol):
    """What a builtin function needs of the evaluator."""

    limits: Limits

    def too_long(self, node: Any, what: str, size: int) -> ScadError:
        """The error for a vector or string of ``size`` elements, over the limit."""
        ...


BuiltinFunction = Callable[[FunctionEvaluator, Args, Any], Value]


def _positional(args: Args, name: str, node: Any) -> list[Value]:
    for arg_name, _, arg_node in args:
        if arg_name is not None:
            raise error_at(f"{name}(): unexpected named argument '{arg_name}'", arg_node)
    return [v for _, v, _ in args]


def _math1(fn: Callable[[float], float], name: str) -> BuiltinFunction:
    def run(ev: FunctionEvaluator, args: Args, node: Any) -> Value:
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


def _fn_log(ev: FunctionEvaluator, args: Args, node: Any) -> Value:
    values = _positional(args, "log", node)
    if not values or not all(type(v) is float for v in values):
        return None
    if len(values) == 1:
        return math.log10(values[0]) if values[0] > 0 else _ln(values[0])
    if len(values) == 2:
        return fdiv(_ln(values[1]), _ln(values[0]))
    return None


def _fn_pow(ev: FunctionEvaluator, args: Args, node: Any) -> Value:
    values = _positional(args, "pow", node)
    if len(values) == 2:
        return op_pow(values[0], values[1])
    return None


def _fn_atan2(ev: FunctionEvaluator, args: Args, node: Any) -> Value:
    values = _positional(args, "atan2", node)
    if len(values) == 2 and all(type(v) is float for v in values):
        return math.degrees(math.atan2(values[0], values[1]))
    return None


def _min_max(pick: Callable[..., float], name: str) -> BuiltinFunction:
    def run(ev: FunctionEvaluator, args: Args, node: Any) -> Value:
        values = _positional(args, name, node)
        if len(values) == 1 and type(values[0]) is tuple:
            values = [v for v in values[0] if type(v) is float]  # OpenSCAD skips the rest
        if not values or not all(type(v) is float for v in values):
            return None
        return pick(values)

    return run


def _fn_len(ev: FunctionEvaluator, args: Args, node: Any) -> Value:
    values = _positional(args, "len", node)
    if len(values) == 1 and isinstance(values[0], (tuple, str)):
        return float(len(values[0]))
    return None


def _fn_concat(ev: FunctionEvaluator, args: Args, node: Any) -> Value:
    out: list[Value] = []
    for v in _positional(args, "concat", node):
        if type(v) is tuple:
            out.extend(v)
        else:
            out.append(v)
        if len(out) > ev.limits.elements:
            raise ev.too_long(node, "concat() result", len(out))
    return tuple(out)


def _fn_norm(ev: FunctionEvaluator, args: Args, node: Any) -> Value:
    values = _positional(args, "norm", node)
    if len(values) != 1 or type(values[0]) is not tuple:
        return None
    if not all(type(x) is float for x in values[0]):
        return None
    return math.sqrt(sum(x * x for x in values[0]))


def _fn_cross(ev: FunctionEvaluator, args: Args, node: Any) -> Value:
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


def _fn_str(ev: FunctionEvaluator, args: Args, node: Any) -> Value:
    text = "".join(value_str(v) for v in _positional(args, "str", node))
    if len(text) > ev.limits.elements:
        raise ev.too_long(node, "str() result", len(text))
    return text


def _fn_chr(ev: FunctionEvaluator, args: Args, node: Any) -> Value:
    out = []
    for v in _positional(args, "chr", node):
        try:
            codes = iter_values(v, ev.limits.elements) if not isinstance(v, str) else []
        except ValueError as exc:
            raise error_at(f"chr(): {exc}", node) from None
        for x in codes:
            if type(x) is float and 0 < x < 0x110000:
                out.append(chr(int(x)))
    return "".join(out)


def _fn_ord(ev: FunctionEvaluator, args: Args, node: Any) -> Value:
    values = _positional(args, "ord", node)
    if len(values) == 1 and isinstance(values[0], str) and values[0]:
        return float(ord(values[0][0]))
    return None


def _fn_lookup(ev: FunctionEvaluator, args: Args, node: Any) -> Value:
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
    f = fdiv(key - low_p, high_p - low_p)
    return high_v * f + low_v * (1 - f)


def _type_test(check: Callable[[Value], bool], name: str) -> BuiltinFunction:
    def run(ev: FunctionEvaluator, args: Args, node: Any) -> Value:
        values = _positional(args, name, node)
        return len(values) == 1 and check(values[0])

    return run


def _fn_version(ev: FunctionEvaluator, args: Args, node: Any) -> Value:
    return (2021.0, 1.0, 0.0)


def _fn_version_num(ev: FunctionEvaluator, args: Args, node: Any) -> Value:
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


BUILTIN_FUNCTIONS = _make_builtin_functions()
