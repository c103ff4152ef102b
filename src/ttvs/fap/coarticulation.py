"""Coarticulation, the paper's formula 5 with the decisions of spec section 6.

Every keyframe is pulled toward the previous keyframe's ORIGINAL value (no recursion)::

    F'(n) = F(n) + alpha * (F(n-1) - F(n))

except: the first keyframe, a keyframe right after a REST (pause) keyframe, and REST keyframes
themselves are not pulled; an ``I_bpm`` keyframe keeps its lip-opening FAPs 4, 5, 8, 9, 10, 11 and
their outer-lip twins 51, 52, 55, 56, 57, 58 (the lips must close for b p m).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ttvs.errors import RangeError, UsageError
from ttvs.types import VISEME_FAPS, Keyframe

#: FAPs an ``I_bpm`` keyframe never lets coarticulation change.
BILABIAL_FIXED_FAPS: tuple[int, ...] = (4, 5, 8, 9, 10, 11, 51, 52, 55, 56, 57, 58)
_BILABIAL = "I_bpm"
_REST = "REST"


def _cols(faps: Sequence[int]) -> np.ndarray:
    try:
        return np.array([VISEME_FAPS.index(int(f)) for f in faps], dtype=np.intp)
    except ValueError:
        raise UsageError(f"keep: FAPs {list(faps)} are not all viseme FAPs") from None


def _is_rest(k: Keyframe) -> bool:
    return k.viseme == _REST or k.part == "rest"


def coarticulate(
    keyframes: Sequence[Keyframe],
    alpha: float,
    *,
    keep: Mapping[str, Sequence[int]] | None = None,
) -> tuple[Keyframe, ...]:
    """Apply formula 5 to a keyframe sequence.

    Parameters
    ----------
    keyframes : sequence of Keyframe
        In time order, ``faps`` of shape ``(28,)``.
    alpha : float
        Pull strength in ``[0, 0.5)``; 0 returns the keyframes unchanged.
    keep : Mapping[str, sequence of int], optional
        Viseme id -> FAP numbers that formula 5 leaves at the keyframe's own value. Default
        (the spec's decision, also ``--paper``): ``{"I_bpm": BILABIAL_FIXED_FAPS}``. The improved
        mode adds the contacts of :mod:`ttvs.fap.timing` (f's lower lip).

    Returns
    -------
    tuple of Keyframe
        Same times, visemes and parts; new ``faps`` arrays where pulled.

    Examples
    --------
    >>> import numpy as np
    >>> from ttvs.types import Keyframe
    >>> kf = [Keyframe(0.1, "F_a", "final", 0, np.full(28, 100.0)),
    ...       Keyframe(0.2, "F_i", "final", 1, np.zeros(28))]
    >>> float(coarticulate(kf, 0.3)[1].faps[0])
    30.0
    """
    if not (0.0 <= alpha < 0.5):
        raise RangeError("alpha", alpha, "0-0.5, 0.5 excluded")
    kfs = tuple(keyframes)
    if alpha == 0.0 or len(kfs) < 2:
        return kfs
    orig = np.stack([np.asarray(k.faps, dtype=np.float64) for k in kfs])  # (K, 28)
    rest = np.fromiter((_is_rest(k) for k in kfs), dtype=bool, count=len(kfs))
    keep = {_BILABIAL: BILABIAL_FIXED_FAPS} if keep is None else keep
    pulled = np.ones(len(kfs), dtype=bool)
    pulled[0] = False
    pulled &= ~rest
    pulled[1:] &= ~rest[:-1]
    new = orig.copy()
    new[1:] += alpha * (orig[:-1] - orig[1:])  # formula 5 on the ORIGINAL previous values
    new[~pulled] = orig[~pulled]
    visemes = np.array([k.viseme for k in kfs])
    for vid, faps in keep.items():
        rows = np.flatnonzero(visemes == vid)
        cols = _cols(faps)
        new[np.ix_(rows, cols)] = orig[np.ix_(rows, cols)]
    new.flags.writeable = False  # keyframes are values; their rows are views of this array
    out = []
    for n, k in enumerate(kfs):
        if pulled[n]:
            k = Keyframe(t_s=k.t_s, viseme=k.viseme, part=k.part, syllable=k.syllable, faps=new[n])
        out.append(k)
    return tuple(out)
