"""Expressions of OpenSCAD 2021.01: literals, operators, variables, ``let``, ``echo`` and
``assert`` expressions, list comprehensions, function literals and function calls.

``ExpressionEvaluator`` evaluates them in a ``Scope`` within a ``limits.Budget`` (time,
vector sizes, call depth); ``evaluator.Evaluator`` builds on it with statements.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from openscad_parser.ast import nodes as ast

from geometry.errors import ScadError
from geometry.openscad.builtin_functions import BUILTIN_FUNCTIONS, UNSUPPORTED_FUNCTIONS
from geometry.openscad.limits import Budget, limit_text
from geometry.openscad.literal_tables import ConstantVector
from geometry.openscad.operators import BINARY_OPS, op_neg
from geometry.openscad.positions import error_at, where
from geometry.openscad.values import (
    MISSING,
    Args,
    FunctionValue,
    Range,
    Scope,
    Value,
    iter_values,
    lookup_def,
    lookup_var,
    truthy,
    unescape,
    value_repr,
    value_str,
)


class ExpressionEvaluator:
    """Evaluates expressions and calls functions within a budget; collects echoes.

    The base of ``Evaluator``, which adds statements, modules and files: everything here
    is what a function body needs (arguments, ``echo``/``assert``, ``let``, list
    comprehensions, calls), with the call depth and the time counted as it goes.
    """

    def __init__(self, budget: Budget | None = None) -> None:
        self.budget = Budget() if budget is None else budget
        self.limits = self.budget.limits
        self.echoes: list[str] = []
        self.depth = 0
        self._expr_dispatch = self._make_expr_dispatch()

    # -- limits ------------------------------------------------------------------------

    def tick(self, node: Any) -> None:
        """A unit of evaluation work at ``node``: the time limit is checked now and then."""
        if self.budget.due():
            self.budget.check_time("evaluating", where(node))

    def _enter(self, node: Any, name: str) -> None:
        self.depth += 1
        self.tick(node)
        if self.depth > self.limits.calls:
            self.depth -= 1
            what = (
                f"recursion too deep: more than {self.limits.calls:,} nested module/"
                f"function calls (calling '{name}')"
            )
            raise error_at(limit_text(what, "calls", self.limits.calls), node)

    def _too_deep(self, node: Any, name: str) -> ScadError:
        """The error for Python's own stack running out inside a call of ``name``."""
        return error_at(
            f"recursion too deep: the interpreter's stack ran out {self.depth:,} calls deep "
            f"(calling '{name}')",
            node,
        )

    # -- arguments ---------------------------------------------------------------------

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
                    raise error_at(f"{what}: too many arguments (takes {len(names)})", node)
                target.vars[names[position]] = value
                given.add(names[position])
                position += 1
            elif name.startswith("$") or name in names:
                target.vars[name] = value
                given.add(name)
            else:
                raise error_at(f"{what}: unknown argument '{name}'", node)
        for p in params:
            pname = p.name.name
            if pname not in given:
                target.vars[pname] = None if p.default is None else self.eval(p.default, def_scope)

    # -- echo / assert -----------------------------------------------------------------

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
            raise error_at(f"assertion '{text}' failed{detail}", node)

    # -- expressions -------------------------------------------------------------------

    def eval(self, e: Any, scope: Scope) -> Value:
        """Evaluate an expression in a scope."""
        handler = self._expr_dispatch.get(type(e))
        if handler is None:
            raise error_at(f"unsupported expression {type(e).__name__}", e)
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
            ConstantVector: self._eval_constant,
            ast.PrimaryCall: self._eval_call,
            ast.PrimaryIndex: self._eval_index,
            ast.PrimaryMember: self._eval_member,
            ast.LetOp: lambda e, s: self.eval(e.body, self._sequential_scope(e.assignments, s)),
            ast.EchoOp: self._eval_echo,
            ast.AssertOp: self._eval_assert,
            ast.FunctionLiteral: lambda e, s: FunctionValue(tuple(e.parameters), e.body, s),
        }
        for cls, fn in BINARY_OPS.items():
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
        raise error_at(f"unsupported construct: {type(e).__name__} is not OpenSCAD 2021.01", e)

    def _eval_identifier(self, e: Any, scope: Scope) -> Value:
        value = lookup_var(scope, e.name)
        if value is MISSING:
            raise error_at(f"unknown variable '{e.name}'", e)
        return value

    def _eval_ternary(self, e: Any, scope: Scope) -> Value:
        branch = e.true_expr if truthy(self.eval(e.condition, scope)) else e.false_expr
        return self.eval(branch, scope)

    def _eval_range(self, e: Any, scope: Scope) -> Value:
        begin, end = self.eval(e.start, scope), self.eval(e.end, scope)
        step = 1.0 if e.implicit_step else self.eval(e.step, scope)
        if not (type(begin) is float and type(end) is float and type(step) is float):
            raise error_at("range bounds and step must be numbers", e)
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
            raise error_at(str(exc), first) from None
        for value in values:
            self.tick(first)
            inner = Scope(parent=scope)
            inner.vars[name] = value
            inner.final = True
            yield from self._loop_scopes(rest, inner)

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

    # -- vectors and list comprehensions -----------------------------------------------

    def _eval_vector(self, e: Any, scope: Scope) -> Value:
        out: list[Value] = []
        for element in e.elements:
            self._element(element, scope, out)
        if len(out) > self.limits.elements:
            raise self.too_long(e, "vector", len(out))
        return tuple(out)

    def _eval_constant(self, e: ConstantVector, scope: Scope) -> Value:
        """A number table read around the parser (``literal_tables``): its values, unless
        one of its vectors is over the ``elements`` limit (an AST cached under a larger
        limit; the parser leaves such tables to the evaluator's usual check)."""
        if e.longest > self.limits.elements:
            raise self.too_long(e, "vector", self.limits.elements + 1)
        return e.value

    def too_long(self, node: Any, what: str, size: int) -> ScadError:
        """The error for a vector or string of ``size`` elements, over the limit."""
        return error_at(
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
            raise error_at(str(exc), el) from None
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
        raise error_at(limit_text(what, "elements", self.limits.elements), el)

    # -- function calls ----------------------------------------------------------------

    def _eval_call(self, e: Any, scope: Scope) -> Value:
        left = e.left
        if isinstance(left, ast.Identifier):
            name = left.name
            user = lookup_def(scope, name, "funcs")
            if user is not None:
                args = self.eval_args(e.arguments, scope)
                return self.call_function(
                    user.decl.parameters, user.decl.expr, user.scope, args, scope, e, name
                )
            builtin = BUILTIN_FUNCTIONS.get(name)
            if builtin is not None:
                return builtin(self, self.eval_args(e.arguments, scope), e)
            value = lookup_var(scope, name)
            if value is MISSING:
                if name in UNSUPPORTED_FUNCTIONS:
                    raise error_at(f"unsupported function '{name}()'", e)
                raise error_at(f"unknown function '{name}'", e)
        else:
            name = str(left)
            value = self.eval(left, scope)
        if not isinstance(value, FunctionValue):
            raise error_at(f"'{name}' is not a function", e)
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
