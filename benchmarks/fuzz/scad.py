"""The ``.scad`` input kind: seeded mutations of our OpenSCAD files, read by
``scripts.make_meshes``.

The corpus is every ``.scad`` file of ``scad/``, ``tests/geometry/openscad/scad/`` and
``tests/geometry/openscad/data/``. A case copies the entry file's folder tree (so ``include`` and
``use`` resolve), mutates the entry or a file it includes, and builds the entry. Each case
applies one to three mutations, drawn by weight from ``MUTATIONS``:

- ``number``: a number literal becomes an extreme value (1e300, 1/0, 0/0, -0, 1e-300, ...)
- ``special``: ``$fn``/``$fa``/``$fs`` set to an extreme value, globally or in one call
- ``token`` / ``line`` / ``bracket``: deletion, duplication or swap of tokens, lines,
  brackets and separators
- ``nesting``: deep nesting (chained translates, nested unions, parentheses, vectors,
  recursive modules and functions), 50 to 3,000 levels
- ``loop``: a loop or list comprehension of up to 10^12 iterations
- ``name``: a 5,000-character identifier, ``use``/``include`` name or string
- ``bytes``: non-UTF-8 bytes, NUL bytes or truncation, at the byte level

and, on the tokens of the source (``_TOKEN``: strings, comments, names, numbers, one
character otherwise):

- ``literal``: a number literal becomes one at the edge of the float range or beyond
  (1e308, 1.7976931348623157e308, 5e-324, -0.0, 2^53 + 1, 2^64 + 1, a 400-digit and a
  5,000-digit integer: past Python's 4,300-digit ``int`` conversion limit, 1e-400, an
  overflowing product such as ``(1e308 * 10)``) or the name ``nan`` / ``inf``
- ``chain``: nesting without brackets (which ``parse.check_nesting`` does not count):
  1,000 to 200,000 unary minuses or nots, binary operators, ternaries, ``let``/``each``
  prefixes or modifiers (``! # % *``) before a statement; or 10,000 to 100,000 brackets,
  balanced or left open
- ``repeat``: one token repeated 10 to 100,000 times (joined by nothing, spaces or commas)
- ``replace``: one token replaced by another of the file's tokens or by a keyword,
  builtin or punctuation of the language (``KEYWORDS``)
"""

from __future__ import annotations

import json
import random
import re
import shutil
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path

from benchmarks.fuzz.kinds import Case, InputKind
from benchmarks.fuzz.mutator import Syntax, apply_mutations, line_column, mutate_line, splice

REPO = Path(__file__).resolve().parents[2]
CORPUS_ROOTS = ("scad", "tests/geometry/openscad/scad", "tests/geometry/openscad/data")
EXTREME_NUMBERS = (
    "1e300",
    "-1e300",
    "(1/0)",
    "(-1/0)",
    "(0/0)",
    "-0",
    "1e-300",
    "1e9",
    "1e12",
    "1e6",
    "4294967297",
    "-1",
    "0",
)
SPECIAL_VALUES = ("(1/0)", "(0/0)", "1e9", "1e6", "1e300", "-1", "0", "1e-300", "100000")
NESTING_DEPTHS = (50, 500, 1000, 1001, 3000)
#: literals at the edges of the float range and beyond, and overflowing products
EDGE_LITERALS = (
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1.8e308",
    "5e-324",
    "2.2250738585072014e-308",
    "1e-400",
    "-0.0",
    "9007199254740993",
    "18446744073709551617",
    "1" + "0" * 400,
    "9" * 5000,
    "0." + "0" * 400 + "1",
    "(1e308 * 10)",
    "(1e308 + 1e308)",
    "(-1e308 * 1e308)",
    "(5e-324 / 2)",
    "(1e308 / 5e-324)",
    "nan",
    "inf",
)
#: lengths of the bracket-free chains, and of the bracket runs
CHAIN_LENGTHS = (1_000, 10_000, 50_000, 200_000)
BRACKET_RUNS = (10_000, 100_000)
REPEAT_COUNTS = (10, 1_000, 100_000)
#: what ``replace`` may put in a token's place, besides the file's own tokens
KEYWORDS = (
    *("module", "function", "include", "use", "for", "intersection_for", "let", "each"),
    *("if", "else", "assert", "echo", "undef", "true", "false", "children", "$children"),
    *("$fn", "$fa", "$fs", "$t", "$preview", "PI", "cube", "sphere", "union", "hull"),
    *("{", "}", "(", ")", "[", "]", ";", ",", "=", "?", ":", "<", ">", "==", "&&", "||"),
    *("!", "#", "%", "*", "/", "^", "-", "+", ".", '"', "//", "/*", "*/", "\\"),
)

_TOKEN = re.compile(
    r'"(?:[^"\\]|\\.)*"|//[^\n]*|/\*.*?\*/|[A-Za-z_$][A-Za-z0-9_$]*'
    r"|(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|\S",
    re.S,
)
_NUMBER = re.compile(r"(?<![A-Za-z0-9_$.])(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_IDENT = re.compile(r"(?<![A-Za-z0-9_$])[A-Za-z_][A-Za-z0-9_]*")
_CALL = re.compile(r"\b([A-Za-z_][A-Za-z0-9_]*)\s*\(")
_STATEMENT_START = re.compile(r"(?m)^[ \t]*(?=[A-Za-z_!#%*])")
_IMPORT = re.compile(r"\b(?:include|use)\s*<([^>]+)>")
_BRACKETS = "{}()[];,"


def _pick(rng: random.Random, matches: list[re.Match[str]]) -> re.Match[str] | None:
    return rng.choice(matches) if matches else None


# ---- text mutations: (rng, text) -> (text, description) ------------------------------


def _replace_number(
    rng: random.Random, text: str, values: Sequence[str]
) -> tuple[str, re.Match[str], str, str] | None:
    """A number literal of ``text`` drawn by ``rng`` replaced by one of ``values``: (the new
    text, the literal's match, the value, its line:column), or None without a literal."""
    m = _pick(rng, list(_NUMBER.finditer(text)))
    if m is None:
        return None
    value = rng.choice(values)
    return splice(text, m.start(), m.end(), value), m, value, line_column(text, m.start())


def mutate_number(rng: random.Random, text: str) -> tuple[str, str]:
    """Replace a number literal with an extreme value."""
    got = _replace_number(rng, text, EXTREME_NUMBERS)
    if got is None:
        return text, "number: none"
    out, m, value, where = got
    return out, f"number {m.group()!r}->{value} @{where}"


def mutate_special(rng: random.Random, text: str) -> tuple[str, str]:
    """Set $fn, $fa or $fs to an extreme value, at the top or as one call's argument."""
    name = rng.choice(("$fn", "$fa", "$fs"))
    value = rng.choice(SPECIAL_VALUES)
    calls = list(_CALL.finditer(text))
    if calls and rng.random() < 0.6:
        m = rng.choice(calls)
        new = f"{m.group()}{name} = {value}, "
        where = line_column(text, m.start())
        return splice(text, m.start(), m.end(), new), f"special {name}={value} in call @{where}"
    return f"{name} = {value};\n{text}", f"special {name}={value} global"


def mutate_token(rng: random.Random, text: str) -> tuple[str, str]:
    """Delete, duplicate or swap tokens."""
    tokens = list(_TOKEN.finditer(text))
    if not tokens:
        return text, "token: none"
    m = rng.choice(tokens)
    op = rng.choice(("delete", "duplicate", "swap"))
    where = line_column(text, m.start())
    if op == "delete":
        return splice(text, m.start(), m.end(), ""), f"token delete {m.group()[:20]!r} @{where}"
    if op == "duplicate":
        new = m.group() + " " + m.group()
        return splice(text, m.start(), m.end(), new), f"token dup {m.group()[:20]!r} @{where}"
    other = rng.choice(tokens)
    a, b = sorted((m, other), key=lambda t: t.start())
    if a.start() == b.start():
        return text, "token swap: same"
    swapped = text[: a.start()] + b.group() + text[a.end() : b.start()] + a.group()
    swapped += text[b.end() :]
    return swapped, f"token swap {a.group()[:10]!r}<->{b.group()[:10]!r} @{where}"


def mutate_bracket(rng: random.Random, text: str) -> tuple[str, str]:
    """Delete or insert a bracket, semicolon or comma."""
    spots = [i for i, c in enumerate(text) if c in _BRACKETS]
    if spots and rng.random() < 0.5:
        i = rng.choice(spots)
        return splice(text, i, i + 1, ""), f"bracket delete {text[i]!r} @{line_column(text, i)}"
    i = rng.randrange(len(text) + 1)
    c = rng.choice(_BRACKETS)
    return splice(text, i, i, c), f"bracket insert {c!r} @{line_column(text, i)}"


def mutate_nesting(rng: random.Random, text: str) -> tuple[str, str]:
    """Deep nesting of statements, expressions or calls."""
    depth = rng.choice(NESTING_DEPTHS)
    form = rng.choice(("translate", "union", "paren", "vector", "module", "function"))
    if form == "translate":
        starts = list(_STATEMENT_START.finditer(text))
        m = _pick(rng, starts)
        at = m.end() if m else 0
        return splice(text, at, at, "translate([0, 0, 0]) " * depth), f"nesting translate x{depth}"
    if form == "union":
        return "union() {" * depth + text + "}" * depth, f"nesting union x{depth}"
    if form in ("paren", "vector"):
        m = _pick(rng, list(_NUMBER.finditer(text)))
        if m is None:
            return text, f"nesting {form}: no number"
        o, c = ("(", ")") if form == "paren" else ("[", "]")
        new = o * depth + m.group() + c * depth
        return splice(text, m.start(), m.end(), new), f"nesting {form} x{depth}"
    if form == "module":
        extra = (
            "\nmodule fuzz_deep(n) { if (n > 0) translate([0, 0, 1]) fuzz_deep(n - 1); "
            f"else cube(1); }}\nfuzz_deep({depth});\n"
        )
        return text + extra, f"nesting module recursion x{depth}"
    extra = f"\nfunction fuzz_f(n) = n <= 0 ? 0 : 1 + fuzz_f(n - 1);\ncube(fuzz_f({depth}) + 1);\n"
    return text + extra, f"nesting function recursion x{depth}"


def mutate_loop(rng: random.Random, text: str) -> tuple[str, str]:
    """A long loop or comprehension (up to 10^12 iterations: the time limit's job)."""
    n = rng.choice(("1e3", "1e5", "1e6", "2e6"))
    form = rng.choice(
        (
            f"for (i = [0 : {n}]) translate([i, 0, 0]) cube(0.5);",
            f"fuzz_v = [for (i = [0 : {n}]) [for (j = [0 : {n}]) i * j]];",
            f"fuzz_v = [for (i = [0 : {n}]) i]; echo(len(fuzz_v));",
            f"for (i = [0 : {n}]) sphere(1);",
            "fuzz_s = [for (i = 0; i < 1e9; i = i + 1) i];",
            f"echo(len(str([for (i = [0 : {n}]) i])));",
        )
    )
    return f"{text}\n{form}\n", f"loop {form[:40]!r}"


def mutate_name(rng: random.Random, text: str) -> tuple[str, str]:
    """A very long identifier, use/include name or string."""
    long = "n" * 5000
    form = rng.choice(("ident", "use", "include", "string"))
    if form == "ident":
        m = _pick(rng, list(_IDENT.finditer(text)))
        if m is not None:
            return splice(text, m.start(), m.end(), long), f"name ident {m.group()!r} long"
    if form in ("use", "include"):
        return f"{form} <{long}.scad>\n{text}", f"name {form} <5000 chars>"
    return f'{text}\necho("{"x" * 100_000}");\n', "name string 100000 chars"


def mutate_literal(rng: random.Random, text: str) -> tuple[str, str]:
    """Replace a number literal with one at the edge of the float range or beyond."""
    got = _replace_number(rng, text, EDGE_LITERALS)
    if got is None:
        return text, "literal: none"
    out, m, value, where = got
    return out, f"literal {m.group()[:20]!r}->{value[:24]}({len(value)} chars) @{where}"


def _chain(form: str, n: int, operand: str) -> str:
    """``operand`` nested ``n`` deep without brackets, in the expression ``form``."""
    if form == "minus":
        return "-" * n + operand
    if form == "not":
        return "!" * n + operand
    if form in ("+", "*", "^", "&&", "<"):
        return operand + f" {form} {operand}" * n
    if form == "then":
        return "true ? " * n + operand + " : 0" * n
    if form == "else":
        return "false ? 0 : " * n + operand
    return "let (fuzz_a = 1) " * n + operand


def mutate_chain(rng: random.Random, text: str) -> tuple[str, str]:
    """Nesting without brackets (operator chains, prefixes, modifiers), or a long run of
    brackets, balanced or left open."""
    form = rng.choice(("minus", "not", "+", "*", "^", "&&", "<", "then", "else", "let"))
    form = rng.choice((form, form, "modifier", "brackets"))
    if form == "modifier":
        n = rng.choice(CHAIN_LENGTHS)
        m = _pick(rng, list(_STATEMENT_START.finditer(text)))
        at = m.end() if m else 0
        mark = rng.choice("!#%*")
        return splice(text, at, at, mark * n), f"chain modifier {mark!r} x{n}"
    if form == "brackets":
        n = rng.choice(BRACKET_RUNS)
        o, c = rng.choice((("(", ")"), ("[", "]"), ("{", "}")))
        m = _pick(rng, list(_NUMBER.finditer(text)))
        at, end, inner = (m.start(), m.end(), m.group()) if m else (len(text), len(text), "1")
        closed = rng.random() < 0.5
        new = o * n + inner + (c * n if closed else "")
        what = "balanced" if closed else "open"
        return splice(text, at, end, new), f"chain brackets {o!r} x{n} {what}"
    m = _pick(rng, list(_NUMBER.finditer(text)))
    if m is None:
        return text, f"chain {form}: no number"
    n = rng.choice(CHAIN_LENGTHS)
    new = _chain(form, n, m.group())
    return splice(text, m.start(), m.end(), new), (
        f"chain {form} x{n} @{line_column(text, m.start())}"
    )


def mutate_repeat(rng: random.Random, text: str) -> tuple[str, str]:
    """Repeat one token 10 to 100,000 times."""
    m = _pick(rng, list(_TOKEN.finditer(text)))
    if m is None:
        return text, "repeat: none"
    k = rng.choice(REPEAT_COUNTS)
    sep = rng.choice(("", " ", ", "))
    where = line_column(text, m.start())
    new = sep.join([m.group()] * k)
    return splice(text, m.start(), m.end(), new), f"repeat {m.group()[:20]!r} x{k} @{where}"


def mutate_replace(rng: random.Random, text: str) -> tuple[str, str]:
    """Replace one token with another of the file's tokens or with a keyword, builtin or
    punctuation of the language."""
    tokens = list(_TOKEN.finditer(text))
    if not tokens:
        return text, "replace: none"
    m = rng.choice(tokens)
    new = rng.choice(tokens).group() if rng.random() < 0.5 else rng.choice(KEYWORDS)
    where = line_column(text, m.start())
    return splice(text, m.start(), m.end(), new), (
        f"replace {m.group()[:20]!r}->{new[:20]!r} @{where}"
    )


TextMutation = Callable[[random.Random, str], tuple[str, str]]
MUTATIONS: dict[str, tuple[float, TextMutation | None]] = {
    "number": (6.0, mutate_number),
    "special": (2.0, mutate_special),
    "token": (3.0, mutate_token),
    "line": (1.5, partial(mutate_line, syntax=Syntax(_BRACKETS))),
    "bracket": (1.5, mutate_bracket),
    "nesting": (1.0, mutate_nesting),
    "loop": (0.5, mutate_loop),
    "name": (0.5, mutate_name),
    "literal": (2.0, mutate_literal),
    "chain": (1.0, mutate_chain),
    "repeat": (1.0, mutate_repeat),
    "replace": (2.0, mutate_replace),
    "bytes": (1.0, None),  # applied to the encoded text, last
}


def mutate(rng: random.Random, text: str) -> tuple[bytes, list[str]]:
    """``text`` after one to three mutations drawn from ``MUTATIONS``; their descriptions
    (``benchmarks.fuzz.mutator.apply_mutations``)."""
    return apply_mutations(rng, text, MUTATIONS)


# ---- the corpus and the case -----------------------------------------------------------


def corpus(repo: Path = REPO) -> list[tuple[Path, Path]]:
    """(root folder, entry file relative to it) for every corpus file, sorted."""
    entries = []
    for root in CORPUS_ROOTS:
        folder = repo / root
        entries += [(folder, p.relative_to(folder)) for p in sorted(folder.rglob("*.scad"))]
    return entries


_CORPUS = corpus()


def _imports(path: Path) -> list[Path]:
    text = path.read_text(encoding="utf-8", errors="replace")
    found = [path.parent / m.group(1) for m in _IMPORT.finditer(text)]
    return [p for p in found if p.is_file()]


def make_case(rng: random.Random, work: Path) -> Case:
    """Copy a corpus entry's tree into ``work/src``, mutate the entry or a file it
    includes or uses, and return the make_meshes case building it into ``work/out``."""
    root, entry = rng.choice(_CORPUS)
    src = work / "src"
    for path in root.rglob("*.scad"):
        dest = src / path.relative_to(root)
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, dest)
    target = src / entry
    imported = _imports(target)
    if imported and rng.random() < 0.25:
        target = rng.choice(imported)
    data, done = mutate(rng, target.read_text(encoding="utf-8"))
    target.write_bytes(data)
    out = work / "out"
    described = f"{root.relative_to(REPO) / entry}"
    if target != src / entry:
        described += f" (mutated {target.relative_to(src)})"
    return Case(
        ["--scad", str(src / entry), "--out", str(out)],
        target,
        f"{described}: {'; '.join(done)}",
        lambda: check_scene(out / "scene.json"),
    )


def check_scene(scene: Path) -> str | None:
    """None when ``scene`` is strict JSON (no NaN or Infinity) with a list of bodies whose
    mesh files exist; else what is wrong."""

    def refuse(name: str) -> None:
        raise ValueError(f"non-standard JSON constant {name}")

    try:
        data = json.loads(scene.read_text(encoding="utf-8"), parse_constant=refuse)
    except (OSError, ValueError) as exc:
        return f"{scene.name}: {exc}"
    bodies = data.get("bodies") if isinstance(data, dict) else None
    if not isinstance(bodies, list) or not bodies:
        return f"{scene.name}: no bodies"
    for body in bodies:
        if not (scene.parent / str(body.get("mesh", ""))).is_file():
            return f"{scene.name}: mesh of {body.get('name')!r} missing"
    return None


def warm_up() -> None:
    """Import the interpreter, builder and scene writer and build the OpenSCAD grammar
    (0.5 s together) once, before the fork server forks."""
    import geometry.openscad  # noqa: F401 - the interpreter, builder and scene writer
    from geometry.openscad.parse import get_parser

    get_parser()


KIND = InputKind(
    name="scad",
    module="scripts.make_meshes",
    make_case=make_case,
    env={"SCAD_TIME_LIMIT": "5"},  # the interpreter's own limit, below the harness timeout
    warm_up="benchmarks.fuzz.scad:warm_up",
)
