"""The openscad-parser wrapper: ASTs, located syntax errors, caching by content."""

from __future__ import annotations

from pathlib import Path

import pytest
from openscad_parser.ast import nodes as ast

from geometry.errors import ScadError
from geometry.openscad import parse
from geometry.openscad.limits import Budget, Limits
from geometry.openscad.parse import CACHE_ENV, parse_file, parse_source, read_source


def test_parses_statements_with_positions() -> None:
    stmts = parse_source("a = 1;\nmodule m() cube(a);\nm();", "f.scad")
    assert [type(s) for s in stmts] == [ast.Assignment, ast.ModuleDeclaration, ast.ModularCall]
    call = stmts[2]
    assert (call.position.origin, call.position.line, call.position.column) == ("f.scad", 3, 1)


def test_empty_source() -> None:
    assert parse_source("") == ()
    assert parse_source("// only a comment\n/* and another */") == ()


def test_top_level_block_keeps_every_statement() -> None:
    # the library's builder drops all but the first statement of a top-level { } block
    stmts = parse_source("{ a = 1; cube(a); sphere(2); }")
    assert [type(s) for s in stmts] == [ast.Assignment, ast.ModularCall, ast.ModularCall]


@pytest.mark.parametrize(
    ("src", "line", "column"),
    [
        ("cube(1);\nfoo(;\n", 2, 5),
        ("cube(1)", 1, 8),
        ("x = [1, 2;", 1, 10),
        ("module m() {\n  cube(1);\n", 3, 1),
        ("a = 1 +;", 1, 8),
    ],
)
def test_syntax_error_location(src: str, line: int, column: int) -> None:
    with pytest.raises(ScadError) as info:
        parse_source(src, "bad.scad")
    err = info.value
    assert (err.file, err.line, err.column) == ("bad.scad", line, column)
    assert err.message.startswith("syntax error at ")
    assert str(err).startswith(f"bad.scad:{line}:{column}: syntax error")


def test_syntax_error_prints_nothing(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(ScadError):
        parse_source("foo(;")
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""


def test_read_source_errors(tmp_path: Path) -> None:
    with pytest.raises(ScadError, match="file not found") as info:
        read_source(tmp_path / "missing.scad")
    assert info.value.file.endswith("missing.scad")
    with pytest.raises(ScadError, match="cannot read"):
        read_source(tmp_path)


def test_parse_file_reparses_changed_content(tmp_path: Path) -> None:
    path = tmp_path / "a.scad"
    path.write_text("cube(1);")
    first = parse_file(path)
    assert parse_file(path) is first  # memory cache
    path.write_text("cube(1); sphere(1);")
    assert len(parse_file(path)) == 2


def test_disk_cache_only_where_the_env_var_says(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    home = tmp_path / "home"
    home.mkdir()
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.delenv(CACHE_ENV, raising=False)
    monkeypatch.setattr(parse, "_memory_cache", {})
    src = tmp_path / "b.scad"
    src.write_text("cube(2);")
    parse_file(src)
    assert list(home.rglob("*")) == []

    cache = tmp_path / "cache"
    monkeypatch.setenv(CACHE_ENV, str(cache))
    monkeypatch.setattr(parse, "_memory_cache", {})
    stmts = parse_file(src)
    assert len(list(cache.glob("*.ast.pickle"))) == 1
    monkeypatch.setattr(parse, "_memory_cache", {})
    monkeypatch.setattr(parse, "parse_source", _fail)
    again = parse_file(src)  # served from disk, not reparsed
    assert [type(s) for s in again] == [type(s) for s in stmts]
    assert list(home.rglob("*")) == []


def _fail(*args: object, **kwargs: object) -> None:
    raise AssertionError("should have been served from the disk cache")


def test_corrupt_disk_cache_is_ignored(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    cache = tmp_path / "cache"
    monkeypatch.setenv(CACHE_ENV, str(cache))
    monkeypatch.setattr(parse, "_memory_cache", {})
    src = tmp_path / "c.scad"
    src.write_text("sphere(3);")
    parse_file(src)
    (entry,) = cache.glob("*.ast.pickle")
    entry.write_bytes(b"not a pickle")
    monkeypatch.setattr(parse, "_memory_cache", {})
    assert len(parse_file(src)) == 1


def test_deeply_nested_source_parses() -> None:
    depth = 300
    (stmt,) = parse_source("x = " + "(" * depth + "1" + ")" * depth + ";")
    assert isinstance(stmt, ast.Assignment)


def test_deep_ast_with_disk_cache_does_not_crash(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "cache"))
    monkeypatch.setattr(parse, "_memory_cache", {})
    src = tmp_path / "deep.scad"
    src.write_text("x = " + "[" * 400 + "]" * 400 + ";")
    assert len(parse_file(src)) == 1  # cached if shallow enough to pickle, else not


# ---- hostile input: encodings, nesting, long names -------------------------------------


def test_not_utf8_reports_line_and_column_of_the_first_bad_byte(tmp_path: Path) -> None:
    path = tmp_path / "latin1.scad"
    path.write_bytes("cube(1);\n// café \xff".encode()[:-2] + b"\xff and more\n")
    with pytest.raises(ScadError) as info:
        read_source(path)
    err = info.value
    assert (err.file, err.line, err.column) == (str(path), 2, 9)  # "// café " is 8 characters
    assert err.message == "not UTF-8 text (byte 0xff: invalid start byte)"


def test_not_utf8_on_the_first_line_after_a_bom(tmp_path: Path) -> None:
    path = tmp_path / "bom.scad"
    path.write_bytes(b"\xef\xbb\xbfab\xc3(")
    with pytest.raises(ScadError) as info:
        read_source(path)
    assert (info.value.line, info.value.column) == (1, 3)


def test_byte_order_mark_is_dropped(tmp_path: Path) -> None:
    path = tmp_path / "bom.scad"
    path.write_bytes(b"\xef\xbb\xbfcube(1);")
    (stmt,) = parse_file(path)
    assert (stmt.position.line, stmt.position.column) == (1, 1)


def test_unreadable_name_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(ScadError) as info:
        read_source(tmp_path / ("x" * 5000 + ".scad"))
    assert info.value.message in ("file not found", "cannot read file (File name too long)")


def depth_of(src: str) -> int:
    """The nesting ``check_nesting`` measures: the smallest limit it accepts."""
    for limit in range(100):
        try:
            parse.check_nesting(src, "f.scad", limit)
            return limit
        except ScadError:
            continue
    raise AssertionError("deeper than 100")


@pytest.mark.parametrize(
    ("src", "depth"),
    [
        ("cube(1);", 1),
        ("translate([1, 2, 3]) cube(1);", 2),
        ("translate(v) rotate(a) cube(1);", 3),
        ("translate(v) rotate(a) { cube(1); }", 3),
        ("union() { cube(1); sphere(2); }", 2),
        ("union() { translate(v) cube(1); }", 3),
        ("a = f(1) + g(2) * h(3);", 1),
        ("a = [for (i = [0 : 3]) let (b = i) [b, b]];", 3),
        ("if (x) cube(1); else sphere(1);", 2),
        ('x = "((((((("; // ((((\n/* [[[[ */ cube(1);', 1),
        ("))) }}} ]]] cube(1);", 1),  # unbalanced: the parser reports it
        ("for (i = [0 : 3]) translate([i, 0, 0]) cube(1);", 3),
    ],
)
def test_nesting_depth_counts_brackets_and_chained_instances(src: str, depth: int) -> None:
    assert depth_of(src) == depth


def test_nesting_limit_located_at_the_first_token_beyond() -> None:
    src = "x = 1;\n" + "translate([0, 0, 1]) " * 60 + "cube(1);"
    with pytest.raises(ScadError) as info:
        parse_source(src, "deep.scad", Budget(Limits(depth=50)))
    err = info.value
    # the 50th translate is chained 49 deep, its "(" makes 50, its "[" 51
    assert (err.file, err.line, err.column) == ("deep.scad", 2, 21 * 49 + 11)
    assert err.message == (
        "nesting too deep: 51 levels of brackets and module instances "
        "(limit 50; set SCAD_MAX_DEPTH to raise it)"
    )
    assert len(parse_source(src, "deep.scad", Budget(Limits(depth=62)))) == 2


def test_nesting_checked_on_a_cache_hit_too(tmp_path: Path) -> None:
    path = tmp_path / "deep.scad"
    path.write_text("x = " + "(" * 60 + "1" + ")" * 60 + ";")
    parse_file(path, budget=Budget(Limits(depth=100)))
    with pytest.raises(ScadError, match="nesting too deep"):
        parse_file(path, budget=Budget(Limits(depth=50)))


def test_deep_nesting_parses_on_its_own_stack() -> None:
    """2,000 chained instances overflowed the main thread's C stack (SIGSEGV) at ~3,000;
    the parse runs on a thread sized for the limit."""
    depth = 2000
    src = "x = " + "[" * depth + "1" + "]" * depth + ";"
    (stmt,) = parse_source(src, "deep.scad", Budget(Limits(depth=depth + 1)))
    assert isinstance(stmt, ast.Assignment)
