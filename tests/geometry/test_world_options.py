"""The [world] table: reading, errors naming the key and value, the plan.json round trip."""

from __future__ import annotations

import pytest

from geometry.errors import InputError
from geometry.world_options import WorldOptions, read_world_options


def test_defaults_and_values() -> None:
    assert read_world_options("p.toml", {}) == WorldOptions()
    o = read_world_options(
        "p.toml",
        {"workbench_z_mm": -3, "open_meshes": "error", "reference_point": [1, 2, 3]},
    )
    assert o == WorldOptions(True, -3.0, "error", (1.0, 2.0, 3.0))
    assert o.reference_point_local() == (1.0, 2.0, 3.0)
    off = read_world_options("p.toml", {"workbench": False, "reference_point": "origin"})
    assert not off.workbench and off.workbench_z is None
    assert off.reference_point_local() == (0.0, 0.0, 0.0)
    assert WorldOptions().reference_point_local() is None


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"bench": True}, "unknown key 'world.bench'"),
        ({"workbench": "no"}, "world.workbench must be true or false, got 'no'"),
        ({"workbench_z_mm": "low"}, "world.workbench_z_mm must be a number >= -1e"),
        ({"workbench_z_mm": 1e300}, r"world.workbench_z_mm must be .* got 1e\+300"),
        ({"workbench_z_mm": True}, "world.workbench_z_mm must be a number .* got true"),
        ({"workbench": 1}, "world.workbench must be true or false, got 1"),
        ({"reference_point": [1, 2, True]}, "world.reference_point must be"),
        ({"workbench": False, "workbench_z_mm": 1.0}, "world.workbench_z_mm = 1.0 needs"),
        ({"open_meshes": "ignore"}, "world.open_meshes must be one of"),
        ({"reference_point": "centre"}, "world.reference_point must be"),
        ({"reference_point": [1, 2]}, "world.reference_point must be"),
    ],
)
def test_bad_values_name_the_key(table: dict, message: str) -> None:
    with pytest.raises(InputError, match=f"p.toml: {message}"):
        read_world_options("p.toml", table)


def test_plan_json_round_trip() -> None:
    """to_json / from_json keep every option (extra keys of the record are ignored)."""
    for o in (
        WorldOptions(),
        WorldOptions(False, None, "surface", "origin"),
        WorldOptions(True, 12.5, "error", (0.5, -1.0, 2.0)),
    ):
        record = {**o.to_json(), "open_surfaces": ["env"], "workbench_top_mm": None}
        assert WorldOptions.from_json(record, "plan.json: world") == o
    with pytest.raises(InputError, match="plan.json: world must be an object"):
        WorldOptions.from_json([1], "plan.json: world")
