"""JSON files: objects read with errors that name the file, documents written atomically
as strict JSON (non-finite numbers as null, never ``NaN``/``Infinity``)."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from geometry.errors import InputError
from geometry.formats.atomic import write_text_atomic


def read_json_object(path: str | Path, what: str = "file") -> dict[str, Any]:
    """Return the JSON object in ``path``.

    Raises InputError naming the file when it is missing (``"<path>: <what> not found"``),
    unreadable, not JSON (nesting deeper than Python's recursion limit included), or not
    an object at the top level.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError as exc:
        raise InputError(f"{path}: {what} not found") from exc
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: not readable JSON ({exc})") from exc
    except RecursionError:
        raise InputError(f"{path}: not readable JSON (nested too deeply)") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: top level is not a JSON object")
    return data


def plain_json(value: Any) -> Any:
    """``value`` as plain JSON data: records (anything with ``to_json``) as objects, tuples
    and arrays as lists, numpy scalars as Python numbers, non-finite floats as None."""
    if hasattr(value, "to_json"):
        return value.to_json()
    if isinstance(value, dict):
        return {str(k): plain_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return plain_json(value.tolist())
    if isinstance(value, np.generic):
        return plain_json(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(path: str | os.PathLike[str], document: Any, indent: int = 2) -> None:
    """Write ``document`` (``plain_json`` of it) to ``path`` atomically, indented, strict
    JSON (``allow_nan=False``) with a final newline."""
    text = json.dumps(plain_json(document), indent=indent, allow_nan=False) + "\n"
    write_text_atomic(path, text)


def json_text(doc: Any, default: Callable[[Any], Any] | None = None, **kwargs: Any) -> str:
    """``doc`` as strict JSON text: ``plain_json`` of it dumped with ``allow_nan=False``, so
    non-finite floats are ``null``, never ``NaN``/``Infinity``; ``default`` and ``kwargs``
    as for ``json.dumps``."""
    return json.dumps(plain_json(doc), allow_nan=False, default=default, **kwargs)
