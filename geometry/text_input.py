"""Reading a user's text input file with one-line errors naming it."""

from __future__ import annotations

import os
from pathlib import Path


def read_text_file(path: str | os.PathLike[str], what: str) -> str:
    """Return the UTF-8 text of ``path``; InputError "path: <what> not found" or
    "path: cannot read <what> (reason)" otherwise (``what`` e.g. "problem file")."""
    from geometry.errors import InputError

    p = Path(path)
    try:
        return p.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise InputError(f"{p}: {what} not found") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{p}: cannot read {what} ({exc})") from exc
