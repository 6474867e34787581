"""OpenSCAD 2021.01's builtin modules: primitives (cube, sphere, cylinder, polyhedron,
square, circle, polygon), transforms, ``color``, booleans, ``hull``, extrusions and
``projection``, each turned into CSG nodes.

A handler gets the evaluator (only what ``ModuleEvaluator`` names), the instance
statement, its scope (holding the ``$`` arguments) and the bound arguments. Every number
that reaches geometry is checked here (type) and by ``csg.number_problem`` (range).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from geometry.errors import ScadError
from geometry.openscad import csg
from geometry.openscad.colors import to_rgba
from geometry.openscad.fragments import F_MINIMUM, fragments_from_r
from geometry.openscad.limits import Limits, count_text, limit_text
from geometry.openscad.positions import error_at, shown_name, source_ref
from geometry.openscad.transforms import (
    IDENTITY,
    axis_angle_matrix,
    euler_matrix,
    mirror_matrix,
    scale_matrix,
    translation_matrix,
)
from geometry.openscad.values import (
    Args,
    Scope,
    Value,
    format_number,
    lookup_var,
    quote,
    type_name,
    value_repr,
)

UNSUPPORTED_MODULES = frozenset(
    {
        "import",
        "surface",
        "text",
        "offset",
        "minkowski",
        "resize",
        "parent_module",
        "import_stl",
        "import_dxf",
        "import_off",
        "dxf_linear_extrude",
        "dxf_rotate_extrude",
    }
)


class ModuleEvaluator(Protocol):
    """What a builtin module needs of the evaluator."""

    limits: Limits

    def child_nodes(self, st: Any, scope: Scope) -> tuple[csg.Node, ...]:
        """The nodes of the instance's children (in their own block scope)."""
        ...


Handler = Callable[[ModuleEvaluator, Any, Scope, dict[str, Value]], list[csg.Node]]


@dataclass(frozen=True)
class BuiltinModule:
    """A builtin module: positional parameter names, named-only ones, handler."""

    name: str
    positional: tuple[str, ...]
    named: tuple[str, ...]
    handler: Handler
    children: bool = True


def bind_builtin(builtin: BuiltinModule, args: Args, inner: Scope, st: Any) -> dict[str, Value]:
    """Bind a builtin module's arguments; ``$`` ones go into the instance scope."""
    values: dict[str, Value] = {}
    position = 0
    allowed = set(builtin.positional) | set(builtin.named)
    for name, value, node in args:
        if name is None:
            if position >= len(builtin.positional):
                raise error_at(f"{builtin.name}(): too many positional arguments", node)
            values[builtin.positional[position]] = value
            position += 1
        elif name.startswith("$"):
            inner.vars[name] = value
        elif name in allowed:
            values[name] = value
        else:
            raise error_at(f"{builtin.name}(): unknown argument '{name}'", node)
    return values


def _arg_error(st: Any, what: str, expected: str, value: Value) -> ScadError:
    return error_at(
        f"{st.name.name}(): {what} must be {expected}, got {type_name(value)} {value_repr(value)}",
        st,
    )


def _number(st: Any, values: dict[str, Value], name: str, default: float | None) -> Any:
    v = values.get(name)
    if v is None:
        return default
    if type(v) is not float:
        raise _arg_error(st, name, "a number", v)
    return v


def _flag(st: Any, values: dict[str, Value], name: str) -> bool:
    v = values.get(name)
    if v is None:
        return False
    if type(v) is not bool:
        raise _arg_error(st, name, "true or false", v)
    return v


def _numbers(st: Any, what: str, v: Value, sizes: tuple[int, ...]) -> tuple[float, ...]:
    if type(v) is not tuple or len(v) not in sizes or not all(type(x) is float for x in v):
        sizes_text = " or ".join(str(n) for n in sizes)
        raise _arg_error(st, what, f"a vector of {sizes_text} numbers", v)
    return v


def _vec3(
    st: Any, values: dict[str, Value], name: str, fill: float, scalar: bool = False
) -> tuple[float, float, float] | None:
    v = values.get(name)
    if v is None:
        return None
    if scalar and type(v) is float:
        return (v, v, v)
    nums = _numbers(st, name, v, (2, 3))
    return (nums[0], nums[1], nums[2] if len(nums) == 3 else fill)


def _special(scope: Scope, st: Any, name: str) -> float:
    v = lookup_var(scope, name)
    if type(v) is not float:
        raise error_at(f"{name} must be a number, got {value_repr(v)}", st)
    if not math.isfinite(v):
        raise error_at(f"{st.name.name}(): {name} = {format_number(v)} is not a finite number", st)
    return v


def _fn_fa_fs(scope: Scope, st: Any) -> tuple[float, float, float]:
    fn = _special(scope, st, "$fn")
    fa = max(_special(scope, st, "$fa"), F_MINIMUM)
    fs = max(_special(scope, st, "$fs"), F_MINIMUM)
    return fn, fa, fs


def _fragments(ev: ModuleEvaluator, scope: Scope, st: Any, r: float) -> int:
    fn, fa, fs = _fn_fa_fs(scope, st)
    if not math.isfinite(r):
        return 3  # the size check of the node reports it
    n = fragments_from_r(r, fn, fs, fa)
    limit = ev.limits.fragments
    if n > limit:
        what = f"{st.name.name}(): {count_text(n)} fragments per circle (from $fn, $fa, $fs)"
        raise error_at(limit_text(what, "fragments", limit), st)
    return n


def _radius(
    st: Any, values: dict[str, Value], r_name: str, d_name: str, default: float | None
) -> float | None:
    d = _number(st, values, d_name, None)
    if d is not None:
        return d / 2.0
    return _number(st, values, r_name, default)


def _size(st: Any, values: dict[str, Value], dims: int) -> tuple[float, ...]:
    """``size`` of a cube or square: ``dims`` numbers, one number for all, or 1s."""
    size = values.get("size")
    if size is None:
        return (1.0,) * dims
    if type(size) is float:
        return (size,) * dims
    return _numbers(st, "size", size, (dims,))


def _box(kind: type[csg.Cube] | type[csg.Square], dims: int) -> Handler:
    """The handler of ``cube`` or ``square``: ``size`` (``dims`` numbers) and ``center``."""

    def run(ev: ModuleEvaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
        return [kind(_size(st, values, dims), _flag(st, values, "center"), src=source_ref(st))]

    return run


def _round(kind: type[csg.Sphere] | type[csg.Circle]) -> Handler:
    """The handler of ``sphere`` or ``circle``: radius ``r`` (or diameter ``d``), its
    fragments from ``$fn``, ``$fa``, ``$fs``."""

    def run(ev: ModuleEvaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
        r = _radius(st, values, "r", "d", 1.0)
        return [kind(r, _fragments(ev, scope, st, r), src=source_ref(st))]

    return run


def _cylinder(
    ev: ModuleEvaluator, st: Any, scope: Scope, values: dict[str, Value]
) -> list[csg.Node]:
    h = _number(st, values, "h", 1.0)
    r = _radius(st, values, "r", "d", None)
    r1 = _radius(st, values, "r1", "d1", None)
    r2 = _radius(st, values, "r2", "d2", None)
    base = 1.0 if r is None else r
    r1 = base if r1 is None else r1
    r2 = base if r2 is None else r2
    frags = _fragments(ev, scope, st, max(r1, r2))
    return [csg.Cylinder(h, r1, r2, frags, _flag(st, values, "center"), src=source_ref(st))]


def _point_list(st: Any, v: Value, dims: tuple[int, ...], what: str) -> tuple:
    if type(v) is not tuple:
        raise _arg_error(st, what, "a vector of points", v)
    return tuple(_numbers(st, f"{what} element", p, dims) for p in v)


def _index_lists(st: Any, v: Value, what: str) -> tuple[tuple[int, ...], ...]:
    if type(v) is not tuple:
        raise _arg_error(st, what, "a vector of index vectors", v)
    out = []
    for item in v:
        if type(item) is not tuple or not all(type(i) is float and i.is_integer() for i in item):
            raise _arg_error(st, f"{what} element", "a vector of integer indices", item)
        out.append(tuple(int(i) for i in item))
    return tuple(out)


def _polygon(
    ev: ModuleEvaluator, st: Any, scope: Scope, values: dict[str, Value]
) -> list[csg.Node]:
    points = _point_list(st, values.get("points"), (2,), "points")
    paths = values.get("paths")
    index_paths = None if paths is None else _index_lists(st, paths, "paths")
    return [csg.Polygon(points, index_paths, src=source_ref(st))]


def _polyhedron(
    ev: ModuleEvaluator, st: Any, scope: Scope, values: dict[str, Value]
) -> list[csg.Node]:
    points = _point_list(st, values.get("points"), (3,), "points")
    faces = values.get("faces")
    if faces is None:
        faces = values.get("triangles")
    return [csg.Polyhedron(points, _index_lists(st, faces, "faces"), src=source_ref(st))]


def _transform(ev: ModuleEvaluator, st: Any, scope: Scope, matrix: csg.Matrix4) -> list[csg.Node]:
    return [csg.Transform(matrix, ev.child_nodes(st, scope), src=source_ref(st))]


def _translate(
    ev: ModuleEvaluator, st: Any, scope: Scope, values: dict[str, Value]
) -> list[csg.Node]:
    v = _vec3(st, values, "v", 0.0)
    return _transform(ev, st, scope, IDENTITY if v is None else translation_matrix(*v))


def _rotate(ev: ModuleEvaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    a = values.get("a")
    if a is None:
        matrix = IDENTITY
    elif type(a) is tuple:
        matrix = euler_matrix(_numbers(st, "a", a, (0, 1, 2, 3)))
    elif type(a) is float:
        axis = _vec3(st, values, "v", 0.0) or (0.0, 0.0, 1.0)
        matrix = axis_angle_matrix(a, axis)
    else:
        raise _arg_error(st, "a", "a number or a vector", a)
    return _transform(ev, st, scope, matrix)


def _scale(ev: ModuleEvaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    v = _vec3(st, values, "v", 1.0, scalar=True)
    return _transform(ev, st, scope, IDENTITY if v is None else scale_matrix(*v))


def _mirror(ev: ModuleEvaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    v = _vec3(st, values, "v", 0.0) or (1.0, 0.0, 0.0)
    return _transform(ev, st, scope, mirror_matrix(*v))


def _multmatrix(
    ev: ModuleEvaluator, st: Any, scope: Scope, values: dict[str, Value]
) -> list[csg.Node]:
    m = values.get("m")
    if m is None:
        return _transform(ev, st, scope, IDENTITY)
    if type(m) is not tuple or len(m) not in (3, 4):
        raise _arg_error(st, "m", "a 3x4 or 4x4 matrix", m)
    rows = [list(row) for row in IDENTITY]
    for i, row in enumerate(m):
        for j, x in enumerate(_numbers(st, "m row", row, (3, 4))):
            rows[i][j] = x
    matrix = tuple(tuple(row) for row in rows)
    return _transform(ev, st, scope, matrix)


def _color(ev: ModuleEvaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    c = values.get("c")
    alpha = _number(st, values, "alpha", None)
    children = ev.child_nodes(st, scope)
    if c is None and alpha is None:
        return [csg.Group(children, src=source_ref(st))]
    if c is None:
        c = (-1.0, -1.0, -1.0)
    if isinstance(c, str):
        try:
            rgba = to_rgba(c, alpha)
        except ValueError:
            raise error_at(f"color(): unknown colour name {quote(shown_name(c))}", st) from None
    elif type(c) is tuple:
        rgba = to_rgba(_numbers(st, "c", c, (0, 1, 2, 3, 4)), alpha)
    else:
        raise _arg_error(st, "c", "a colour name or an RGB(A) vector", c)
    return [csg.Color(rgba, children, src=source_ref(st))]


def _boolean(op: str) -> Handler:
    def run(ev: ModuleEvaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
        return [csg.Boolean(op, ev.child_nodes(st, scope), src=source_ref(st))]

    return run


def _hull(ev: ModuleEvaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    return [csg.Hull(ev.child_nodes(st, scope), src=source_ref(st))]


def _group(ev: ModuleEvaluator, st: Any, scope: Scope, values: dict[str, Value]) -> list[csg.Node]:
    return [csg.Group(ev.child_nodes(st, scope), src=source_ref(st))]


def _linear_extrude(
    ev: ModuleEvaluator, st: Any, scope: Scope, values: dict[str, Value]
) -> list[csg.Node]:
    if values.get("file") is not None:
        raise error_at("unsupported construct: linear_extrude(file=...) (DXF import)", st)
    height = max(_number(st, values, "height", 100.0), 0.0)
    twist = _number(st, values, "twist", 0.0)
    slices_value = _number(st, values, "slices", None)
    if slices_value is not None and not math.isfinite(slices_value):
        raise error_at(
            f"linear_extrude(): slices = {format_number(slices_value)} is not finite", st
        )
    slices = None if slices_value is None else max(int(slices_value), 1)
    if slices is not None and slices > ev.limits.fragments:
        what = f"linear_extrude(): {count_text(slices)} slices"
        raise error_at(limit_text(what, "fragments", ev.limits.fragments), st)
    scale_value = values.get("scale")
    if scale_value is None:
        scale = (1.0, 1.0)
    elif type(scale_value) is float:
        scale = (scale_value, scale_value)
    else:
        nums = _numbers(st, "scale", scale_value, (2,))
        scale = (nums[0], nums[1])
    fn, fa, fs = _fn_fa_fs(scope, st)
    return [
        csg.LinearExtrude(
            height,
            ev.child_nodes(st, scope),
            twist=twist,
            slices=slices,
            scale=scale,
            center=_flag(st, values, "center"),
            fn=fn,
            fa=fa,
            fs=fs,
            src=source_ref(st),
        )
    ]


def _rotate_extrude(
    ev: ModuleEvaluator, st: Any, scope: Scope, values: dict[str, Value]
) -> list[csg.Node]:
    if values.get("file") is not None:
        raise error_at("unsupported construct: rotate_extrude(file=...) (DXF import)", st)
    angle = _number(st, values, "angle", 360.0)
    if math.isfinite(angle) and (angle <= -360.0 or angle > 360.0):
        angle = 360.0  # OpenSCAD's rule; a non-finite angle is refused by the node check
    fn, fa, fs = _fn_fa_fs(scope, st)
    return [
        csg.RotateExtrude(
            ev.child_nodes(st, scope), angle=angle, fn=fn, fa=fa, fs=fs, src=source_ref(st)
        )
    ]


def _projection(
    ev: ModuleEvaluator, st: Any, scope: Scope, values: dict[str, Value]
) -> list[csg.Node]:
    return [csg.Projection(ev.child_nodes(st, scope), _flag(st, values, "cut"), src=source_ref(st))]


def _make_builtin_modules() -> dict[str, BuiltinModule]:
    specs: list[BuiltinModule] = [
        BuiltinModule("cube", ("size", "center"), (), _box(csg.Cube, 3), children=False),
        BuiltinModule("sphere", ("r",), ("d",), _round(csg.Sphere), children=False),
        BuiltinModule(
            "cylinder",
            ("h", "r1", "r2", "center"),
            ("r", "d", "d1", "d2"),
            _cylinder,
            children=False,
        ),
        BuiltinModule(
            "polyhedron",
            ("points", "faces", "convexity"),
            ("triangles",),
            _polyhedron,
            children=False,
        ),
        BuiltinModule("square", ("size", "center"), (), _box(csg.Square, 2), children=False),
        BuiltinModule("circle", ("r",), ("d",), _round(csg.Circle), children=False),
        BuiltinModule("polygon", ("points", "paths", "convexity"), (), _polygon, children=False),
        BuiltinModule("translate", ("v",), (), _translate),
        BuiltinModule("rotate", ("a", "v"), (), _rotate),
        BuiltinModule("scale", ("v",), (), _scale),
        BuiltinModule("mirror", ("v",), (), _mirror),
        BuiltinModule("multmatrix", ("m",), (), _multmatrix),
        BuiltinModule("color", ("c", "alpha"), (), _color),
        BuiltinModule("union", (), (), _boolean("union")),
        BuiltinModule("difference", (), (), _boolean("difference")),
        BuiltinModule("intersection", (), (), _boolean("intersection")),
        BuiltinModule("hull", (), (), _hull),
        BuiltinModule("render", ("convexity",), (), _group),
        BuiltinModule("group", (), (), _group),
        BuiltinModule(
            "linear_extrude",
            ("height",),
            ("center", "convexity", "twist", "slices", "scale", "file", "layer", "origin"),
            _linear_extrude,
        ),
        BuiltinModule(
            "rotate_extrude", (), ("angle", "convexity", "file", "layer", "origin"), _rotate_extrude
        ),
        BuiltinModule("projection", ("cut",), ("convexity",), _projection),
    ]
    return {spec.name: spec for spec in specs}


BUILTIN_MODULES = _make_builtin_modules()
