"""One module per file format, each holding its reader and its writer, used by every
stage and by the test fixtures (formats in docs/architecture.md):

    scene_json      build/scene.json (bodies, meshes, placements, colours)
    path_csv        out/path.csv (waypoints)
    trajectory_csv  out/trajectory.csv (the timed motion with velocities)
    tree_npz        out/tree.npz (both RRT trees, the raw and the solution path)
    plan_json       out/plan.json (a typed record: the plan's facts and proofs)

with the rule every pose reader applies (``poses``), atomic writes (``atomic``), JSON
objects read with located errors (``jsonio``) and the checks on the meshes a scene names
(``mesh_checks``: recorded hashes, closed surfaces). Errors are ``geometry.errors.InputError``
naming the file and the row, key or array.
"""
