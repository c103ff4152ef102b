"""ttvs.motion: visual prosody and expressions -> additive FAP layers (issue 14).

- :func:`strip_markup`, :func:`parse_expression`, :func:`sentence_kinds` the text side: the inline
  expression markup (``[joy]...[/joy]``), ``--expression NAME[:INTENSITY]``, questions
- :func:`build` timeline (+ audio) -> :class:`MotionLayer`: head pitch/yaw/roll (FAPs 48-50) with
  nods on accents and phrase-final lowering over a filtered-noise sway, brows (31-38), cheeks
  (39-42), gaze (23-26), expressions, blink events, and the list of gestures
- :func:`compose` adds a layer to a track's values, keeping the eyelids physical
"""

from ttvs.motion.layers import (
    AU_PER_DEG,
    PROTECTED_FAPS,
    MotionLayer,
    build,
    compose,
    config,
    expression_vector,
)
from ttvs.motion.markup import EXPRESSIONS, Mark, parse_expression, sentence_kinds, strip_markup
from ttvs.motion.prosody import Prosody, analyze

__all__ = [
    "AU_PER_DEG",
    "EXPRESSIONS",
    "PROTECTED_FAPS",
    "Mark",
    "MotionLayer",
    "Prosody",
    "analyze",
    "build",
    "compose",
    "config",
    "expression_vector",
    "parse_expression",
    "sentence_kinds",
    "strip_markup",
]
