"""Off-screen rendering set-up: find EGL (or OSMesa) before VTK can crash, configure pyvista.

With neither EGL nor OSMesa present, VTK kills the process with SIGSEGV when the first
render window is created instead of raising. :func:`ensure_offscreen` checks for the
libraries first and raises :class:`OffscreenUnavailable` naming the Debian packages.
It must run before the first ``pyvista.Plotter`` is created (importing pyvista is fine).
"""

from __future__ import annotations

import ctypes
import glob
import os
from dataclasses import dataclass

EGL_PACKAGES = ("libegl1", "libegl-mesa0", "libgl1-mesa-dri")
EGL_WINDOW = "vtkEGLRenderWindow"
OSMESA_WINDOW = "vtkOSOpenGLRenderWindow"

_DRI_DIRS = (
    "/usr/lib/x86_64-linux-gnu/dri",
    "/usr/lib/aarch64-linux-gnu/dri",
    "/usr/lib/*-linux-gnu/dri",
    "/usr/lib64/dri",
    "/usr/lib/dri",
)


class OffscreenUnavailable(RuntimeError):
    """No usable off-screen OpenGL (EGL with Mesa, or OSMesa) on this machine."""


@dataclass(frozen=True)
class OffscreenBackend:
    """The chosen VTK render-window class and what was found."""

    window_class: str
    found: tuple[str, ...]


def _loadable(name: str) -> bool:
    try:
        ctypes.CDLL(name)
    except OSError:
        return False
    return True


def _dri_driver_present() -> bool:
    dirs = [d for d in os.environ.get("LIBGL_DRIVERS_PATH", "").split(":") if d]
    dirs += list(_DRI_DIRS)
    for pattern in dirs:
        for d in glob.glob(pattern):
            if glob.glob(os.path.join(d, "swrast_dri.so")) or glob.glob(
                os.path.join(d, "*_dri.so")
            ):
                return True
    # Newer Mesa keeps the drivers in libgallium-*.so beside libEGL_mesa.
    return bool(glob.glob("/usr/lib/*-linux-gnu/libgallium*.so*"))


def probe_backend() -> OffscreenBackend:
    """Return the off-screen backend to use; raise :class:`OffscreenUnavailable` if none.

    EGL needs the glvnd loader (``libEGL.so.1``, package libegl1), the Mesa EGL vendor
    (``libEGL_mesa.so.0``, libegl-mesa0) and a Mesa DRI driver (libgl1-mesa-dri).
    OSMesa (``libOSMesa.so``) is the fallback.
    """
    egl = {
        "libEGL.so.1 (libegl1)": _loadable("libEGL.so.1"),
        "libEGL_mesa.so.0 (libegl-mesa0)": _loadable("libEGL_mesa.so.0"),
        "Mesa DRI driver (libgl1-mesa-dri)": _dri_driver_present(),
    }
    if all(egl.values()):
        return OffscreenBackend(EGL_WINDOW, tuple(egl))
    for name in ("libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"):
        if _loadable(name):
            return OffscreenBackend(OSMESA_WINDOW, (name,))
    missing = ", ".join(k for k, ok in egl.items() if not ok)
    raise OffscreenUnavailable(
        "off-screen rendering needs EGL with Mesa (or OSMesa); missing: "
        f"{missing}. Install the Debian packages: apt-get install {' '.join(EGL_PACKAGES)}"
    )


_CONFIGURED: OffscreenBackend | None = None


def ensure_offscreen() -> OffscreenBackend:
    """Check the libraries, pick the VTK window class and configure pyvista for off-screen use.

    Sets ``VTK_DEFAULT_OPENGL_WINDOW`` (kept if the user chose a class that is available),
    ``pyvista.OFF_SCREEN = True`` and ``pyvista.global_theme.multi_samples = 0`` (MSAA with
    depth peeling makes translucent meshes vanish off-screen). Idempotent.
    """
    global _CONFIGURED
    if _CONFIGURED is not None:
        return _CONFIGURED
    backend = probe_backend()
    wanted = os.environ.get("VTK_DEFAULT_OPENGL_WINDOW")
    if wanted != backend.window_class:
        if wanted == OSMESA_WINDOW and _loadable("libOSMesa.so.8"):
            backend = OffscreenBackend(OSMESA_WINDOW, ("libOSMesa.so.8",))
        os.environ["VTK_DEFAULT_OPENGL_WINDOW"] = backend.window_class
    import pyvista

    pyvista.OFF_SCREEN = True
    pyvista.global_theme.multi_samples = 0
    pyvista.global_theme.notebook = False
    _CONFIGURED = backend
    return backend
