"""The one quaternion rule of every pose reader (path.csv, trajectory.csv, tree.npz)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from geometry.errors import InputError
from geometry.formats.poses import EXACT_TOL, QUAT_TOL, PoseWarning, unit_quaternions


def _where(i: int) -> str:
    return f"row {i + 2}"


def test_unit_quaternions_are_used_as_written() -> None:
    q = np.array([[1.0, 0.0, 0.0, 0.0], [0.5, 0.5, 0.5, 0.5], [0.6, 0.0, 0.8, 0.0]])
    q[1] *= 1.0 + 0.5 * EXACT_TOL
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.array_equal(unit_quaternions(q, "f", _where), q)


def test_nearly_unit_quaternions_are_normalised_with_one_warning() -> None:
    q = np.array([[1.0 + 0.5 * QUAT_TOL, 0, 0, 0], [1.0, 0, 0, 0], [0, 0, 0, 1 - 0.9 * QUAT_TOL]])
    with pytest.warns(PoseWarning, match=r"f: 2 quaternion\(s\) normalised \(first at row 2"):
        out = unit_quaternions(q, "f", _where)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0, rtol=0, atol=1e-15)
    assert np.array_equal(out[1], q[1])


@pytest.mark.parametrize("scale", [1.0 + 2.0 * QUAT_TOL, 1.0 - 2.0 * QUAT_TOL, 0.0, 1.001])
def test_farther_from_unit_is_refused_naming_the_row(scale: float) -> None:
    q = np.array([[1.0, 0, 0, 0], [scale, 0, 0, 0]])
    with pytest.raises(InputError, match=r"^f: row 3: quaternion norm .* is not 1"):
        unit_quaternions(q, "f", _where)
