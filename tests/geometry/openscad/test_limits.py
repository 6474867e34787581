"""The interpreter's resource limits: read from the environment, reported with the variable
that raises them, spent through a Budget; deep work on a thread sized for them."""

from __future__ import annotations

import sys
import threading

import pytest

from geometry.errors import InputError, ScadError
from geometry.openscad.limits import (
    ENV,
    Budget,
    Limits,
    count_text,
    limit_text,
    limits_from_env,
    number_text,
    run_deep,
)


def test_defaults_without_environment() -> None:
    assert limits_from_env({}) == Limits()
    assert set(ENV) == set(Limits.__dataclass_fields__)


def test_each_variable_raises_its_limit() -> None:
    env = {
        "SCAD_MAX_FRAGMENTS": "20000",
        "SCAD_MAX_BODY_TRIANGLES": "2_000_000",
        "SCAD_TIME_LIMIT": "2.5",
        "SCAD_MAX_DEPTH": " 4000 ",
    }
    limits = limits_from_env(env)
    assert limits.fragments == 20_000
    assert limits.body_triangles == 2_000_000
    assert limits.seconds == 2.5
    assert limits.depth == 4000
    assert limits.calls == Limits().calls


@pytest.mark.parametrize("value", ["0", "-5", "abc", "1.5", "inf", "1e400"])
def test_bad_integer_values_name_the_variable(value: str) -> None:
    with pytest.raises(InputError, match=f"SCAD_MAX_NODES={value!r}: expected a positive integer"):
        limits_from_env({"SCAD_MAX_NODES": value})


@pytest.mark.parametrize("value", ["0", "nan", "inf", "-1", "soon"])
def test_bad_time_limit_named(value: str) -> None:
    with pytest.raises(InputError, match="SCAD_TIME_LIMIT"):
        limits_from_env({"SCAD_TIME_LIMIT": value})


def test_limit_text_names_limit_and_variable() -> None:
    text = limit_text("sphere(): 20,000 fragments per circle", "fragments", 10_000)
    assert text == (
        "sphere(): 20,000 fragments per circle (limit 10,000; set SCAD_MAX_FRAGMENTS to raise it)"
    )
    assert "(limit 60 s; set SCAD_TIME_LIMIT" in limit_text("slow", "seconds", 60.0, " s")


def test_number_and_count_text() -> None:
    assert [number_text(x) for x in (1e9, 3e9, 1e300, 1e-7, 0.5)] == [
        "1e9",
        "3e9",
        "1e300",
        "1e-7",
        "0.5",
    ]
    assert number_text(float("inf")) == "inf" and number_text(float("nan")) == "nan"
    assert count_text(12345) == "12,345" and count_text(10**300) == "1e300"


class FakeClock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_budget_time_checked_every_256_units() -> None:
    clock = FakeClock()
    budget = Budget(Limits(seconds=10.0), clock=clock)
    budget.check_time("evaluating", ("a.scad", 1, 1))  # in time
    clock.now += 11.0
    due = [budget.due() for _ in range(512)]
    assert due.count(True) == 2
    with pytest.raises(ScadError) as info:
        budget.check_time("evaluating", ("a.scad", 3, 7))
    err = info.value
    assert (err.file, err.line, err.column) == ("a.scad", 3, 7)
    assert err.message == (
        "out of time while evaluating (limit 10 s; set SCAD_TIME_LIMIT to raise it)"
    )


def test_budget_counts_nodes_and_triangles() -> None:
    budget = Budget(Limits(nodes=2, triangles=100))
    budget.add_nodes(2, "statement", lambda node: ("a.scad", 1, 1))
    with pytest.raises(ScadError, match="too many CSG nodes .limit 2; set SCAD_MAX_NODES") as e:
        budget.add_nodes(1, "statement", lambda node: ("a.scad", 2, 1))
    assert e.value.line == 2
    budget.add_triangles(60, ("a.scad", 1, 1))
    with pytest.raises(ScadError, match="120 triangles or more .limit 100; set SCAD_MAX_TRIANGLES"):
        budget.add_triangles(60, ("a.scad", 4, 2))


def test_budget_reads_the_environment_by_default(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SCAD_MAX_CALLS", "77")
    assert Budget().limits.calls == 77
    monkeypatch.setenv("SCAD_MAX_CALLS", "none")
    with pytest.raises(InputError, match="SCAD_MAX_CALLS"):
        Budget()


def test_run_deep_returns_raises_and_restores() -> None:
    budget = Budget(Limits())
    before = sys.getrecursionlimit()
    inside: dict[str, object] = {}

    def work() -> int:
        inside["thread"] = threading.current_thread().name
        inside["limit"] = sys.getrecursionlimit()
        return 42

    assert run_deep(budget, work) == 42
    assert inside["thread"] == "scad-deep" and inside["limit"] == budget.recursion_limit()
    assert sys.getrecursionlimit() == before

    def fail() -> None:
        raise ScadError("bad", "x.scad", 1, 2)

    with pytest.raises(ScadError, match="bad"):
        run_deep(budget, fail)
    assert sys.getrecursionlimit() == before


def test_run_deep_recurses_far_beyond_the_main_threads_stack() -> None:
    """50,000 nested Python calls through C (``map``) need more than the 8 MiB main stack."""
    budget = Budget(Limits(depth=1000, calls=1000))

    def nest(n: int) -> int:
        return 0 if n == 0 else 1 + sum(map(nest, [n - 1]))

    assert run_deep(budget, lambda: nest(30_000)) == 30_000


def test_run_deep_nested_call_runs_inline() -> None:
    budget = Budget(Limits())
    names = run_deep(budget, lambda: run_deep(budget, lambda: threading.current_thread().name))
    assert names == "scad-deep"
