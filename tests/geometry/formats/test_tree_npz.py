"""tree.npz: exact round trip, the arrays the writer refuses, located read errors."""

from __future__ import annotations

import io
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from geometry.errors import InputError
from geometry.formats.tree_npz import KEYS, TreeFile, read_tree, write_tree
from tests.geometry.formats.strategies import pose_arrays


@st.composite
def trees(draw: st.DrawFn) -> TreeFile:
    """Two trees (every parent index before its child, the root -1) and two paths, each
    empty or of at least two poses."""

    def parents(n: int) -> np.ndarray:
        return np.array([-1] + [draw(st.integers(0, i - 1)) for i in range(1, n)], np.int64)

    start = draw(pose_arrays(min_rows=1))
    goal = draw(pose_arrays(min_rows=1))
    raw, solution = (draw(st.one_of(st.just(np.zeros((0, 7))), pose_arrays(2))) for _ in "ab")
    ref = draw(pose_arrays(min_rows=1, max_rows=1))[0, :3]
    return TreeFile(start, parents(len(start)), goal, parents(len(goal)), raw, solution, ref)


def _same(a: TreeFile, b: TreeFile) -> bool:
    return all(
        np.array_equal(x, y) for x, y in zip(a.arrays().values(), b.arrays().values(), strict=True)
    )


@given(trees())
def test_any_tree_round_trips_exactly(tree: TreeFile) -> None:
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "tree.npz"
        write_tree(p, tree)
        with np.load(p) as z:
            assert sorted(z.files) == sorted(KEYS)
        got = read_tree(p)
    assert _same(got, tree)
    assert got.start_parents.dtype == np.int64 and got.raw_path.shape[1] == 7


def _tree() -> TreeFile:
    pose = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    poses = np.stack([pose, pose + [1, 0, 0, 0, 0, 0, 0]])
    return TreeFile(poses, np.array([-1, 0]), poses, np.array([-1, 0]), poses, poses, np.zeros(3))


def test_writer_refuses_what_the_reader_would(tmp_path: Path) -> None:
    good = _tree()
    write_tree(tmp_path / "ok.npz", good)
    for change in (
        {"start_parents": np.array([-1, 5])},
        {"goal_poses": np.zeros((0, 7)), "goal_parents": np.zeros(0, np.int64)},
        {"raw_path": good.raw_path[:1]},
        {"solution_path": np.full((2, 7), np.nan)},
    ):
        with pytest.raises(ValueError):
            write_tree(tmp_path / "bad.npz", TreeFile(**{**good.__dict__, **change}))
    assert not (tmp_path / "bad.npz").exists()


def _save(tmp_path: Path, **change: np.ndarray) -> Path:
    arrays = {**_tree().arrays(), **change}
    p = tmp_path / "tree.npz"
    np.savez(p, **arrays)
    return p


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"start_tree_poses": np.zeros((0, 7))}, "start_tree_poses is empty"),
        ({"goal_tree_parents": np.array([-1])}, "goal_tree_parents shape"),
        ({"start_tree_parents": np.array([-1, 2])}, "out-of-range"),
        ({"raw_path": np.zeros((1, 7))}, "raw_path must be"),
        ({"reference_point": np.zeros(4)}, "reference_point shape"),
        ({"solution_path": np.tile([0, 0, 0, 2.0, 0, 0, 0], (2, 1))}, r"solution_path\[0\]"),
    ],
)
def test_bad_trees_name_the_file_and_array(tmp_path: Path, change: dict, message: str) -> None:
    p = _save(tmp_path, **change)
    with pytest.raises(InputError, match=message) as err:
        read_tree(p)
    assert str(p) in str(err.value)


def test_missing_array_and_file(tmp_path: Path) -> None:
    arrays = _tree().arrays()
    del arrays["raw_path"]
    np.savez(tmp_path / "tree.npz", **arrays)
    with pytest.raises(InputError, match="missing arrays"):
        read_tree(tmp_path / "tree.npz")
    with pytest.raises(InputError, match="not found"):
        read_tree(tmp_path / "none.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(InputError, match="cannot read"):
        read_tree(tmp_path / "junk.npz")


@pytest.mark.parametrize("keep", [0.1, 0.5, 0.9, 0.99])
def test_a_truncated_file_is_an_input_error(tmp_path: Path, keep: float) -> None:
    write_tree(tmp_path / "tree.npz", _tree())
    data = (tmp_path / "tree.npz").read_bytes()
    (tmp_path / "tree.npz").write_bytes(data[: int(len(data) * keep)])
    with pytest.raises(InputError, match="tree.npz: cannot read"):
        read_tree(tmp_path / "tree.npz")


def test_a_corrupted_compression_method_is_an_input_error(tmp_path: Path) -> None:
    """The first central-directory entry's method (bytes 10-11, 0 = stored) set to 99."""
    p = tmp_path / "tree.npz"
    write_tree(p, _tree())
    data = bytearray(p.read_bytes())
    at = data.index(b"PK\x01\x02")
    assert data[at + 10 : at + 12] == b"\x00\x00"
    data[at + 10] = 99
    p.write_bytes(bytes(data))
    with pytest.raises(InputError, match="tree.npz: cannot read"):
        read_tree(p)


def test_a_corrupted_array_shape_is_an_input_error(tmp_path: Path) -> None:
    """A (well-formed) array header claiming 10**11 poses: refused without allocating."""
    p = tmp_path / "tree.npz"
    with zipfile.ZipFile(p, "w") as zf:
        for key, a in _tree().arrays().items():
            buf = io.BytesIO()
            if key == "start_tree_poses":
                header = {"descr": "<f8", "fortran_order": False, "shape": (10**11, 7)}
                np.lib.format.write_array_header_1_0(buf, header)
                buf.write(a.tobytes())
            else:
                np.save(buf, a)
            zf.writestr(f"{key}.npy", buf.getvalue())
    with pytest.raises(InputError, match="tree.npz: cannot read"):
        read_tree(p)
