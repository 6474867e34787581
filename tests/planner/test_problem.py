"""Problem files: strict validation, every error an InputError naming the key and value."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from geometry.errors import InputError
from planner.pipeline import prepare
from planner.problem import apply_overrides, load_problem, rotation_deg_to_quat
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
        ("[planner]\nescape_step_mm = 0\n", ["planner.escape_step_mm", "> 0"]),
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
    ],
)
def test_bad_keys_and_values(scene: Path, tmp_path: Path, extra: str, words: list[str]) -> None:
    with pytest.raises(InputError) as e:
        load_problem(_write(tmp_path, BASE.format(scene=scene) + extra))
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


def test_missing_problem_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="not found"):
        load_problem(tmp_path / "none.toml")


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


def test_a_body_of_pieces_prepares(pieces_scene: Path, tmp_path: Path) -> None:
    setup = prepare(load_problem(_write(tmp_path, BASE.format(scene=pieces_scene))))
    assert len(setup.world.pieces()) == 2 and setup.release is None


def test_cli_overrides_are_validated(scene: Path, tmp_path: Path) -> None:
    prob = load_problem(_write(tmp_path, BASE.format(scene=scene)))
    assert apply_overrides(prob, seed="12").planner.seed == 12
    assert apply_overrides(prob, time_limit="2.5").planner.time_limit == 2.5
    for kw, word in (
        (dict(seed="1.5"), "--seed"),
        (dict(seed="x"), "--seed"),
        (dict(time_limit="0"), "--time-limit"),
        (dict(time_limit="-1"), "--time-limit"),
        (dict(time_limit="soon"), "--time-limit"),
        (dict(planner="astar"), "--planner"),
    ):
        with pytest.raises(InputError, match=word):
            apply_overrides(prob, **kw)


@pytest.mark.parametrize("args", [["--seed", "abc"], ["--time-limit", "0"], ["--planner", "prm"]])
def test_cli_bad_input_exits_2_and_writes_nothing(
    scene: Path, tmp_path: Path, args: list[str], capsys
) -> None:  # noqa: ANN001
    prob = _write(tmp_path, BASE.format(scene=scene))
    out = tmp_path / "out"
    rc = plan_cli.main(
        ["--problem", str(prob), "--out", str(out), "--no-render", "--no-progress", *args]
    )
    assert rc == 2
    assert not out.exists()
    assert args[0] in capsys.readouterr().err


def test_cli_goal_in_collision_exits_2(scene: Path, tmp_path: Path, capsys) -> None:  # noqa: ANN001
    text = BASE.format(scene=scene).replace(
        "position = [100.0, 0.0, 0.0]", "position = [12.0, 0.0, 0.0]"
    )
    out = tmp_path / "out"
    rc = plan_cli.main(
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
