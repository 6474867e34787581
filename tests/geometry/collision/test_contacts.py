"""Contact reports: clustered regions, totals, the JSON form."""

from __future__ import annotations

import json

import numpy as np

from geometry.collision.contacts import ContactReport, ObstacleContact, contact_regions


def test_regions_cluster_points_by_single_linkage() -> None:
    left = np.array([[0.0, 0, 0], [4.0, 0, 0], [8.0, 0, 0]])  # a chain, 4 mm apart
    right = np.array([[30.0, 0, 0], [31.0, 1, 0]])
    regions = contact_regions(np.vstack([right, left]), link_mm=5.0)
    assert [r["count"] for r in regions] == [3, 2]  # largest first
    np.testing.assert_array_equal(regions[0]["min"], [0, 0, 0])
    np.testing.assert_array_equal(regions[0]["max"], [8, 0, 0])
    assert len(contact_regions(np.vstack([right, left]), link_mm=3.0)) == 4
    assert contact_regions(np.zeros((0, 3))) == ()
    assert contact_regions(np.ones(3))[0]["count"] == 1


def test_report_totals_and_json() -> None:
    pts = np.array([[1.0, 2.0, 3.0], [1.5, 2.0, 3.0]])
    touching = ObstacleContact(
        "gear", True, 0.0, 0.0, len(pts), pts, pts.min(0), pts.max(0), regions=contact_regions(pts)
    )
    far = ObstacleContact("case", False, 12.5, 0.0)
    report = ContactReport(np.array([0, 0, 0, 1.0, 0, 0, 0]), (touching, far))
    assert report.in_collision and report.colliding == ["gear"]
    assert report.clearance_mm == 0.0 and report.intersection_volume_mm3 == 0.0
    assert report.get("case") is far
    doc = json.loads(json.dumps(report.to_json(), allow_nan=False))
    assert doc["touching_only"] is True and doc["colliding"] == ["gear"]
    assert doc["obstacles"][0]["regions"] == [{"min": [1, 2, 3], "max": [1.5, 2, 3], "count": 2}]
    assert doc["obstacles"][1]["distance_mm"] == 12.5
