"""render.animation: the frame plan, the camera track, the GIF writer, and a tiny video
(the video test needs an off-screen renderer and skips without one)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from render.animation import AnimationSettings, camera_track, frame_plan, save_gif
from render.inputs import PlanOutputs, load_outputs
from render.scene3d import SceneMeshes


@pytest.fixture
def outputs(plan_copy: Path) -> PlanOutputs:
    """The synthetic plan folder, loaded."""
    return load_outputs(plan_copy)


def test_settings_count_frames() -> None:
    assert AnimationSettings(duration_s=10.0, fps=30).frames == 300
    assert AnimationSettings(duration_s=0.01, fps=1).frames == 2  # never fewer than two


def test_camera_track_eases_a_thirty_degree_orbit() -> None:
    az, el = camera_track(101, azimuth_deg=-62.0)
    assert az[0] == pytest.approx(-77.0) and az[-1] == pytest.approx(-47.0)
    assert np.all(np.diff(az) >= 0)  # one way round
    assert np.diff(az)[0] < np.diff(az)[50] > np.diff(az)[-1]  # eased in and out
    assert el[0] == pytest.approx(18.0) and el[-1] == pytest.approx(18.0)
    assert el.max() == pytest.approx(26.0)


def test_frame_plan_maps_video_time_onto_the_trajectory(outputs: PlanOutputs) -> None:
    settings = AnimationSettings(duration_s=1.0, fps=9, size=(321, 199))
    plan = frame_plan(SceneMeshes(outputs), settings)
    assert len(plan.times) == len(plan.poses) == settings.frames == 9
    assert plan.times[0] == outputs.times[0] and plan.times[-1] == outputs.times[-1]
    np.testing.assert_allclose(np.diff(plan.times), np.diff(plan.times)[0])
    np.testing.assert_allclose(plan.poses, outputs.poses_at(plan.times))
    assert plan.size == (320, 198)  # even, for H.264
    assert plan.centre.shape == (9, 3) and np.all(plan.distance > 0)


def test_save_gif_writes_every_frame(tmp_path: Path) -> None:
    frames = []
    for i in range(5):  # a dark square moving across a white frame
        a = np.full((24, 32, 3), 255, dtype=np.uint8)
        a[8:16, 4 * i : 4 * i + 8] = (20, 40, 200)
        frames.append(Image.fromarray(a))
    dest = save_gif(frames, tmp_path / "a.gif", fps=5.0)
    with Image.open(dest) as im:
        assert im.n_frames == 5 and im.size == (32, 24)
        assert im.info["duration"] == 200 and im.info["loop"] == 0
        im.seek(4)
        last = np.asarray(im.convert("RGB"))
    assert last[12, 20].tolist() != [255, 255, 255] and last[12, 2].tolist() == [255, 255, 255]
    assert [p.name for p in tmp_path.iterdir()] == ["a.gif"]


def test_render_animation_writes_a_small_video(outputs: PlanOutputs, tmp_path: Path) -> None:
    import imageio_ffmpeg

    from render.animation import render_animation
    from render.offscreen import OffscreenUnavailable, ensure_offscreen

    try:
        ensure_offscreen()
    except OffscreenUnavailable as exc:  # pragma: no cover - depends on the machine
        pytest.skip(str(exc))
    settings = AnimationSettings(duration_s=1.0, fps=4, size=(160, 96), gif_width=80, gif_fps=4)
    mp4, gif = tmp_path / "v" / "a.mp4", tmp_path / "v" / "a.gif"
    mp4.parent.mkdir()
    assert render_animation(SceneMeshes(outputs), mp4, gif, settings, progress=False) == [mp4, gif]
    reader = imageio_ffmpeg.read_frames(str(mp4))
    assert next(reader)["size"] == (160, 96)
    assert sum(1 for _ in reader) == 4
    with Image.open(gif) as im:
        assert im.n_frames == 4 and im.size == (80, 48)
    assert sorted(p.name for p in mp4.parent.iterdir()) == ["a.gif", "a.mp4"]
