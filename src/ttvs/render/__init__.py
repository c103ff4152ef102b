"""ttvs.render (stage package): a face and deformed vertices -> RGB frames.

:class:`Renderer` warps the moved triangles of the mesh from the neutral photo (piecewise affine,
only the moving region) and draws the mouth interior in the lips' opening. :class:`SideView`
draws the learner's midsagittal view of an articulator track (:mod:`ttvs.render.side`).
"""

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
