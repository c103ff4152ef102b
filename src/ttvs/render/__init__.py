"""ttvs.render (stage package): a face and deformed vertices -> RGB frames.

:class:`Renderer` warps the moved triangles of the mesh from the neutral photo (piecewise affine,
only the moving region) and draws the mouth interior in the lips' opening. :class:`SideView`
draws the learner's midsagittal view of an articulator track (:mod:`ttvs.render.side`).

The names are imported on first use (OpenCV comes with the renderer; :data:`FRAMINGS` alone
does not need it).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ttvs.kernel.lazy import lazy_attributes

if TYPE_CHECKING:  # the static view of the names below (linters, import-linter, IDEs)
    from ttvs.render.eyes import EyeLayer, eye_models, eyes_document
    from ttvs.render.framing import DEFAULT_FRAMING, FRAMINGS, framing_crop
    from ttvs.render.mouth import (
        MouthModel,
        face_colors,
        find_inner_lips,
        mouth_document,
        opening_area,
    )
    from ttvs.render.renderer import Renderer, default_crop
    from ttvs.render.side import SideView, side_frames
    from ttvs.render.warp import TriangleWarper, affine_to_source, rasterize

_WHERE = {
    "EyeLayer": "eyes",
    "eye_models": "eyes",
    "eyes_document": "eyes",
    "DEFAULT_FRAMING": "framing",
    "FRAMINGS": "framing",
    "framing_crop": "framing",
    "MouthModel": "mouth",
    "face_colors": "mouth",
    "find_inner_lips": "mouth",
    "mouth_document": "mouth",
    "opening_area": "mouth",
    "Renderer": "renderer",
    "default_crop": "renderer",
    "SideView": "side",
    "side_frames": "side",
    "TriangleWarper": "warp",
    "affine_to_source": "warp",
    "rasterize": "warp",
}
__getattr__ = lazy_attributes(__name__, _WHERE)

__all__ = [
    "Renderer",
    "EyeLayer",
    "eye_models",
    "eyes_document",
    "SideView",
    "side_frames",
    "default_crop",
    "FRAMINGS",
    "DEFAULT_FRAMING",
    "framing_crop",
    "MouthModel",
    "face_colors",
    "mouth_document",
    "find_inner_lips",
    "opening_area",
    "TriangleWarper",
    "affine_to_source",
    "rasterize",
]
