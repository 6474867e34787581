"""Key poses: about six labelled configurations in time order."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from render.inputs import load_outputs
from render.keyposes import case_body, key_poses


def test_key_poses_synthetic(plan_copy: Path) -> None:
    o = load_outputs(plan_copy)
    kps = key_poses(o)
    labels = [k.label for k in kps]
    assert labels[0] == "start" and labels[-1] == "at rest"
    assert "release" in labels and "clear of the case" in labels
    assert 5 <= len(kps) <= 6
    ts = [k.t for k in kps]
    assert all(a < b for a, b in zip(ts, ts[1:], strict=False))
    np.testing.assert_allclose(kps[0].pose, o.trajectory[0], atol=1e-9)
    np.testing.assert_allclose(kps[-1].pose, o.trajectory[-1], atol=1e-9)
    assert case_body(o).name == "case"
