"""Reading a user's text input file, and parsing TOML, with one-line errors naming it."""

from __future__ import annotations

import os
import tomllib
from pathlib import Path
from typing import Any

#: about how deep arrays and inline tables may nest before tomllib (recursive) runs out
#: of Python's recursion limit (measured: 400 nested arrays or 300 inline tables pass at
#: the default limit of 1,000 frames); deeper files are refused by ``parse_toml``
TOML_DEPTH_NOTE = "about 300 levels"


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


def parse_toml(text: str, src: str) -> dict[str, Any]:
    """The TOML document ``text`` (from the file ``src``, named in errors); InputError
    "src: not valid TOML: ..." for a syntax error and for arrays or inline tables nested
    deeper than the reader can follow (``TOML_DEPTH_NOTE``: tomllib is recursive, and a
    file nested 1,000 deep raised RecursionError, a traceback)."""
    from geometry.errors import InputError

    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"{src}: not valid TOML: {e}") from None
    except RecursionError:
        raise InputError(
            f"{src}: TOML nested too deeply: arrays or inline tables deeper than the "
            f"reader follows ({TOML_DEPTH_NOTE} at most)"
        ) from None
