"""The one module that composes the stages: text -> speech -> keyframes -> FAP track -> frames.

Everything the CLI and the web server do goes through these functions.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ttvs import export, fap, face, render, speech, text, viseme
from ttvs.errors import InputError, UsageError
from ttvs.types import Face, FapTrack, Keyframe, Speech, SpeechOptions, Syllable

#: Frame-rate limits accepted everywhere (frames per second).
MIN_FPS, MAX_FPS = 1.0, 240.0


@dataclass(frozen=True)
class AnimationParams:
    """How keyframes become a FAP track (spec sections 5 and 6)."""

    fps: float = 25.0
    interp: str = "quadratic"  #: ``quadratic``, ``hermite`` or ``linear``
    beta0: float = 0.5  #: split point for transitions other than the two below
    beta0_if: float = 0.2  #: initial -> final
    beta0_fi: float = 0.8  #: final -> initial
    alpha: float = 0.3  #: coarticulation strength, 0 <= alpha < 0.5
    profile: str | None = None  #: a TOML viseme profile overriding any of the 26 vectors
    blink: bool = True  #: add natural eye blinks (FAPs 19-22)
    seed: int = 0  #: blink timing seed

    def validate(self) -> AnimationParams:
        """Raise :class:`UsageError` for any value out of range; returns self."""
        if not (MIN_FPS <= self.fps <= MAX_FPS):
            raise UsageError(f"fps={self.fps:g} must be between {MIN_FPS:g} and {MAX_FPS:g}")
        if self.interp not in fap.INTERPOLATORS:
            raise UsageError(
                f"unknown interpolation {self.interp!r}; choose one of: "
                + ", ".join(fap.INTERPOLATORS.names())
            )
        for name in ("beta0", "beta0_if", "beta0_fi"):
            v = getattr(self, name)
            if not (0.0 < v < 1.0):
                raise UsageError(f"{name.replace('_', '-')}={v:g} must be inside (0, 1)")
        if not (0.0 <= self.alpha < 0.5):
            raise UsageError(f"alpha={self.alpha:g} must be in [0, 0.5)")
        return self

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True, eq=False)
class Animation:
    """A spoken utterance and the face animation that goes with it."""

    speech: Speech
    keyframes: tuple[Keyframe, ...]
    track: FapTrack
    params: AnimationParams = field(default_factory=AnimationParams)


def syllables(text_in: str | None = None, *, pinyin: str | None = None) -> tuple[Syllable, ...]:
    """Chinese text (or pinyin with tone digits) -> syllables."""
    if (text_in is None) == (pinyin is None):
        raise UsageError("give either TEXT or --pinyin, not both")
    if pinyin is not None:
        return text.parse_pinyin(pinyin)
    return text.analyze(text_in)


def speak(
    text_in: str | None = None,
    *,
    pinyin: str | None = None,
    engine: str = "fastspeech2",
    options: SpeechOptions | None = None,
) -> Speech:
    """Text -> audio and timeline with the named speech engine."""
    sylls = syllables(text_in, pinyin=pinyin)
    return speech.synthesize(sylls, engine=engine, options=options or SpeechOptions())


def animate(sp: Speech, params: AnimationParams | None = None) -> Animation:
    """Speech -> keyframes -> coarticulated keyframes -> FAP track at ``params.fps``."""
    params = (params or AnimationParams()).validate()
    table = viseme.load_visemes(params.profile)
    raw = viseme.keyframes(sp.timeline, table)
    kfs = fap.coarticulate(raw, params.alpha)
    track = fap.interpolate(
        kfs,
        sp.timeline.duration_s,
        params.fps,
        kind=params.interp,
        beta0=params.beta0,
        beta0_if=params.beta0_if,
        beta0_fi=params.beta0_fi,
    )
    if params.blink:
        track = fap.add_blinks(track, seed=params.seed)
    return Animation(speech=sp, keyframes=kfs, track=track, params=params)


def load_face(spec: str | Path | None = None) -> Face:
    """The default face (None), a face JSON, or a photo fitted on the fly."""
    return face.load_face(spec)


def frames(track: FapTrack, face_model: Face, *, size: int = 512) -> Iterator[np.ndarray]:
    """FAP track -> RGB frames, uint8 ``(size, size, 3)``, one per track frame."""
    deformer = face.deformer(face_model)
    renderer = render.Renderer(face_model, size=size)
    for values in track.values:
        yield renderer.frame(deformer(values), values)


__all__ = [
    "AnimationParams",
    "Animation",
    "syllables",
    "speak",
    "animate",
    "load_face",
    "frames",
    "InputError",
    "export",
]
