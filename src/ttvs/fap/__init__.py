"""ttvs.fap: coarticulation, interpolation and blinks (spec sections 5 and 6).

- :func:`coarticulate` keyframes -> keyframes pulled toward their predecessor (formula 5)
- :data:`INTERPOLATORS`, :func:`weight` the linear, Hermite and two-segment quadratic weights
- :func:`interpolate` keyframes -> :class:`~ttvs.types.FapTrack` at a frame rate
- :func:`visual_timing` the improved mode's visual lead and frame-proof closure/contact holds
- :func:`add_blinks` natural eye blinks on FAPs 19-22
"""

from ttvs.fap.blink import add_blinks, blink_times
from ttvs.fap.coarticulation import BILABIAL_FIXED_FAPS, coarticulate
from ttvs.fap.interpolate import INTERPOLATORS, interpolate, weight
from ttvs.fap.timing import cover_frames, timing_rules, visual_timing

__all__ = [
    "INTERPOLATORS",
    "weight",
    "interpolate",
    "coarticulate",
    "BILABIAL_FIXED_FAPS",
    "visual_timing",
    "timing_rules",
    "cover_frames",
    "add_blinks",
    "blink_times",
]
