"""ttvs.articulation (stage package): the side view's midsagittal articulators.

A 2D articulatory model in the spirit of Maeda 1990, reduced to what a learner needs to see:
jaw, lips, tongue tip / blade / dorsum / root and velum (:data:`ttvs.types.ARTICULATOR_COLUMNS`).
Targets per initial and final are data (``data/articulation.toml``).

The stage follows the FAP track's machinery: :func:`plan` maps the track's own (timed) keyframes
to articulator targets and coarticulates them by formula 5 with the track's alpha
(:func:`coarticulate`: the same exemptions, each shape's contact / channel / curl / velum kept,
the tongue tip pulled by half of alpha: it is the fastest articulator), the pipeline hands back
the FAP interpolator's per-frame ``(index, weight)`` pairs (:func:`ttvs.fap.frame_weights`), and
:func:`track` applies them. The jaw and lips use the FAP keyframes alone, so the side view's lips
close on exactly the front view's closed frames; the tongue and velum add one keyframe per
offglide or nasal coda (the -n / -ng contrast the front view cannot show).
"""

from ttvs.articulation.model import ArticulatorPlan, coarticulate, plan, shape, shape_names, track

__all__ = ["ArticulatorPlan", "coarticulate", "plan", "shape", "shape_names", "track"]
