"""Every output of render_all exists, decodes and shows something (synthetic scene)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from tests.render.conftest import DURATION_S, FPS

PNGS = {
    "path": (1600, 1200),
    "trees_3d": (1600, 1200),
    "trees_2d": (1600, 1000),
    "keyposes": (1600, 1200),
    "kinematics": (1600, 1400),
}
RING_YELLOW = np.array([196, 186, 33])


def _png(rendered: dict, stem: str) -> np.ndarray:
    path = rendered["out"] / "figures" / f"{stem}.png"
    assert path.is_file()
    with Image.open(path) as im:
        im.load()
        return np.asarray(im.convert("RGB"))


def _yellowish(img: np.ndarray) -> int:
    """Pixels close in hue to the synchro rings' yellow (shaded brighter or darker)."""
    r, g, b = (img[..., k].astype(float) for k in range(3))
    return int(np.sum((r > 90) & (g > 80) & (b < 0.45 * r) & (np.abs(r - g) < 0.25 * r)))


def test_written_files(rendered: dict) -> None:
    out: Path = rendered["out"]
    names = {p.relative_to(out).as_posix() for p in rendered["files"]}
    expected = {f"figures/{s}.{e}" for s in PNGS for e in ("png", "pdf")}
    expected |= {"animation.mp4", "animation.gif", "report.md"}
    assert names == expected
    assert not list(out.rglob("*.tmp")), "temporary files left behind"


@pytest.mark.parametrize("stem", sorted(PNGS))
def test_png_decodes_and_not_blank(rendered: dict, stem: str) -> None:
    img = _png(rendered, stem)
    w, h = PNGS[stem]
    assert img.shape[1] >= w and img.shape[0] >= h
    assert img.reshape(-1, 3).std(axis=0).mean() > 15.0


@pytest.mark.parametrize("stem", ["path", "keyposes"])
def test_mainshaft_colour_present(rendered: dict, stem: str) -> None:
    assert _yellowish(_png(rendered, stem)) > 200


@pytest.mark.parametrize("stem", ["trees_3d", "trees_2d"])
def test_tree_colours_present(rendered: dict, stem: str) -> None:
    img = _png(rendered, stem).astype(int)
    from render.scene3d import GOAL_TREE_COLOR, SOLUTION_COLOR, START_TREE_COLOR

    for colour in (START_TREE_COLOR, GOAL_TREE_COLOR, SOLUTION_COLOR):
        ref = (np.array(colour) * 255).astype(int)
        near = np.abs(img - ref).max(axis=-1) < 40
        assert near.sum() > 30, colour


@pytest.mark.parametrize("stem", sorted(PNGS))
def test_pdf_one_page(rendered: dict, stem: str) -> None:
    data = (rendered["out"] / "figures" / f"{stem}.pdf").read_bytes()
    assert data.startswith(b"%PDF-")
    assert b"%%EOF" in data[-64:]
    assert len(re.findall(rb"/Type\s*/Page(?![a-zA-Z])", data)) == 1


def _decode(path: Path) -> tuple[dict, list[np.ndarray]]:
    import imageio_ffmpeg

    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta["size"]
    frames = [np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in gen]
    return meta, frames


def _moving_mask(out: Path, frame: int) -> np.ndarray:
    """Pixels covered by the moving body alone at a frame, with the animation's camera."""
    import pyvista as pv

    from geometry.pose import pose_to_matrix
    from render.animation import AnimationSettings, frame_plan
    from render.inputs import load_outputs
    from render.scene3d import SceneMeshes

    meshes = SceneMeshes(load_outputs(out))
    plan = frame_plan(meshes, AnimationSettings(duration_s=DURATION_S, fps=FPS))
    pl = pv.Plotter(off_screen=True, window_size=list(plan.size))
    pl.set_background("black")
    actor = pl.add_mesh(meshes.moving.poly, color="white", lighting=False)
    actor.user_matrix = pose_to_matrix(plan.poses[frame])
    plan.camera(pl, frame)
    img = np.asarray(pl.screenshot(return_img=True))
    pl.close()
    return img[..., 0] > 128


def test_mp4_frames_resolution_codec(rendered: dict) -> None:
    meta, frames = _decode(rendered["out"] / "animation.mp4")
    assert meta["codec"] == "h264"
    assert tuple(meta["size"]) == (1280, 720)
    assert meta["fps"] == pytest.approx(FPS)
    assert len(frames) == round(DURATION_S * FPS)


def _without_moving(out: Path, frame: int) -> np.ndarray:
    """The animation's frame re-rendered with the moving body hidden."""
    from render.animation import AnimationSettings, animation_plotter, frame_plan
    from render.inputs import load_outputs
    from render.scene3d import SceneMeshes

    meshes = SceneMeshes(load_outputs(out))
    plan = frame_plan(meshes, AnimationSettings(duration_s=DURATION_S, fps=FPS))
    pl, actor, _ = animation_plotter(meshes, plan)
    actor.SetVisibility(False)
    plan.camera(pl, frame)
    img = np.asarray(pl.screenshot(return_img=True))[..., :3].astype(int)
    pl.close()
    return img


@pytest.mark.parametrize("which", ["first", "last"])
def test_mp4_shows_the_mainshaft_where_it_is(rendered: dict, which: str) -> None:
    """Against the same view without the mainshaft: the frame differs inside the mainshaft's
    silhouette and matches (up to compression and the time label) elsewhere."""
    _, frames = _decode(rendered["out"] / "animation.mp4")
    k = 0 if which == "first" else len(frames) - 1
    mask = _moving_mask(rendered["out"], k)
    assert mask.sum() > 500
    empty = _without_moving(rendered["out"], k)
    diff = np.abs(frames[k].astype(int) - empty).max(axis=-1)
    outside = ~mask
    outside[-60:, -260:] = False  # the time label changes
    assert np.mean(diff[mask] > 12) > 0.5
    assert np.mean(diff[outside]) < 3.0


def test_mp4_first_and_last_frames_differ_where_the_mainshaft_was(rendered: dict) -> None:
    _, frames = _decode(rendered["out"] / "animation.mp4")
    mask = _moving_mask(rendered["out"], 0)
    diff = np.abs(frames[0].astype(int) - frames[-1].astype(int)).max(axis=-1)
    assert np.mean(diff[mask] > 12) > 0.5


def test_gif_preview(rendered: dict) -> None:
    with Image.open(rendered["out"] / "animation.gif") as im:
        assert im.format == "GIF"
        assert im.n_frames >= 5
        assert im.size[0] <= 640


def test_report_embeds_every_figure(rendered: dict) -> None:
    out: Path = rendered["out"]
    text = (out / "report.md").read_text()
    links = re.findall(r"\]\(([^)]+)\)", text)
    for stem in PNGS:
        assert f"figures/{stem}.png" in links
        assert f"figures/{stem}.pdf" in links
    assert "animation.mp4" in links and "animation.gif" in links
    for link in links:
        assert (out / link).is_file(), link
    for needle in (
        "RRT-Connect",
        "manifold3d",
        "python-fcl",
        "pyvista",
        "trimesh",
        "minimum clearance",
        "Start contact",
        "Release",
        "start tree vertices",
        "it touches for **0 mm**",
        "smallest normal speed at the contacts",
        "| countershaft | yes |",
        "RRT-Connect (seed 1) found",
    ):
        assert needle in text, needle
