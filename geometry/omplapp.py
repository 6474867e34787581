"""OMPL.app rigid-body problems: the ``.cfg`` problem file and the ``.path`` solution file.

A ``.cfg`` is an INI file (boost program_options syntax: ``key = value``, ``#`` comments,
``[section]`` headers). ``[problem]`` names the robot and world meshes (paths relative
to the cfg), the start and goal as position + axis-angle (``theta`` in radians about
``axis``, normalised) and the state bounds ``volume.min/max.x/y/z``; ``[benchmark]``
holds ``time_limit`` (s), ``mem_limit`` (MB), ``run_count``; ``[planner]`` lists the
planners to benchmark (kept verbatim, in order).

OMPL.app's state is the pose of the *robot frame*: the robot mesh recentred at the mean
of its loaded vertices (``geometry.mesh_files.MeshFile.vertex_mean``), so a state
(p, q) places a robot vertex v (file coordinates) at R(q) (v - c) + p. The bounds apply
to p. A ``.path`` file (``PathGeometric::printAsMatrix``) holds one state per line,
``x y z qx qy qz qw``.

Here states are our pose arrays ``[x, y, z, qw, qx, qy, qz]`` of that robot frame
(``geometry.pose``). ``mesh_frame_poses`` converts them to placements of the mesh as
stored in the file. Errors are one-line ``InputError`` naming the file, line and key.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geometry.errors import InputError
from geometry.formats.atomic import write_text_atomic
from geometry.formats.path_csv import MAX_ROWS, RowLimitError, read_limited_text
from geometry.pose import quat_to_matrix
from geometry.text_input import read_text_file

Array = NDArray[np.float64]

#: largest accepted | |q| - 1 | in a .path line (normalised below it, rejected above)
QUAT_TOL = 1e-6
AXES = ("x", "y", "z")
POSE_KEYS = tuple(f"{which}.{k}" for which in ("start", "goal") for k in AXES) + tuple(
    f"{which}.{k}" for which in ("start", "goal") for k in ("theta", "axis.x", "axis.y", "axis.z")
)
VOLUME_KEYS = tuple(f"volume.{end}.{k}" for end in ("min", "max") for k in AXES)
REQUIRED_PROBLEM_KEYS = ("robot", *POSE_KEYS, *VOLUME_KEYS)
#: keys of ``[problem]`` that are read but not interpreted here (kept in ``extra``)
OTHER_PROBLEM_KEYS = ("name", "world", "objective", "objective.threshold")
PROBLEM_KEYS = (*REQUIRED_PROBLEM_KEYS, *OTHER_PROBLEM_KEYS)
BENCHMARK_KEYS = ("time_limit", "mem_limit", "run_count", "output", "save_paths", "simplify")
SECTIONS = ("problem", "benchmark", "planner")


@dataclass(frozen=True)
class AxisAngle:
    """A cfg pose: position (3,), rotation ``theta`` (rad) about ``axis`` (3,)."""

    position: Array
    theta: float
    axis: Array

    @property
    def state(self) -> Array:
        """The pose ``[x, y, z, qw, qx, qy, qz]`` (SO3StateSpace::setAxisAngle: the axis is
        normalised; a zero axis gives the identity rotation)."""
        return axis_angle_state(self.position, self.theta, self.axis)


@dataclass(frozen=True)
class OmplAppProblem:
    """A parsed OMPL.app ``.cfg``: meshes (absolute paths), start, goal, bounds, limits."""

    path: Path
    name: str
    robot: Path
    world: Path | None
    start: AxisAngle
    goal: AxisAngle
    bounds_min: Array
    bounds_max: Array
    time_limit: float | None = None
    mem_limit: float | None = None
    run_count: int | None = None
    planners: tuple[tuple[str, str], ...] = ()
    extra: dict[str, str] = field(default_factory=dict)

    @property
    def start_state(self) -> Array:
        """Start pose of the robot frame ``[x, y, z, qw, qx, qy, qz]``."""
        return self.start.state

    @property
    def goal_state(self) -> Array:
        """Goal pose of the robot frame ``[x, y, z, qw, qx, qy, qz]``."""
        return self.goal.state


def axis_angle_state(position: ArrayLike, theta: float, axis: ArrayLike) -> Array:
    """Return the pose ``[x, y, z, qw, qx, qy, qz]`` for a position and an axis-angle."""
    p = np.asarray(position, dtype=np.float64).reshape(3)
    a = np.asarray(axis, dtype=np.float64).reshape(3)
    norm = float(np.linalg.norm(a))
    if norm < 1e-12:  # OMPL's setAxisAngle: identity for a (near) zero axis
        return np.concatenate([p, [1.0, 0.0, 0.0, 0.0]])
    s = math.sin(theta / 2.0) / norm
    return np.concatenate([p, [math.cos(theta / 2.0), a[0] * s, a[1] * s, a[2] * s]])


# ---------------------------------------------------------------------------------------
# .cfg


def read_cfg(path: str | os.PathLike[str]) -> OmplAppProblem:
    """Read an OMPL.app ``.cfg`` (3D rigid body) and return the problem.

    Raises InputError ``file:line: key = value: reason`` for an unknown section or key,
    a line that is not ``key = value``, a duplicated ``[problem]`` key, a value that is
    not a (finite) number, an empty volume (min >= max) or a missing mesh file, and
    ``file: missing key`` for a required key that is absent.
    """
    p = Path(path)
    return parse_cfg(read_text_file(p, "problem file"), p)


def parse_cfg(text: str, path: Path) -> OmplAppProblem:
    """Parse cfg text (see ``read_cfg``); mesh paths resolve against ``path``'s folder."""
    problem: dict[str, tuple[int, str]] = {}
    bench: dict[str, tuple[int, str]] = {}
    planners: list[tuple[str, str]] = []
    section: str | None = None
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if line.startswith("["):
            if not line.endswith("]") or line[1:-1].strip() not in SECTIONS:
                raise InputError(
                    f"{path}:{number}: unknown section {line!r}; expected one of "
                    + ", ".join(f"[{s}]" for s in SECTIONS)
                )
            section = line[1:-1].strip()
            continue
        key, sep, value = (s.strip() for s in line.partition("="))
        if not sep or not key:
            raise InputError(f"{path}:{number}: expected 'key = value', got {line!r}")
        if section is None:
            raise InputError(f"{path}:{number}: {key} = {value}: key before any [section]")
        if section == "planner":
            planners.append((key, value))
            continue
        known = PROBLEM_KEYS if section == "problem" else BENCHMARK_KEYS
        if key not in known:
            raise InputError(f"{path}:{number}: {key} = {value}: unknown key in [{section}]")
        table = problem if section == "problem" else bench
        if key in table:
            raise InputError(
                f"{path}:{number}: {key} = {value}: duplicate key (first on line {table[key][0]})"
            )
        table[key] = (number, value)
    return _build_problem(path, problem, bench, tuple(planners))


def _number(path: Path, table: dict[str, tuple[int, str]], key: str) -> float:
    """The finite float value of ``key`` (which must be present)."""
    line, value = table[key]
    try:
        v = float(value)
    except ValueError:
        raise InputError(f"{path}:{line}: {key} = {value}: not a number") from None
    if not math.isfinite(v):
        raise InputError(f"{path}:{line}: {key} = {value}: not a finite number")
    return v


def _mesh_path(path: Path, table: dict[str, tuple[int, str]], key: str) -> Path:
    line, value = table[key]
    mesh = (path.parent / value).resolve() if value else None
    if mesh is None or not mesh.is_file():
        raise InputError(f"{path}:{line}: {key} = {value}: mesh file not found ({mesh})")
    return mesh


def _build_problem(
    path: Path,
    problem: dict[str, tuple[int, str]],
    bench: dict[str, tuple[int, str]],
    planners: tuple[tuple[str, str], ...],
) -> OmplAppProblem:
    missing = [k for k in REQUIRED_PROBLEM_KEYS if k not in problem]
    if missing:
        raise InputError(f"{path}: [problem] is missing key {missing[0]} ({len(missing)} missing)")

    def pose(which: str) -> AxisAngle:
        return AxisAngle(
            position=np.array([_number(path, problem, f"{which}.{k}") for k in AXES]),
            theta=_number(path, problem, f"{which}.theta"),
            axis=np.array([_number(path, problem, f"{which}.axis.{k}") for k in AXES]),
        )

    lo = np.array([_number(path, problem, f"volume.min.{k}") for k in AXES])
    hi = np.array([_number(path, problem, f"volume.max.{k}") for k in AXES])
    for i, k in enumerate(AXES):
        if not lo[i] < hi[i]:
            line, value = problem[f"volume.max.{k}"]
            raise InputError(
                f"{path}:{line}: volume.max.{k} = {value}: must exceed volume.min.{k} = {lo[i]:g}"
            )
    limits: dict[str, float | None] = {}
    for key in ("time_limit", "mem_limit", "run_count"):
        limits[key] = _number(path, bench, key) if key in bench else None
        if limits[key] is not None and limits[key] <= 0:  # type: ignore[operator]
            line, value = bench[key]
            raise InputError(f"{path}:{line}: {key} = {value}: must be positive")
    run_count = limits["run_count"]
    if run_count is not None and run_count != int(run_count):
        line, value = bench["run_count"]
        raise InputError(f"{path}:{line}: run_count = {value}: not a whole number")
    return OmplAppProblem(
        path=path,
        name=problem["name"][1] if "name" in problem else path.stem,
        robot=_mesh_path(path, problem, "robot"),
        world=_mesh_path(path, problem, "world") if "world" in problem else None,
        start=pose("start"),
        goal=pose("goal"),
        bounds_min=lo,
        bounds_max=hi,
        time_limit=limits["time_limit"],
        mem_limit=limits["mem_limit"],
        run_count=None if run_count is None else int(run_count),
        planners=planners,
        extra={k: v for k, (_, v) in problem.items() if k in ("objective", "objective.threshold")},
    )


def format_cfg(problem: OmplAppProblem, relative_to: Path | None = None) -> str:
    """Return cfg text for ``problem``; mesh paths relative to ``relative_to`` (a folder)
    when given and possible, else absolute."""

    def mesh(p: Path) -> str:
        if relative_to is not None:
            try:
                return os.path.relpath(p, relative_to)
            except ValueError:  # another drive: keep it absolute
                pass
        return str(p)

    lines = ["[problem]", f"name = {problem.name}", f"robot = {mesh(problem.robot)}"]
    if problem.world is not None:
        lines.append(f"world = {mesh(problem.world)}")
    lines += [f"{k} = {v}" for k, v in problem.extra.items()]
    for which, aa in (("start", problem.start), ("goal", problem.goal)):
        lines += [f"{which}.{k} = {float(v)!r}" for k, v in zip(AXES, aa.position, strict=True)]
        lines.append(f"{which}.theta = {float(aa.theta)!r}")
        lines += [f"{which}.axis.{k} = {float(v)!r}" for k, v in zip(AXES, aa.axis, strict=True)]
    for end, values in (("min", problem.bounds_min), ("max", problem.bounds_max)):
        lines += [f"volume.{end}.{k} = {float(v)!r}" for k, v in zip(AXES, values, strict=True)]
    bench = [
        f"{k} = {v!r}"
        for k, v in (
            ("time_limit", problem.time_limit),
            ("mem_limit", problem.mem_limit),
            ("run_count", problem.run_count),
        )
        if v is not None
    ]
    if bench:
        lines += ["", "[benchmark]", *bench]
    if problem.planners:
        lines += ["", "[planner]", *(f"{k} = {v}".rstrip() for k, v in problem.planners)]
    return "\n".join(lines) + "\n"


def write_cfg(path: str | os.PathLike[str], problem: OmplAppProblem) -> None:
    """Write ``problem`` as a cfg at ``path`` atomically (mesh paths relative to it)."""
    p = Path(path)
    write_text_atomic(p, format_cfg(problem, relative_to=p.parent.resolve()))


def with_meshes(problem: OmplAppProblem, robot: Path, world: Path | None) -> OmplAppProblem:
    """Return a copy of ``problem`` naming other mesh files."""
    return replace(problem, robot=Path(robot), world=None if world is None else Path(world))


# ---------------------------------------------------------------------------------------
# .path


def read_path_file(path: str | os.PathLike[str], max_rows: int = MAX_ROWS) -> Array:
    """Read an OMPL.app ``.path`` (``x y z qx qy qz qw`` per line) as (N, 7) poses
    ``[x, y, z, qw, qx, qy, qz]`` of the robot frame.

    Blank lines are skipped. Raises InputError ``file:line: reason`` for a line without
    7 numbers, a non-finite value, a quaternion whose norm is off 1 by more than
    QUAT_TOL (smaller errors are normalised away) or fewer than 2 states;
    ``RowLimitError`` (``geometry.formats.path_csv``'s limits) for more than
    ``max_rows`` states or a file larger than that many rows can be.
    """
    return read_path_file_rows(path, max_rows)[0]


def read_path_file_rows(
    path: str | os.PathLike[str], max_rows: int = MAX_ROWS
) -> tuple[Array, list[int]]:
    """``read_path_file`` and the 1-based line number of each state in the file (the
    file is read once; its size and its number of states are checked before any state
    is parsed)."""
    p = Path(path)
    text = read_limited_text(p, "path file", max_rows)
    numbered = [(n, raw) for n, raw in enumerate(text.splitlines(), start=1) if raw.split()]
    if len(numbered) > max_rows:
        raise RowLimitError(
            f"{p}: {len(numbered):,} states, more than the limit of {max_rows:,}", max_rows
        )
    rows = []
    for number, raw in numbered:
        fields = raw.split()
        if len(fields) != 7:
            raise InputError(
                f"{p}:{number}: expected 7 values (x y z qx qy qz qw), got {len(fields)}"
            )
        try:
            x, y, z, qx, qy, qz, qw = (float(f) for f in fields)
        except ValueError:
            raise InputError(f"{p}:{number}: not a number in {raw.strip()!r}") from None
        values = np.array([x, y, z, qw, qx, qy, qz])
        if not np.all(np.isfinite(values)):
            raise InputError(f"{p}:{number}: not a finite number in {raw.strip()!r}")
        norm = float(np.linalg.norm(values[3:]))
        if abs(norm - 1.0) > QUAT_TOL:
            raise InputError(f"{p}:{number}: quaternion norm {norm:.9g} is not 1")
        if abs(norm - 1.0) > 1e-15:  # leave unit quaternions bit-exact
            values[3:] /= norm
        rows.append(values)
    if len(rows) < 2:
        raise InputError(f"{p}: a path needs at least 2 states, found {len(rows)}")
    return np.array(rows), [n for n, _ in numbered]


def format_path_file(states: ArrayLike) -> str:
    """Return ``.path`` text (``x y z qx qy qz qw``, repr precision) for (N, 7) poses."""
    s = np.asarray(states, dtype=np.float64)
    if s.ndim != 2 or s.shape[1] != 7:
        raise ValueError(f"states must have shape (N, 7), got {s.shape}")
    order = [0, 1, 2, 4, 5, 6, 3]
    return "".join(" ".join(repr(float(v)) for v in row[order]) + "\n" for row in s)


def write_path_file(path: str | os.PathLike[str], states: ArrayLike) -> None:
    """Write (N >= 2, 7) robot-frame poses as an OMPL.app ``.path`` atomically."""
    s = np.asarray(states, dtype=np.float64)
    if s.ndim != 2 or s.shape[1] != 7 or len(s) < 2:
        raise ValueError(f"a path needs shape (N >= 2, 7), got {s.shape}")
    if np.any(np.abs(np.linalg.norm(s[:, 3:], axis=1) - 1.0) > QUAT_TOL):
        raise ValueError("path quaternions must be unit")
    write_text_atomic(path, format_path_file(s))


# ---------------------------------------------------------------------------------------
# frames


def mesh_frame_poses(states: ArrayLike, centre: ArrayLike) -> Array:
    """Placements of the mesh as stored in its file for robot-frame poses ``states``.

    The robot frame is the mesh recentred at ``centre`` (file coordinates): a state
    (p, q) puts v at R (v - centre) + p, i.e. the file mesh is placed at (p - R centre, q).
    """
    s = np.array(states, dtype=np.float64).reshape(-1, 7)
    c = np.asarray(centre, dtype=np.float64).reshape(3)
    rot = quat_to_matrix(s[:, 3:])
    s[:, :3] -= np.einsum("nij,j->ni", rot, c)
    return s


def robot_frame_poses(poses: ArrayLike, centre: ArrayLike) -> Array:
    """Inverse of ``mesh_frame_poses``: robot-frame poses of file-mesh placements."""
    s = np.array(poses, dtype=np.float64).reshape(-1, 7)
    c = np.asarray(centre, dtype=np.float64).reshape(3)
    rot = quat_to_matrix(s[:, 3:])
    s[:, :3] += np.einsum("nij,j->ni", rot, c)
    return s


__all__ = [
    "AxisAngle",
    "OmplAppProblem",
    "axis_angle_state",
    "read_cfg",
    "parse_cfg",
    "format_cfg",
    "write_cfg",
    "with_meshes",
    "read_path_file",
    "read_path_file_rows",
    "format_path_file",
    "write_path_file",
    "mesh_frame_poses",
    "robot_frame_poses",
]
