"""Contact sheets: a labelled grid of images in one PNG (the visemes on the face, for judging).

>>> import tempfile, pathlib, numpy as np, cv2
>>> p = pathlib.Path(tempfile.mkdtemp()) / "sheet.png"
>>> imgs = [np.zeros((64, 64, 3), np.uint8)] * 3
>>> write_sheet(p, imgs, ["F_a", "F_o", "I_bpm"], columns=2, title="test").name
'sheet.png'
>>> cv2.imread(str(p)).shape[1]  # 2 columns of 64 px and 3 margins of 6
146
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ttvs.errors import OutputError

from .atomic import atomic_output, check_writable, is_special

__all__ = ["write_sheet", "compose_sheet"]

_MARGIN = 6  # px between cells
_BG = (255, 255, 255)
_INK = (20, 20, 20)


def compose_sheet(
    images: Sequence[np.ndarray],
    labels: Sequence[str],
    *,
    columns: int = 7,
    title: str | None = None,
) -> np.ndarray:
    """The contact sheet as an RGB array (see :func:`write_sheet`).

    Returns
    -------
    ndarray, uint8, shape (H, W, 3)
        RGB.
    """
    import cv2  # here: 'ttvs pinyin' and the other commands without sheets skip OpenCV

    if len(images) == 0:
        raise ValueError("no images for the contact sheet")
    if len(labels) != len(images):
        raise ValueError(f"{len(images)} images but {len(labels)} labels")
    if columns < 1:
        raise ValueError(f"columns={columns} must be at least 1")
    cjk = _cjk_font() if any(not str(t).isascii() for t in labels) else None
    if cjk is None:  # OpenCV's font is ASCII only: drop what it cannot draw (hanzi)
        labels = [" ".join(_ascii(str(t)).split()) for t in labels]
    h, w = np.asarray(images[0]).shape[:2]
    cols = min(columns, len(images))
    rows = -(-len(images) // cols)
    font = cv2.FONT_HERSHEY_SIMPLEX
    scale = max(0.35, w / 320.0)
    thick = max(1, int(round(scale * 1.6)))
    (_, th), base = cv2.getTextSize("Ag", font, scale, thick)
    label_h = th + base + 2 * _MARGIN
    title_h = 0
    sheet_w = cols * w + (cols + 1) * _MARGIN
    if title:
        tscale = scale * 1.3
        # a long title (the pinyin of a long text) is cut to the sheet's width
        core = title
        while len(core) > 4 and (
            cv2.getTextSize(title, font, tscale, thick + 1)[0][0] > sheet_w - 2 * _MARGIN
        ):
            core = core[: int(len(core) * 0.9)].rstrip()
            title = core + " ..."
        (_, tth), tbase = cv2.getTextSize(title, font, tscale, thick + 1)
        title_h = tth + tbase + 2 * _MARGIN
    sheet_h = title_h + rows * (h + label_h) + (rows + 1) * _MARGIN
    sheet = np.full((sheet_h, sheet_w, 3), _BG, dtype=np.uint8)
    if title:
        cv2.putText(
            sheet, title, (_MARGIN, _MARGIN + tth), font, tscale, _INK, thick + 1, cv2.LINE_AA
        )
    pending: list[tuple[int, int, str]] = []
    for i, (img, label) in enumerate(zip(images, labels, strict=True)):
        a = np.asarray(img)
        if a.ndim == 2:
            a = np.repeat(a[..., None], 3, axis=2)
        if a.shape[:2] != (h, w):
            a = cv2.resize(a, (w, h), interpolation=cv2.INTER_AREA)
        r, c = divmod(i, cols)
        x = _MARGIN + c * (w + _MARGIN)
        y = title_h + _MARGIN + r * (h + label_h + _MARGIN)
        sheet[y : y + h, x : x + w] = a[..., :3]
        text = str(label)
        if cjk is not None:
            pending.append((x + w // 2, y + h + _MARGIN, text))
            continue
        # a label wider than its cell is drawn smaller, to fit (never over the next cell)
        (tw, _), _ = cv2.getTextSize(text, font, scale, thick)
        fit = scale * min(1.0, (w - 2) / max(tw, 1))
        (tw, _), _ = cv2.getTextSize(text, font, fit, thick)
        while tw > w - 2 and fit > 0.05:
            fit *= 0.95
            (tw, _), _ = cv2.getTextSize(text, font, fit, thick)
        tx = x + max((w - tw) // 2, 0)
        cv2.putText(sheet, text, (tx, y + h + _MARGIN + th), font, fit, _INK, thick, cv2.LINE_AA)
    if pending:
        sheet = _draw_unicode(sheet, pending, cjk, int(round(th * 1.5)), w - 2)
    return sheet


#: Fonts with hanzi that Debian packages install (fonts-wqy-microhei, fonts-noto-cjk).
_CJK_FONTS = (
    "/usr/share/fonts/truetype/wqy/wqy-microhei.ttc",
    "/usr/share/fonts/truetype/wqy/wqy-zenhei.ttc",
    "/usr/share/fonts/opentype/noto/NotoSansCJK-Regular.ttc",
)


def _cjk_font() -> str | None:
    return next((f for f in _CJK_FONTS if Path(f).is_file()), None)


def _ascii(text: str) -> str:
    return "".join(c for c in text if c.isascii())


def _draw_unicode(
    sheet: np.ndarray, items, font_path: str, size_px: int, width_px: int
) -> np.ndarray:
    """Labels with hanzi, centred at ``(x, top)``, drawn with a CJK font through Pillow; a label
    wider than ``width_px`` (its cell) in a smaller size, to fit."""
    from PIL import Image, ImageDraw, ImageFont

    img = Image.fromarray(sheet)
    draw = ImageDraw.Draw(img)
    font = ImageFont.truetype(font_path, max(8, size_px))
    for x, top, text in items:
        f, size = font, max(8, size_px)
        while f.getlength(text) > width_px and size > 6:
            size -= 1
            f = ImageFont.truetype(font_path, size)
        draw.text((x, top), text, font=f, fill=_INK, anchor="ma")
    return np.asarray(img).copy()


def write_sheet(
    path: str | os.PathLike[str],
    images: Sequence[np.ndarray],
    labels: Sequence[str],
    *,
    columns: int = 7,
    title: str | None = None,
) -> Path:
    """Write a labelled contact sheet PNG, atomically.

    Parameters
    ----------
    path : str or PathLike
        Output ``.png`` file.
    images : sequence of ndarray, uint8, shape (H, W, 3)
        RGB images, drawn at the size of the first (others are resized to it).
    labels : sequence of str
        One label per image (e.g. viseme ids ``F_a``), printed under it. Labels with hanzi are
        drawn with a CJK font when one is installed (``fonts-wqy-microhei``); without one the
        characters OpenCV cannot draw are left out.
    columns : int
        Images per row.
    title : str, optional
        A line of text above the grid.

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    OutputError
        If the path does not end in ``.png`` or cannot be written.
    """
    import cv2  # here: 'ttvs pinyin' and the other commands without sheets skip OpenCV

    if Path(os.fspath(path)).suffix.lower() != ".png" and not is_special(path):
        raise OutputError(f"contact sheet {os.fspath(path)!r} must be a .png file")
    target = check_writable(path)
    sheet = compose_sheet(images, labels, columns=columns, title=title)
    ok, buf = cv2.imencode(".png", cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR))
    if not ok:  # pragma: no cover - OpenCV always encodes PNG
        raise OutputError(f"cannot encode the contact sheet {str(target)!r}")
    with atomic_output(target) as tmp:
        tmp.write_bytes(buf.tobytes())
    return target
