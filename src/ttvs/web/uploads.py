"""Upload checks: image type and pixel count from the header, before anything decodes it."""

from __future__ import annotations

import io

from ttvs.web.errors import ApiError, one_line


def sniff_image(data: bytes) -> tuple[str, int, int]:
    """``(ext, width, height)`` of a JPEG or PNG from its header; ApiError otherwise.

    Pillow's ``Image.open`` reads only the header, so a 100,000 x 100,000 "bomb" of a few
    kilobytes is measured, not decoded.
    """
    from PIL import Image

    if data[:3] == b"\xff\xd8\xff":
        ext = "jpg"
    elif data[:8] == b"\x89PNG\r\n\x1a\n":
        ext = "png"
    else:
        raise ApiError(415, "the upload is not a JPEG or PNG image")
    try:
        with Image.open(io.BytesIO(data)) as im:
            w, h = im.size
    except Image.DecompressionBombError:
        raise ApiError(413, "the image has too many pixels (decompression bomb)") from None
    except Exception as exc:  # noqa: BLE001 - any header Pillow cannot read is a bad upload
        raise ApiError(
            415, f"the upload is not a readable JPEG or PNG image: {one_line(exc)}"
        ) from None
    return ext, int(w), int(h)
