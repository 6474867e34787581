"""``plan.json``: a plan's facts and proofs as a typed record (format ``plan/1``).

The parts other stages read are frozen dataclasses (``Plan``, ``Interpolation``,
``Release`` with its ``Separation``, ``DenseSamples``, ``ReleaseCertificate`` and
``SecondSegment``, ``TrajectorySummary`` with ``Limits`` and ``Reached``, ``PathLength``);
the open-ended tables (timings, counts, options, the start-contact report, ...) are plain
JSON objects. Every record keeps the keys it does not type in ``extra``, so a document read
and written again loses nothing. ``from_json`` checks every typed value and raises
``geometry.errors.InputError`` naming the file and the dotted key; a missing key takes the
field's default. ``write_plan`` writes atomically, with non-finite numbers as ``null``
(``allow_nan=False``).
"""

from __future__ import annotations

import dataclasses
import math
import os
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar, get_args, get_origin, get_type_hints

from geometry.errors import InputError
from geometry.formats.jsonio import plain_json, read_json_object, write_json

PLAN_FORMAT = "plan/1"
INTERPOLATION_METHOD = "reference point linear, orientation slerp"

__all__ = [
    "PLAN_FORMAT",
    "DenseSamples",
    "Interpolation",
    "Limits",
    "PathLength",
    "Plan",
    "Reached",
    "Release",
    "ReleaseCertificate",
    "SecondSegment",
    "Separation",
    "TrajectorySummary",
    "read_plan",
    "scene_of",
    "write_plan",
]

R = TypeVar("R", bound="Record")
Pose = tuple[float, ...]


def _check(predicate: Callable[[Any], bool], description: str) -> dict[str, Any]:
    """Field metadata: values must satisfy ``predicate`` (``description`` names the rule)."""
    return {"check": (predicate, description)}


def _extra() -> Any:
    """The ``extra`` field of a record: every key of the object it does not type."""
    return field(default_factory=dict, compare=True)


class Record:
    """Base of the plan.json records: typed fields plus ``extra``, to and from JSON."""

    extra: dict[str, Any]

    def to_json(self) -> dict[str, Any]:
        """The record as a JSON object (typed fields in order, then ``extra``)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            if f.name != "extra":
                out[f.name] = plain_json(getattr(self, f.name))
        out.update(plain_json(self.extra))
        return out

    @classmethod
    def from_json(cls: type[R], data: Any, where: str) -> R:
        """The record of JSON object ``data``; ``where`` (``"<file>: key"``) names it in
        errors. InputError for a value of the wrong type or outside its field's rule."""
        if not isinstance(data, dict):
            raise InputError(f"{where} must be an object, got {data!r}")
        hints = get_type_hints(cls)
        values: dict[str, Any] = {}
        typed = set()
        for f in dataclasses.fields(cls):  # type: ignore[arg-type]
            if f.name == "extra":
                continue
            typed.add(f.name)
            if f.name in data:
                values[f.name] = _parse(hints[f.name], data[f.name], _key(where, f.name), f)
        values["extra"] = {k: v for k, v in data.items() if k not in typed}
        return cls(**values)


def _key(where: str, key: str) -> str:
    """``"<file>: a.b"`` for key ``b`` under ``"<file>: a"``; ``"<file>: b"`` under the
    top level ``"<file>: "``."""
    return f"{where}{key}" if where.endswith(": ") else f"{where}.{key}"


def _parse(tp: Any, value: Any, where: str, f: dataclasses.Field[Any] | None = None) -> Any:
    """``value`` as type ``tp`` (None allowed for optional types), or InputError."""
    origin, args = get_origin(tp), get_args(tp)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        (tp,) = [a for a in args if a is not type(None)]
        origin, args = get_origin(tp), get_args(tp)
    out = _convert(tp, origin, args, value, where)
    if f is not None and "check" in f.metadata:
        predicate, description = f.metadata["check"]
        if not predicate(out):
            raise InputError(f"{where} must be {description}, got {value!r}")
    return out


def _convert(tp: Any, origin: Any, args: tuple[Any, ...], value: Any, where: str) -> Any:
    """One value of a non-optional type (see ``_parse``)."""

    def refuse(what: str) -> InputError:
        return InputError(f"{where} must be {what}, got {value!r}")

    if isinstance(tp, type) and issubclass(tp, Record):
        return tp.from_json(value, where)
    if tp is Any:
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise refuse("true or false")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise refuse("an integer")
        return value
    if tp is float:
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not math.isfinite(value)
        ):
            raise refuse("a finite number")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise refuse("a string")
        return value
    if origin is tuple:
        if not isinstance(value, list):
            raise refuse("a list")
        return tuple(_parse(args[0], v, f"{where}[{i}]") for i, v in enumerate(value))
    if origin is list:
        if not isinstance(value, list):
            raise refuse("a list")
        return [_parse(args[0], v, f"{where}[{i}]") for i, v in enumerate(value)]
    if origin is dict:
        if not isinstance(value, dict):
            raise refuse("an object")
        return {k: _parse(args[1], v, _key(where, str(k))) for k, v in value.items()}
    raise TypeError(f"plan.json records cannot hold {tp!r}")  # a programming error


_POSITIVE_INT = _check(lambda v: v is None or v >= 1, "an integer >= 1")
_NONNEGATIVE = _check(lambda v: v is None or v >= 0.0, "a number >= 0")


# ---------------------------------------------------------------------------------------
# the records


@dataclass(frozen=True)
class Interpolation(Record):
    """The interpolation of every motion: the reference point (local mm) moves linearly,
    the orientation by slerp; ``radius_mm`` bounds the body around it."""

    reference_point: Pose | None = field(
        default=None, metadata=_check(lambda v: v is None or len(v) == 3, "3 numbers")
    )
    radius_mm: float | None = None
    method: str | None = INTERPOLATION_METHOD
    extra: dict[str, Any] = _extra()


@dataclass(frozen=True)
class DenseSamples(Record):
    """Exact distances at dense samples of the release's first part."""

    samples: int | None = None
    min_distance_mm: float | None = None
    extra: dict[str, Any] = _extra()


@dataclass(frozen=True)
class Separation(Record):
    """The first-order proof that the release leaves every contact at once."""

    ok: bool | None = None
    min_normal_speed: float | None = None
    first_part_mm: float | None = None
    lower_bound_mm: float | None = None
    within_mm: float | None = None
    pairs: int | None = None
    touching: int | None = None
    dense: DenseSamples | None = None
    extra: dict[str, Any] = _extra()


@dataclass(frozen=True)
class ReleaseCertificate(Record):
    """The standard certificate of the release after its first part (mm of travel)."""

    from_mm: float | None = None
    to_mm: float | None = None
    backend: str | None = None
    free: bool | None = None
    extra: dict[str, Any] = _extra()


@dataclass(frozen=True)
class SecondSegment(Record):
    """The release's second straight segment, after a stalled first one."""

    direction: str | None = None
    travel_mm: float | None = None
    extra: dict[str, Any] = _extra()


@dataclass(frozen=True)
class Release(Record):
    """The release out of the touching start (``geometry.collision.release``) and its proof."""

    start: Pose | None = None
    end: Pose | None = None
    waypoints: tuple[Pose, ...] = ()
    segments: int = field(default=1, metadata=_POSITIVE_INT)
    direction: str | None = None
    twist: dict[str, Any] | None = None
    distance_mm: float | None = None
    contact_travel_mm: float = field(default=0.0, metadata=_NONNEGATIVE)
    end_clearance_mm: float | None = None
    target_clearance_mm: float | None = None
    separation: Separation | None = None
    certificate: ReleaseCertificate | None = None
    second_segment: SecondSegment | None = None
    verification: str | None = None
    extra: dict[str, Any] = _extra()


@dataclass(frozen=True)
class Limits(Record):
    """The trajectory's limits on any body point within the body radius."""

    applies_to: str | None = None
    max_velocity_mm_s: float | None = None
    max_acceleration_mm_s2: float | None = None
    max_jerk_mm_s3: float | None = None
    extra: dict[str, Any] = _extra()


@dataclass(frozen=True)
class Reached(Record):
    """The largest speed, acceleration and jerk bounds the trajectory reaches."""

    velocity_mm_s: float | None = None
    acceleration_mm_s2: float | None = None
    jerk_mm_s3: float | None = None
    time_scale: float | None = None
    extra: dict[str, Any] = _extra()


@dataclass(frozen=True)
class TrajectorySummary(Record):
    """The smooth trajectory: duration, samples, limits, rests and blends."""

    profile: str | None = None
    duration_s: float | None = None
    rest_to_rest_duration_s: float | None = None
    samples: int | None = None
    recertified_sample_pairs: int | None = None
    release_segments: int | None = None
    #: the index of the sample ending the release (its pairs get the release's checks)
    release_samples: int | None = field(default=None, metadata=_POSITIVE_INT)
    limits: Limits | None = None
    reached: Reached | None = None
    rest_waypoints: tuple[int, ...] = ()
    blends: list[dict[str, Any]] = field(default_factory=list)
    blends_shrunk: list[int] = field(default_factory=list)
    blends_stopped: list[int] = field(default_factory=list)
    blend_certificates: int | None = None
    compute_s: float | None = None
    compute_cpu_s: float | None = None
    min_clearance_mm: float | None = None
    extra: dict[str, Any] = _extra()


@dataclass(frozen=True)
class PathLength(Record):
    """A path's length: reference-point translation (mm), rotation (degrees), metric (mm)."""

    translation_mm: float | None = None
    rotation_deg: float | None = None
    metric_mm: float | None = None
    waypoints: int | None = None
    extra: dict[str, Any] = _extra()


@dataclass(frozen=True)
class Plan(Record):
    """A plan.json document (see docs/architecture.md for every key)."""

    format: str = PLAN_FORMAT
    certified: bool = False
    solved: bool | None = None
    message: str | None = None
    timings: dict[str, Any] = field(default_factory=dict)
    interpolation: Interpolation | None = None
    start_contact: dict[str, Any] | None = None
    release_segment: bool = False
    release: Release | None = None
    scene: str | None = None
    moving: str | None = None
    seed: int | None = None
    options: dict[str, Any] = field(default_factory=dict)
    problem: dict[str, Any] = field(default_factory=dict)
    bounds: dict[str, Any] | None = None
    counts: dict[str, Any] = field(default_factory=dict)
    lengths: dict[str, PathLength] = field(default_factory=dict)
    min_clearance_mm: float | None = None
    start_pose: Pose | None = None
    plan_start_pose: Pose | None = None
    liftoff_pose: Pose | None = None
    goal_pose: Pose | None = None
    approach_pose: Pose | None = None
    trajectory: TrajectorySummary | None = None
    versions: dict[str, Any] = field(default_factory=dict)
    extra: dict[str, Any] = _extra()

    @property
    def reference_point(self) -> tuple[float, float, float] | None:
        """``interpolation.reference_point`` (local mm), None when the plan has none."""
        ref = None if self.interpolation is None else self.interpolation.reference_point
        if ref is None:
            return None
        x, y, z = ref
        return (x, y, z)

    def timing(self, key: str) -> float | None:
        """``timings[key]`` (seconds), None when absent or not a number."""
        v = self.timings.get(key)
        return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else None


def scene_of(plan_path: str | os.PathLike[str], plan: Plan) -> Path:
    """The scene source ``plan.scene`` names for the plan.json at ``plan_path``: absolute,
    else relative to the working folder, the plan folder, its parent or the repository
    (the first where it exists; else relative to the working folder). InputError when the
    plan names no scene."""
    plan_path = Path(plan_path)
    value = plan.scene
    if not value:
        raise InputError(f"{plan_path}: missing key 'scene' (path to scene.json)")
    p = Path(value)
    if p.is_absolute():
        return p
    repo = Path(__file__).resolve().parents[2]
    for base in (Path.cwd(), plan_path.parent, plan_path.parent.parent, repo):
        if (base / p).is_file():
            return base / p
    return Path.cwd() / p


def read_plan(path: str | os.PathLike[str]) -> Plan:
    """Read a plan.json; InputError naming the file (and the key) when it is missing, not
    a JSON object, or holds a value of the wrong type."""
    p = Path(path)
    return Plan.from_json(read_json_object(p, "plan file"), f"{p}: ")


def write_plan(path: str | os.PathLike[str], plan: Plan) -> None:
    """Write ``plan`` to ``path`` atomically (indented JSON, non-finite numbers as null)."""
    write_json(path, plan.to_json())
