"""The OpenSCAD evaluator: language semantics, CSG produced, errors, the SM-465 model.

Tests marked with the ``openscad`` binary compare against OpenSCAD 2021.01 itself (its
``.echo`` output, and its ``.csg`` export, which is OpenSCAD code with every ``$fn``/``$fa``/
``$fs`` written out, evaluated back with our interpreter); they skip when it is absent.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import random
from collections.abc import Callable
from pathlib import Path

import pytest

from geometry.errors import ScadError
from geometry.openscad import csg
from geometry.openscad.evaluator import EvalResult, evaluate_file, evaluate_source
from geometry.openscad.transforms import cos_degrees, sin_degrees
from tests.geometry.openscad.reference import needs_openscad, openscad_export

HERE = Path(__file__).resolve().parent
FIXTURES = HERE / "scad"
DIFF_FIXTURES = sorted((FIXTURES / "diff").glob("*.scad"))
REPO = HERE.parents[2]
MODEL_FILES = [REPO / "scad" / "sm465_assembled.scad", REPO / "scad" / "sm465_apart.scad"]


def run(src: str) -> EvalResult:
    """Evaluate a source snippet."""
    return evaluate_source(src, "t.scad", base_dir=FIXTURES)


def nodes(src: str) -> tuple[csg.Node, ...]:
    """The top-level nodes of a snippet."""
    return run(src).nodes


def echoes(src: str) -> list[str]:
    """The echo lines of a snippet, without the ``ECHO: `` prefix."""
    return [line.removeprefix("ECHO: ") for line in run(src).echoes]


def echo1(expr: str) -> str:
    """What ``echo(expr)`` prints."""
    (line,) = echoes(f"echo({expr});")
    return line


def one(src: str) -> csg.Node:
    """The single top-level node of a snippet."""
    (node,) = nodes(src)
    return node


def tree_diff(a: object, b: object, path: str = "root") -> str | None:
    """First difference between two CSG trees (floats to OpenSCAD's 6 printed digits;
    ``src`` and ``Group.module`` ignored, as the .csg export has no module names)."""
    if type(a) is not type(b):
        return f"{path}: {type(a).__name__} != {type(b).__name__}"
    if isinstance(a, csg.Node):
        for f in dataclasses.fields(a):
            if f.name in ("src", "module"):
                continue
            if (
                isinstance(a, csg.LinearExtrude)
                and a.slices is not None
                and f.name in ("fn", "fa", "fs")
            ):
                continue  # the export omits $fn/$fa/$fs when slices is given
            found = tree_diff(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}")
            if found:
                return found
        return None
    if isinstance(a, tuple):
        if len(a) != len(b):
            return f"{path}: {len(a)} items != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            found = tree_diff(x, y, f"{path}[{i}]")
            if found:
                return found
        return None
    if isinstance(a, float):
        ok = math.isclose(a, b, rel_tol=1e-5, abs_tol=1e-6)
        return None if ok else f"{path}: {a!r} != {b!r}"
    return None if a == b else f"{path}: {a!r} != {b!r}"


def find_all(node: csg.Node, cls: type) -> list[csg.Node]:
    """Every node of a class in a tree (pre-order)."""
    found = [node] if isinstance(node, cls) else []
    for child in getattr(node, "children", ()):
        found.extend(find_all(child, cls))
    return found


def ident(matrix: csg.Matrix4) -> bool:
    """Whether a matrix is exactly the identity."""
    return matrix == tuple(tuple(1.0 if i == j else 0.0 for j in range(4)) for i in range(4))


ECHO_CASES = [
    ("1 + 2 * 3", "7"),
    ("7 / 2", "3.5"),
    ("-7 % 3", "-1"),
    ("7 % -3", "1"),
    ("5.5 % 2", "1.5"),
    ("2 ^ 10", "1024"),
    ("2 ^ 0.5", "1.41421"),
    ("1 / 0", "inf"),
    ("-1 / 0", "-inf"),
    ("0 / 0", "nan"),
    ("[1, 2] + [10, 20]", "[11, 22]"),
    ("[1, 2] + [1, 2, 3]", "[2, 4]"),
    ("[1, 2, 3] - [1, 1, 1]", "[0, 1, 2]"),
    ("-[1, [2, 3]]", "[-1, [-2, -3]]"),
    ("[1, 2, 3] * 2", "[2, 4, 6]"),
    ("2 * [1, 2, 3]", "[2, 4, 6]"),
    ("[1, 2, 3] / 2", "[0.5, 1, 1.5]"),
    ("6 / [1, 2, 3]", "[6, 3, 2]"),
    ("[1, 2, 3] * [4, 5, 6]", "32"),
    ("[[1, 2], [3, 4]] * [5, 6]", "[17, 39]"),
    ("[5, 6] * [[1, 2], [3, 4]]", "[23, 34]"),
    ("[[1, 2], [3, 4]] * [[5, 6], [7, 8]]", "[[19, 22], [43, 50]]"),
    ("[1, 2] * [1, 2, 3]", "undef"),
    ("true + 1", "undef"),
    ('"a" + "b"', "undef"),
    ("undef + 1", "undef"),
    ("1 < 2", "true"),
    ('"abc" < "abd"', "true"),
    ('1 < "a"', "undef"),
    ("[1, 2] == [1, 2]", "true"),
    ("[1, 2] == [1, 2, 3]", "false"),
    ("1 == true", "false"),
    ("undef == undef", "true"),
    ('"a" == "a"', "true"),
    ("1 != 2", "true"),
    ("true && 0", "false"),
    ("1 || 0", "true"),
    ("!0", "true"),
    ("![]", "true"),
    ('!""', "true"),
    ('!"a"', "false"),
    ('1 ? "y" : "n"', '"y"'),
    ('[] ? "y" : "n"', '"n"'),
    ('[0] ? "y" : "n"', '"y"'),
    ('undef ? "y" : "n"', '"n"'),
    ("[0:3]", "[0 : 1 : 3]"),
    ("[0:0.5:2]", "[0 : 0.5 : 2]"),
    ("[3:1]", "[1 : 1 : 3]"),
    ("[for (i = [0:3]) i * i]", "[0, 1, 4, 9]"),
    ("[for (i = [3:1]) i]", "[1, 2, 3]"),
    ("[for (i = [0:0.1:0.3]) i]", "[0, 0.1, 0.2, 0.3]"),
    ("[for (i = [5:-2:0]) i]", "[5, 3, 1]"),
    ("[for (i = [0:1:-1]) i]", "[]"),
    ("[for (i = [0:2], j = [0:1]) [i, j]]", "[[0, 0], [0, 1], [1, 0], [1, 1], [2, 0], [2, 1]]"),
    ("[for (i = [0:3], a = i * 10) a]", "[0, 10, 20, 30]"),
    ("[for (i = [0:5]) if (i % 2 == 0) i]", "[0, 2, 4]"),
    ("[for (i = [0:5]) if (i % 2 == 0) i else -i]", "[0, -1, 2, -3, 4, -5]"),
    ("[for (i = [0:2]) let(a = i * 2, b = a + 1) [a, b]]", "[[0, 1], [2, 3], [4, 5]]"),
    ("[for (i = [0:2]) each [i, i]]", "[0, 0, 1, 1, 2, 2]"),
    ("[each [1, 2], each [0:2], 9]", "[1, 2, 0, 1, 2, 9]"),
    ('[for (x = "abc") x]', '["a", "b", "c"]'),
    ("[for (x = 5) x]", "[5]"),
    ("[for (x = undef) x]", "[]"),
    ("[for (i = 0; i < 4; i = i + 1) i]", "[0, 1, 2, 3]"),
    ("[for (i = 0, j = 10; i < 3; i = i + 1, j = j - 1) [i, j]]", "[[0, 10], [1, 9], [2, 8]]"),
    ("let(a = 2, b = a * 3) [a, b]", "[2, 6]"),
    ("[1, 2, 3][1]", "2"),
    ("[1, 2, 3][5]", "undef"),
    ("[1, 2, 3][-1]", "undef"),
    ("[1, 2, 3][1.7]", "2"),
    ('"hello"[1]', '"e"'),
    ("[1, 2, 3].x", "1"),
    ("[1, 2, 3].y", "2"),
    ("[1, 2, 3].z", "3"),
    ("[1, 2].z", "undef"),
    ("len([1, 2, 3])", "3"),
    ('len("abcd")', "4"),
    ("len(5)", "undef"),
    ("concat([1, 2], [3], 4, [[5]])", "[1, 2, 3, 4, [5]]"),
    ("norm([3, 4])", "5"),
    ("norm([1, 2, 2])", "3"),
    ("cross([1, 0, 0], [0, 1, 0])", "[0, 0, 1]"),
    ("cross([1, 2], [3, 4])", "-2"),
    ("floor(-1.5)", "-2"),
    ("ceil(-1.5)", "-1"),
    ("round(-2.5)", "-3"),
    ("round(2.5)", "3"),
    ("round(0.49999999999999994)", "0"),
    ("abs(-3)", "3"),
    ("sign(-2)", "-1"),
    ("sign(0)", "0"),
    ("min(3, 1, 2)", "1"),
    ("min([4, 2, 8])", "2"),
    ("max(3, 1, 2)", "3"),
    ("max([4, 2, 8])", "8"),
    ("min(4)", "4"),
    ("max([])", "undef"),
    ("sqrt(16)", "4"),
    ("sqrt(-1)", "nan"),
    ("pow(2, 10)", "1024"),
    ("exp(1)", "2.71828"),
    ("ln(10)", "2.30259"),
    ("log(1000)", "3"),
    ("log(2, 8)", "3"),
    ("sin(30)", "0.5"),
    ("cos(60)", "0.5"),
    ("sin(45) == sqrt(2) / 2", "true"),
    ("sin(10)", "0.173648"),
    ("cos(10)", "0.984808"),
    ("tan(45)", "1"),
    ("tan(90)", "inf"),
    ("tan(30)", "0.57735"),
    ("tan(135)", "-1"),
    ("asin(0.5)", "30"),
    ("acos(0.5)", "60"),
    ("atan(1)", "45"),
    ("atan2(1, 1)", "45"),
    ("atan2(-1, 0)", "-90"),
    ("sin(-90)", "-1"),
    ("cos(180)", "-1"),
    ("sin(1e10)", "-0.984808"),
    ('str("a", 1, [1, "b"], undef, true, 2.5)', '"a1[1, "b"]undeftrue2.5"'),
    ("str(1/3)", '"0.333333"'),
    ("str([0:2])", '"[0 : 1 : 2]"'),
    ('str("x")', '"x"'),
    ("chr(65)", '"A"'),
    ("chr([72, 105])", '"Hi"'),
    ('ord("A")', "65"),
    ("lookup(1.5, [[1, 10], [2, 20]])", "15"),
    ("lookup(0, [[1, 10], [2, 20]])", "10"),
    ("lookup(5, [[1, 10], [2, 20]])", "20"),
    ("lookup(2.5, [[1, 10], [2, 20], [3, 40]])", "30"),
    ("is_undef(undef)", "true"),
    ("is_num(1)", "true"),
    ('is_num("1")', "false"),
    ("is_bool(false)", "true"),
    ('is_string("s")', "true"),
    ("is_list([])", "true"),
    ("version()", "[2021, 1, 0]"),
    ("version_num()", "2.02101e+7"),
    ("PI", "3.14159"),
    ("1e-7", "1e-7"),
    ("123456789", "1.23457e+8"),
    ("1234567", "1.23457e+6"),
    ("0.000123456", "0.000123456"),
    ("100000", "100000"),
    ("1000000", "1e+6"),
    ("-0", "0"),
    ("1.5e300 * 1e300", "inf"),
    ('"quote\\"d\\\\"', '"quote"d\\"'),
    ('"\\x41\\u00e9"', '"Aé"'),
    ("undef", "undef"),
    ("true", "true"),
    ("false", "false"),
    ("[]", "[]"),
    ('[[1, [2]], "s"]', '[[1, [2]], "s"]'),
    ("(function(x) x * 2)(21)", "42"),
    ("let(f = function(x, y = 3) x + y) f(1)", "4"),
    ("let(f = function(n) n <= 1 ? 1 : n * f(n - 1)) 0", "0"),
    ("$fn", "0"),
    ("$fa", "12"),
    ("$fs", "2"),
    ("$t", "0"),
]


# ---- expressions -----------------------------------------------------------------------


@pytest.mark.parametrize(("expr", "expected"), ECHO_CASES)
def test_expression_echo(expr: str, expected: str) -> None:
    assert echo1(expr) == expected


@needs_openscad
def test_expression_table_matches_openscad(tmp_path: Path) -> None:
    src = tmp_path / "exprs.scad"
    src.write_text("".join(f"echo({expr});\n" for expr, _ in ECHO_CASES))
    theirs = [
        line.removeprefix("ECHO: ")
        for line in openscad_export(src, ".echo", tmp_path).splitlines()
        if line.startswith("ECHO: ")
    ]
    assert theirs == [expected for _, expected in ECHO_CASES]


def test_echo_named_arguments_and_stderr(capsys: pytest.CaptureFixture[str]) -> None:
    result = run('echo("a", 5, x = [1, 2]);')
    assert result.echoes == ('ECHO: "a", 5, x = [1, 2]',)
    assert 'ECHO: "a", 5, x = [1, 2]' in capsys.readouterr().err


def test_exact_trig_at_special_angles() -> None:
    for a in range(-720, 721, 30):
        for f, ref in ((sin_degrees, math.sin), (cos_degrees, math.cos)):
            assert f(a) == pytest.approx(ref(math.radians(a)), abs=1e-15)
    assert sin_degrees(180) == 0.0 and cos_degrees(90) == 0.0 and cos_degrees(270) == 0.0
    assert sin_degrees(30) == 0.5 and cos_degrees(60) == 0.5 and sin_degrees(-90) == -1.0
    assert echo1("sin(180) == 0 && cos(90) == 0 && sin(30) == 0.5") == "true"


def test_number_formatting() -> None:
    assert echoes("echo(1/3, 1e-7, 123456789, -0, 1e21, 2.5e-5);") == [
        "0.333333, 1e-7, 1.23457e+8, 0, 1e+21, 2.5e-5"
    ]


def test_strings_escapes_and_indexing() -> None:
    assert echo1('len("a\\tb")') == "3"
    assert echo1('"abc"[2]') == '"c"'
    assert echo1('str("x", 1.5, [1, "y"])') == '"x1.5[1, "y"]"'


def test_function_literals_and_recursion() -> None:
    assert echo1("let(f = function(x) x * 2) f(4)") == "8"
    src = "function fib(n) = n < 2 ? n : fib(n - 1) + fib(n - 2); echo(fib(15));"
    assert echoes(src) == ["610"]


def test_deep_but_legal_recursion() -> None:
    src = "function down(n) = n == 0 ? 0 : 1 + down(n - 1); echo(down(900));"
    assert echoes(src) == ["900"]


def test_range_inclusive_end_with_float_tolerance() -> None:
    assert echo1("len([for (x = [0:0.1:1]) x])") == "11"
    assert echo1("[for (x = [0:0.25:1]) x]") == "[0, 0.25, 0.5, 0.75, 1]"
    assert echo1("len([for (x = [0:1/3:1]) x])") == "4"


def test_echo_and_assert_expressions() -> None:
    assert echoes('x = echo("side") 5; echo(x);') == ['"side"', "5"]
    assert echoes("y = assert(true) 3; echo(y);") == ["3"]


# ---- scopes, modules, functions ----------------------------------------------------------


def test_last_assignment_wins_for_whole_scope() -> None:
    assert echoes("a = 1; echo(a); a = 2; echo(a);") == ["2", "2"]
    assert echoes("a = 1; b = a; a = 2; echo(b);") == ["2"]


def test_assignments_run_before_instantiations() -> None:
    assert echoes("echo(v); v = 4;") == ["4"]


def test_separate_namespaces() -> None:
    src = "f = 3; function f(x) = x + 1; module f() echo(m = f(f)); f();"
    assert echoes(src) == ["m = 4"]


def test_lexical_variable_scope_in_modules() -> None:
    src = "x = 1; module m() echo(x); module n() { x = 2; m(); } n();"
    assert echoes(src) == ["1"]


def test_module_arguments() -> None:
    src = """module m(a, b = 2, c = a0) echo(a = a, b = b, c = c);
             a0 = 9; m(1); m(1, 3); m(b = 5, a = 4); m();"""
    assert echoes(src) == [
        "a = 1, b = 2, c = 9",
        "a = 1, b = 3, c = 9",
        "a = 4, b = 5, c = 9",
        "a = undef, b = 2, c = 9",
    ]


def test_defaults_evaluate_in_definition_scope() -> None:
    src = "c = 10; module p(v = c) echo(v); module q() { c = 20; p(); } q();"
    assert echoes(src) == ["10"]


def test_local_assignments_and_parameter_shadowing() -> None:
    assert echoes("module m(x) { x = x + 1; echo(x); } m(1);") == ["2"]


def test_nested_function_and_module_definitions() -> None:
    src = """module outer(r) {
                 function twice(t) = 2 * t + r;
                 module inner(v) cube(twice(v));
                 inner(1);
             }
             outer(10);"""
    (group,) = nodes(src)
    assert isinstance(group, csg.Group) and group.module == "outer"
    (inner,) = group.children
    assert inner == csg.Group((csg.Cube((12.0, 12.0, 12.0)),), module="inner")


def test_nested_definitions_are_local() -> None:
    with pytest.raises(ScadError, match="unknown function 'g'"):
        run("module m() { function g() = 1; } m(); echo(g());")


def test_special_variables_are_dynamic() -> None:
    src = """module j() echo(jfn = $fn);
             module jj() { $fn = 7; j(); }
             jj();
             function f() = $fn;
             module ff() { $fn = 9; echo(f()); }
             ff(); echo($fn, $fa, $fs, $t);"""
    assert echoes(src) == ["jfn = 7", "9", "0, 12, 2, 0"]


def test_special_variables_reach_children() -> None:
    src = "module k() { $fn = 6; children(); } k() circle(1);"
    (group,) = nodes(src)
    (children_group,) = group.children
    assert children_group.children == (csg.Circle(1.0, 6),)


def test_dollar_arguments_on_builtins_reach_children() -> None:
    (t,) = nodes("translate([0, 0, 0], $fn = 5) circle(1);")
    assert t.children == (csg.Circle(1.0, 5),)


def test_children_forms() -> None:
    src = """module c2() { echo(n = $children); children(1); children(0); }
             c2() { cube(1); x = 1; sphere(x); cylinder(); }"""
    result = run(src)
    assert result.echoes == ("ECHO: n = 3",)
    (group,) = result.nodes
    assert group.children == (csg.Sphere(1.0, 5), csg.Cube((1.0, 1.0, 1.0)))


def test_children_all_is_a_group_and_vector_index() -> None:
    (all_group,) = nodes("module a() children(); a() { cube(2); sphere(2); }")
    assert all_group.children == (csg.Group((csg.Cube((2.0,) * 3), csg.Sphere(2.0, 7))),)
    (pick,) = nodes("module p() children([0, 2]); p() { cube(3); sphere(3); cube(4); }")
    assert pick.children == (csg.Group((csg.Cube((3.0,) * 3), csg.Cube((4.0,) * 3))),)


def test_children_passed_through_nested_modules() -> None:
    src = """module inner() children();
             module outer() inner() children();
             outer() cube(1);"""
    (outer,) = nodes(src)
    cubes = find_all(outer, csg.Cube)
    assert cubes == [csg.Cube((1.0, 1.0, 1.0))]


def test_include_runs_top_level_and_use_imports_only_definitions() -> None:
    src = """include <include_lib.scad>
             use <use_lib.scad>
             echo(lib_f(1), inc_var);
             lib_m();"""
    result = run(src)
    assert result.echoes == ('ECHO: "include_lib top level"', "ECHO: 8, 3")
    assert result.nodes == (
        csg.Cube((3.0, 3.0, 3.0)),
        csg.Group((csg.Cube((7.0, 7.0, 7.0)),), module="lib_m"),
    )
    names = {p.name for p in result.files}
    assert {"include_lib.scad", "use_lib.scad"} <= names


def test_use_does_not_export_variables() -> None:
    with pytest.raises(ScadError, match="unknown variable 'lib_var'") as info:
        evaluate_file(FIXTURES / "use_hides_vars.scad")
    assert info.value.line == 2


def test_include_paths_are_relative_to_the_including_file() -> None:
    result = run("include <sub/inner.scad>\ninner_m();")
    (group,) = result.nodes
    assert group.children[0].matrix[0][3] == 42.0
    assert {"inner.scad", "deeper.scad"} <= {p.name for p in result.files}


def test_evaluate_file_reports_every_file_read() -> None:
    result = evaluate_file(FIXTURES / "diff" / "include_use.scad")
    names = [p.name for p in result.files]
    assert names[0] == "include_use.scad"
    assert set(names) == {
        "include_use.scad",
        "include_lib.scad",
        "use_lib.scad",
        "inner.scad",
        "deeper.scad",
    }
    assert all(p.is_absolute() for p in result.files)


# ---- control structures ------------------------------------------------------------------


def test_for_makes_a_group_of_iterations() -> None:
    (group,) = nodes("for (i = [0:2]) translate([i, 0, 0]) cube(1);")
    assert isinstance(group, csg.Group) and group.module is None
    assert [t.matrix[0][3] for t in group.children] == [0.0, 1.0, 2.0]


def test_for_with_several_variables_nests() -> None:
    (group,) = nodes("for (i = [0:1], j = [5, 6]) translate([i, j, 0]) cube(1);")
    assert [(t.matrix[0][3], t.matrix[1][3]) for t in group.children] == [
        (0.0, 5.0),
        (0.0, 6.0),
        (1.0, 5.0),
        (1.0, 6.0),
    ]


def test_for_over_empty_is_an_empty_group() -> None:
    assert nodes("for (i = []) cube(1);") == (csg.Group(()),)


def test_intersection_for() -> None:
    (node,) = nodes("intersection_for (i = [1, 2]) cube(i);")
    assert node == csg.Boolean("intersection", (csg.Cube((1.0,) * 3), csg.Cube((2.0,) * 3)))


def test_if_else() -> None:
    assert nodes("if (1 > 0) cube(1); else sphere(1);") == (csg.Group((csg.Cube((1.0,) * 3),)),)
    assert nodes("if (0) cube(1); else sphere(1);") == (csg.Group((csg.Sphere(1.0, 5),)),)


def test_untaken_if_produces_no_node() -> None:
    (diff,) = nodes("difference() { if (false) cube(5); sphere(1); }")
    assert diff.children == (csg.Sphere(1.0, 5),)


def test_let_statement() -> None:
    assert nodes("let (a = 2, b = a + 1) cube(b);") == (csg.Group((csg.Cube((3.0,) * 3),)),)


def test_list_comprehension_with_scalar_binding() -> None:
    src = "n = 4; echo([for (i = [0:n - 1], a = i * 360 / n) [round(cos(a)), round(sin(a))]]);"
    assert echoes(src) == ["[[1, 0], [0, 1], [-1, 0], [0, -1]]"]


def test_modifiers() -> None:
    assert nodes("*cube(1); %cube(2); #cube(3);") == (csg.Cube((3.0,) * 3),)
    assert nodes("cube(1); !sphere(2); cube(3);") == (csg.Sphere(2.0, 7),)
    assert echoes('%echo("background still runs");') == ['"background still runs"']
    assert echoes('*echo("disabled does not");') == []


def test_echo_and_assert_statements_make_no_geometry() -> None:
    assert nodes('echo("x"); assert(true); cube(1);') == (csg.Cube((1.0,) * 3),)


def test_module_instance_is_a_named_group() -> None:
    (g,) = nodes("module part() { cube(1); sphere(1); } part();")
    assert g == csg.Group((csg.Cube((1.0,) * 3), csg.Sphere(1.0, 5)), module="part")
    assert g.src == csg.SourceRef("t.scad", 1, 39)


def test_top_level_block_keeps_all_statements() -> None:
    assert nodes("{ a = 2; cube(a); sphere(a); }") == (csg.Cube((2.0,) * 3), csg.Sphere(2.0, 7))


def test_child_block_assignments() -> None:
    (t,) = nodes("translate([0, 0, 1]) { a = 2; cube(a); }")
    assert t.children == (csg.Cube((2.0,) * 3),)


# ---- primitives ----------------------------------------------------------------------------


def test_cube_forms() -> None:
    assert one("cube(5);") == csg.Cube((5.0, 5.0, 5.0))
    assert one("cube([1, 2, 3], center = true);") == csg.Cube((1.0, 2.0, 3.0), True)
    assert one("cube();") == csg.Cube((1.0, 1.0, 1.0))


def test_cylinder_forms() -> None:
    assert one("cylinder(10, 5);") == csg.Cylinder(10.0, 5.0, 1.0, 16)
    assert one("cylinder(h = 2, d = 4);") == csg.Cylinder(2.0, 2.0, 2.0, 7)
    assert one("cylinder(h = 2, r = 3, d1 = 8);") == csg.Cylinder(2.0, 4.0, 3.0, 13)
    assert one("cylinder(h = 3, d1 = 2, d2 = 6, $fn = 5, center = true);") == csg.Cylinder(
        3.0, 1.0, 3.0, 5, True
    )
    assert one("cylinder(h = 1, r1 = 60, r2 = 54);").fragments == 30


def test_sphere_circle_square() -> None:
    assert one("sphere(d = 5);") == csg.Sphere(2.5, 8)
    assert one("sphere(10, $fn = 12);") == csg.Sphere(10.0, 12)
    assert one("circle(d = 3, $fs = 0.1);") == csg.Circle(1.5, 30)
    assert one("circle(1e-7);") == csg.Circle(1e-7, 3)
    assert one("square([2, 3], true);") == csg.Square((2.0, 3.0), True)
    assert one("square(4);") == csg.Square((4.0, 4.0))


def test_polygon_and_polyhedron() -> None:
    assert one("polygon([[0, 0], [1, 0], [0, 1]]);") == csg.Polygon(
        ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0))
    )
    poly = one(
        "polygon(points = [[0,0],[4,0],[4,4],[1,1],[2,1],[1,2]], paths = [[0,1,2],[3,4,5]]);"
    )
    assert poly.paths == ((0, 1, 2), (3, 4, 5))
    ph = one(
        "polyhedron(points = [[0,0,0],[1,0,0],[0,1,0],[0,0,1]], "
        "faces = [[0,1,2],[0,3,1],[0,2,3],[1,3,2]]);"
    )
    assert ph.faces[1] == (0, 3, 1) and ph.points[3] == (0.0, 0.0, 1.0)
    tri = one("polyhedron(points = [[0,0,0],[1,0,0],[0,1,0]], triangles = [[0,1,2]]);")
    assert tri.faces == ((0, 1, 2),)


# ---- transforms and operations ------------------------------------------------------------


def test_translate_and_scale_matrices() -> None:
    t = one("translate([1, 2, 3]) cube(1);")
    assert t.matrix == (
        (1.0, 0.0, 0.0, 1.0),
        (0.0, 1.0, 0.0, 2.0),
        (0.0, 0.0, 1.0, 3.0),
        (0.0, 0.0, 0.0, 1.0),
    )
    assert one("translate([1, 2]) cube(1);").matrix[2][3] == 0.0
    s = one("scale([2, 3]) cube(1);")
    assert [s.matrix[i][i] for i in range(4)] == [2.0, 3.0, 1.0, 1.0]
    assert [one("scale(2) cube(1);").matrix[i][i] for i in range(3)] == [2.0, 2.0, 2.0]


def test_rotate_vector_is_rz_ry_rx() -> None:
    m = one("rotate([10, 20, 30]) cube(1);").matrix

    def rot(axis: int, deg: float) -> list[list[float]]:
        c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        r = [[1.0 if a == b else 0.0 for b in range(3)] for a in range(3)]
        r[i][i], r[i][j], r[j][i], r[j][j] = c, -s, s, c
        return r

    def mul(a: list[list[float]], b: list[list[float]]) -> list[list[float]]:
        return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]

    expected = mul(rot(2, 30), mul(rot(1, 20), rot(0, 10)))
    for i in range(3):
        for j in range(3):
            assert m[i][j] == pytest.approx(expected[i][j], abs=1e-15)


def test_rotate_exact_quarter_turns() -> None:
    m = one("rotate([0, 90, 0]) cube(1);").matrix
    assert m == (
        (0.0, 0.0, 1.0, 0.0),
        (0.0, 1.0, 0.0, 0.0),
        (-1.0, 0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0, 1.0),
    )


def test_rotate_scalar_and_axis_angle() -> None:
    z = one("rotate(90) cube(1);").matrix
    assert z[0][:3] == (0.0, -1.0, 0.0) and z[1][:3] == (1.0, 0.0, 0.0)
    m = one("rotate(a = 120, v = [1, 1, 1]) cube(1);").matrix
    # a third of a turn about the diagonal permutes the axes: x -> y -> z -> x
    for i, j in ((1, 0), (2, 1), (0, 2)):
        assert m[i][j] == pytest.approx(1.0, abs=1e-15)


def test_mirror_and_multmatrix() -> None:
    m = one("mirror([1, 0, 0]) cube(1);").matrix
    assert [m[i][i] for i in range(4)] == [-1.0, 1.0, 1.0, 1.0]
    mm = one("multmatrix([[1, 0, 0, 5], [0, 1, 0, 6], [0, 0, 1, 7]]) cube(1);").matrix
    assert mm[0][3] == 5.0 and mm[2][3] == 7.0 and mm[3] == (0.0, 0.0, 0.0, 1.0)


def test_color_forms() -> None:
    assert one('color("red") cube(1);').rgba == (1.0, 0.0, 0.0, 1.0)
    assert one('color("#c4ba21") cube(1);').rgba == pytest.approx(
        (196 / 255, 186 / 255, 33 / 255, 1.0)
    )
    assert one('color("green", 0.5) cube(1);').rgba == pytest.approx((0, 128 / 255, 0, 0.5))
    assert one("color([0.5, 0.5, 1.0, 0.45]) cube(1);").rgba == (0.5, 0.5, 1.0, 0.45)
    assert one("color(c = [1, 1, 0], alpha = 0.25) cube(1);").rgba == (1.0, 1.0, 0.0, 0.25)
    assert one('color("gray") cube(1);').rgba == pytest.approx((128 / 255,) * 3 + (1.0,))
    assert isinstance(one("color() cube(1);"), csg.Group)


def test_booleans_hull_render_group() -> None:
    d = one("difference() { cube(3); sphere(2); }")
    assert d.op == "difference" and len(d.children) == 2
    assert one("union() cube(1);").op == "union"
    assert one("intersection() { cube(1); cube(2); }").op == "intersection"
    assert isinstance(one("hull() { cube(1); sphere(1); }"), csg.Hull)
    assert one("render() cube(2);") == csg.Group((csg.Cube((2.0,) * 3),))
    assert one("group() cube(2);") == csg.Group((csg.Cube((2.0,) * 3),))


def test_linear_extrude() -> None:
    e = one("linear_extrude(height = 25, twist = 15) circle(3);")
    assert (e.height, e.twist, e.slices, e.scale, e.center) == (25.0, 15.0, None, (1.0, 1.0), False)
    assert (e.fn, e.fa, e.fs) == (0.0, 12.0, 2.0)
    e2 = one("linear_extrude(5, center = true, slices = 3.7, scale = 0.5, $fn = 16) square(1);")
    assert (e2.height, e2.center, e2.slices, e2.scale, e2.fn) == (5.0, True, 3, (0.5, 0.5), 16.0)
    assert one("linear_extrude() square(1);").height == 100.0
    assert one("linear_extrude(scale = [2, 3]) square(1);").scale == (2.0, 3.0)


def test_rotate_extrude_and_projection() -> None:
    r = one("rotate_extrude($fn = 24) translate([5, 0]) circle(1);")
    assert (r.angle, r.fn) == (360.0, 24.0) and isinstance(r.children[0], csg.Transform)
    assert one("rotate_extrude(angle = 90) square(1);").angle == 90.0
    assert one("rotate_extrude(angle = 400) square(1);").angle == 360.0
    assert one("projection(cut = true) sphere(1);").cut is True
    assert one("projection() sphere(1);").cut is False


# ---- errors ----------------------------------------------------------------------------------


def located(src: str) -> ScadError:
    """The ScadError a snippet raises."""
    with pytest.raises(ScadError) as info:
        run(src)
    return info.value


def test_error_syntax() -> None:
    err = located("cube(1);\nfoo(;\n")
    assert (err.file, err.line, err.column) == ("t.scad", 2, 5)
    assert "syntax error" in err.message
    assert str(err).startswith("t.scad:2:5: syntax error")


def test_error_unknown_module() -> None:
    err = located("cube(1);\n  frob(2);")
    assert (err.line, err.column, err.message) == (2, 3, "unknown module 'frob'")


def test_error_unknown_function() -> None:
    err = located("x = 1;\ny = nope(1);")
    assert (err.line, err.column, err.message) == (2, 5, "unknown function 'nope'")


def test_error_unknown_variable() -> None:
    err = located("cube(size = zz);")
    assert (err.line, err.column, err.message) == (1, 13, "unknown variable 'zz'")


def test_error_unknown_variable_inside_module_body() -> None:
    err = located("module m() {\n  cube(q);\n}\nm();")
    assert (err.line, err.column) == (2, 8)


def test_error_missing_include_file() -> None:
    with pytest.raises(ScadError, match="include file 'no_such_file.scad' not found") as info:
        evaluate_file(FIXTURES / "missing_include.scad")
    assert info.value.line == 2 and info.value.file.endswith("missing_include.scad")


def test_error_missing_use_file() -> None:
    with pytest.raises(ScadError, match="use file 'no_such_lib.scad' not found") as info:
        evaluate_file(FIXTURES / "missing_use.scad")
    assert info.value.line == 1


def test_error_missing_top_file(tmp_path: Path) -> None:
    with pytest.raises(ScadError, match="file not found"):
        evaluate_file(tmp_path / "nope.scad")


@pytest.mark.parametrize(
    "src",
    [
        'import("part.stl");',
        'surface(file = "h.dat");',
        'text("hi");',
        "offset(r = 1) square(1);",
        "minkowski() { cube(1); sphere(1); }",
        "resize([1, 2, 3]) cube(1);",
    ],
)
def test_error_unsupported_construct_named(src: str) -> None:
    err = located(src)
    name = src.split("(")[0]
    assert f"unsupported construct '{name}()'" in err.message
    assert (err.line, err.column) == (1, 1)


def test_error_unsupported_function_named() -> None:
    assert "unsupported function 'rands()'" in located("x = rands(0, 1, 1);").message


def test_error_runaway_function_recursion() -> None:
    err = located("function f(n) = f(n + 1);\nx = f(0);")
    assert "recursion too deep" in err.message and err.line == 1


def test_error_runaway_module_recursion() -> None:
    err = located("module m() m();\nm();")
    assert "recursion too deep" in err.message and (err.line, err.column) == (1, 12)


@pytest.mark.parametrize(
    ("src", "fragment"),
    [
        ('cube(size = "a");', "size must be"),
        ('cylinder(h = "x", r = 1);', "h must be a number"),
        ("sphere(r = [1]);", "r must be a number"),
        ('translate("a") cube(1);', "v must be a vector"),
        ("polygon(points = 5);", "points must be a vector"),
        ("cube(1, center = 1);", "center must be true or false"),
        ('color("notacolour") cube(1);', "unknown colour name"),
        ("cylinder(h = 1, radius = 5);", "unknown argument 'radius'"),
        ("cube(1, true, 3);", "too many positional arguments"),
        ("module m(a) cube(a); m(1, 2);", "too many arguments"),
        ("module m(a) cube(a); m(b = 1);", "unknown argument 'b'"),
        ("cube(1) sphere(1);", "does not take children"),
        ("module m() children(2); m() cube(1);", "index out of range"),
        ("for (i = [0:0:1]) cube(1);", "too many elements"),
    ],
)
def test_error_wrong_arguments(src: str, fragment: str) -> None:
    err = located(src)
    assert fragment in err.message and err.line == 1 and err.column is not None


def test_error_assert_failure_located() -> None:
    err = located('x = 1;\nassert(x > 2, "x too small");')
    assert (err.line, err.column) == (2, 1)
    assert err.message == "assertion 'x > 2' failed: x too small"


def test_error_assert_expression_failure_located() -> None:
    err = located("y = assert(false) 1;")
    assert err.line == 1 and "assertion" in err.message


def test_error_in_included_file_names_that_file(tmp_path: Path) -> None:
    (tmp_path / "lib.scad").write_text("module broken() {\n  nosuch();\n}\n")
    (tmp_path / "main.scad").write_text("include <lib.scad>\nbroken();\n")
    with pytest.raises(ScadError) as info:
        evaluate_file(tmp_path / "main.scad")
    assert info.value.file.endswith("lib.scad") and info.value.line == 2


# ---- against the OpenSCAD binary ------------------------------------------------------------


@needs_openscad
@pytest.mark.parametrize("path", DIFF_FIXTURES, ids=lambda p: p.stem)
def test_matches_openscad_csg_and_echo(path: Path, tmp_path: Path) -> None:
    ours = evaluate_file(path)
    csg_text = openscad_export(path, ".csg", tmp_path)
    reference = evaluate_source(csg_text, str(tmp_path / "ref.csg")).nodes
    assert tree_diff(ours.nodes, reference) is None
    theirs = [
        line
        for line in openscad_export(path, ".echo", tmp_path).splitlines()
        if line.startswith("ECHO: ")
    ]
    assert list(ours.echoes) == theirs


# ---- the SM-465 model --------------------------------------------------------------------


@pytest.fixture(scope="module")
def assembled() -> EvalResult:
    """The assembled SM-465 model, evaluated."""
    return evaluate_file(MODEL_FILES[0])


def test_model_has_three_bodies(assembled: EvalResult) -> None:
    assert len(assembled.nodes) == 3
    assert {p.name for p in assembled.files} == {"sm465_assembled.scad", "sm465_lib.scad"}
    assert assembled.echoes == ()


def test_model_mainshaft_placement(assembled: EvalResult) -> None:
    outer = assembled.nodes[0]
    assert isinstance(outer, csg.Transform)
    assert outer.matrix == (
        (1.0, 0.0, 0.0, -85.0),
        (0.0, 1.0, 0.0, 0.0),
        (0.0, 0.0, 1.0, 227.5),
        (0.0, 0.0, 0.0, 1.0),
    )
    (inner,) = outer.children
    assert isinstance(inner, csg.Transform)
    assert inner.matrix == (
        (0.0, 0.0, 1.0, 0.0),
        (0.0, 1.0, 0.0, 0.0),
        (-1.0, 0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0, 1.0),
    )
    (group,) = inner.children
    assert isinstance(group, csg.Group) and group.module == "primary_shaft_assembly"
    assert group.src is not None and group.src.file.endswith("sm465_assembled.scad")


def test_model_countershaft_and_case(assembled: EvalResult) -> None:
    t = assembled.nodes[1]
    assert t.matrix[0][3] == 165.0 and t.matrix[2][3] == 112.5
    r = t.children[0].matrix
    # rotate([0, 90, 180]) = Rz(180)·Ry(90), exactly: local +Z runs along world -X
    assert [row[:3] for row in r[:3]] == [(0.0, 0.0, -1.0), (0.0, -1.0, 0.0), (-1.0, 0.0, 0.0)]
    assert t.children[0].children[0].module == "secondary_shaft_assembly"
    case = assembled.nodes[2]
    assert isinstance(case, csg.Group) and case.module == "case"
    (color,) = case.children
    assert color.rgba == (0.5, 0.5, 1.0, 0.45)


def test_model_tooth_profiles(assembled: EvalResult) -> None:
    shaft = assembled.nodes[0].children[0].children[0]
    gears = [g for g in find_all(shaft, csg.Group) if g.module == "helical_gear"]
    assert len(gears) == 3
    for gear, r in zip(gears, (45.0, 53.0, 65.0), strict=True):
        (poly,) = find_all(gear, csg.Polygon)
        assert len(poly.points) == 100 and poly.paths is None
        radii = (0.9 * r, r, r, 0.9 * r)
        for i, (x, y) in enumerate(poly.points):
            a = 360 * i / 100
            assert (x, y) == (radii[i % 4] * cos_degrees(a), radii[i % 4] * sin_degrees(a))
            assert math.hypot(x, y) == pytest.approx(radii[i % 4], rel=1e-14)
            assert math.degrees(math.atan2(y, x)) % 360 == pytest.approx(a, abs=1e-9)
        (extrude,) = find_all(gear, csg.LinearExtrude)
        assert (extrude.height, extrude.twist, extrude.slices) == (25.0, 15.0, None)
    rings = [g for g in find_all(shaft, csg.Group) if g.module == "synchro_ring"]
    assert len(rings) == 4
    ring_poly = find_all(rings[0], csg.Polygon)[0]
    assert len(ring_poly.points) == 200 and ring_poly.points[0] == (45.0, 0.0)


def test_model_fragment_counts(assembled: EvalResult) -> None:
    shaft = assembled.nodes[0].children[0].children[0]
    collars = [g for g in find_all(shaft, csg.Group) if g.module == "collar"]
    assert len(collars) == 2
    for collar in collars:
        cylinders = find_all(collar, csg.Cylinder)
        assert [(c.r1, c.r2, c.h) for c in cylinders] == [
            (54.0, 60.0, 10.5),
            (48.0, 48.0, 9.0),
            (60.0, 54.0, 10.5),
        ]
        assert all(c.fragments == 30 for c in cylinders)
    (shaft_group,) = [g for g in find_all(shaft, csg.Group) if g.module == "shaft"]
    body, hole1, hole2 = find_all(shaft_group, csg.Cylinder)
    assert (body.r1, body.h, body.fragments) == (18.0, 330.0, 30)
    assert (hole1.r1, hole1.fragments, hole2.fragments) == (9.0, 29, 29)
    assert hole1.h == pytest.approx(33.0)
    bores = find_all(assembled.nodes[2], csg.Cylinder)
    assert len(bores) == 4 and all(c.fragments == 30 and c.center for c in bores)


def test_model_apart_view_placement() -> None:
    result = evaluate_file(MODEL_FILES[1])
    assert len(result.nodes) == 3
    outer = result.nodes[0]
    assert outer.matrix[0][3] == -100.0 and outer.matrix[2][3] == 347.5
    rot = outer.children[0].matrix
    c, s = math.cos(math.radians(115)), math.sin(math.radians(115))
    assert rot[0][0] == pytest.approx(c, abs=1e-15) and rot[0][2] == pytest.approx(s, abs=1e-15)
    assert rot[2][0] == pytest.approx(-s, abs=1e-15)
    assert outer.children[0].children[0].module == "primary_shaft_assembly"


@needs_openscad
@pytest.mark.parametrize("path", MODEL_FILES, ids=lambda p: p.stem)
def test_model_matches_openscad_csg(path: Path, tmp_path: Path) -> None:
    reference = evaluate_source(
        openscad_export(path, ".csg", tmp_path), str(tmp_path / "ref.csg")
    ).nodes
    assert tree_diff(evaluate_file(path).nodes, reference) is None


def test_deeply_nested_expression_evaluates() -> None:
    depth = 300
    assert echo1("(" * depth + "1 + 2" + ")" * depth) == "3"
    assert echo1("len(" + "[" * 100 + "]" * 100 + ")") == "1"


def test_assign_evaluates_in_the_caller() -> None:
    assert echoes("x = 1; assign(x = 5, y = x) echo(x, y);") == ["5, 1"]


def test_builtin_edge_cases() -> None:
    assert echo1('max([1, [2], "a", 3])') == "3"
    assert echo1('max(1, "a")') == "undef"
    assert echo1('ord("ab")') == "97"
    assert echo1("is_num(0/0)") == "false"
    assert echo1("[1, 2, 3] * [[1], [2], [3]]") == "[14]"


# ---- random expressions against the binary ---------------------------------------------------

_LEAVES = [
    "0",
    "1",
    "2",
    "-3",
    "0.5",
    "2.5",
    "1e3",
    "7",
    "0.1",
    "360",
    "45",
    "90",
    "30",
    "-0.25",
    "1/3",
    '"ab"',
    "true",
    "undef",
    "[1, 2, 3]",
    "[[1, 2], [3, 4]]",
    "[0:2]",
]
_FUN1 = [
    "floor",
    "ceil",
    "round",
    "abs",
    "sqrt",
    "sin",
    "cos",
    "tan",
    "asin",
    "acos",
    "atan",
    "exp",
    "ln",
    "log",
    "sign",
    "len",
    "norm",
    "str",
    "is_num",
    "is_list",
]
_FUN2 = ["atan2", "pow", "max", "min", "concat", "cross", "log", "lookup"]
_OPS = ["+", "-", "*", "/", "%", "^", "<", ">", "<=", ">=", "==", "!=", "&&", "||"]
_ITERS = ["[0:3]", "[1, 2]", "[0:0.5:2]", '"xy"']


def random_expression(rng: random.Random, depth: int) -> str:
    """A random OpenSCAD expression over numbers, strings, vectors, ranges and builtins."""
    r = rng.random()
    sub = functools.partial(random_expression, rng, depth - 1)
    if depth <= 0 or r < 0.25:
        return rng.choice(_LEAVES)
    if r < 0.45:
        return f"({sub()} {rng.choice(_OPS)} {sub()})"
    if r < 0.55:
        return "[" + ", ".join(sub() for _ in range(rng.randint(0, 3))) + "]"
    if r < 0.7:
        return f"{rng.choice(_FUN1)}({sub()})"
    if r < 0.8:
        return f"{rng.choice(_FUN2)}({sub()}, {sub()})"
    if r < 0.85:
        return f"({sub()} ? {sub()} : {sub()})"
    if r < 0.9:
        return f"-{sub()}"
    if r < 0.95:
        return f"[for (i = {rng.choice(_ITERS)}) {sub()}]"
    return f"{sub()}[{rng.choice(['0', '1', '2', '-1', '0.5'])}]"


@needs_openscad
@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_random_expressions_match_openscad(seed: int, tmp_path: Path) -> None:
    rng = random.Random(seed)
    exprs = [random_expression(rng, 4) for _ in range(300)]
    src = tmp_path / "random.scad"
    src.write_text("".join(f"echo({e});\n" for e in exprs))
    theirs = [
        line
        for line in openscad_export(src, ".echo", tmp_path).splitlines()
        if line.startswith("ECHO: ")
    ]
    ours = evaluate_file(src).echoes
    mismatches = [(e, m, t) for e, m, t in zip(exprs, ours, theirs, strict=True) if m != t]
    assert mismatches == []


# ---- random geometry against the binary ------------------------------------------------------


class _GeometryGen:
    """Random trees of primitives, transforms, colours, booleans and extrusions."""

    def __init__(self, seed: int) -> None:
        self.rng = random.Random(seed)

    def num(self, lo: float = -50, hi: float = 50) -> str:
        return repr(round(self.rng.uniform(lo, hi), self.rng.choice([0, 1, 3])))

    def vec(self, n: int, lo: float = -50, hi: float = 50) -> str:
        return "[" + ", ".join(self.num(lo, hi) for _ in range(n)) + "]"

    def special(self) -> str:
        return self.rng.choice(
            [
                "",
                f", $fn = {self.rng.randint(0, 40)}",
                f", $fa = {self.num(1, 30)}",
                f", $fs = {self.num(0.1, 5)}",
            ]
        )

    def flag(self) -> str:
        return self.rng.choice(["true", "false"])

    def prim3(self) -> str:
        kind = self.rng.choice(["cube", "cylinder", "sphere"])
        if kind == "cube":
            size = self.rng.choice([self.num(0.1, 20), self.vec(3, 0.1, 20)])
            return f"cube({size}, center = {self.flag()});"
        if kind == "cylinder":
            radius = self.rng.choice(
                [
                    f"r = {self.num(0.1, 60)}",
                    f"d = {self.num(0.1, 60)}",
                    f"r1 = {self.num(0.1, 60)}, r2 = {self.num(0, 60)}",
                ]
            )
            return (
                f"cylinder(h = {self.num(0.1, 30)}, {radius}, center = {self.flag()}"
                f"{self.special()});"
            )
        return f"sphere({self.rng.choice(['r', 'd'])} = {self.num(0.1, 40)}{self.special()});"

    def prim2(self) -> str:
        kind = self.rng.choice(["square", "circle", "polygon"])
        if kind == "square":
            return f"square({self.vec(2, 0.1, 20)}, center = {self.flag()});"
        if kind == "circle":
            return f"circle(r = {self.num(0.1, 30)}{self.special()});"
        points = ", ".join(self.vec(2, -20, 20) for _ in range(self.rng.randint(3, 7)))
        return f"polygon([{points}]);"

    def transform(self) -> str:
        rng = self.rng
        return rng.choice(
            [
                f"translate({self.vec(rng.choice([2, 3]))})",
                f"rotate({self.vec(rng.choice([1, 2, 3]), -400, 400)})",
                f"rotate({self.num(-400, 400)}, {self.vec(3, -2, 2)})",
                "rotate("
                f"{rng.choice(['90', '-90', '180', '45', '30', '60', self.num(-360, 360)])})",
                f"scale({rng.choice([self.num(0.1, 3), self.vec(3, -3, 3)])})",
                f"mirror({self.vec(3, -2, 2)})",
                "multmatrix([" + ", ".join(self.vec(4, -3, 3) for _ in range(3)) + "])",
                rng.choice(
                    [
                        'color("red")',
                        "color([0.2, 0.4, 0.6, 0.5])",
                        'color("#abcdef")',
                        'color("Olive", 0.3)',
                    ]
                ),
            ]
        )

    def boolean(self, child: Callable[[int], str], depth: int) -> str:
        op = self.rng.choice(["union", "difference", "intersection", "hull"])
        body = " ".join(child(depth - 1) for _ in range(self.rng.randint(1, 3)))
        return f"{op}() {{ {body} }}"

    def tree3(self, depth: int) -> str:
        r = self.rng.random()
        if depth <= 0 or r < 0.3:
            return self.prim3()
        if r < 0.6:
            return f"{self.transform()} {self.tree3(depth - 1)}"
        if r < 0.75:
            return self.boolean(self.tree3, depth)
        if r < 0.9:
            extra = self.rng.choice(
                [
                    "",
                    f", twist = {self.num(-90, 90)}",
                    ", slices = 4",
                    ", scale = 0.5",
                    ", center = true",
                ]
            )
            return (
                f"linear_extrude(height = {self.num(0.1, 30)}{extra}{self.special()}) "
                f"{self.tree2(depth - 1)}"
            )
        angle = self.rng.choice(["360", self.num(-360, 360)])
        return (
            f"rotate_extrude(angle = {angle}{self.special()}) translate([30, 0]) "
            f"{self.tree2(depth - 1)}"
        )

    def tree2(self, depth: int) -> str:
        r = self.rng.random()
        if depth <= 0 or r < 0.4:
            return self.prim2()
        if r < 0.7:
            t = self.rng.choice(
                [
                    f"translate({self.vec(2)})",
                    f"rotate({self.num(-180, 180)})",
                    f"scale({self.vec(2, 0.1, 3)})",
                    "mirror([1, 0])",
                ]
            )
            return f"{t} {self.tree2(depth - 1)}"
        return self.boolean(self.tree2, depth)


@needs_openscad
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_geometry_matches_openscad(seed: int, tmp_path: Path) -> None:
    gen = _GeometryGen(seed)
    src = tmp_path / "geometry.scad"
    src.write_text("\n".join(gen.tree3(4) for _ in range(40)) + "\n")
    reference = evaluate_source(
        openscad_export(src, ".csg", tmp_path), str(tmp_path / "ref.csg")
    ).nodes
    assert tree_diff(evaluate_file(src).nodes, reference) is None
