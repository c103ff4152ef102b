"""The one input record every exporter's ``write(path, record)`` takes.

The pipeline builds it from an animation (:func:`ttvs.pipeline.export_input`); writers read only
what their format needs, so a new format is one module plus one registry line.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ttvs.errors import UsageError
from ttvs.types import FapTrack, Gesture, Keyframe, Timeline


@dataclass(frozen=True, eq=False)
class ExportInput:
    """Everything any exporter may write, for one utterance.

    Attributes
    ----------
    track : FapTrack
        The coarticulated FAP track, ``values`` shape ``(n_frames, 68)`` in FAP units.
    timeline : Timeline
        Syllables and timed phones (audio time); may have no phones (a ``.fap`` input).
    keyframes : tuple of Keyframe
        The viseme keyframes at the voice's phone timing (what the timeline JSON records).
    visual_keyframes : tuple of Keyframe
        The keyframes the track interpolates (led, with closure holds): what the face shows.
    fps : float
        Frames per second of ``track``.
    params : Mapping
        The animation parameters (``AnimationParams.to_dict()``).
    gestures : tuple of Gesture
        The motion layer's nods, brow raises, gaze shifts, blinks, expression spans.
    audio : ndarray or None
        float32 mono samples in [-1, 1], shape ``(n_samples,)``; None for a silent engine.
    sample_rate : int or None
        Hz of ``audio``.
    name : str or None
        A one-token name for formats that carry one (``.fap`` header); None: from the file name.
    sound_file : str or None
        The audio file that goes with the outputs (Rhubarb's ``metadata.soundFile``).
    """

    track: FapTrack
    timeline: Timeline
    keyframes: tuple[Keyframe, ...] = ()
    visual_keyframes: tuple[Keyframe, ...] = ()
    fps: float = 25.0
    params: Mapping[str, Any] = field(default_factory=dict)
    gestures: tuple[Gesture, ...] = ()
    audio: np.ndarray | None = None
    sample_rate: int | None = None
    name: str | None = None
    sound_file: str | None = None

    @property
    def duration_s(self) -> float:
        """The utterance's length: the timeline's, or the track's when longer."""
        return max(float(self.timeline.duration_s), float(self.track.duration_s))

    @property
    def shown_keyframes(self) -> tuple[Keyframe, ...]:
        """``visual_keyframes``, or ``keyframes`` when there are none."""
        return self.visual_keyframes or self.keyframes

    def need(self, what: str, fmt: str) -> None:
        """:class:`UsageError` when the record lacks ``what`` (keyframes, phones, audio)."""
        missing = {
            "keyframes": not self.shown_keyframes,
            "phones": not self.timeline.phones,
            "audio": self.audio is None or not self.sample_rate,
        }[what]
        if missing:
            hint = {
                "keyframes": "a timeline (not a .fap track)",
                "phones": "the phone timeline (from text, not a file)",
                "audio": "audio (a speech engine that makes sound)",
            }[what]
            raise UsageError(f"the {fmt} output needs {hint}")
