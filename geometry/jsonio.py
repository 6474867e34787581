"""Reading JSON input files with errors that name the file."""

from __future__ import annotations

import json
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
