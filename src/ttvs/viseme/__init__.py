"""ttvs.viseme: pinyin -> viseme ids, and a timeline -> viseme keyframes (spec sections 2-4).

- :data:`VISEME_IDS` the 26 ids; :func:`load_visemes` the 26 FAP vectors (+ a user profile)
- :func:`viseme_sequence` one syllable -> ``(viseme_id, part)`` pairs
- :func:`keyframes` a :class:`~ttvs.types.Timeline` -> :class:`~ttvs.types.Keyframe` tuple
"""

from ttvs.viseme.classes import normalize_final, rules, viseme_sequence
from ttvs.viseme.keyframes import keyframes
from ttvs.viseme.table import VISEME_IDS, VisemeTable, fap_limits, load_visemes

__all__ = [
    "VISEME_IDS",
    "VisemeTable",
    "load_visemes",
    "fap_limits",
    "viseme_sequence",
    "normalize_final",
    "rules",
    "keyframes",
]
