"""read_json_object: every failure is an InputError naming the file."""

from __future__ import annotations

from pathlib import Path

import pytest

from geometry.errors import InputError
from geometry.formats.jsonio import read_json_object


def test_reads_an_object(tmp_path: Path) -> None:
    p = tmp_path / "a.json"
    p.write_text('{"k": [1, 2]}')
    assert read_json_object(p) == {"k": [1, 2]}


@pytest.mark.parametrize(
    ("text", "message"),
    [(None, "plan not found"), ("{nope", "not readable JSON"), ("[1]", "not a JSON object")],
)
def test_errors_name_the_file(tmp_path: Path, text: str | None, message: str) -> None:
    p = tmp_path / "plan.json"
    if text is not None:
        p.write_text(text)
    with pytest.raises(InputError, match=message) as err:
        read_json_object(p, "plan")
    assert str(p) in str(err.value)


def test_json_text_is_strict_json() -> None:
    import json
    import math

    import numpy as np

    from geometry.formats.jsonio import json_text

    doc = {"a": math.nan, "b": [1.0, math.inf, (2, -math.inf)], "c": np.float64(3.5)}
    doc["d"] = np.array([1.0, np.nan])
    text = json_text(doc, indent=1)

    def refuse(name: str) -> None:
        raise AssertionError(name)

    assert json.loads(text, parse_constant=refuse) == {
        "a": None,
        "b": [1.0, None, [2, None]],
        "c": 3.5,
        "d": [1.0, None],
    }
    assert json_text({"x": object()}, default=lambda o: "obj") == '{"x": "obj"}'
