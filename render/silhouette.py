"""A body's orthographic silhouette on a matplotlib axes: the projection of every triangle.

Up to ``VECTOR_TRIANGLES`` triangles each is drawn as a filled polygon (the outline
exact at any zoom, rasterised in the PDF). Above, the triangles are painted into a
boolean image of ``RASTER_PIXELS`` along the projection's longer side with Pillow and
the image is shown in their place: matplotlib spends ~30 us per polygon, so a
327,680-triangle mesh took 28 s for the three views of ``trees_2d``; painted, it takes
about a second, at the resolution of the saved figure.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["RASTER_PIXELS", "VECTOR_TRIANGLES", "silhouette"]

#: meshes with more triangles than this are painted into an image
VECTOR_TRIANGLES = 20_000
#: pixels of that image along the projection's longer side
RASTER_PIXELS = 1600


def silhouette(
    ax: Any,
    verts: NDArray[np.float64],
    faces: NDArray[np.int64],
    axes: tuple[int, int],
    color: tuple[float, ...],
    zorder: float,
    label: str | None,
) -> None:
    """Fill the projection of every triangle of ``verts[faces]`` on the world axes
    ``axes`` (i, j) in ``color`` (opaque) at ``zorder``, with ``label`` for the legend."""
    tri = verts[faces][:, :, list(axes)]
    if len(tri) <= VECTOR_TRIANGLES:
        from matplotlib.collections import PolyCollection

        pc = PolyCollection(
            tri,
            facecolors=[color],
            edgecolors=[color],
            linewidths=0.4,
            rasterized=True,
            zorder=zorder,
            label=label,
        )
        ax.add_collection(pc)
        return
    image, extent = _painted(tri, color)
    ax.imshow(
        image,
        extent=extent,
        origin="lower",
        interpolation="nearest",
        zorder=zorder,
        aspect="auto",
    )
    ax.fill([], [], color=color, label=label)  # the legend's swatch


def _painted(
    tri: NDArray[np.float64], color: tuple[float, ...]
) -> tuple[NDArray[np.uint8], tuple[float, float, float, float]]:
    """An RGBA image of the (T, 3, 2) triangles painted in ``color`` (transparent
    elsewhere) and its extent (left, right, bottom, top) in the triangles' units."""
    from PIL import Image, ImageDraw

    lo, hi = tri.reshape(-1, 2).min(axis=0), tri.reshape(-1, 2).max(axis=0)
    span = float(max((hi - lo).max(), 1e-12))
    size = np.maximum(1, np.ceil((hi - lo) / span * RASTER_PIXELS)).astype(int)
    px = (tri - lo) / span * RASTER_PIXELS  # pixel coordinates, y up
    mask = Image.new("1", (int(size[0]) + 1, int(size[1]) + 1), 0)
    draw = ImageDraw.Draw(mask)
    polygon = draw.polygon
    for xy in px.reshape(-1, 6).tolist():  # flat x0, y0, x1, y1, x2, y2: few objects
        polygon(xy, fill=1, outline=1)
    alpha = np.asarray(mask, dtype=bool)
    rgba = np.zeros((*alpha.shape, 4), dtype=np.uint8)
    rgba[alpha] = [int(round(255 * c)) for c in (*color[:3], 1.0)]
    w, h = mask.size
    scale = span / RASTER_PIXELS
    return rgba, (float(lo[0]), float(lo[0] + w * scale), float(lo[1]), float(lo[1] + h * scale))
