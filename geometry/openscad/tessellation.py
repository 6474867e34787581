"""Where OpenSCAD 2021.01's tessellation puts vertices, and what the kernels accept.

Its degree cosines and sines (exact at multiples of 90 degrees), its ``n``-gons (vertex 0
at angle 0), its 2^-16 Clipper grid for 2D geometry, and the coordinate range beyond
which manifold3d and Clipper2 crash or silently lose geometry (``limits.MAX_COORDINATE``).
"""

from __future__ import annotations

import math

import numpy as np

from geometry.errors import ScadError
from geometry.openscad import csg
from geometry.openscad.limits import COORDINATE_RANGE, MAX_COORDINATE, number_text

CLIPPER_SCALE = 65536.0  # OpenSCAD 2021.01 runs 2D geometry through Clipper on a 2^-16 grid


def cos_sin_degrees(angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of angles in degrees, exact at multiples of 90 (as OpenSCAD's)."""
    rad = np.radians(angles)
    c, s = np.cos(rad), np.sin(rad)
    quarter = np.isclose(np.mod(angles, 90.0), 0.0, atol=0.0, rtol=0.0)
    if quarter.any():
        k = (np.round(angles[quarter] / 90.0).astype(int)) % 4
        c[quarter] = np.array([1.0, 0.0, -1.0, 0.0])[k]
        s[quarter] = np.array([0.0, 1.0, 0.0, -1.0])[k]
    return c, s


def circle_points(r: float, n: int) -> np.ndarray:
    """OpenSCAD's ``n``-gon of circumradius ``r``: vertex i at angle 360·i/n."""
    c, s = cos_sin_degrees(360.0 * np.arange(n) / n)
    return np.column_stack([r * c, r * s])


def signed_area(poly: np.ndarray) -> float:
    """Signed area of a closed 2D outline (positive when counter-clockwise)."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def snap_2d(points: np.ndarray, truncate: bool = True) -> np.ndarray:
    """Points on OpenSCAD 2021.01's 2^-16 Clipper grid.

    OpenSCAD converts coordinates to Clipper integers by C++ truncation (toward zero);
    intersection points Clipper computes are rounded.
    """
    scaled = np.asarray(points, dtype=np.float64) * CLIPPER_SCALE
    return (np.trunc(scaled) if truncate else np.round(scaled)) / CLIPPER_SCALE


def check_coordinates(values: np.ndarray, node: csg.Node | None) -> np.ndarray:
    """``values`` (coordinates, sizes or a matrix), or a ScadError at ``node`` when one is
    not finite or lies beyond ±MAX_COORDINATE (what manifold3d and Clipper2 handle)."""
    if values.size and not np.abs(values).max() <= MAX_COORDINATE:  # nan fails too
        bad = float(values[~(np.abs(values) <= MAX_COORDINATE)].flat[0])
        if not math.isfinite(bad):
            what = f"a non-finite coordinate ({number_text(bad)})"
        else:
            what = (
                f"a coordinate of {number_text(bad)} mm, beyond the {COORDINATE_RANGE} "
                "the geometry kernels handle"
            )
        raise ScadError(what, *csg.where(node))
    return values
