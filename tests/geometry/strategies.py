"""Hypothesis strategies for poses: positions (mm), unit quaternions, poses, motion
parameters and body radii."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from geometry import pose as P

coords = st.floats(-500.0, 500.0, allow_nan=False)
positions = st.tuples(coords, coords, coords).map(np.array)
unit_parts = st.floats(-1.0, 1.0, allow_nan=False)
quaternions = (
    st.tuples(unit_parts, unit_parts, unit_parts, unit_parts)
    .filter(lambda q: np.linalg.norm(q) > 0.1)
    .map(P.quat_normalize)
)
poses = st.builds(P.make_pose, positions, quaternions)
params = st.floats(0.0, 1.0, allow_nan=False)
radii = st.floats(0.1, 300.0, allow_nan=False)
