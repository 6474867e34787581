"""OpenSCAD 2021.01's resolution rules: how many fragments a circle gets and how many
slices an extrusion gets, from its size and the special variables ``$fn``, ``$fa``, ``$fs``.

Used by the builtin modules (circle, sphere, cylinder: resolved at the statement) and by
the mesh builder (linear_extrude, rotate_extrude: they need the 2D shape first).
"""

from __future__ import annotations

import math

import numpy as np

from geometry.openscad import csg

GRID_FINE = 0.00000095367431640625  # OpenSCAD's GRID_FINE: radii below it count as zero
F_MINIMUM = 0.01  # OpenSCAD raises a smaller $fa or $fs to this (with a warning)


def fragments_from_r(r: float, fn: float, fs: float, fa: float) -> int:
    """The fragments of a circle of radius ``r`` (mm) under ``$fn``, ``$fs`` (mm) and
    ``$fa`` (degrees): OpenSCAD 2021.01's ``Calc::get_fragments_from_r``.

    3 for a radius below ``GRID_FINE`` and for an infinite or NaN ``$fn``; a positive
    ``$fn`` truncated, but at least 3; else ``ceil(max(min(360 / $fa, 2 pi r / $fs), 5))``
    with C's ``fmin``/``fmax``, which skip a NaN operand (a NaN ``$fa`` leaves the ``$fs``
    rule, an infinite one gives 5). ``fs`` and ``fa`` as OpenSCAD passes them, raised to
    at least ``F_MINIMUM`` (a NaN passes that); ``r`` finite.
    """
    if r < GRID_FINE or math.isinf(fn) or math.isnan(fn):
        return 3
    if fn > 0.0:
        return int(fn) if fn >= 3 else 3
    return int(math.ceil(_fmax(_fmin(360.0 / fa, r * 2 * math.pi / fs), 5.0)))


def _fmin(a: float, b: float) -> float:
    """C's ``fmin``: the smaller of two numbers, the other one if either is NaN."""
    if math.isnan(a):
        return b
    return a if math.isnan(b) or a <= b else b


def _fmax(a: float, b: float) -> float:
    """C's ``fmax``: the larger of two numbers, the other one if either is NaN."""
    if math.isnan(a):
        return b
    return a if math.isnan(b) or a >= b else b


def _min_twist_slices(twist: float) -> int:
    return max(int(math.ceil(abs(twist) / 120.0)), 1)


def helix_slices(r: float, height: float, twist: float, fn: float, fs: float, fa: float) -> int:
    """Default slices of a twisted, unscaled extrusion (OpenSCAD ``get_helix_slices``).

    The helix a vertex at radius ``r`` traces has length ``T * sqrt(r^2 + c^2)`` with
    ``T`` the twist in radians and ``c = height / T``; one slice per ``$fs`` of it, but
    no more than one per ``$fa`` of twist, and at least one per 120 degrees.
    """
    twist = abs(twist)
    min_slices = _min_twist_slices(twist)
    if r < GRID_FINE or math.isinf(fn) or math.isnan(fn):
        return min_slices
    if fn > 0.0:
        return max(int(math.ceil(twist / 360.0 * fn)), min_slices)
    t = math.radians(twist)
    c = height / t
    length = t * math.sqrt(r * r + c * c)
    if not math.isfinite(length):  # a tiny twist: c * c overflows; t * c is the height
        length = math.hypot(t * r, height)
    fs_slices = int(math.ceil(length / fs))
    fa_slices = int(math.ceil(twist / fa))
    return max(min(fa_slices, fs_slices), min_slices)


def _conical_spiral_length(r0: float, r1: float, height: float, t: float) -> float:
    """Arc length of r(θ) = r0 + (r1 - r0)·θ/t, z = height·θ/t over θ ∈ [0, t]."""
    a = (r1 - r0) / t
    b2 = (height / t) ** 2
    if abs(a) < 1e-15:
        return t * math.sqrt(r0 * r0 + b2)
    k2 = (a * a + b2) / (a * a)  # integrand |a| * sqrt(u^2 + k2) with u = r / a

    def antiderivative(u: float) -> float:
        s = math.sqrt(u * u + k2)
        return 0.5 * (u * s + k2 * math.log(u + s))

    u0, u1 = sorted((r0 / a, r1 / a))
    return abs(a) * (antiderivative(u1) - antiderivative(u0))


def conical_helix_slices(
    r: float, height: float, twist: float, scale: float, fn: float, fs: float, fa: float
) -> int:
    """Default slices of a twisted extrusion with a uniform top scale.

    Measured against OpenSCAD 2021.01: the length of the conical spiral a vertex traces,
    between radius ``r`` and ``r * s`` where ``s = min(scale, 1/scale)`` (2021.01 treats a
    growing extrusion like the equally shrinking one), one slice per ``$fs``, capped by
    ``$fa`` as for a helix.
    """
    twist = abs(twist)
    min_slices = _min_twist_slices(twist)
    if r < GRID_FINE or math.isinf(fn) or math.isnan(fn):
        return min_slices
    if fn > 0.0:
        return max(int(math.ceil(twist * fn / 360.0)), min_slices)
    s = scale if scale <= 1.0 else 1.0 / scale
    try:
        length = _conical_spiral_length(r, r * s, height, math.radians(twist))
    except (OverflowError, ValueError, ZeroDivisionError):
        length = math.inf
    if not math.isfinite(length):  # a tiny twist: the spiral is the straight slant
        length = math.hypot(height, r - r * s)
    fs_slices = int(math.ceil(length / fs))
    fa_slices = int(math.ceil(twist / fa))
    return max(min(fa_slices, fs_slices), min_slices)


def diagonal_slices(delta: float, height: float, fn: float, fs: float) -> int:
    """Default slices of an untwisted extrusion with a non-uniform top scale.

    ``delta`` is the largest distance a vertex moves between bottom and top (in XY);
    one slice per ``$fs`` of the diagonal ``sqrt(delta^2 + height^2)`` (``$fn`` if set).
    """
    if delta < GRID_FINE or math.isinf(fn) or math.isnan(fn):
        return 1
    if fn > 0.0:
        return max(int(fn), 1)
    return max(int(math.ceil(math.sqrt(delta * delta + height * height) / fs)), 1)


def extrude_slices(node: csg.LinearExtrude, points: np.ndarray) -> int:
    """OpenSCAD 2021.01's slice count for ``node`` extruding a shape with vertices ``points``."""
    if node.slices is not None:
        return max(int(node.slices), 1)
    sx, sy = node.scale
    r = float(np.sqrt((points**2).sum(axis=1).max())) if len(points) else 0.0
    if node.twist != 0.0:
        if sx == 1.0 and sy == 1.0:
            return helix_slices(r, node.height, node.twist, node.fn, node.fs, node.fa)
        if sx != sy:
            return helix_slices(r, node.height, node.twist, node.fn, node.fs, node.fa)
        return conical_helix_slices(r, node.height, node.twist, sx, node.fn, node.fs, node.fa)
    if sx != sy:
        moved = points - points * np.array([sx, sy])
        delta = float(np.sqrt((moved**2).sum(axis=1).max())) if len(points) else 0.0
        return diagonal_slices(delta, node.height, node.fn, node.fs)
    return 1
