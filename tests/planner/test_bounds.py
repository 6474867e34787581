"""Reference-point bounds: the given box ([bounds]) or the static bodies' box grown."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from planner.bounds import BoundsSpec, body_length, default_bounds


def test_body_length_is_the_longest_side_of_the_local_box() -> None:
    shaft = trimesh.creation.box(extents=(20.0, 30.0, 330.0))
    assert body_length(shaft.vertices) == pytest.approx(330.0)
    shaft.apply_translation([100.0, -5.0, 7.0])  # the position does not matter
    assert body_length(shaft.vertices) == pytest.approx(330.0)


def test_default_bounds_grow_the_box_but_stay_above_the_bench() -> None:
    lo, hi = default_bounds([0.0, 0.0, 10.0], [100.0, 50.0, 80.0], 30.0, bench_z=0.0)
    np.testing.assert_array_equal(lo, [-30.0, -30.0, 0.0])  # z clamped at the bench top
    np.testing.assert_array_equal(hi, [130.0, 80.0, 110.0])
    lo, _ = default_bounds([0.0, 0.0, 10.0], [1.0, 1.0, 11.0], 5.0, bench_z=-100.0)
    assert lo[2] == 5.0  # a bench far below does not move the bound
    lo, _ = default_bounds([0.0, 0.0, 10.0], [1.0, 1.0, 11.0], 5.0, bench_z=None)
    assert lo[2] == 5.0


def test_bounds_spec_rules() -> None:
    b = BoundsSpec(lo=[-1, -2, -3], hi=[1, 2, 3])
    assert b.given and isinstance(b.lo, np.ndarray) and b.lo.dtype == np.float64
    assert not BoundsSpec().given and BoundsSpec(around=["case"]).around == ("case",)
    with pytest.raises(ValueError, match=r"missing bounds\.hi"):
        BoundsSpec(lo=[0, 0, 0])
    with pytest.raises(ValueError, match=r"missing bounds\.lo"):
        BoundsSpec(hi=[0, 0, 0])
    with pytest.raises(ValueError, match="must exceed bounds.lo on every axis"):
        BoundsSpec(lo=[0, 0, 0], hi=[1, 0, 1])
    with pytest.raises(ValueError, match=r"margin \(margin_mm\) must be a number > 0"):
        BoundsSpec(margin=0.0)
    with pytest.raises(ValueError, match=r"lo \(lo\) must be a list of 3 numbers"):
        BoundsSpec(lo=[0, 0, 2e6], hi=[1, 1, 3e6])
