"""openscad-parser behind a thin wrapper: source text → AST statements, or a ScadError.

The library's convenience functions print syntax errors and return None, and cache ASTs
in the home folder; this wrapper calls its parser directly, turns Arpeggio's ``NoMatch``
into ``ScadError(message, file, line, column)``, and caches parsed files in memory and,
only when ``OPENSCAD_PARSER_CACHE_DIR`` is set, on disk there (keyed by content hash).
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import os
import pickle
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from arpeggio import NoMatch
from openscad_parser import getOpenSCADParser
from openscad_parser.ast.builder import ASTBuilderVisitor
from openscad_parser.ast.source_map import SourceMap

from geometry.errors import ScadError

CACHE_ENV = "OPENSCAD_PARSER_CACHE_DIR"
_CACHE_FORMAT = "scad_parse/1"
PY_RECURSION_LIMIT = 100_000  # the PEG parser and the evaluator recurse deeply
_PICKLE_RECURSION_LIMIT = 5_000  # pickling recurses in C: keep the C stack safe

_parser: Any = None
_memory_cache: dict[str, tuple[Any, ...]] = {}


class _Builder(ASTBuilderVisitor):
    """The library's AST builder, fixed to keep every statement of a top-level ``{ }`` block
    (its ``visit_toplevel_statement`` keeps only the first)."""

    def visit_toplevel_statement(self, node: Any, children: Any) -> Any:
        return list(children)


@contextmanager
def recursion_limit(limit: int = PY_RECURSION_LIMIT) -> Iterator[None]:
    """Temporarily set Python's recursion limit (restored afterwards)."""
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(limit)
    try:
        yield
    finally:
        sys.setrecursionlimit(old)


def _get_parser() -> Any:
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


def parse_source(text: str, filename: str = "<string>") -> tuple[Any, ...]:
    """Parse OpenSCAD source into a tuple of openscad-parser AST statements.

    Positions in the AST carry ``filename`` as their origin. Raises ScadError (with
    file, line and column) on a syntax error.
    """
    parser = _get_parser()
    source_map = SourceMap()
    source_map.add_origin(filename, text)
    try:
        with recursion_limit(max(sys.getrecursionlimit(), PY_RECURSION_LIMIT)):
            tree = parser.parse(text)
            ast = _Builder(parser, source_map=source_map, file=filename).visit_parse_tree(tree)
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
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_bytes(data)
        os.replace(tmp, path)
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
    """The text of an OpenSCAD file; ScadError naming the file if it cannot be read."""
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScadError("file not found", str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScadError(f"cannot read file: {exc}", str(path)) from None


def parse_file(path: str | Path, text: str | None = None) -> tuple[Any, ...]:
    """Parse an OpenSCAD file (``text`` if already read), with the AST cached by content."""
    path = Path(path)
    filename = str(path)
    if text is None:
        text = read_source(path)
    key = _cache_key(text, filename)
    ast = _memory_cache.get(key)
    if ast is None:
        ast = _load_disk(key)
        if ast is None:
            ast = parse_source(text, filename)
            _save_disk(key, ast)
        _memory_cache[key] = ast
    return ast
