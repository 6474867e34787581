"""The one rule for quaternions read from a file, applied by every pose reader.

A pose row's quaternion (w, x, y, z) is accepted when its norm is within ``QUAT_TOL`` of
1: within ``EXACT_TOL`` it is used as written (our writers print ``repr`` floats, so a
file read back gives the very poses that were written and certified); otherwise it is
normalised and a ``PoseWarning`` says how many were and where the first is. A norm
farther from 1 is refused with an ``InputError`` naming the file and the row. Writers
refuse quaternions the readers would refuse.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from geometry.errors import InputError

#: largest accepted | |q| - 1 |; beyond it a pose is refused
QUAT_TOL = 1e-6
#: quaternions this close to unit norm are used exactly as written
EXACT_TOL = 1e-12

__all__ = ["EXACT_TOL", "QUAT_TOL", "PoseWarning", "unit_quaternions"]


class PoseWarning(UserWarning):
    """A file's quaternions were accepted after normalisation (norms within QUAT_TOL)."""


def unit_quaternions(
    q: NDArray[np.float64], name: str, where: Callable[[int], str]
) -> NDArray[np.float64]:
    """``q`` (N, 4) under the rule above: a copy with the normalised rows replaced.

    ``name`` is the file, ``where(i)`` locates row i in it (``"row 7, columns qw..qz"``);
    InputError for the first row whose norm is off by more than QUAT_TOL.
    """
    q = np.array(q, dtype=np.float64).reshape(-1, 4)
    norms = np.sqrt(np.einsum("ij,ij->i", q, q))
    off = np.abs(norms - 1.0)
    bad = np.flatnonzero(~(off <= QUAT_TOL))
    if len(bad):
        i = int(bad[0])
        raise InputError(
            f"{name}: {where(i)}: quaternion norm {norms[i]:.9g} is not 1 (tolerance {QUAT_TOL:g})"
        )
    fixed = np.flatnonzero(off > EXACT_TOL)
    if len(fixed):
        q[fixed] /= norms[fixed, None]
        warnings.warn(
            f"{name}: {len(fixed)} quaternion(s) normalised (first at {where(int(fixed[0]))}; "
            f"norms within {QUAT_TOL:g} of 1)",
            PoseWarning,
            stacklevel=3,
        )
    return q
