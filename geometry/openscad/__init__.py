"""Our OpenSCAD 2021.01 interpreter: ``.scad`` source -> CSG tree -> manifold3d meshes -> scene.

    from geometry.openscad import build_scene

    build_scene("scad/sm465_assembled.scad", "build")  # build/scene.json, build/meshes/
    update_scene("scad/sm465_assembled.scad", "build").up_to_date  # True: nothing rebuilt

``evaluate_file`` / ``evaluate_source`` stop at the CSG tree (``EvalResult``: nodes, files
read, echoes); ``build_bodies`` meshes its bodies in memory. Bad input raises
``geometry.errors.ScadError`` located by file, line and column; every build spends a
``Budget`` of explicit ``Limits`` (SCAD_* environment variables).

Modules, each importing only those above it::

    limits             resource limits, the Budget, the deep-stack thread
    literal_tables     vectors of number literals read around the parser (polyhedra)
    parse              source text -> openscad-parser AST (located syntax errors, caches)
    csg                the CSG tree: frozen dataclasses between the evaluator and the builder
    colors             colour names, hex strings and vectors -> RGBA
    values             values and scopes; truth, equality, printing, escapes
    operators          arithmetic and comparison on values
    transforms         degree trigonometry and the 4x4 matrices of the transforms
    fragments          fragments of a circle and slices of an extrusion ($fn, $fa, $fs)
    positions          where AST nodes stand (located errors, CSG source references)
    builtin_functions  sin, len, concat, lookup, str, ...
    builtin_modules    cube, sphere, translate, color, union, linear_extrude, ...
    expressions        ExpressionEvaluator: expressions and function calls
    evaluator          Evaluator: statements, modules, children(), include/use; the entry
    tessellation       OpenSCAD's vertex placement, its Clipper grid, the kernels' range
    extrude            linear_extrude and rotate_extrude meshes
    mesh_arrays        per-leaf colours and a solid's coloured triangle arrays
    mesh_build         MeshBuilder: CSG nodes -> manifold3d solids
    scene              bodies of an assembly -> STL, colours and scene.json
"""

from geometry.openscad.evaluator import EvalResult, evaluate_file, evaluate_source
from geometry.openscad.limits import Budget, Limits
from geometry.openscad.scene import SceneUpdate, build_bodies, build_scene, update_scene

__all__ = [
    "Budget",
    "EvalResult",
    "Limits",
    "SceneUpdate",
    "build_bodies",
    "build_scene",
    "evaluate_file",
    "evaluate_source",
    "update_scene",
]
