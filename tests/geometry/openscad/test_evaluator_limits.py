"""The evaluator on hostile input: non-finite and out-of-range numbers reaching geometry,
every resource limit, deep nesting, and work linear in the nesting depth.

Each example of issue 12 gives one located error (file, line, column) here; the
subprocess-level promise (one line, exit 2, no traceback) is in
tests/scripts/test_make_meshes.py and the fuzz sample (tests/benchmarks/test_fuzz.py).
"""

from __future__ import annotations

import sys
import threading
from collections import Counter
from fractions import Fraction
from pathlib import Path

import pytest

from geometry.errors import ScadError
from geometry.openscad import csg
from geometry.openscad.evaluator import evaluate_source
from geometry.openscad.limits import Budget, Limits
from geometry.openscad.mesh_build import build
from geometry.openscad.transforms import mirror_matrix
from geometry.openscad.values import Range

HERE = Path(__file__).resolve().parent


def run(src: str, limits: Limits | None = None, clock=None):
    budget = (
        None
        if limits is None and clock is None
        else Budget(limits or Limits(), *([clock] if clock else []))
    )
    return evaluate_source(src, "t.scad", base_dir=HERE / "scad", budget=budget)


def located(src: str, limits: Limits | None = None, clock=None) -> ScadError:
    with pytest.raises(ScadError) as info:
        run(src, limits, clock)
    err = info.value
    assert err.file == "t.scad" and err.line is not None and err.column is not None, str(err)
    assert "\n" not in str(err)
    return err


# ---- numbers reaching geometry ---------------------------------------------------------


@pytest.mark.parametrize(
    ("src", "where", "fragment"),
    [
        # the examples of issue 12
        (
            "union(){cube(10); translate([0,1/0,0]) cube(1);}",
            (1, 19),
            "translate(): a non-finite number (inf) in its transform",
        ),
        ("translate([0,1/0,0]) cube(1);", (1, 1), "non-finite number (inf) in its transform"),
        ("$fn = 1/0; sphere(1);", (1, 12), "sphere(): $fn = inf is not a finite number"),
        ("$fa = 0/0; sphere(1);", (1, 12), "sphere(): $fa = nan is not a finite number"),
        (
            "linear_extrude(height=1, twist=1/0) square(1);",
            (1, 1),
            "linear_extrude(): a non-finite number (inf) in its twist",
        ),
        (
            "linear_extrude(height=1) polygon([[0,0],[1e300,0],[0,1]]);",
            (1, 26),
            "polygon(): 1e300 in its points is beyond the ±1e9 mm",
        ),
        # the other numbers that reach geometry
        ("cube([1, 1/0, 1]);", (1, 1), "cube(): a non-finite number (inf) in its size"),
        ("cube(-1e300);", (1, 1), "cube(): -1e300 in its size is beyond"),
        ("sphere(r = 0/0);", (1, 1), "sphere(): a non-finite number (nan) in its radius"),
        (
            "cylinder(h = 1/0, r = 1);",
            (1, 1),
            "cylinder(): a non-finite number (inf) in its height",
        ),
        ("cylinder(h = 1, r1 = 1, r2 = 2e9);", (1, 1), "2e9 in its radius r2 is beyond"),
        ("square([1e300, 1]);", (1, 1), "square(): 1e300 in its size"),
        ("circle(d = 1/0);", (1, 1), "circle(): a non-finite number (inf) in its radius"),
        (
            "polyhedron([[0,0,0],[1,0,0],[0,1,0],[0,0,0/0]], [[0,1,2],[0,3,1],[0,2,3],[1,3,2]]);",
            (1, 1),
            "polyhedron(): a non-finite number (nan) in its points",
        ),
        ("scale([1, 1, 1e10]) cube(1);", (1, 1), "scale(): 1e10 in its transform is beyond"),
        ("rotate(0/0) cube(1);", (1, 1), "rotate(): a non-finite number (nan) in its transform"),
        ("rotate([0, 1/0, 0]) cube(1);", (1, 1), "rotate(): a non-finite number"),
        ("mirror([0/0, 0, 0]) cube(1);", (1, 1), "mirror(): a non-finite number"),
        (
            "multmatrix([[1,0,0,1/0],[0,1,0,0],[0,0,1,0]]) cube(1);",
            (1, 1),
            "multmatrix(): a non-finite",
        ),
        ("color([0/0, 0, 0]) cube(1);", (1, 1), "color(): a non-finite number (nan) in its colour"),
        ('color("red", alpha = 1/0) cube(1);', (1, 1), "color(): a non-finite number (inf)"),
        (
            "linear_extrude(height = 1/0) square(1);",
            (1, 1),
            "linear_extrude(): a non-finite number (inf) in its height",
        ),
        ("linear_extrude(1, scale = [1, 0/0]) square(1);", (1, 1), "in its scale"),
        ("linear_extrude(1, slices = 1/0) square(1);", (1, 1), "slices = inf is not finite"),
        (
            "rotate_extrude(angle = 1/0) translate([2, 0]) square(1);",
            (1, 1),
            "rotate_extrude(): a non-finite number (inf) in its angle",
        ),
        (
            "x = 1/0;\nmodule m(s) cube(s);\nm(x);",
            (2, 13),
            "cube(): a non-finite number (inf) in its size",
        ),
        ("sphere(1, $fs = 0/0);", (1, 1), "sphere(): $fs = nan is not a finite number"),
        ("$fn = -1/0; cylinder(h = 1, r = 1);", (1, 13), "$fn = -inf is not a finite number"),
    ],
)
def test_non_finite_or_huge_number_reaching_geometry_is_located(
    src: str, where: tuple[int, int], fragment: str
) -> None:
    err = located(src)
    assert (err.line, err.column) == where
    assert fragment in err.message


def test_expressions_may_still_compute_inf_and_nan() -> None:
    result = run("x = 1/0; y = 0/0; echo(x, y, -x, is_num(y)); cube(1e9);")
    assert result.echoes == ("ECHO: inf, nan, -inf, false",)
    assert result.nodes == (csg.Cube((1e9, 1e9, 1e9)),)


def test_rotate_extrude_angle_beyond_a_turn_is_still_a_full_turn() -> None:
    (node,) = run("rotate_extrude(angle = 1e300) translate([2, 0]) square(1);").nodes
    assert isinstance(node, csg.RotateExtrude) and node.angle == 360.0


def test_colour_channels_clamped_to_0_1() -> None:
    (node,) = run("color([2, -1, 0.5], 7) cube(1);").nodes
    assert isinstance(node, csg.Color) and node.rgba == (1.0, 0.0, 0.5, 1.0)


@pytest.mark.parametrize("k", [1e300, 1e-300])
def test_huge_or_tiny_direction_vectors_keep_their_direction(k: float) -> None:
    assert mirror_matrix(k, 0.0, 0.0) == mirror_matrix(1.0, 0.0, 0.0)
    (tiny,) = run(f"rotate(90, [0, 0, {k}]) cube(1);").nodes
    (unit,) = run("rotate(90, [0, 0, 1]) cube(1);").nodes
    assert tiny == unit


def test_long_use_name_is_not_found_and_shown_short() -> None:
    err = located(f"use <{'a' * 5000}.scad>\ncube(1);")
    assert (err.line, err.column) == (1, 1)
    assert "not found" in err.message and "(5,005 characters)" in err.message
    assert len(err.message) < 400


# ---- resource limits -----------------------------------------------------------------


@pytest.mark.parametrize(
    ("src", "where", "fragment"),
    [
        ("$fn = 1e9; sphere(1);", (1, 12), "sphere(): 1,000,000,000 fragments per circle"),
        ("sphere(1, $fn = 1e6);", (1, 1), "sphere(): 1,000,000 fragments per circle"),
        ("$fn = 1e300; circle(1);", (1, 14), "circle(): 1e300 fragments per circle"),
        ("$fa = 0.01; $fs = 0.01; cylinder(h = 1, r = 1000);", (1, 25), "36,000 fragments"),
        ("linear_extrude(1, slices = 1e9) square(1);", (1, 1), "1,000,000,000 slices"),
    ],
)
def test_fragment_limit(src: str, where: tuple[int, int], fragment: str) -> None:
    err = located(src)
    assert (err.line, err.column) == where
    assert fragment in err.message
    assert "(limit 10,000; set SCAD_MAX_FRAGMENTS to raise it)" in err.message


def test_fragment_limit_raised() -> None:
    (node,) = run("$fa = 0.01; $fs = 0.01; circle(1000);", Limits(fragments=40_000)).nodes
    assert isinstance(node, csg.Circle) and node.fragments == 36_000


@pytest.mark.parametrize(
    ("src", "where"),
    [
        ("for (i = [0 : 100]) cube(1);", (1, 6)),
        ("x = [for (i = [0 : 50]) each [i, i, i]];", (1, 25)),
        ("x = [for (i = 0; i < 1e9; i = i + 1) i];", (1, 38)),
        ("v = [for (i = [0 : 60]) i]; x = concat(v, v);", (1, 33)),
        ('s = "abcdefghijklmnopqrstuvwxyz"; x = str(s, s, s, s, s);', (1, 39)),
        ("x = chr([0 : 200]);", (1, 5)),
        ("v = [for (i = [0 : 99]) i]; x = [each v, 1];", (1, 42)),
    ],
)
def test_element_limit(src: str, where: tuple[int, int]) -> None:
    err = located(src, Limits(elements=100))
    assert (err.line, err.column) == where
    assert "(limit 100; set SCAD_MAX_ELEMENTS to raise it)" in err.message


def test_node_limit() -> None:
    err = located("for (i = [0 : 100]) translate([i, 0, 0]) cube(1);", Limits(nodes=50))
    assert "too many CSG nodes (limit 50; set SCAD_MAX_NODES to raise it)" in err.message
    assert err.line == 1


def recursive(n: int) -> str:
    return f"module m(n) {{ if (n > 0) translate([0, 0, 1]) m(n - 1); else cube(1); }}\nm({n});"


def test_call_limit_default_and_raised() -> None:
    assert run(recursive(990)).nodes  # 991 nested calls, under the default 1,000
    err = located(recursive(1200))
    assert "recursion too deep: more than 1,000 nested module/function calls" in err.message
    assert "set SCAD_MAX_CALLS to raise it" in err.message and err.line == 1
    assert run(recursive(1200), Limits(calls=1300)).nodes
    err = located("function f(n) = n <= 0 ? 0 : 1 + f(n - 1);\nx = f(50);", Limits(calls=20))
    assert "more than 20 nested" in err.message and err.line == 1


class SteppingClock:
    """A clock that advances one second each time it is read."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        self.now += 1.0
        return self.now


def test_time_limit_while_evaluating_is_located() -> None:
    err = located(
        "for (i = [0 : 1e5]) translate([i, 0, 0]) cube(1);", Limits(seconds=5), SteppingClock()
    )
    assert (
        err.message == "out of time while evaluating (limit 5 s; set SCAD_TIME_LIMIT to raise it)"
    )
    assert err.line == 1


def test_time_limit_while_parsing_is_located() -> None:
    src = "".join(
        f"module m{i}(a = {i}) {{ translate([a, 0, 0]) cube(a + 1); }}\n" for i in range(40)
    )
    err = located(src, Limits(seconds=5), SteppingClock())
    assert err.message.startswith("out of time while parsing (limit 5 s")
    assert 1 <= err.line <= 40


# ---- nesting ---------------------------------------------------------------------------


def chained_translates(n: int) -> str:
    return "translate([0, 0, 1]) " * n + "cube(1);"


def test_3000_nested_translates_fail_fast_at_the_limit() -> None:
    err = located(chained_translates(3000))
    assert err.message.startswith("nesting too deep: 1,001 levels of brackets and module instances")
    assert "(limit 1,000; set SCAD_MAX_DEPTH to raise it)" in err.message
    # the 1,000th translate is 1,000 deep; its vector's bracket is the first token beyond
    assert (err.line, err.column) == (1, 21 * 999 + 11)


def test_nesting_within_the_limit_builds() -> None:
    limits = Limits(depth=250)
    (node,) = run(chained_translates(240), limits).nodes
    depth = 0
    while isinstance(node, csg.Transform):
        depth, node = depth + 1, node.children[0]
    assert depth == 240 and isinstance(node, csg.Cube)
    nested = "union() {" * 240 + "cube(1);" + "}" * 240
    shape, _ = build(run(nested, limits).nodes)
    assert shape.volume() == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("src", "about"),
    [
        ("for (i = [1.7976931348623157e308 : 2]) cube(1);", "about 1.79e+308"),  # swapped
        ("for (i = [-1e308 : 1e308]) cube(1);", "about 2.00e+308"),
        ("x = [for (i = [0 : 1e-320 : 1]) i];", "about 1.00e+320"),
    ],
)
def test_ranges_beyond_the_floats_are_too_many_elements(src: str, about: str) -> None:
    """A range whose (end - begin) / step overflows to inf (found by the .scad fuzz kind's
    edge literals) raised OverflowError converting inf to int: a traceback. It is counted
    exactly and refused by the elements limit."""
    err = located(src)
    assert err.message.startswith(f"range has too many elements ({about})"), err.message
    assert Range(-1e308, 1.0, 1e308).count() == int(Fraction(1e308) * 2) + 1
    assert Range(0.0, 1.0, 10.0).count() == 11


@pytest.mark.parametrize(
    ("src", "where"),
    [
        ("x = " + "-" * 2000 + "1;\ncube(1);", (1, 5)),  # an assignment's expression
        ("x = 1" + " + 1" * 2000 + ";\ncube(1);", (1, 5)),  # a left-deep operator chain
        ("cube(1);\ncube(" + "!" * 2000 + "true);", (2, 1)),  # an instance's argument
        ("module m() cube(" + "-" * 2000 + "1);\nm();", (1, 12)),  # inside a module's body
    ],
)
def test_an_expression_deeper_than_the_stack_is_a_located_error(
    src: str, where: tuple[int, int], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Unary operators and operator chains nest without brackets (``check_nesting`` does
    not see them): 200,000 of them parsed, then ran the evaluator out of stack and gave
    "recursion too deep (expression nesting)" with no file, line or column. The stack is
    made small here (3,000 frames: enough to parse 2,000 levels, not to evaluate them)."""
    monkeypatch.setattr(Budget, "recursion_limit", lambda self: 3000)
    err = located(src)
    assert err.message == "expression nested too deeply: the interpreter's stack ran out"
    assert (err.line, err.column) == where


def count_calls(src: str, limits: Limits) -> Counter:
    """Calls of every Python and C function while evaluating and meshing ``src``."""
    counts: Counter = Counter()

    def profile(frame, event, arg) -> None:
        if event == "call":
            counts[(frame.f_code.co_filename, frame.f_code.co_firstlineno)] += 1
        elif event == "c_call":
            counts[getattr(arg, "__qualname__", repr(arg))] += 1

    threading.setprofile(profile)
    sys.setprofile(profile)
    try:
        build(evaluate_source(src, "t.scad", budget=Budget(limits)).nodes)
    finally:
        sys.setprofile(None)
        threading.setprofile(None)
    return counts


NESTING_FORMS = {
    "chained translates": chained_translates,
    "nested blocks, variables and $fn used innermost": lambda n: (
        "s = 2; $fn = 8;\n" + "union() { translate([0, 0, 1]) {" * n + "sphere(s);" + "}}" * n
    ),
    "recursive module": recursive,
}


@pytest.mark.parametrize("form", sorted(NESTING_FORMS))
def test_work_is_linear_in_nesting_depth(form: str) -> None:
    """Doubling the depth at most doubles the calls of every function (parse, evaluation,
    meshing): nothing is re-walked per level. (Before: the parser's end positions and
    every module and variable lookup walked the whole chain above them.)"""
    make = NESTING_FORMS[form]
    limits = Limits(depth=500)
    small, large = count_calls(make(40), limits), count_calls(make(80), limits)
    superlinear = {k: (small[k], n) for k, n in large.items() if n > 2 * small[k] + 8}
    assert not superlinear, superlinear


# ---- found by the fuzz harness ---------------------------------------------------------


@pytest.mark.parametrize(
    "src",
    [
        "use <a\nb.scad>\ncube(1);",
        'assert(false, "two\\nlines");',
        'color("re\\nd") cube(1);',
        "include <x\x00y.scad>\ncube(1);",
    ],
)
def test_errors_quoting_line_breaks_stay_one_line(src: str) -> None:
    err = located(src)
    assert "\n" not in str(err) and "\x00" not in str(err)
    assert "\\n" in str(err) or "\\x00" in str(err)


def test_lookup_of_a_non_finite_key_is_undef() -> None:
    """OpenSCAD 2021.01 warns and returns undef; it raised ValueError (max of nothing)."""
    result = run("echo(lookup(0/0, [[0, 1], [1, 2]]), lookup(1/0, [[0, 1], [1, 2]])); cube(1);")
    assert result.echoes == ("ECHO: undef, undef",)


def test_lookup_with_nan_keys_in_the_table_as_openscad() -> None:
    """The values OpenSCAD 2021.01 echoes for these (a nan table key raised ValueError)."""
    tables = (
        "lookup(1, [[0/0, 0]]), lookup(1, [[0/0, 0], [2, 5]]), "
        "lookup(1, [[0, 1], [0/0, 7], [2, 5]]), lookup(3, [[0, 1], [0/0, 7], [2, 5]]), "
        "lookup(1, [[0, 1], [2, 1/0]])"
    )
    assert run(f"echo({tables});").echoes == ("ECHO: nan, nan, 3, 5, inf",)


@pytest.mark.parametrize("twist", ["1e-300", "1e-160"])
@pytest.mark.parametrize("scale", ["1", "0.5", "[0.5, 0.7]"])
def test_tiny_twist_extrudes(twist: str, scale: str) -> None:
    """A tiny twist overflowed the helix length (OverflowError)."""
    nodes = run(f"linear_extrude(height = 10, twist = {twist}, scale = {scale}) square(5);").nodes
    shape, _ = build(nodes)
    assert shape.volume() > 0
