"""Colour parsing as OpenSCAD 2021.01's color() does it."""

from __future__ import annotations

import pytest

from geometry.openscad.colors import (
    NAMED_COLORS,
    color_from_name,
    color_from_vector,
    parse_hex_color,
    to_rgba,
)


def test_all_css_names_present() -> None:
    assert len(NAMED_COLORS) >= 147
    for name in (
        "aliceblue",
        "gray",
        "grey",
        "darkslategrey",
        "rebeccapurple",
        "yellowgreen",
        "steelblue",
        "lightgoldenrodyellow",
    ):
        assert name in NAMED_COLORS
    assert all(all(0 <= c <= 255 for c in rgb) for rgb in NAMED_COLORS.values())


def test_names_case_insensitive() -> None:
    assert color_from_name("Red") == (1.0, 0.0, 0.0, 1.0)
    assert color_from_name("STEELBLUE") == pytest.approx((70 / 255, 130 / 255, 180 / 255, 1.0))
    assert color_from_name("gray") == pytest.approx((128 / 255,) * 3 + (1.0,))
    assert color_from_name("transparent") == (0.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize(
    ("text", "rgba"),
    [
        ("#c4ba21", (196, 186, 33, 255)),
        ("#C4BA21", (196, 186, 33, 255)),
        ("#abc", (170, 187, 204, 255)),
        ("#1234", (17, 34, 51, 68)),
        ("#11223344", (17, 34, 51, 68)),
    ],
)
def test_hex_forms(text: str, rgba: tuple[int, int, int, int]) -> None:
    assert color_from_name(text) == pytest.approx(tuple(c / 255 for c in rgba))


@pytest.mark.parametrize("text", ["#gg0000", "#12345", "#", "c4ba21", "notacolour", ""])
def test_bad_colours(text: str) -> None:
    assert parse_hex_color(text.lower()) is None
    with pytest.raises(ValueError, match="unknown colour"):
        color_from_name(text)


def test_vectors_fill_missing_channels_with_one() -> None:
    assert color_from_vector([0.5, 0.5, 1.0, 0.45]) == (0.5, 0.5, 1.0, 0.45)
    assert color_from_vector([1, 0, 0]) == (1.0, 0.0, 0.0, 1.0)
    assert color_from_vector([1, 0]) == (1.0, 0.0, 1.0, 1.0)


def test_alpha_argument_replaces_alpha() -> None:
    assert to_rgba("green", 0.5) == pytest.approx((0.0, 128 / 255, 0.0, 0.5))
    assert to_rgba([1, 1, 0, 0.3], 0.25) == (1.0, 1.0, 0.0, 0.25)
    assert to_rgba("#11223344", 1.0)[3] == 1.0
    assert to_rgba([0.2, 0.4, 0.6]) == (0.2, 0.4, 0.6, 1.0)
