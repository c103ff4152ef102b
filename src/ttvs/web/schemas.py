"""Request and response models of the API, built per app from AnimationParams and its Limits.

The animation fields of a request are those of :class:`ttvs.pipeline.AnimationParams`: a field
added there (with its type, default and ``#:`` comment) appears in the API, its schema and
``/info`` without a change here. This module adds only what the web needs beyond the dataclass:
the text fields (their length cap is the app's own ``max_stream_chars``), the engine, the
speaking rate, an inline profile, and tighter ranges for a few fields (:data:`WEB_FIELDS`).
"""

from __future__ import annotations

import dataclasses
import inspect
import logging
import re
import typing
from dataclasses import dataclass
from typing import Annotated, Any, ClassVar, Literal

from fastapi import File, UploadFile
from pydantic import BaseModel, ConfigDict, Field, create_model, model_validator
from pydantic.fields import FieldInfo

from ttvs import pipeline
from ttvs.web.ids import ID_RE
from ttvs.web.limits import Limits

_LOGGER = logging.getLogger("ttvs.web")

#: AnimationParams fields a client never sets directly: ``profile`` is a server path (the API
#: takes inline TOML or JSON instead). Names ending in ``_path``/``_file``/``_dir`` are skipped too.
SERVER_ONLY = frozenset({"profile"})

#: Largest integer a client may send in a field without its own range (exact in a double).
MAX_SAFE_INT = 2**53 - 1

#: Constraints and descriptions the web adds to AnimationParams fields (ranges the page offers;
#: the pipeline checks its own, wider, ranges again). Fields not listed get their type, default
#: and ``#:`` comment only.
WEB_FIELDS: dict[str, dict[str, Any]] = {
    "fps": {"ge": 1.0, "le": 60.0, "description": "Frames per second of the FAP track."},
    "interp": {
        "pattern": r"^[a-z0-9_]{1,32}$",
        "description": "Interpolation: quadratic, hermite or linear.",
    },
    "beta0": {"gt": 0.0, "lt": 1.0, "description": "Quadratic split point, other moves."},
    "beta0_if": {"gt": 0.0, "lt": 1.0, "description": "Split point initial -> final."},
    "beta0_fi": {"gt": 0.0, "lt": 1.0, "description": "Split point final -> initial."},
    "alpha": {"ge": 0.0, "lt": 0.5, "description": "Coarticulation strength."},
    "blink": {"description": "Add natural eye blinks (FAPs 19-22)."},
    "seed": {"ge": 0, "le": 2**31 - 1, "description": "Seed of the blinks and the head motion."},
    "still": {"description": "No head, brow or gaze motion and no expression (blinks stay)."},
    "expression": {
        "pattern": r"^[a-z]{1,16}(:[0-9]{1,3}(\.[0-9]{1,6})?)?$",
        "description": "joy, sadness, anger, fear, disgust, surprise or neutral[:0-2].",
    },
}


def field_docs(cls: type) -> dict[str, str]:
    """The ``#:`` comment of each field of dataclass ``cls`` and its bases (same line or above).

    >>> "alpha" in field_docs(pipeline.AnimationParams)
    True
    """
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if not dataclasses.is_dataclass(klass):
            continue
        try:
            lines = inspect.getsource(klass).splitlines()
        except (OSError, TypeError):  # pragma: no cover - no source (a frozen app)
            continue
        above: list[str] = []
        for line in lines:
            m = re.match(r"^\s+#:\s?(.*)$", line)
            if m:
                above.append(m.group(1).strip())
                continue
            m = re.match(r"^\s+([A-Za-z_]\w*)\s*:[^#]*?(?:#:\s?(.*))?$", line)
            if m and not line.lstrip().startswith(("def ", "return", "@")):
                doc = (m.group(2) or " ".join(above)).strip()
                if doc:
                    docs[m.group(1)] = doc.replace("``", "")
            above = []
    return docs


def animation_fields() -> dict[str, tuple[Any, FieldInfo]]:
    """Pydantic fields for every client-settable field of AnimationParams, in its order."""
    cls = pipeline.AnimationParams
    hints = typing.get_type_hints(cls)
    docs = field_docs(cls)
    out: dict[str, tuple[Any, FieldInfo]] = {}
    for f in dataclasses.fields(cls):
        if f.name in SERVER_ONLY or f.name.endswith(("_path", "_file", "_dir")):
            continue
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:  # pragma: no cover - every AnimationParams field has a default
            continue
        extra = dict(WEB_FIELDS.get(f.name, {}))
        desc = extra.pop("description", None) or f.metadata.get("doc") or docs.get(f.name, "")
        tp = hints[f.name]
        if tp is float or tp == float | None:
            extra.setdefault("allow_inf_nan", False)
        elif tp is int or tp == int | None:  # JSON-safe integers (a 400-digit one is a 422)
            extra.setdefault("ge", -MAX_SAFE_INT)
            extra.setdefault("le", MAX_SAFE_INT)
        out[f.name] = (tp, Field(default, description=desc, **extra))
    return out


class _SpeakBase(BaseModel):
    """What to say and how to animate it (the ``ttvs fap`` options)."""

    model_config = ConfigDict(extra="forbid")

    #: The fields that determine a result (set on the built model).
    result_fields: ClassVar[frozenset[str]] = frozenset()

    @model_validator(mode="after")
    def _one_input(self) -> _SpeakBase:
        text, pinyin = getattr(self, "text", None), getattr(self, "pinyin", None)
        if (text is None) == (pinyin is None):
            raise ValueError("give exactly one of 'text' or 'pinyin'")
        src = text if text is not None else pinyin
        if not src.strip():
            raise ValueError("the text is empty")
        return self

    def key_body(self) -> dict:
        """The fields that determine the result (the cache key's content), normalized."""
        body = self.model_dump(include=set(self.result_fields))
        if body["text"] is not None:
            body["text"] = body["text"].strip()
        if body["pinyin"] is not None:
            body["pinyin"] = " ".join(body["pinyin"].split())
        return body


class ErrorBody(BaseModel):
    error: str


Photo = Annotated[UploadFile, File(description="JPEG or PNG: frontal, neutral, lips closed")]


@dataclass(frozen=True)
class Models:
    """The request models of one app."""

    speak: type[_SpeakBase]
    video: type[_SpeakBase]


def build_models(limits: Limits) -> Models:
    """The request models of an app with ``limits`` (its text caps, not the class defaults)."""
    cap = limits.max_stream_chars
    text_doc = (
        f"At most {limits.max_text_chars} characters per /speak or /video request, "
        f"{limits.max_stream_chars} for /speak/stream."
    )
    speak_fields: dict[str, Any] = {
        "text": (
            str | None,
            Field(
                None,
                min_length=1,
                max_length=cap,
                description="Chinese text (hanzi). Give either text or pinyin. " + text_doc,
                examples=["你好，世界。"],
            ),
        ),
        "pinyin": (
            str | None,
            Field(
                None,
                min_length=1,
                max_length=cap,
                description="Pinyin with tone digits instead of text, e.g. 'ni3 hao3'. " + text_doc,
            ),
        ),
        "engine": (
            str,
            Field(
                pipeline.DEFAULT_ENGINE,
                pattern=r"^[a-z0-9_]{1,32}$",
                description="Speech engine: fastspeech2 (neural), espeak, "
                "silent (timing only, no audio).",
            ),
        ),
        **animation_fields(),
        "rate": (
            float,
            Field(
                1.0,
                ge=0.5,
                le=2.0,
                allow_inf_nan=False,
                description="Speaking rate (> 1 is faster).",
            ),
        ),
        "profile": (
            str | dict[str, Any] | None,
            Field(
                None,
                description="Viseme profile overriding any of the 26 vectors: inline TOML "
                "text, or the same as a JSON object. Never a server file path.",
            ),
        ),
    }
    speak = create_model(
        "SpeakRequest",
        __base__=_SpeakBase,
        __doc__=_SpeakBase.__doc__,
        __module__=__name__,
        **speak_fields,
    )
    speak.result_fields = frozenset(speak_fields)
    video = create_model(
        "VideoRequest",
        __base__=speak,
        __doc__="A SpeakRequest plus the video's container, size, face, framing and view.",
        __module__=__name__,
        format=(
            Literal["mp4", "webm"],
            Field("mp4", description="Container: MP4 (H.264 + AAC) or WebM (VP9 + Opus)."),
        ),
        size=(
            int,
            Field(512, ge=64, le=1024, multiple_of=2, description="Frame side in pixels."),
        ),
        face_id=(
            str | None,
            Field(None, pattern=ID_RE.pattern, description="A face id from POST /api/v1/faces."),
        ),
        framing=(
            Literal[pipeline.FRAMINGS],  # type: ignore[valid-type]
            Field(
                pipeline.DEFAULT_FRAMING,
                description="How much of the photo the video shows: portrait (head and "
                "shoulders), photo (the whole photo) or mouth (the lower face).",
            ),
        ),
        view=(
            Literal[pipeline.VIEWS],  # type: ignore[valid-type]
            Field(
                "front",
                description="front (the face), side (the midsagittal drawing of lips, teeth, "
                "tongue, palate and velum) or both side by side: the frame is then twice as "
                "wide as size.",
            ),
        ),
    )
    return Models(speak=speak, video=video)


#: The models of an app with the default limits (for documentation and type hints).
DEFAULT_MODELS = build_models(Limits())
SpeakRequest = DEFAULT_MODELS.speak
VideoRequest = DEFAULT_MODELS.video
