"""Atomic image output: PNG files and one-page PDFs that embed a rendered image."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from PIL import Image

from geometry.atomic import atomic_path as _atomic_path


@contextlib.contextmanager
def atomic_path(dest: Path) -> Iterator[Path]:
    """``geometry.atomic.atomic_path`` that also gives the file normal permissions (0644 & umask).

    ``tempfile.mkstemp`` creates files readable by the owner only; figures are for sharing.
    """
    with _atomic_path(dest) as tmp:
        yield tmp
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)


def save_png(image: NDArray[np.uint8], dest: Path) -> Path:
    """Write an (H, W, 3|4) uint8 image as PNG via a temporary file; return ``dest``."""
    with atomic_path(dest) as tmp:
        Image.fromarray(np.ascontiguousarray(image)).save(tmp, format="PNG", optimize=False)
    return dest


def save_pdf_from_image(image: NDArray[np.uint8], dest: Path, *, dpi: float = 200.0) -> Path:
    """Write a one-page PDF holding the image (pyvista has no robust vector PDF off-screen)."""
    with atomic_path(dest) as tmp:
        Image.fromarray(np.ascontiguousarray(image)).convert("RGB").save(
            tmp, format="PDF", resolution=dpi
        )
    return dest


def save_figure(fig: object, png: Path, pdf: Path, *, dpi: int = 200) -> list[Path]:
    """Save a matplotlib figure as PNG and (vector) PDF atomically; returns both paths."""
    with atomic_path(png) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)  # type: ignore[attr-defined]
    with atomic_path(pdf) as tmp:
        fig.savefig(tmp, format="pdf")  # type: ignore[attr-defined]
    return [png, pdf]
