"""Atomic image output: PNG files and one-page PDFs that embed a rendered image."""

from __future__ import annotations

import io
import struct
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from PIL import Image

from geometry.formats.atomic import atomic_path


def save_png(image: NDArray[np.uint8], dest: Path) -> Path:
    """Write an (H, W, 3|4) uint8 image as PNG via a temporary file; return ``dest``."""
    with atomic_path(dest) as tmp:
        Image.fromarray(np.ascontiguousarray(image)).convert("RGB").save(
            tmp, format="PNG", optimize=False
        )
    return dest


def save_pdf_from_image(image: NDArray[np.uint8], dest: Path, *, dpi: float = 200.0) -> Path:
    """Write a one-page PDF holding the image losslessly (pyvista has no robust vector PDF
    off-screen; PIL's PDF writer would re-encode it as JPEG)."""
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image)).convert("RGB").save(buf, format="PNG")
    return save_pdf_from_png(buf.getvalue(), dest, dpi=dpi)


def save_pdf_from_png(png: bytes, dest: Path, *, dpi: float = 200.0) -> Path:
    """Write a one-page PDF that embeds an 8-bit RGB PNG's compressed data as it is."""
    data = pdf_from_png(png, dpi=dpi)
    with atomic_path(dest) as tmp:
        tmp.write_bytes(data)
    return dest


def _png_chunks(png: bytes) -> Iterator[tuple[bytes, bytes]]:
    if png[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG")
    pos = 8
    while pos + 8 <= len(png):
        (length,) = struct.unpack(">I", png[pos : pos + 4])
        kind = png[pos + 4 : pos + 8]
        yield kind, png[pos + 8 : pos + 8 + length]
        pos += 12 + length


def pdf_from_png(png: bytes, *, dpi: float = 200.0) -> bytes:
    """A minimal one-page PDF whose page is the PNG image (Flate + PNG predictors, lossless).

    PDF's FlateDecode with ``/Predictor 15`` reads PNG's IDAT stream directly, so nothing is
    decoded or recompressed. Only non-interlaced 8-bit RGB PNGs are accepted.
    """
    width = height = 0
    idat = []
    for kind, body in _png_chunks(png):
        if kind == b"IHDR":
            width, height, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", body)
            if depth != 8 or ctype != 2 or interlace != 0:
                raise ValueError("only 8-bit RGB non-interlaced PNGs can be embedded")
        elif kind == b"IDAT":
            idat.append(body)
    stream = b"".join(idat)
    w_pt, h_pt = width * 72.0 / dpi, height * 72.0 / dpi
    content = f"q {w_pt:.3f} 0 0 {h_pt:.3f} 0 0 cm /Im0 Do Q".encode()
    objs = [
        b"<< /Type /Catalog /Pages 2 0 R >>",
        b"<< /Type /Pages /Kids [3 0 R] /Count 1 >>",
        (
            f"<< /Type /Page /Parent 2 0 R /MediaBox [0 0 {w_pt:.3f} {h_pt:.3f}] "
            "/Resources << /XObject << /Im0 4 0 R >> >> /Contents 5 0 R >>"
        ).encode(),
        (
            f"<< /Type /XObject /Subtype /Image /Width {width} /Height {height} "
            "/ColorSpace /DeviceRGB /BitsPerComponent 8 /Filter /FlateDecode "
            f"/DecodeParms << /Predictor 15 /Colors 3 /BitsPerComponent 8 /Columns {width} >> "
            f"/Length {len(stream)} >>\nstream\n"
        ).encode()
        + stream
        + b"\nendstream",
        f"<< /Length {len(content)} >>\nstream\n".encode() + content + b"\nendstream",
    ]
    out = bytearray(b"%PDF-1.4\n%\xe2\xe3\xcf\xd3\n")
    offsets = []
    for k, body in enumerate(objs, start=1):
        offsets.append(len(out))
        out += f"{k} 0 obj\n".encode() + body + b"\nendobj\n"
    xref = len(out)
    out += f"xref\n0 {len(objs) + 1}\n0000000000 65535 f \n".encode()
    out += b"".join(f"{o:010d} 00000 n \n".encode() for o in offsets)
    out += (
        f"trailer\n<< /Size {len(objs) + 1} /Root 1 0 R >>\nstartxref\n{xref}\n%%EOF\n"
    ).encode()
    return bytes(out)


def save_figure(fig: object, png: Path, pdf: Path, *, dpi: int = 200) -> list[Path]:
    """Save a matplotlib figure as PNG and (vector) PDF atomically; returns both paths."""
    with atomic_path(png) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)  # type: ignore[attr-defined]
    with atomic_path(pdf) as tmp:
        fig.savefig(tmp, format="pdf")  # type: ignore[attr-defined]
    return [png, pdf]
