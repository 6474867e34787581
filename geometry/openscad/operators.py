"""OpenSCAD 2021.01's operators on values: arithmetic (numbers, vectors, matrices),
comparison, and the table from the parser's operator nodes to them.

An operation on operands it does not apply to gives ``undef`` (None), as in OpenSCAD.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from openscad_parser.ast import nodes as ast

from geometry.openscad.values import Value, values_equal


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


def fdiv(a: float, b: float) -> float:
    """``a / b`` in IEEE arithmetic (x/0 is ±inf, 0/0 nan), as C++ divides."""
    if b != 0.0:
        return a / b
    if a == 0.0 or math.isnan(a):
        return math.nan
    return math.copysign(math.inf, a) * math.copysign(1.0, b)


def op_div(a: Value, b: Value) -> Value:
    """``a / b`` (IEEE: x/0 is ±inf, 0/0 nan); vector/number and number/vector too."""
    ta, tb = type(a), type(b)
    if ta is float and tb is float:
        return fdiv(a, b)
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


BINARY_OPS: dict[type, Callable[[Value, Value], Value]] = {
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
