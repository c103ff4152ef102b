"""Contact sheets of the side view for looking at: every target shape, and a sentence's frames.

python scripts/side_sheets.py OUT_DIR
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np

from ttvs import pipeline
from ttvs.articulation import shape, shape_names
from ttvs.render.side import SideView


def _label(img: np.ndarray, text: str) -> np.ndarray:
    img = img.copy()
    cv2.putText(img, text, (8, 26), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (0, 0, 0), 2, cv2.LINE_AA)
    return img


def _grid(images: list[np.ndarray], cols: int) -> np.ndarray:
    blank = np.full_like(images[0], 255)
    images = images + [blank] * (-len(images) % cols)
    return np.concatenate(
        [np.concatenate(images[i : i + cols], 1) for i in range(0, len(images), cols)], 0
    )


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    view = SideView(320)
    cells = []
    for name in shape_names():
        v = shape(name).copy()
        if name.startswith("coda"):  # codas carry no jaw / lips: show them after an open vowel
            v[:4] = shape("a_front")[:4]
        cells.append(_label(view.frame(v), name))
    cv2.imwrite(str(out / "shapes.png"), cv2.cvtColor(_grid(cells, 6), cv2.COLOR_RGB2BGR))
    sp = pipeline.speak(pinyin="shan1 shang4 zhao3 zao3", engine="silent")
    anim = pipeline.animate(sp, pipeline.AnimationParams(fps=25.0, blink=False, still=True))
    t = np.arange(anim.track.n_frames) / anim.track.fps
    labels = []
    for ti in t:
        ph = [p for p in sp.timeline.phones if p.start_s <= ti + 0.04 < p.end_s]
        labels.append(ph[0].label if ph else "")
    cells = [
        _label(view.frame(row), f"{k} {lab}")
        for k, (row, lab) in enumerate(zip(anim.articulators.values, labels, strict=True))
    ]
    cv2.imwrite(
        str(out / "shan_shang_zhao_zao.png"), cv2.cvtColor(_grid(cells, 8), cv2.COLOR_RGB2BGR)
    )


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "sheets/side"))
