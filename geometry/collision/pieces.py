"""Which of a body's pieces overlap an obstacle's (the pieces: ``geometry.solids``).

Surface-mesh collision checks see nothing when a piece lies wholly inside an obstacle
(or an obstacle's piece wholly inside the body): no surfaces cross. ``piece_overlaps``
measures the exact intersection volume of every (body piece, obstacle piece) pair, so
such a case is found and named piece by piece; a sum over the whole body could not say
which piece it is.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import manifold3d as mf
import numpy as np
from numpy.typing import NDArray

from geometry.solids import box_centre

Array = NDArray[np.float64]

#: a piece counts as wholly inside when the overlap is this close to its whole volume
WHOLLY_REL = 1e-6


@dataclass(frozen=True)
class PieceOverlap:
    """A body piece and an obstacle piece sharing volume at a pose.

    ``kind``: ``"inside"`` (the body piece lies wholly inside the obstacle), ``"around"``
    (the obstacle piece lies wholly inside the body), else ``"penetrates"``. Pieces are
    numbered from 1 out of ``*_pieces``; ``body_centre`` is the body piece's bounding-box
    centre in the body's local frame (mm), ``volume_mm3`` the exact shared volume.
    """

    obstacle: str
    kind: str
    volume_mm3: float
    body_piece: int
    body_pieces: int
    body_centre: Array
    obstacle_piece: int
    obstacle_pieces: int

    def describe(self) -> str:
        """One clause for an error message, e.g. "piece 2 of 3 of the body (centre
        [5, 0, 3] mm, local) lies wholly inside case"."""
        body = "the body"
        if self.body_pieces > 1:
            c = ", ".join(f"{x:.6g}" for x in self.body_centre)
            body = f"piece {self.body_piece} of {self.body_pieces} of the body"
            body += f" (centre [{c}] mm, local)"
        obstacle = self.obstacle
        if self.obstacle_pieces > 1:
            obstacle = f"piece {self.obstacle_piece} of {self.obstacle_pieces} of {self.obstacle}"
        if self.kind == "inside":
            return f"{body} lies wholly inside {obstacle}"
        if self.kind == "around":
            return f"{obstacle} lies wholly inside {body}"
        return f"{body} penetrates {obstacle} (intersection volume {self.volume_mm3:.6g} mm^3)"


def piece_overlaps(
    body: Sequence[mf.Manifold],
    transform: Array,
    obstacles: dict[str, Sequence[mf.Manifold]],
    tol_mm3: float,
) -> list[PieceOverlap]:
    """Every (body piece, obstacle piece) pair whose exact intersection volume exceeds
    ``tol_mm3``, the body's local pieces placed by ``transform`` (3x4 [R | t]) and the
    obstacles' pieces given in the world frame. Pairs whose boxes are apart are skipped."""
    placed = [p.transform(transform) for p in body]
    boxes = [np.asarray(p.bounding_box(), dtype=np.float64) for p in placed]
    found: list[PieceOverlap] = []
    for name, pieces in obstacles.items():
        for j, obs in enumerate(pieces):
            ob = np.asarray(obs.bounding_box(), dtype=np.float64)
            for i, piece in enumerate(placed):
                if np.any(boxes[i][:3] > ob[3:]) or np.any(ob[:3] > boxes[i][3:]):
                    continue
                vol = float((piece ^ obs).volume())
                if vol <= tol_mm3:
                    continue
                kind = "penetrates"
                if vol >= piece.volume() * (1.0 - WHOLLY_REL) - tol_mm3:
                    kind = "inside"
                elif vol >= obs.volume() * (1.0 - WHOLLY_REL) - tol_mm3:
                    kind = "around"
                found.append(
                    PieceOverlap(
                        name, kind, vol, i + 1, len(body), box_centre(body[i]), j + 1, len(pieces)
                    )
                )
    return found
