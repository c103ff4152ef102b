"""ttvs: Chinese text to audiovisual speech.

Chinese text goes in; a talking face that speaks it in sync with synthesized Mandarin speech comes
out, with the MPEG-4 facial animation (FAP) stream behind it.

The public API (see the README for examples):

- :func:`syllables` text or pinyin -> :class:`Syllable` tuple
- :func:`speak` text -> :class:`Speech` (audio + timeline) with a named engine
- :func:`animate` speech -> :class:`Animation` (keyframes + :class:`FapTrack`)
- :func:`say` text -> video file (and the animation behind it)
- :func:`write_outputs` an animation -> ``.fap``, timeline JSON, TextGrid, CSV, plot
- :func:`read_fap` an MPEG-4 ``.fap`` stream (ours or another tool's) -> :class:`FapTrack`
- :func:`load_face`, :func:`frames`, :func:`view_frames` (front, side or both views),
  :func:`write_video` the face and its rendering

Attributes are loaded lazily so that ``import ttvs`` stays cheap.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_PIPELINE = {
    "AnimationParams",
    "Animation",
    "DEFAULT_ENGINE",
    "syllables",
    "speak",
    "animate",
    "say",
    "write_outputs",
    "read_fap",
    "timeline_dict",
    "load_face",
    "frames",
    "view_frames",
    "write_video",
    "viseme_table",
    "engine_names",
}
_TYPES = {
    "Syllable",
    "Break",
    "Phone",
    "Timeline",
    "Speech",
    "SpeechOptions",
    "Keyframe",
    "FapTrack",
    "Face",
    "VISEME_FAPS",
}
_ERRORS = {
    "TtvsError",
    "UsageError",
    "InputError",
    "DataFileError",
    "FaceError",
    "EngineError",
    "OutputError",
}

__all__ = sorted(_PIPELINE | _TYPES | _ERRORS | {"__version__"})


def __getattr__(name: str) -> Any:
    if name in _PIPELINE:
        module = "ttvs.pipeline"
    elif name in _TYPES:
        module = "ttvs.types"
    elif name in _ERRORS:
        module = "ttvs.errors"
    else:
        raise AttributeError(f"module 'ttvs' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
