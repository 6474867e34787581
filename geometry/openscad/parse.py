"""openscad-parser behind a thin wrapper: source text → AST statements, or a ScadError.

The library's convenience functions print syntax errors and return None, and cache ASTs
in the home folder; this wrapper calls its parser directly, turns Arpeggio's ``NoMatch``
into ``ScadError(message, file, line, column)``, and caches parsed files in memory and,
only when ``OPENSCAD_PARSER_CACHE_DIR`` is set, on disk there (keyed by content hash).

Before parsing, a linear scan measures the nesting of the source (brackets and chained
module instances) against the ``depth`` limit, so a too-deep file gets a located error
instead of exhausting the stack; the parse itself runs on a thread sized for that depth,
counts against the build's time limit, and stays linear in the nesting depth (the
library's end-position lookup walks the whole last-child chain of every node; ours
remembers it).
"""

from __future__ import annotations

import codecs
import gc
import hashlib
import importlib.metadata
import os
import pickle
import re
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from arpeggio import NoMatch, NonTerminal
from openscad_parser import getOpenSCADParser
from openscad_parser.ast.builder import ASTBuilderVisitor
from openscad_parser.ast.source_map import SourceMap

from geometry.errors import ScadError
from geometry.formats.atomic import write_bytes_atomic
from geometry.openscad.limits import Budget, limit_text, run_deep
from geometry.openscad.literal_tables import (
    ConstantVector,
    Table,
    blank,
    find_tables,
    placeholder_prefix,
)

CACHE_ENV = "OPENSCAD_PARSER_CACHE_DIR"
_CACHE_FORMAT = "scad_parse/2"  # 2: number tables as ConstantVector (literal_tables)
PY_RECURSION_LIMIT = 100_000  # the PEG parser and the evaluator recurse deeply
_PICKLE_RECURSION_LIMIT = 5_000  # pickling recurses in C: keep the C stack safe

_parser: Any = None
_memory_cache: dict[str, tuple[Any, ...]] = {}


class _Builder(ASTBuilderVisitor):
    """The library's AST builder, fixed to keep every statement of a top-level ``{ }`` block
    (its ``visit_toplevel_statement`` keeps only the first)."""

    tables: dict[str, Table] = {}  # placeholder name -> number table (literal_tables)

    def visit_toplevel_statement(self, node: Any, children: Any) -> Any:
        return list(children)

    def visit_TOK_ID(self, node: Any, children: Any) -> Any:
        """An identifier, or the number table a placeholder name stands for."""
        table = self.tables.get(str(node.value))
        if table is None:
            return super().visit_TOK_ID(node, children)
        position = self._get_node_position(node)
        return ConstantVector(position=position, value=table.value, longest=table.longest)

    def _get_node_end_position(self, node: Any) -> int:
        """One past the last character of ``node``, remembered for every node on the way
        down its last-child chain (the library's ``position_end`` walks the chain on
        every call: quadratic in the nesting depth)."""
        ends: dict[int, int] = self.__dict__.setdefault("_ends", {})
        chain: list[Any] = []
        end = None
        while isinstance(node, NonTerminal) and len(node):
            end = ends.get(id(node))
            if end is not None:
                break
            chain.append(node)
            node = node[-1]
        if end is None:
            if node is None:
                end = 0
            elif isinstance(node, NonTerminal):
                end = node.position
            else:
                end = node.position + len(str(getattr(node, "value", "")))
        for n in chain:
            ends[id(n)] = end
        return end


@contextmanager
def recursion_limit(limit: int = PY_RECURSION_LIMIT) -> Iterator[None]:
    """Temporarily set Python's recursion limit (restored afterwards)."""
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(limit)
    try:
        yield
    finally:
        sys.setrecursionlimit(old)


def get_parser() -> Any:
    """The Arpeggio parser of the OpenSCAD grammar (built once, on first use: 0.15 s)."""
    global _parser
    if _parser is None:
        _parser = getOpenSCADParser(reduce_tree=False)
    return _parser


def _line_col(text: str, offset: int) -> tuple[int, int]:
    offset = max(0, min(offset, len(text)))
    before = text[:offset]
    line = before.count("\n") + 1
    return line, offset - before.rfind("\n")


def _describe_expected(exc: NoMatch) -> str:
    names: list[str] = []
    for rule in getattr(exc, "rules", []) or []:
        name = getattr(rule, "to_match", None) if type(rule).__name__ == "StrMatch" else None
        label = repr(name) if name else getattr(rule, "rule_name", "") or str(rule)
        if label.startswith("comment") or label in names:
            continue
        names.append(label)
    if not names:
        return ""
    shown = ", ".join(names[:8]) + (", ..." if len(names) > 8 else "")
    return f" (expected {shown})"


def _syntax_error(exc: NoMatch, text: str, filename: str) -> ScadError:
    offset = exc.position if isinstance(exc.position, int) else 0
    line, column = _line_col(text, offset)
    rest = text[offset:].split(None, 1)
    found = repr(rest[0][:20]) if rest else "end of file"
    message = f"syntax error at {found}{_describe_expected(exc)}"
    return ScadError(message, filename, line, column)


_NEST_TOKEN = re.compile(
    r"""//[^\n]*|/\*.*?(?:\*/|\Z)|"(?:[^"\\]|\\.)*"?"""  # comments, strings
    r"|[A-Za-z_$][A-Za-z0-9_$]*|[0-9.]+(?:[eE][-+]?[0-9]+)?|\S",
    re.S,
)
_OPEN = frozenset("([{")
_CLOSE = frozenset(")]}")


def check_nesting(text: str, filename: str, max_depth: int) -> None:
    """ScadError at the first token nested deeper than ``max_depth``.

    Depth counts open brackets ``( [ {`` and module instances chained without braces
    (``translate(v) rotate(a) cube(1)`` is 3 deep: each closing parenthesis followed
    by a name nests one level; ``union() { cube(1); }`` is 2). Comments and strings are
    skipped; unbalanced brackets are left to the parser to report.
    """
    stack: list[int] = []  # the chain count of each enclosing level
    base = 0  # open brackets plus the chains of the enclosing levels
    chain = 0  # instances chained at the current level
    prev = ""
    for m in _NEST_TOKEN.finditer(text):
        tok = m.group()
        if tok.startswith(("//", "/*", '"')):
            prev = "x"
            continue
        grew = False
        if tok in _OPEN:
            stack.append(chain)
            base += chain + 1
            chain = 0
            grew = True
        elif tok in _CLOSE:
            if stack:
                chain = stack.pop()
                base -= chain + 1
            if tok == "}":
                chain = 0
        elif tok in (";", ","):
            chain = 0
        elif prev == ")" and (tok[0].isalpha() or tok[0] in "_$"):
            chain += 1
            grew = True
        if grew and base + chain > max_depth:
            line, column = _line_col(text, m.start())
            what = f"nesting too deep: {base + chain:,} levels of brackets and module instances"
            raise ScadError(limit_text(what, "depth", max_depth), filename, line, column)
        prev = ")" if tok == ")" else "x"


def _parse_tree(parser: Any, text: str, filename: str, budget: Budget) -> Any:
    """Arpeggio's parse tree of ``text``, within the budget's time.

    The parser is not interruptible, so the deadline is checked in its failed-match hook
    (called throughout any parse).
    """
    original = parser._nm_raise
    calls = 0

    def nm_raise(*args: Any) -> Any:
        nonlocal calls
        calls += 1
        if calls & 1023 == 0 and budget.clock() > budget.deadline:
            line, column = _line_col(text, parser.position)
            raise budget.out_of_time("parsing", (filename, line, column))
        return original(*args)

    parser._nm_raise = nm_raise
    try:
        return parser.parse(text)
    finally:
        del parser._nm_raise


@contextmanager
def _gc_paused() -> Iterator[None]:
    """The cyclic garbage collector paused: parsing makes millions of objects and no
    cycles worth collecting early, and every collection walks the growing parse tree
    (same peak memory; the parse and the AST build 1.5-2x faster)."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def parse_source(
    text: str, filename: str = "<string>", budget: Budget | None = None
) -> tuple[Any, ...]:
    """Parse OpenSCAD source into a tuple of openscad-parser AST statements.

    Positions in the AST carry ``filename`` as their origin. Raises ScadError (with
    file, line and column) on a syntax error, on nesting deeper than the budget's
    ``depth`` limit and when the budget's time runs out. ``budget`` defaults to a new
    one with the limits of the environment.
    """
    budget = Budget() if budget is None else budget
    check_nesting(text, filename, budget.limits.depth)
    return _parse_checked(text, filename, budget)


def _parse_checked(text: str, filename: str, budget: Budget) -> tuple[Any, ...]:
    parser = get_parser()
    source_map = SourceMap()
    source_map.add_origin(filename, text)

    def check(offset: int) -> None:
        budget.check_time("parsing", (filename, *_line_col(text, offset)))

    # number tables go around the PEG parser (literal_tables): same lines and columns
    tables = find_tables(text, budget.limits.elements, check)
    parsed, names = blank(text, tables, placeholder_prefix(text)) if tables else (text, {})

    def work() -> Any:
        with _gc_paused():
            tree = _parse_tree(parser, parsed, filename, budget)
            builder = _Builder(parser, source_map=source_map, file=filename)
            builder.tables = names
            return builder.visit_parse_tree(tree)

    try:
        ast = run_deep(budget, work)
    except NoMatch as exc:
        raise _syntax_error(exc, text, filename) from None
    except RecursionError:
        raise ScadError("source nested too deeply to parse", filename, 1, 1) from None
    if ast is None:
        return ()
    return tuple(ast) if isinstance(ast, list) else (ast,)


def _cache_key(text: str, filename: str) -> str:
    version = importlib.metadata.version("openscad-parser")
    h = hashlib.sha256(f"{_CACHE_FORMAT}\0{version}\0{filename}\0".encode())
    h.update(text.encode("utf-8"))
    return h.hexdigest()


def _disk_cache_path(key: str) -> Path | None:
    folder = os.environ.get(CACHE_ENV)
    return Path(folder) / f"{key[:32]}.ast.pickle" if folder else None


def _load_disk(key: str) -> tuple[Any, ...] | None:
    path = _disk_cache_path(key)
    if path is None or not path.is_file():
        return None
    try:
        with path.open("rb") as f:
            stored_key, ast = pickle.load(f)
    except (OSError, pickle.UnpicklingError, EOFError, ValueError, AttributeError, TypeError):
        return None
    return ast if stored_key == key else None


def _save_disk(key: str, ast: tuple[Any, ...]) -> None:
    path = _disk_cache_path(key)
    if path is None:
        return
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        data = _pickle((key, ast))
        if data is None:
            return
        write_bytes_atomic(path, data)  # no temporary left by an interrupt or a kill
    except OSError:
        pass


def _pickle(obj: Any) -> bytes | None:
    """Pickle with a bounded recursion depth; None for an AST too deep to cache."""
    try:
        with recursion_limit(_PICKLE_RECURSION_LIMIT):
            return pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    except (RecursionError, pickle.PicklingError):
        return None


def read_source(path: Path) -> str:
    """The text of an OpenSCAD file (UTF-8, an optional byte-order mark dropped).

    ScadError naming the file if it cannot be read, and its line and column of the
    first byte that is not UTF-8.
    """
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise ScadError("file not found", str(path)) from None
    except OSError as exc:
        raise ScadError(f"cannot read file ({exc.strerror or exc})", str(path)) from None
    body = data[3:] if data.startswith(codecs.BOM_UTF8) else data
    try:
        return body.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _not_utf8(body, exc, str(path)) from None


def _not_utf8(data: bytes, exc: UnicodeDecodeError, filename: str) -> ScadError:
    """The error at the first byte of ``data`` that is not UTF-8 (column in characters)."""
    start = exc.start
    line_start = data.rfind(b"\n", 0, start) + 1
    line = data.count(b"\n", 0, start) + 1
    column = len(data[line_start:start].decode("utf-8")) + 1
    message = f"not UTF-8 text (byte 0x{data[start]:02x}: {exc.reason})"
    return ScadError(message, filename, line, column)


def parse_file(
    path: str | Path, text: str | None = None, budget: Budget | None = None
) -> tuple[Any, ...]:
    """Parse an OpenSCAD file (``text`` if already read), with the AST cached by content.

    ``budget`` as for ``parse_source``; the nesting is checked on a cache hit too.
    """
    path = Path(path)
    filename = str(path)
    if text is None:
        text = read_source(path)
    budget = Budget() if budget is None else budget
    check_nesting(text, filename, budget.limits.depth)
    key = _cache_key(text, filename)
    ast = _memory_cache.get(key)
    if ast is None:
        ast = _load_disk(key)
        if ast is None:
            ast = _parse_checked(text, filename, budget)
            _save_disk(key, ast)
        _memory_cache[key] = ast
    return ast
