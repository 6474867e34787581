"""Atomic image output and the lossless PNG-in-PDF writer."""

from __future__ import annotations

import io
import re
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from render.output import atomic_path, pdf_from_png, save_pdf_from_image, save_png


def _png(img: np.ndarray) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(img).save(buf, format="PNG")
    return buf.getvalue()


def test_pdf_structure_and_stream() -> None:
    rng = np.random.default_rng(1)
    img = rng.integers(0, 255, (37, 53, 3), dtype=np.uint8)
    pdf = pdf_from_png(_png(img), dpi=72)
    assert pdf.startswith(b"%PDF-1.4") and pdf.rstrip().endswith(b"%%EOF")
    assert len(re.findall(rb"/Type\s*/Page(?![a-zA-Z])", pdf)) == 1
    assert b"/MediaBox [0 0 53.000 37.000]" in pdf
    # every xref offset points at its object
    xref = int(re.search(rb"startxref\n(\d+)", pdf).group(1))
    table = pdf[xref:].split(b"\n")
    entries = [line for line in table[3:] if line.endswith(b" n ")]
    assert len(entries) == 5
    for k, line in enumerate(entries, start=1):
        off = int(line[:10])
        assert pdf[off:].startswith(f"{k} 0 obj".encode())
    # the image stream is PNG scanlines: one filter byte + 3 bytes per pixel per row
    m = re.search(rb"/Length (\d+) >>\nstream\n", pdf)
    start = m.end()
    raw = zlib.decompress(pdf[start : start + int(m.group(1))])
    assert len(raw) == 37 * (1 + 53 * 3)


def test_pdf_rejects_non_rgb_png() -> None:
    buf = io.BytesIO()
    Image.new("L", (4, 4)).save(buf, format="PNG")
    with pytest.raises(ValueError):
        pdf_from_png(buf.getvalue())


def test_saves_are_atomic_and_readable(tmp_path: Path) -> None:
    img = np.zeros((10, 12, 4), dtype=np.uint8)
    img[..., 0] = 200
    png = save_png(img, tmp_path / "a.png")
    pdf = save_pdf_from_image(img[..., :3], tmp_path / "a.pdf")
    with Image.open(png) as im:
        assert im.mode == "RGB" and im.size == (12, 10)
    assert pdf.read_bytes().startswith(b"%PDF")
    assert oct(png.stat().st_mode & 0o777) != oct(0o600)
    with pytest.raises(RuntimeError), atomic_path(tmp_path / "b.png") as tmp:
        tmp.write_bytes(b"partial")
        raise RuntimeError("boom")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.pdf", "a.png"]
