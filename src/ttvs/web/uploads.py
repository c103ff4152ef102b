"""Upload checks: image type and pixel count from the header, before anything decodes it."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from ttvs.web.errors import ApiError, one_line


async def receive(upload: Any, dest: Path, hasher: Any, limit_bytes: int, what: str) -> int:
    """Write an upload to ``dest`` in 1 MiB chunks (never whole in memory), feeding ``hasher``
    (its id) on the way; returns the byte count. ApiError 413 over ``limit_bytes``: ``dest`` is
    then partial, and the caller removes it."""
    import asyncio

    n = 0
    with dest.open("wb") as out:
        while chunk := await upload.read(1 << 20):
            n += len(chunk)
            if n > limit_bytes:
                raise ApiError(413, f"the {what} is over the limit of {limit_bytes} bytes")
            hasher.update(chunk)
            await asyncio.to_thread(out.write, chunk)
    return n


def sniff_image(data: bytes | Path) -> tuple[str, int, int]:
    """``(ext, width, height)`` of a JPEG or PNG (bytes, or a file) from its header.

    Pillow's ``Image.open`` reads only the header, so a 100,000 x 100,000 "bomb" of a few
    kilobytes is measured, not decoded. ApiError 415 for anything else.
    """
    from PIL import Image

    if isinstance(data, Path):
        with data.open("rb") as f:
            head = f.read(16)
        source: Any = data
    else:
        head, source = data[:16], io.BytesIO(data)
    if head[:3] == b"\xff\xd8\xff":
        ext = "jpg"
    elif head[:8] == b"\x89PNG\r\n\x1a\n":
        ext = "png"
    else:
        raise ApiError(415, "the upload is not a JPEG or PNG image")
    try:
        with Image.open(source) as im:
            w, h = im.size
    except Image.DecompressionBombError:
        raise ApiError(413, "the image has too many pixels (decompression bomb)") from None
    except Exception as exc:  # noqa: BLE001 - any header Pillow cannot read is a bad upload
        raise ApiError(
            415, f"the upload is not a readable JPEG or PNG image: {one_line(exc)}"
        ) from None
    return ext, int(w), int(h)
