"""The off-screen check names the Debian packages instead of letting VTK crash."""

from __future__ import annotations

import pytest

from render import offscreen


def test_missing_libraries_named(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(offscreen, "_loadable", lambda name: False)
    monkeypatch.setattr(offscreen, "_dri_driver_present", lambda: False)
    with pytest.raises(offscreen.OffscreenUnavailable) as ei:
        offscreen.probe_backend()
    msg = str(ei.value)
    for pkg in ("libegl1", "libegl-mesa0", "libgl1-mesa-dri"):
        assert pkg in msg


def test_osmesa_fallback(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(offscreen, "_loadable", lambda name: name.startswith("libOSMesa"))
    assert offscreen.probe_backend().window_class == offscreen.OSMESA_WINDOW


def test_configures_pyvista() -> None:
    try:
        backend = offscreen.ensure_offscreen()
    except offscreen.OffscreenUnavailable as exc:  # pragma: no cover - machine dependent
        pytest.skip(str(exc))
    import os

    import pyvista

    assert os.environ["VTK_DEFAULT_OPENGL_WINDOW"] == backend.window_class
    assert pyvista.OFF_SCREEN is True
    assert pyvista.global_theme.multi_samples == 0
