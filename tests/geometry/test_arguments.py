"""geometry.arguments: the benchmarks' --seeds parser and its limits."""

from __future__ import annotations

import pytest

from geometry.arguments import MAX_SEEDS, parse_seeds
from geometry.errors import InputError


def test_parse_seeds_ranges_lists_and_limits() -> None:
    assert parse_seeds("1-3") == [1, 2, 3] and parse_seeds("4,2,9") == [4, 2, 9]
    assert len(parse_seeds(f"1-{MAX_SEEDS}")) == MAX_SEEDS
    for bad, said in (
        ("1-1000000000", "over 10,000 seeds"),  # refused before a billion-long list
        ("3-x", "expected a-b or a,b,c"),
        ("", "gives no seeds"),
        ("5-2", "gives no seeds"),
        ("-1,2", "expected a-b"),
        ("2,-1", "expected a-b"),
    ):
        with pytest.raises(InputError, match=said):
            parse_seeds(bad, "--seeds")
