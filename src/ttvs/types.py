"""Frozen value types that the pipeline's stages exchange.

Data flows one way::

    text -> Syllable* -> Speech(Timeline, audio) -> Keyframe* -> FapTrack -> (Face) -> frames

Conventions: times are float seconds (``*_s``), FAP values are in FAP units (FAPU / 1024 of the
reference distance, MPEG-4 signs), image coordinates are pixels with x right and y down.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import IntEnum
from functools import cached_property
from typing import Literal

import numpy as np

from ttvs import timebase

#: FAP numbers 1..68 are stored in arrays of width 68; column ``j`` holds FAP ``j + 1``.
N_FAPS = 68

#: The 28 FAPs that describe a viseme (spec section 3), in this order everywhere.
VISEME_FAPS: tuple[int, ...] = (
    3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 16, 17,
    44, 45, 46, 47,
    51, 52, 53, 54, 55, 56, 57, 58, 59, 60,
)  # fmt: skip

#: Column indices of :data:`VISEME_FAPS` in a 68-wide FAP array.
VISEME_COLUMNS = np.array(VISEME_FAPS, dtype=np.intp) - 1


class Break(IntEnum):
    """Strength of the boundary after a syllable (prosody and pauses)."""

    NONE = 0  #: inside a word
    WORD = 1  #: word boundary, no pause
    PHRASE = 2  #: a short pause: comma, enumeration comma, semicolon-like marks
    SENTENCE = 3  #: full stop, question, exclamation
    PARAGRAPH = 4  #: a blank line / paragraph end


@dataclass(frozen=True, slots=True)
class Syllable:
    """One Mandarin syllable, as the text front end resolved it.

    Attributes
    ----------
    text : str
        The hanzi (after normalization), or the syllable as typed in pinyin mode.
    pinyin : str
        Pinyin with a tone digit 1-5 (5 = neutral), ``ü`` written ``v``: ``"lv4"``, ``"de5"``.
        Dictionary tones: tone sandhi is applied by the speech engine for the voice only.
    initial : str
        One of the 21 initials, or ``""`` for the zero initial (y/w are spellings, not initials).
    final : str
        The final in the official scheme's full form, ``ü`` as ``v``: ``"iou"`` for ``liu``,
        ``"uei"`` for ``gui``, ``"van"`` for ``yuan``, ``"-i"`` for the apical vowel of zhi/zi.
    tone : int
        1-5.
    break_after : Break
        Boundary strength after this syllable.
    """

    text: str
    pinyin: str
    initial: str
    final: str
    tone: int
    break_after: Break = Break.NONE

    @property
    def toneless(self) -> str:
        """The pinyin without its tone digit (``"lv"`` for ``"lv4"``)."""
        return self.pinyin.rstrip("12345")


PhoneKind = Literal["initial", "final", "pause"]


@dataclass(frozen=True, slots=True)
class Phone:
    """A timed initial, final or pause."""

    kind: PhoneKind
    label: str  #: initial (``"zh"``), final (``"ang"``) or pause (``"sil"``, ``"pau"``)
    start_s: float
    end_s: float
    syllable: int | None = None  #: index into :attr:`Timeline.syllables`; None for pauses


@dataclass(frozen=True)
class Timeline:
    """Syllables and the contiguous timed phones that realize them.

    ``phones`` cover ``[0, duration_s]`` without gaps, in time order; every syllable has exactly
    one final phone and at most one initial phone (none for the zero initial).
    """

    syllables: tuple[Syllable, ...]
    phones: tuple[Phone, ...]
    duration_s: float
    engine: str
    #: per syllable, how sure an automatic alignment is of its timing (0-1); None when the
    #: timing is exact (a speech engine's own) or given (an alignment file)
    confidence: tuple[float, ...] | None = None

    @cached_property
    def _spans(self) -> np.ndarray:
        # one pass over the phones; per-syllable scans would make long texts quadratic
        spans = np.full((len(self.syllables), 2), np.nan)
        for p in self.phones:
            if p.syllable is not None:
                if np.isnan(spans[p.syllable, 0]):
                    spans[p.syllable, 0] = p.start_s
                spans[p.syllable, 1] = p.end_s
        spans.flags.writeable = False
        return spans

    def syllable_spans(self) -> np.ndarray:
        """``(start_s, end_s)`` of each syllable: float64, shape ``(n_syllables, 2)``, read-only."""
        return self._spans

    def syllable_span(self, index: int) -> tuple[float, float]:
        """``(start_s, end_s)`` of syllable ``index`` (its initial's start to its final's end)."""
        start, end = self._spans[index]
        if np.isnan(start):
            raise IndexError(f"syllable {index} has no phones in the timeline")
        return float(start), float(end)


@dataclass(frozen=True)
class SpeechOptions:
    """Per-call synthesis settings; engines ignore what they cannot do."""

    rate: float = 1.0  #: speaking rate, > 1 is faster
    pitch: float = 1.0  #: pitch scale
    energy: float = 1.0  #: energy (loudness) scale
    audio_path: str | None = None  #: ``aligned`` engine: the user's recording
    alignment_path: str | None = None  #: ``aligned`` engine: TextGrid / JSON / Crystal .txt


@dataclass(frozen=True, slots=True)
class ExpressionSpan:
    """An expression over a run of syllables (from the inline text markup, ``[joy]...[/joy]``)."""

    expression: str  #: joy, sadness, anger, fear, disgust, surprise or neutral
    intensity: float  #: 0-2, 1 = the expression's full definition
    first_syllable: int  #: index into :attr:`Timeline.syllables`
    last_syllable: int  #: inclusive


@dataclass(frozen=True)
class TextMarks:
    """What the written text tells the face beyond its syllables (sentence types, markup)."""

    expressions: tuple[ExpressionSpan, ...] = ()
    #: indices of the last syllable of every question (sentence ending in ? or 吗/呢)
    question_ends: tuple[int, ...] = ()
    #: indices of the last syllable of every exclamation (sentence ending in !)
    exclamation_ends: tuple[int, ...] = ()


@dataclass(frozen=True, slots=True)
class Gesture:
    """One visual-prosody event of the motion layer (listed in the timeline JSON and TextGrid).

    ``kind`` is ``nod``, ``brow_raise``, ``head_tilt``, ``gaze_shift``, ``blink`` or
    ``expression``; ``amount`` is in the gesture's natural unit (degrees for nods, tilts and gaze
    shifts, ENS FAP units for brow raises, closure 0-1 for blinks, intensity for expressions).
    """

    kind: str
    start_s: float
    end_s: float
    amount: float
    label: str = ""
    syllable: int | None = None  #: the syllable it is aligned with, if any


@dataclass(frozen=True, eq=False)
class Speech:
    """What a speech engine returns: the timeline and (unless silent) the audio it describes."""

    timeline: Timeline
    audio: np.ndarray | None = None  #: float32, shape (n_samples,), mono, in [-1, 1]
    sample_rate: int | None = None  #: Hz
    marks: TextMarks = field(default_factory=TextMarks)  #: set by the pipeline from the text


KeyframePart = Literal["initial", "final", "rest"]


@dataclass(frozen=True, eq=False)
class Keyframe:
    """A viseme target at one instant."""

    t_s: float
    viseme: str  #: viseme id, e.g. ``"I_bpm"``, ``"F_a"``, ``"REST"``
    part: KeyframePart
    syllable: int | None  #: index into the timeline's syllables; None for rests
    faps: np.ndarray  #: float64, shape (28,), values of :data:`VISEME_FAPS` in FAP units


@dataclass(frozen=True, eq=False)
class FapTrack:
    """FAP values sampled at a fixed frame rate.

    ``values[k, j]`` is FAP ``j + 1`` at time ``k / fps`` (FAP units); ``mask[j]`` tells whether
    FAP ``j + 1`` is animated (written to a ``.fap`` file).
    """

    fps: float
    values: np.ndarray  #: float64, shape (n_frames, 68)
    mask: np.ndarray  #: bool, shape (68,)
    name: str = "ttvs"

    @property
    def n_frames(self) -> int:
        return int(self.values.shape[0])

    @property
    def duration_s(self) -> float:
        """Time of the last frame, ``(n_frames - 1) / fps``."""
        return timebase.frame_to_seconds(self.n_frames - 1, self.fps)


@dataclass(frozen=True, eq=False)
class Face:
    """A 2D triangle mesh fitted to one frontal, neutral photo.

    Attributes
    ----------
    image : ndarray, uint8, shape (H, W, 3)
        The neutral photo, RGB.
    vertices : ndarray, float64, shape (V, 2)
        Neutral vertex positions in pixels (x right, y down).
    triangles : ndarray, int32, shape (T, 3)
        Vertex indices, counter-clockwise in image coordinates.
    regions : ndarray, int8, shape (V,)
        Region code of each vertex (see ``ttvs.face.mesh.REGIONS``).
    feature_points : Mapping[str, int]
        FDP label (``"2.1"``, ``"8.3"``, ...) -> vertex index.
    fapu : Mapping[str, float]
        ``MNS0``, ``MW0``, ``ENS0``, ``ES0``, ``IRISD0`` in pixels (the reference distances; one
        FAPU is that / 1024).
    landmarks : Mapping[str, ndarray]
        Extra named points/polylines in pixels the renderer needs (eye lids, teeth line, ...).
    crop : tuple of int
        ``(x, y, size)``: the square head-and-shoulders crop in the photo.
    name : str
        A short label (``"default"``, the photo's stem).
    contours : Mapping[str, tuple of int]
        Named vertex-index polylines: ``lip_{inner,mid,outer,skin}_{upper,lower}`` (13 vertices,
        face's right corner -> left corner, i.e. image left -> right, corners shared by upper
        and lower), ``eye_{r,l}_{upper,lower}`` (outer -> inner corner), ``eye_{r,l}_pupil``,
        ``eye_{r,l}_{above,below}``, ``brow_{r,l}``, ``face_oval``. The mouth opening is the
        polygon ``lip_inner_upper`` + reversed ``lip_inner_lower``.
    photo : str or None
        Where the photo came from (a path), for saving the face; None if unknown.
    """

    image: np.ndarray
    vertices: np.ndarray
    triangles: np.ndarray
    regions: np.ndarray
    feature_points: Mapping[str, int]
    fapu: Mapping[str, float]
    landmarks: Mapping[str, np.ndarray] = field(default_factory=dict)
    crop: tuple[int, int, int] = (0, 0, 0)
    name: str = "face"
    contours: Mapping[str, tuple[int, ...]] = field(default_factory=dict)
    photo: str | None = None

    @property
    def roll_rad(self) -> float:
        """The head's roll in the photo, radians (see :func:`roll_of`)."""
        return roll_of(self.vertices, self.feature_points)

    @property
    def axes(self) -> np.ndarray:
        """The face's own axes in image coordinates, float64, shape (2, 2).

        Column 0 is the face's horizontal (along the eye line, toward the image right), column 1
        its vertical (toward the chin), both unit vectors: the identity for an upright face,
        the rotation by :attr:`roll_rad` for a tilted one. A displacement ``d`` given in the
        face's axes is ``axes @ d`` in the image; an image point ``p`` is at ``axes.T @ p`` in the
        face's axes.
        """
        return rotation(self.roll_rad)


def roll_of(vertices: np.ndarray, feature_points: Mapping[str, int]) -> float:
    """A face's roll in radians: the angle of its eye line in the image.

    Measured from the face's right pupil (FDP 3.6, image left) to its left pupil (3.5); positive
    when the face's left eye is lower in the image (clockwise on screen, since image y points
    down); 0 for an upright face or when the pupils are not labelled.

    Examples
    --------
    >>> v = np.array([[0.0, 0.0], [10.0, 10.0]])
    >>> round(float(np.degrees(roll_of(v, {"3.6": 0, "3.5": 1}))), 6)
    45.0
    """
    fp = feature_points
    if "3.5" not in fp or "3.6" not in fp:
        return 0.0
    dx, dy = np.asarray(vertices[fp["3.5"]], dtype=np.float64) - vertices[fp["3.6"]]
    return float(np.arctan2(dy, dx)) if dx > 0 else 0.0


def rotation(angle_rad: float) -> np.ndarray:
    """The 2x2 rotation by ``angle_rad`` in image coordinates (clockwise on screen, y down)."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, -s], [s, c]])
