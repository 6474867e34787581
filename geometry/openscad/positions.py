"""Where the parser's AST nodes stand in the source, for located errors and the CSG tree."""

from __future__ import annotations

from typing import Any

from geometry.errors import ScadError
from geometry.openscad import csg
from geometry.openscad.limits import Where


def source_ref(node: Any) -> csg.SourceRef | None:
    """Where an AST node stands, for the CSG node it makes (None if unknown)."""
    pos = getattr(node, "position", None)
    if pos is None:
        return None
    return csg.SourceRef(str(pos.origin), int(pos.line), int(pos.column))


def where(node: Any) -> Where:
    """Where an AST node stands: (file, line, column), Nones if unknown."""
    pos = getattr(node, "position", None)
    if pos is None:
        return (None, None, None)
    return (str(pos.origin), int(pos.line), int(pos.column))


def error_at(message: str, node: Any) -> ScadError:
    """A ScadError with ``message`` located at an AST node."""
    return ScadError(message, *where(node))


def shown_name(name: str, keep: int = 60) -> str:
    """A file name short enough for a one-line message."""
    return name if len(name) <= keep else f"{name[:keep]}... ({len(name):,} characters)"
