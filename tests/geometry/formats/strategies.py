"""Hypothesis strategies for the file-format round trips: poses, times, velocities."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)
unit_parts = st.floats(-1.0, 1.0, allow_nan=False)


def _unit(q: np.ndarray) -> np.ndarray:
    return q / np.linalg.norm(q, axis=1, keepdims=True)


@st.composite
def pose_arrays(draw: st.DrawFn, min_rows: int = 0, max_rows: int = 12) -> np.ndarray:
    """(N, 7) poses: any finite positions (mm), unit quaternions (normalised once, as every
    writer of ours gets them)."""
    n = draw(st.integers(min_rows, max_rows))
    xyz = draw(hnp.arrays(np.float64, (n, 3), elements=finite))
    q = draw(hnp.arrays(np.float64, (n, 4), elements=unit_parts))
    q[np.linalg.norm(q, axis=1) < 0.1] = (1.0, 0.0, 0.0, 0.0)
    return np.hstack([xyz, _unit(q)])


@st.composite
def trajectories(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Increasing times (M,), poses (M, 7) and velocities (M, 6), M >= 2."""
    poses = draw(pose_arrays(min_rows=2))
    steps = draw(
        hnp.arrays(np.float64, len(poses), elements=st.floats(1e-6, 10.0, allow_nan=False))
    )
    t = draw(st.floats(-100.0, 100.0)) + np.cumsum(steps)  # steps >> the rounding of t
    velocity = draw(hnp.arrays(np.float64, (len(poses), 6), elements=finite))
    return t, poses, velocity
