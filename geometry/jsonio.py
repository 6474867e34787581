"""JSON files: reading them with errors that name the file, and writing strict JSON.

Every JSON document we write goes through ``json_text``: standard JSON only
(``allow_nan=False``), with numpy values converted and non-finite floats written as
``null`` (readers treat them as missing). Where a non-finite number would be a bug
(scene.json), the writer uses ``json.dumps(allow_nan=False)`` directly so it fails loudly.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from geometry.errors import InputError


def read_json_object(path: str | Path, what: str = "file") -> dict[str, Any]:
    """Return the JSON object in ``path``.

    Raises InputError naming the file when it is missing (``"<path>: <what> not found"``),
    unreadable, not JSON, or not an object at the top level.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError as exc:
        raise InputError(f"{path}: {what} not found") from exc
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: not readable JSON ({exc})") from exc
    if not isinstance(data, dict):
        raise InputError(f"{path}: top level is not a JSON object")
    return data


def finite_or_none(doc: Any) -> Any:
    """``doc`` with numpy scalars and arrays made Python values and every non-finite float
    replaced by None (dicts, lists and tuples walked; tuples become lists)."""
    if isinstance(doc, dict):
        return {k: finite_or_none(v) for k, v in doc.items()}
    if isinstance(doc, list | tuple):
        return [finite_or_none(v) for v in doc]
    if isinstance(doc, float):
        return doc if math.isfinite(doc) else None
    if hasattr(doc, "tolist") and type(doc).__module__ == "numpy":  # arrays and scalars
        return finite_or_none(doc.tolist())
    return doc


def json_text(doc: Any, default: Callable[[Any], Any] | None = None, **kwargs: Any) -> str:
    """``doc`` as strict JSON text (see the module docstring); ``default`` and ``kwargs`` as
    for ``json.dumps``."""
    return json.dumps(finite_or_none(doc), allow_nan=False, default=default, **kwargs)
