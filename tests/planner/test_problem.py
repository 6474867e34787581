"""Problem files: strict validation, every error an InputError naming the key and value."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from geometry.errors import InputError
from planner.pipeline import prepare
from planner.problem import (
    apply_overrides,
    apply_settings,
    load_problem,
    locate_error,
    rotation_deg_to_quat,
)
from scripts import plan as plan_cli
from tests.planner.scenes import box, cubes, write_scene

BASE = """scene = "{scene}"
moving = "mover"
[start]
position = [-100.0, 0.0, 0.0]
[goal]
position = [100.0, 0.0, 0.0]
[bounds]
lo = [-200.0, -200.0, -200.0]
hi = [200.0, 200.0, 200.0]
"""


@pytest.fixture(scope="module")
def scene(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("probscene")
    return write_scene(
        folder,
        {
            "mover": (box((10.0, 10.0, 10.0)), np.eye(4)),
            "block": (box((20.0, 20.0, 20.0)), np.eye(4)),
        },
    )


def _merged(base: str, extra: str) -> str:
    """``base`` with ``extra`` added: into the base's table when ``extra`` starts with a
    table header the base has (TOML allows each table once), else appended."""
    header, _, rest = extra.partition("\n")
    if header.startswith("[") and f"\n{header}\n" in base:
        return base.replace(f"\n{header}\n", f"\n{header}\n{rest}", 1)
    return base + extra


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "p.toml"
    p.write_text(text)
    return p


def test_a_valid_problem_loads_and_prepares(scene: Path, tmp_path: Path) -> None:
    prob = load_problem(_write(tmp_path, BASE.format(scene=scene) + "[planner]\nseed = 7\n"))
    assert prob.planner.seed == 7 and prob.moving == "mover"
    assert prob.planner.escape and prob.planner.escape_after == 2000  # the defaults
    assert prob.planner.guide_fraction == 0.2 and prob.planner.guide_after == 1000
    text = "[planner]\nguide_after = 0\nguide_tries = 0\nexplore_fraction = 0.3\n"
    opts = load_problem(_write(tmp_path, BASE.format(scene=scene) + text)).planner
    assert (opts.guide_after, opts.guide_tries, opts.explore_fraction) == (0, 0, 0.3)
    setup = prepare(prob)
    assert setup.release is None  # a free start needs no release segment
    np.testing.assert_array_equal(setup.plan_start, prob.start)
    assert setup.approach is None  # an explicit goal is used as it is


@pytest.mark.parametrize(
    "extra, words",
    [
        ("bogus = 1\n", ["unknown key", "bogus"]),
        ("[planner]\nstep_size = 3\n", ["planner.step_size"]),
        ("[planner]\ntime_limit_s = 0\n", ["planner.time_limit_s", "> 0", "0"]),
        ("[planner]\ntime_limit_s = -5.0\n", ["planner.time_limit_s", "-5.0"]),
        ("[planner]\nstep_size_mm = 0.0\n", ["planner.step_size_mm", "0.0"]),
        ("[planner]\nresolution_mm = -1\n", ["planner.resolution_mm", "-1"]),
        ("[planner]\nseed = 1.5\n", ["planner.seed", "integer", "1.5"]),
        ('[planner]\nseed = "one"\n', ["planner.seed", "'one'"]),
        ('[planner]\nplanner = "prm"\n', ["planner.planner", "'prm'"]),
        ("[planner]\nbalance = 1\n", ["planner.balance", "true or false"]),
        ("[planner]\nescape = 0\n", ["planner.escape", "true or false"]),
        ("[planner]\nescape_after = -1\n", ["planner.escape_after", "-1"]),
        ("[planner]\nescape_after = 2.5\n", ["planner.escape_after", "integer"]),
        ("[planner]\nescape_clearance_mm = -0.5\n", ["planner.escape_clearance_mm", ">= 0"]),
        ("[planner]\nescape_step_mm = 0\n", ["planner.escape_step_mm", ">= 0.001", "got 0"]),
        ("[planner]\nescape_length_mm = -10\n", ["planner.escape_length_mm", "-10"]),
        ("[planner]\nclearance_mm = -0.1\n", ["planner.clearance_mm", ">= 0"]),
        ('[planner]\nclearance_mm = "1"\n', ["planner.clearance_mm", "number"]),
        ("[planner]\nguide_fraction = 1.5\n", ["guide_fraction", "1.5"]),
        ("[planner]\nguide_after = -1\n", ["planner.guide_after", "-1"]),
        ("[planner]\nguide_patience = 0\n", ["planner.guide_patience", "0"]),
        ("[planner]\nexplore_fraction = -0.1\n", ["explore_fraction", "-0.1"]),
        ("[planner]\nexplore_range_mm = 0\n", ["planner.explore_range_mm", "> 0"]),
        ("[goal.extra]\nx = 1\n", ["goal.extra"]),
        ("[trajectory]\nmax_velocity_mm_s = 0\n", ["trajectory.max_velocity_mm_s"]),
        # issue 12: seeds outside 0 <= seed < 2**63, lengths past the documented maximum,
        # booleans where numbers are expected
        ("[planner]\nseed = -1\n", ["planner.seed", "an integer >= 0 and < 2**63", "got -1"]),
        ("[planner]\nseed = 1e32\n", ["planner.seed", "< 2**63", "got 1e+32"]),
        (
            "[planner]\nseed = 1180591620717411303424\n",  # 2**70
            ["planner.seed", "< 2**63", "got 1180591620717411303424"],
        ),
        ("[planner]\nseed = 9223372036854775808\n", ["planner.seed", "< 2**63"]),
        ("[planner]\nseed = true\n", ["planner.seed", "integer", "got true"]),
        (
            "[planner]\nresolution_mm = 1e300\n",
            ["planner.resolution_mm", "<= 1e+06", "got 1e+300"],
        ),
        ("[planner]\nresolution_mm = 1e-9\n", ["planner.resolution_mm", ">= 0.001"]),
        ("[planner]\nstep_size_mm = true\n", ["planner.step_size_mm", "number", "got true"]),
        ("[planner]\ntime_limit_s = false\n", ["planner.time_limit_s", "got false"]),
        ("[planner]\ntime_limit_s = nan\n", ["planner.time_limit_s", "got nan"]),
        ("[planner]\ntime_limit_s = inf\n", ["planner.time_limit_s", "got inf"]),
        ("[planner]\nguide_fraction = true\n", ["planner.guide_fraction", "got true"]),
        ("[planner]\nmax_iterations = true\n", ["planner.max_iterations", "got true"]),
        ("[planner]\ngoal_step_size_mm = 1e7\n", ["planner.goal_step_size_mm", "10000000.0"]),
        ("[planner]\nguide_tries = 10001\n", ["planner.guide_tries", "<= 10000"]),
        ("[shortcut]\niterations = true\n", ["shortcut.iterations", "got true"]),
        ("[shortcut]\niterations = 1000000\n", ["shortcut.iterations", "<= 100_000"]),
        ("[trajectory]\ndt_s = true\n", ["trajectory.dt_s", "got true"]),
        ("[trajectory]\nmax_jerk_mm_s3 = 1e300\n", ["trajectory.max_jerk_mm_s3", "1e+300"]),
        ("[goal]\ndistance_mm = true\n", ["goal.distance_mm", "got true"]),
        ("[goal]\ngap_mm = 2.0\n", ["goal.gap_mm", "<= 1", "got 2.0"]),
        ('[goal]\nside = "up"\n', ["goal.side", "one of '+y'", "got 'up'"]),
        ("[start]\nliftoff_mm = -1\n", ["start.liftoff_mm", ">= 0", "got -1"]),
        ("[start]\nliftoff_mm = 1e300\n", ["start.liftoff_mm", "1e+300"]),
        ("[bounds]\nmargin_mm = true\n", ["bounds.margin_mm", "got true"]),
        ("[bounds]\naround = []\n", ["bounds.around", "non-empty list"]),
    ],
)
def test_bad_keys_and_values(scene: Path, tmp_path: Path, extra: str, words: list[str]) -> None:
    """One line naming the file, the dotted key, what the value must be, the value."""
    path = _write(tmp_path, _merged(BASE.format(scene=scene), extra))
    with pytest.raises(InputError) as e:
        load_problem(path)
    assert str(e.value).startswith(f"{path}: ") and "\n" not in str(e.value)
    for w in words:
        assert w in str(e.value)


@pytest.mark.parametrize(
    "text, words",
    [
        ('moving = "mover"\n', ["missing required key 'scene'"]),
        ('scene = "x.json"\n', ["missing required key 'moving'"]),
        ('scene = "x.json"\nmoving = "m"\n[bounds]\nlo = [0, 0, 0]\n', ["missing bounds.hi"]),
        (
            'scene = "x.json"\nmoving = "m"\n[start]\nrotation_deg = [0, 0, 0]\n',
            ["missing start.position"],
        ),
        (
            'scene = "x.json"\nmoving = "m"\n[start]\npose = [0, 0, 0, 2, 0, 0, 0]\n',
            ["start.pose", "unit"],
        ),
        ("scene = = 1\n", ["not valid TOML"]),
    ],
)
def test_missing_fields_and_malformed_files(tmp_path: Path, text: str, words: list[str]) -> None:
    with pytest.raises(InputError) as e:
        load_problem(_write(tmp_path, text))
    for w in words:
        assert w in str(e.value)


@pytest.mark.parametrize("kind", ["arrays", "inline tables"])
@pytest.mark.parametrize("depth", [1_000, 100_000])
def test_deeply_nested_toml_is_a_located_error(tmp_path: Path, kind: str, depth: int) -> None:
    """tomllib recurses per level: 1,000 nested arrays or inline tables raised
    RecursionError (a traceback) before; now one line naming the file."""
    value = "[" * depth + "]" * depth if kind == "arrays" else "{b = " * depth + "1" + "}" * depth
    path = _write(tmp_path, f'scene = "x.json"\nmoving = "m"\na = {value}\n')
    with pytest.raises(InputError) as e:
        load_problem(path)
    msg = str(e.value)
    assert msg.startswith(f"{path}: TOML nested too deeply") and "\n" not in msg


def test_missing_problem_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="not found"):
        load_problem(tmp_path / "none.toml")


def test_unreadable_problem_file_is_a_one_line_error_naming_it(tmp_path: Path) -> None:
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(b'moving = "caf\xe9"\n')
    with pytest.raises(InputError) as e:
        load_problem(bad)
    message = str(e.value)
    assert message.startswith(f"{bad}: cannot read problem file (") and "\n" not in message


def _assert_refused(scene: Path, tmp_path: Path, edit: tuple[str, str], words: list[str]) -> None:
    """Preparing BASE with ``edit`` raises a one-line InputError holding every word."""
    text = BASE.format(scene=scene).replace(*edit)
    with pytest.raises(InputError) as e:
        prepare(load_problem(_write(tmp_path, text)))
    for w in words:
        assert w in str(e.value)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize(
    "edit, words",
    [
        (('moving = "mover"', 'moving = "ghost"'), ["ghost", "mover", "block"]),
        (
            ("position = [-100.0, 0.0, 0.0]", "position = [-300.0, 0.0, 0.0]"),
            ["start", "outside the bounds"],
        ),
        (
            ("position = [100.0, 0.0, 0.0]", "position = [100.0, 0.0, 250.0]"),
            ["goal", "outside the bounds"],
        ),
        (
            ("position = [100.0, 0.0, 0.0]", "position = [12.0, 0.0, 0.0]"),
            ["goal", "in collision with block"],
        ),
        (
            ("position = [-100.0, 0.0, 0.0]", "position = [0.0, 12.0, 0.0]"),
            ["start", "penetrates block"],
        ),
    ],
)
def test_errors_against_the_scene(
    scene: Path, tmp_path: Path, edit: tuple[str, str], words: list[str]
) -> None:
    _assert_refused(scene, tmp_path, edit, words)


@pytest.fixture(scope="module")
def pieces_scene(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A mover of two 10 mm cubes (centres x = -20 and +20, nothing joining them): at the
    origin cube 1 rests on a plate (touching) while cube 2 lies inside a vault."""
    folder = tmp_path_factory.mktemp("pieces")
    mover = cubes(10.0, (-20.0, 0.0, 0.0), (20.0, 0.0, 0.0))
    return write_scene(
        folder,
        {
            "mover": (mover, np.eye(4)),
            "plate": (box((30.0, 30.0, 10.0), (-25.0, 0.0, -10.0)), np.eye(4)),
            "vault": (box((40.0, 40.0, 40.0), (20.0, 0.0, 0.0)), np.eye(4)),
        },
    )


@pytest.mark.parametrize(
    "edit, words",
    [
        (  # the release would lift cube 1 off the plate and carry cube 2 inside the vault
            ("position = [-100.0, 0.0, 0.0]", "position = [0.0, 0.0, 0.0]"),
            [
                "start: pose",
                "piece 2 of 2 of the body (centre [20, 0, 0] mm, local)",
                "inside vault",
            ],
        ),
        (
            ("position = [100.0, 0.0, 0.0]", "position = [40.0, 0.0, 0.0]"),
            [
                "goal: pose",
                "piece 1 of 2 of the body (centre [-20, 0, 0] mm, local)",
                "inside vault",
            ],
        ),
    ],
)
def test_a_piece_inside_an_obstacle_is_refused(
    pieces_scene: Path, tmp_path: Path, edit: tuple[str, str], words: list[str]
) -> None:
    _assert_refused(pieces_scene, tmp_path, edit, words)


def _refusal(problem) -> str:
    with pytest.raises(InputError) as e:
        prepare(problem)
    assert "\n" not in str(e.value)
    return str(e.value)


def test_problem_level_errors_name_the_file_unless_the_command_line_set_the_key(
    scene: Path, tmp_path: Path
) -> None:
    """``start: pose ... outside the bounds`` named the key, not the file it came from;
    a key set with --set keeps the option's name alone."""
    far = _write(tmp_path, BASE.format(scene=scene).replace("[-100.0, 0.0", "[-300.0, 0.0"))
    assert _refusal(load_problem(far)).startswith(f"{far}: start: pose ")
    path = _write(tmp_path, BASE.format(scene=scene))
    tight = apply_settings(load_problem(path), ["bounds.lo=-50,-200,-200"])
    assert _refusal(tight).startswith(f"{path}: start: pose ")  # the start: the file's
    text = BASE.format(scene=scene) + "[planner]\nclearance_mm = 95.0\n"
    path = _write(tmp_path, text)
    assert _refusal(load_problem(path)).startswith(f"{path}: planner.clearance_mm = 95: ")
    prob = apply_settings(load_problem(_write(tmp_path, BASE.format(scene=scene))),
                          ["planner.clearance_mm=95"])  # fmt: skip
    assert _refusal(prob).startswith("planner.clearance_mm = 95: ")
    prob = apply_settings(load_problem(path), ["bounds.around=ghost"])
    assert _refusal(prob).startswith("bounds.around: body 'ghost'")


def test_locate_error_knows_only_problem_keys(scene: Path, tmp_path: Path) -> None:
    prob = apply_settings(load_problem(_write(tmp_path, BASE.format(scene=scene))),
                          ["trajectory.dt_s=0.5"])  # fmt: skip
    src = str(prob.source)
    assert locate_error(prob, "start.toml: not found") == "start.toml: not found"
    assert locate_error(prob, "goal approach: pose x") == f"{src}: goal approach: pose x"
    assert locate_error(prob, "trajectory: 9 samples") == "trajectory: 9 samples"
    assert locate_error(prob, "bounds: no static bodies") == f"{src}: bounds: no static bodies"
    assert locate_error(prob, "moving: x") == f"{src}: moving: x"  # the top-level key
    assert locate_error(prob, "robot: x") == "robot: x"  # not a problem key


def test_a_body_of_pieces_prepares(pieces_scene: Path, tmp_path: Path) -> None:
    setup = prepare(load_problem(_write(tmp_path, BASE.format(scene=pieces_scene))))
    assert len(setup.world.pieces()) == 2 and setup.release is None


def test_cli_overrides_are_validated(scene: Path, tmp_path: Path) -> None:
    prob = load_problem(_write(tmp_path, BASE.format(scene=scene)))
    assert apply_overrides(prob, seed="12").planner.seed == 12
    assert apply_overrides(prob, seed=2**63 - 1).planner.seed == 2**63 - 1
    assert apply_overrides(prob, time_limit="2.5").planner.time_limit == 2.5
    assert apply_overrides(prob, planner="rrt").planner.planner == "rrt"
    for kw, message in (
        (dict(seed="1.5"), "--seed must be an integer >= 0 and < 2**63, got '1.5'"),
        (dict(seed="x"), "--seed must be an integer"),
        (dict(seed="-1"), "--seed must be an integer >= 0 and < 2**63, got '-1'"),
        (dict(seed=str(2**70)), f"--seed must be an integer >= 0 and < 2**63, got '{2**70}'"),
        (dict(seed="1e32"), "--seed must be an integer"),
        (dict(time_limit="0"), "--time-limit must be a number > 0 and <= 1e+06, got '0'"),
        (dict(time_limit="-1"), "--time-limit"),
        (dict(time_limit="soon"), "--time-limit"),
        (dict(time_limit="nan"), "--time-limit"),
        (dict(time_limit="1e300"), "--time-limit"),
        (dict(planner="astar"), "--planner must be one of 'rrtconnect', 'rrt', got 'astar'"),
    ):
        with pytest.raises(InputError) as e:
            apply_overrides(prob, **kw)
        assert str(e.value).startswith(message), str(e.value)


def test_set_overrides_any_declared_option(scene: Path, tmp_path: Path) -> None:
    """--set SECTION.KEY=VALUE: problem-file keys, command-line values, checked by the same
    declarations; bounds.lo and bounds.hi may come in two settings."""
    prob = load_problem(_write(tmp_path, BASE.format(scene=scene)))
    out = apply_settings(
        prob,
        [
            "planner.clearance_mm=0.25",
            "planner.balance=false",
            "shortcut.iterations=7",
            "goal.side=-x",
            "bounds.lo=-50,-50,-50",
            "bounds.hi=50,50,50",
            "planner.clearance_mm=0.5",  # the later one wins
            "world.open_meshes=error",
            "world.reference_point=1,2,3",
        ],
    )
    assert out.world.open_meshes == "error" and out.world.reference_point == (1.0, 2.0, 3.0)
    assert out.planner_given >= {"clearance", "balance"}
    assert out.planner.clearance == 0.5 and out.planner.balance is False
    assert out.shortcut.iterations == 7 and out.goal_spec.side == "-x"
    np.testing.assert_array_equal(out.bounds.lo, [-50.0, -50.0, -50.0])
    assert prob.planner.clearance == 0.0  # the problem itself is unchanged
    for settings, message in (
        (["planner.resolution_mm=1e300"], "--set planner.resolution_mm must be a number"),
        (["planner.seed=-1"], "--set planner.seed must be an integer >= 0 and < 2**63"),
        (["planner.balance=1"], "--set planner.balance must be true or false, got '1'"),
        (["planner.resolution=8"], "--set: unknown key 'planner.resolution'"),
        (["bounds.lo=1,2,3,4"], "--set bounds.lo must be a list of 3 numbers"),
        (["bounds.lo=300,300,300"], "--set: bounds.hi must exceed bounds.lo"),
        (["seed=3"], "--set must be SECTION.KEY=VALUE"),
        (["world.workbench_z_mm=2", "world.workbench=false"], "--set: world.workbench_z_mm"),
        (["world.reference_point=centre"], "--set world.reference_point must be"),
    ):
        with pytest.raises(InputError) as e:
            apply_settings(prob, settings)
        assert str(e.value).startswith(message), str(e.value)


def _toml_value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    return repr(v)


def test_the_options_block_pastes_back_into_a_problem_file(scene: Path, tmp_path: Path) -> None:
    """plan.json's options block holds problem-file keys: written back as TOML it loads as
    the same options (every declared option is in it)."""
    text = '[planner]\nseed = 5\nclearance_mm = 0.2\nedge_policy = "certified"\n'
    prob = load_problem(_write(tmp_path, _merged(BASE.format(scene=scene), text)))
    block = prob.options_json()
    assert set(block) == {"planner", "shortcut", "trajectory"}
    assert block["planner"]["seed"] == 5 and block["planner"]["clearance_mm"] == 0.2
    assert "escape_length_mm" not in block["planner"]  # None: derived, not written
    lines = [BASE.format(scene=scene)]
    for section, table in block.items():
        lines.append(f"[{section}]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    again = load_problem(_write(tmp_path, "\n".join(lines) + "\n"))
    assert (again.planner, again.shortcut, again.trajectory) == (
        prob.planner,
        prob.shortcut,
        prob.trajectory,
    )


@pytest.mark.parametrize(
    "args",
    [
        ["--seed", "abc"],
        ["--seed", "-1"],
        ["--seed", str(2**70)],
        ["--time-limit", "0"],
        ["--planner", "prm"],
        ["--set", "planner.resolution_mm=1e300"],
        ["--set", "planner.step_size_mm=true"],
    ],
)
def test_cli_bad_input_exits_2_and_writes_nothing(
    scene: Path, tmp_path: Path, args: list[str], capsys
) -> None:  # noqa: ANN001
    prob = _write(tmp_path, BASE.format(scene=scene))
    out = tmp_path / "out"
    rc = plan_cli.entry(
        ["--problem", str(prob), "--out", str(out), "--no-render", "--no-progress", *args]
    )
    assert rc == 2
    assert not out.exists()
    err = capsys.readouterr().err
    assert args[0] in err and args[1].partition("=")[0] in err and err.count("\n") == 1


def test_cli_goal_in_collision_exits_2(scene: Path, tmp_path: Path, capsys) -> None:  # noqa: ANN001
    text = BASE.format(scene=scene).replace(
        "position = [100.0, 0.0, 0.0]", "position = [12.0, 0.0, 0.0]"
    )
    out = tmp_path / "out"
    rc = plan_cli.entry(
        [
            "--problem",
            str(_write(tmp_path, text)),
            "--out",
            str(out),
            "--no-render",
            "--no-progress",
        ]
    )
    assert rc == 2 and not out.exists()
    assert "in collision with block" in capsys.readouterr().err


def test_rotation_degrees_follow_openscad_order() -> None:
    from scipy.spatial.transform import Rotation

    q = rotation_deg_to_quat([10.0, 20.0, 30.0])
    m = Rotation.from_euler("xyz", [10.0, 20.0, 30.0], degrees=True).as_matrix()  # Rz Ry Rx
    from geometry import pose as P

    np.testing.assert_allclose(P.quat_to_matrix(q), m, atol=1e-12)
