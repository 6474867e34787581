"""The suite's options: planner labels, problems, seeds, the run order, and one-line errors
that leave nothing written."""

from __future__ import annotations

from pathlib import Path

import pytest

from benchmarks.suite.cli import main, parse_seeds, time_limits
from benchmarks.suite.spec import (
    CPP_PLANNERS,
    PY_PLANNERS,
    RunSpec,
    family,
    parse_planners,
    parse_problems,
    run_order,
)
from geometry.errors import InputError


def test_shorthands_expand_in_order_once_each() -> None:
    labels = parse_planners("ours, py:RRT, py ,cpp:BiTRRT")
    assert labels[:2] == ["ours", "py:RRT"]
    assert labels[2:-1] == [f"py:{n}" for n in PY_PLANNERS if n != "RRT"]
    assert labels[-1] == "cpp:BiTRRT"
    cpp = parse_planners("cpp")
    assert cpp == [f"cpp:{n}" for n in CPP_PLANNERS] and "cpp:pRRT" not in cpp
    assert parse_planners("cpp:pRRT") == ["cpp:pRRT"]  # the parallel ones when named
    assert [family(x) for x in ("ours", "py:PRM", "cpp:PRM")] == ["ours", "py", "cpp"]


@pytest.mark.parametrize(
    ("text", "needle"),
    [("ours,py:EST", "'py:EST'"), ("RRT", "'RRT'"), (" , ", "no planner")],
)
def test_unknown_planner_is_one_line(text: str, needle: str) -> None:
    with pytest.raises(InputError) as err:
        parse_planners(text)
    assert str(err.value).startswith("PLANNERS: ") and needle in str(err.value)
    assert "\n" not in str(err.value)


def test_problems_of_a_folder(tmp_path: Path) -> None:
    for name in ("b", "a", "c"):
        (tmp_path / f"{name}.cfg").write_text("[problem]\n")
    assert [p.stem for p in parse_problems(tmp_path, "")] == ["a", "b", "c"]
    assert [p.stem for p in parse_problems(tmp_path, "c,a")] == ["a", "c"]
    with pytest.raises(InputError, match=r"PROBLEMS: zz not in .* \(there: a, b, c\)"):
        parse_problems(tmp_path, "a,zz")
    with pytest.raises(InputError, match="SUITE: .* is not a folder"):
        parse_problems(tmp_path / "nope", "")
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError, match="holds no .cfg"):
        parse_problems(tmp_path / "empty", "")


def test_seeds() -> None:
    assert parse_seeds("", 3) == [1, 2, 3]
    assert parse_seeds("4-6", 20) == [4, 5, 6]
    assert parse_seeds("7,2", 20) == [7, 2]
    for bad in ("x", "0-2", "3-1"):
        with pytest.raises(InputError, match="--seeds"):
            parse_seeds(bad, 20)
    with pytest.raises(InputError, match="--n 0"):
        parse_seeds("", 0)


def test_run_order_seeds_outermost_and_alternating() -> None:
    problems = [("A", "/a.cfg", 5.0), ("B", "/b.cfg", 7.0)]
    specs = run_order(problems, ["ours", "py:RRT", "cpp:PRM"], [1, 2], 100, 10.0, "/bin/r")
    assert [s.key for s in specs[:3]] == [("A", "ours", 1), ("A", "py:RRT", 1), ("A", "cpp:PRM", 1)]
    assert [s.planner for s in specs[6:9]] == ["cpp:PRM", "py:RRT", "ours"]
    assert [s.seed for s in specs] == [1] * 6 + [2] * 6
    assert {s.time_limit for s in specs if s.problem == "B"} == {7.0}
    assert [s.runner for s in specs[:3]] == [None, None, "/bin/r"]
    assert RunSpec.from_json(specs[2].to_json()) == specs[2]


def test_time_limits_from_the_cfg_replaced_or_capped(tmp_path: Path) -> None:
    with_limit = tmp_path / "a.cfg"
    with_limit.write_text(_cfg("[benchmark]\ntime_limit = 20\n"))
    without = tmp_path / "b.cfg"
    without.write_text(_cfg(""))
    (tmp_path / "r.dae").write_text("")  # read_cfg wants the robot's mesh file to exist
    assert time_limits([with_limit, without], None, None) == [20.0, 10.0]
    assert time_limits([with_limit, without], None, 15.0) == [15.0, 10.0]
    assert time_limits([with_limit, without], 3.0, None) == [3.0, 3.0]


def _cfg(extra: str) -> str:
    pose = "".join(f"{w}.{k} = 0\n" for w in ("start", "goal") for k in ("x", "y", "z"))
    pose += "".join(f"{w}.axis.{k} = {int(k == 'z')}\n" for w in ("start", "goal") for k in "xyz")
    pose += "start.theta = 0\ngoal.theta = 0\n"
    vol = "".join(f"volume.{e}.{k} = {v}\n" for e, v in (("min", -1), ("max", 1)) for k in "xyz")
    return f"[problem]\nrobot = r.dae\n{pose}{vol}{extra}"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--planners", "ours,py:EST"], "error: PLANNERS: unknown planner 'py:EST'"),
        (["--seeds", "0-1"], "error: --seeds '0-1'"),
        (["--max-time", "-1"], "error: --max-time: must be a positive number"),
        (["--problems", "Nowhere"], "error: PROBLEMS: Nowhere not in"),
    ],
)
def test_bad_options_exit_2_and_write_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], needle: str
) -> None:
    suite = tmp_path / "suite"
    suite.mkdir()
    (suite / "Easy.cfg").write_text(_cfg(""))
    out = tmp_path / "out"
    assert main(["--suite", str(suite), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(needle) and "\n" not in err
    assert not out.exists()
