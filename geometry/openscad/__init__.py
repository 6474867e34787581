"""Our OpenSCAD 2021.01 interpreter: ``.scad`` source → CSG tree → manifold3d meshes → scene."""
