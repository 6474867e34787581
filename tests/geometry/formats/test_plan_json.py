"""plan.json as a typed record: exact round trips, unknown keys kept, located errors."""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from geometry.errors import InputError
from geometry.formats import plan_json as pj

numbers = st.floats(-1e9, 1e9, allow_nan=False, allow_infinity=False)
maybe_number = st.none() | numbers
maybe_int = st.none() | st.integers(0, 10**6)
text = st.text(max_size=12)
poses = st.tuples(*[numbers] * 7)
json_leaves = st.none() | st.booleans() | st.integers(-(10**6), 10**6) | numbers | text
json_values = st.recursive(
    json_leaves,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(text, inner, max_size=3),
    max_leaves=8,
)
objects = st.dictionaries(text, json_values, max_size=4)


def _extra(*typed: str) -> st.SearchStrategy[dict]:
    """Unknown keys of a record (never one of its typed keys)."""
    return st.dictionaries(text.filter(lambda k: k not in typed), json_values, max_size=2)


separations = st.builds(
    pj.Separation,
    ok=st.none() | st.booleans(),
    min_normal_speed=maybe_number,
    pairs=maybe_int,
    dense=st.none() | st.builds(pj.DenseSamples, samples=maybe_int, min_distance_mm=maybe_number),
    extra=_extra(
        "ok",
        "min_normal_speed",
        "first_part_mm",
        "lower_bound_mm",
        "within_mm",
        "pairs",
        "touching",
        "dense",
    ),
)
releases = st.builds(
    pj.Release,
    start=st.none() | poses,
    waypoints=st.lists(poses, max_size=3).map(tuple),
    segments=st.integers(1, 5),
    direction=st.none() | text,
    contact_travel_mm=st.floats(0.0, 1.0),
    separation=st.none() | separations,
    certificate=st.none()
    | st.builds(pj.ReleaseCertificate, from_mm=maybe_number, backend=st.none() | text),
    second_segment=st.none() | st.builds(pj.SecondSegment, direction=text, travel_mm=numbers),
    twist=st.none() | objects,
)
summaries = st.builds(
    pj.TrajectorySummary,
    duration_s=maybe_number,
    release_samples=st.none() | st.integers(1, 100),
    limits=st.none() | st.builds(pj.Limits, max_jerk_mm_s3=maybe_number),
    reached=st.none() | st.builds(pj.Reached, time_scale=maybe_number),
    rest_waypoints=st.lists(st.integers(0, 50), max_size=4).map(tuple),
    blends=st.lists(objects, max_size=2),
)
plans = st.builds(
    pj.Plan,
    certified=st.booleans(),
    message=st.none() | text,
    timings=st.dictionaries(text, numbers, max_size=3),
    interpolation=st.none()
    | st.builds(pj.Interpolation, reference_point=st.tuples(numbers, numbers, numbers)),
    start_contact=st.none() | objects,
    release_segment=st.booleans(),
    release=st.none() | releases,
    moving=st.none() | text,
    seed=maybe_int,
    counts=objects,
    lengths=st.dictionaries(text, st.builds(pj.PathLength, metric_mm=maybe_number), max_size=2),
    goal_pose=st.none() | poses,
    trajectory=st.none() | summaries,
    extra=_extra(*pj.Plan.__dataclass_fields__),
)


@given(plans)
def test_any_plan_round_trips_exactly(plan: pj.Plan) -> None:
    doc = plan.to_json()
    assert pj.Plan.from_json(json.loads(json.dumps(doc)), "plan.json: ") == plan
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "plan.json"
        pj.write_plan(p, plan)
        assert pj.read_plan(p) == plan
        assert json.loads(p.read_text()) == doc


def test_unknown_keys_survive_and_missing_keys_take_defaults() -> None:
    doc = {
        "certified": True,
        "later_key": {"a": [1, 2]},
        "release": {"contact_travel_mm": 0, "proof_v2": "x"},
        "interpolation": {"reference_point": [1, 2, 3], "rule": "linear+slerp"},
    }
    plan = pj.Plan.from_json(doc, "f: ")
    assert plan.certified and plan.extra == {"later_key": {"a": [1, 2]}}
    assert plan.release is not None and plan.release.contact_travel_mm == 0.0
    assert plan.release.segments == 1 and plan.release.extra == {"proof_v2": "x"}
    assert plan.reference_point == (1.0, 2.0, 3.0)
    assert plan.interpolation is not None and plan.interpolation.extra["rule"] == "linear+slerp"
    assert plan.trajectory is None and plan.moving is None and not plan.release_segment
    again = plan.to_json()
    assert again["later_key"] == doc["later_key"] and again["release"]["proof_v2"] == "x"


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        ({"release_segment": "yes"}, "f: release_segment must be true or false, got 'yes'"),
        ({"release": {"contact_travel_mm": "none"}}, "f: release.contact_travel_mm must be"),
        ({"release": {"contact_travel_mm": -1}}, "release.contact_travel_mm must be a number >= 0"),
        ({"release": {"segments": 0}}, "f: release.segments must be an integer >= 1"),
        ({"release": {"segments": 1.5}}, "f: release.segments must be an integer"),
        ({"trajectory": {"release_samples": 0}}, "trajectory.release_samples must be an integer"),
        ({"interpolation": {"reference_point": [1, 2]}}, "interpolation.reference_point must be"),
        ({"interpolation": {"reference_point": [1, "a", 2]}}, r"reference_point\[1\] must be"),
        ({"moving": 3}, "f: moving must be a string"),
        ({"lengths": {"raw": {"waypoints": "many"}}}, "f: lengths.raw.waypoints must be"),
        ({"release": []}, "f: release must be an object"),
    ],
)
def test_bad_values_name_the_dotted_key(doc: dict, message: str) -> None:
    with pytest.raises(InputError, match=message):
        pj.Plan.from_json(doc, "f: ")


def test_read_errors_name_the_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="plan file not found"):
        pj.read_plan(tmp_path / "plan.json")
    (tmp_path / "plan.json").write_text("[1]")
    with pytest.raises(InputError, match=r"plan.json: top level is not a JSON object"):
        pj.read_plan(tmp_path / "plan.json")
    (tmp_path / "plan.json").write_text('{"seed": true}')
    with pytest.raises(InputError, match=r"plan.json: seed must be an integer"):
        pj.read_plan(tmp_path / "plan.json")


def test_non_finite_numbers_are_written_as_null(tmp_path: Path) -> None:
    plan = pj.Plan(min_clearance_mm=math.inf, timings={"total_s": math.nan})
    pj.write_plan(tmp_path / "plan.json", plan)
    text = (tmp_path / "plan.json").read_text()
    assert "Infinity" not in text and "NaN" not in text
    back = pj.read_plan(tmp_path / "plan.json")
    assert back.min_clearance_mm is None and back.timings == {"total_s": None}
