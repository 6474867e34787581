"""OpenSCAD 2021.01 semantics: an AST from ``geometry.openscad.parse`` → the CSG tree of
``geometry.openscad.csg``.

Public entry points: ``evaluate_file(path)`` and ``evaluate_source(text, ...)``, both
returning an ``EvalResult``. ``Evaluator`` runs statements, module instances,
``children()`` and the files of ``include``/``use``; expressions and function calls are
its base, ``expressions.ExpressionEvaluator``; the builtins are ``builtin_modules`` and
``builtin_functions``; the values and scopes, ``values``.

Deliberate departures from OpenSCAD (which warns and carries on): an unknown variable,
function, module or named argument, a missing include/use file, a wrong argument type for
a geometry builtin, and runaway recursion are ``ScadError``s, because silently missing
geometry would make a motion planner unsafe. Expressions may compute ``inf`` and ``nan``
as OpenSCAD's do (``echo(1/0)``), but a number that reaches geometry (a size, radius,
point, transform, angle, twist, scale, colour, ``$fn``/``$fa``/``$fs``) must be finite,
and lengths and coordinates within ``limits.MAX_COORDINATE``: else a ScadError at
the statement. Every resource the evaluation uses counts against a
``limits.Budget`` (time, CSG nodes, vector sizes, call depth, fragments).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from openscad_parser.ast import nodes as ast

from geometry.errors import ScadError
from geometry.openscad import csg
from geometry.openscad.builtin_modules import (
    BUILTIN_MODULES,
    UNSUPPORTED_MODULES,
    BuiltinModule,
    bind_builtin,
)
from geometry.openscad.expressions import ExpressionEvaluator
from geometry.openscad.limits import Budget, run_deep
from geometry.openscad.parse import parse_file, parse_source, read_source
from geometry.openscad.positions import error_at, shown_name, source_ref, where
from geometry.openscad.values import (
    ModuleContext,
    Range,
    Scope,
    UserFunction,
    UserModule,
    Value,
    iter_values,
    lookup_def,
    truthy,
    value_repr,
)


@dataclass(frozen=True)
class EvalResult:
    """Top-level geometry nodes in source order, every .scad file read, echo lines."""

    nodes: tuple[csg.Node, ...]
    files: tuple[Path, ...]
    echoes: tuple[str, ...]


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


class Evaluator(ExpressionEvaluator):
    """One evaluation of an OpenSCAD program (collects files read, echoes, show-only root)."""

    def __init__(self, budget: Budget | None = None) -> None:
        super().__init__(budget)
        self.files: list[Path] = []
        self.root = _root_scope()
        self.show_only: list[csg.Node] | None = None
        self._used: dict[Path, Scope] = {}
        self._stmt_dispatch = self._make_stmt_dispatch()

    # -- files, include, use -----------------------------------------------------------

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
        raise error_at(f"{kind} file '{shown_name(name)}' not found (searched {searched})", node)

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
                    raise error_at(f"include cycle: '{st.filepath.val}' includes itself", st)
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

    # -- blocks ------------------------------------------------------------------------

    def _hoist(self, stmts: Sequence[Any], scope: Scope) -> None:
        for st in stmts:
            if isinstance(st, ast.FunctionDeclaration):
                scope.funcs[st.name.name] = UserFunction(st, scope)
            elif isinstance(st, ast.ModuleDeclaration):
                scope.mods[st.name.name] = UserModule(st, scope)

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
            try:
                scope.vars[name] = self.eval(expr, scope)
            except RecursionError:
                raise _nested_too_deeply(expr) from None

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
                try:
                    made = handler(st, scope)
                except RecursionError:
                    raise _nested_too_deeply(st) from None
                nodes.extend(self._counted(made, st))
            elif not isinstance(
                st,
                (ast.Assignment, ast.FunctionDeclaration, ast.ModuleDeclaration, ast.UseStatement),
            ):
                raise error_at(f"unsupported statement {type(st).__name__}", st)
        return nodes

    def _child_block(self, stmts: Sequence[Any], scope: Scope) -> list[csg.Node]:
        return self.run_block(stmts, Scope(parent=scope)) if stmts else []

    # -- statements --------------------------------------------------------------------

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
            budget.add_nodes(len(nodes), st, where)
        if budget.due():
            budget.check_time("evaluating", where(st))
        return nodes

    def _stmt_for(self, st: Any, scope: Scope) -> list[csg.Node]:
        children: list[csg.Node] = []
        for inner in self._loop_scopes(st.assignments, scope):
            children.extend(self._child_block(st.body, inner))
        return [csg.Group(tuple(children), src=source_ref(st))]

    def _stmt_intersection_for(self, st: Any, scope: Scope) -> list[csg.Node]:
        parts: list[csg.Node] = []
        for inner in self._loop_scopes(st.assignments, scope):
            nodes = self._child_block(st.body, inner)
            single = len(nodes) == 1
            parts.append(nodes[0] if single else csg.Group(tuple(nodes), src=source_ref(st)))
        return [csg.Boolean("intersection", tuple(parts), src=source_ref(st))]

    def _stmt_let(self, st: Any, scope: Scope) -> list[csg.Node]:
        inner = self._sequential_scope(st.assignments, scope)
        return [csg.Group(tuple(self._child_block(st.children, inner)), src=source_ref(st))]

    def _stmt_echo(self, st: Any, scope: Scope) -> list[csg.Node]:
        self.echo(self.eval_args(st.arguments, scope))
        if not st.children:
            return []
        return [csg.Group(tuple(self._child_block(st.children, scope)), src=source_ref(st))]

    def _stmt_assert(self, st: Any, scope: Scope) -> list[csg.Node]:
        self.check_assert(st, self.eval_args(st.arguments, scope))
        if not st.children:
            return []
        return [csg.Group(tuple(self._child_block(st.children, scope)), src=source_ref(st))]

    def _stmt_if(self, st: Any, scope: Scope) -> list[csg.Node]:
        if truthy(self.eval(st.condition, scope)):
            branch = st.true_branch
        elif isinstance(st, ast.ModularIfElse):
            branch = st.false_branch
        else:
            return []
        if not isinstance(branch, list):
            branch = [branch]
        return [csg.Group(tuple(self._child_block(branch, scope)), src=source_ref(st))]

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
        if name == "assign" and lookup_def(scope, name, "mods") is None:
            return self._assign(st, scope)
        user = lookup_def(scope, name, "mods")
        if user is not None:
            return [self.call_user_module(user, st, scope)]
        builtin = BUILTIN_MODULES.get(name)
        if builtin is not None:
            return self._call_builtin_module(builtin, st, scope)
        if name in UNSUPPORTED_MODULES:
            raise error_at(
                f"unsupported construct '{name}()': not implemented by this interpreter", st
            )
        raise error_at(f"unknown module '{name}'", st)

    def _assign(self, st: Any, scope: Scope) -> list[csg.Node]:
        """Deprecated ``assign(a = ..., b = ...) children``: all evaluated in the caller."""
        inner = Scope(parent=scope)
        for name, value, node in self.eval_args(st.arguments, scope):
            if name is None:
                raise error_at("assign(): arguments must be named", node)
            inner.vars[name] = value
        return [csg.Group(tuple(self._child_block(st.children, inner)), src=source_ref(st))]

    def call_user_module(self, user: UserModule, st: Any, scope: Scope) -> csg.Node:
        """Instantiate a user module: bind arguments, run its body, wrap in a Group."""
        name = st.name.name
        args = self.eval_args(st.arguments, scope)
        params = Scope(parent=user.scope, dyn=scope)
        self.bind_params(user.decl.parameters, args, params, user.scope, f"module '{name}'")
        count = sum(1 for c in st.children if type(c) in self._stmt_dispatch)
        params.vars["$children"] = float(count)
        params.ctx = ModuleContext(tuple(st.children), scope)
        params.final = True
        self._enter(st, name)
        try:
            nodes = self.run_block(user.decl.children, Scope(parent=params))
        except RecursionError:
            raise self._too_deep(st, name) from None
        finally:
            self.depth -= 1
        return csg.Group(tuple(nodes), module=name, src=source_ref(st))

    def _children(self, st: Any, scope: Scope) -> list[csg.Node]:
        s: Scope | None = scope
        while s is not None and s.ctx is None:
            s = s.ctx_up
        if s is None or s.ctx is None:
            return []
        ctx = s.ctx
        args = self.eval_args(st.arguments, scope)
        if any(name is not None and not name.startswith("$") for name, _, _ in args):
            raise error_at("children() takes only an index argument", st)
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
            return [csg.Group(tuple(nodes), src=source_ref(st))]
        index = positional[0]
        if type(index) is float:
            return self._child_at(insts, index, child_scope, st)
        if type(index) is tuple or isinstance(index, Range):
            nodes = []
            try:
                indices = iter_values(index, self.limits.elements)
            except ValueError as exc:
                raise error_at(str(exc), st) from None
            for i in indices:
                nodes.extend(self._child_at(insts, i, child_scope, st))
            return [csg.Group(tuple(nodes), src=source_ref(st))]
        raise error_at(f"children(): bad index {value_repr(index)}", st)

    def _child_at(self, insts: list[Any], index: Value, scope: Scope, st: Any) -> list[csg.Node]:
        if type(index) is not float or not (0 <= index < len(insts)):
            raise error_at(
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
            raise error_at(f"{builtin.name}() does not take children", st)
        nodes = builtin.handler(self, st, inner, values)
        for node in nodes:
            problem = csg.number_problem(node)
            if problem is not None:
                raise error_at(f"{builtin.name}(): {problem}", st)
        return nodes

    def child_nodes(self, st: Any, scope: Scope) -> tuple[csg.Node, ...]:
        """The nodes of a builtin module instance's children (in their own block scope)."""
        return tuple(self._child_block(st.children, scope))


def _nested_too_deeply(node: Any) -> ScadError:
    """The error, at the statement or assignment ``node``, for Python's stack running out
    inside one expression (a chain of thousands of unary operators, binary operators or
    ternaries: a bracket-free nesting that ``parse.check_nesting`` does not count)."""
    return error_at("expression nested too deeply: the interpreter's stack ran out", node)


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
