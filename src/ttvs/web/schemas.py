"""Request and response models of the API."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, Literal

from fastapi import File, UploadFile
from pydantic import BaseModel, ConfigDict, Field, model_validator

from ttvs import pipeline
from ttvs.web.ids import ID_RE
from ttvs.web.limits import Limits


class SpeakRequest(BaseModel):
    """What to say and how to animate it (the ``ttvs fap`` options)."""

    model_config = ConfigDict(extra="forbid")

    text: str | None = Field(
        None,
        min_length=1,
        max_length=Limits.max_stream_chars,
        description="Chinese text (hanzi). Give either text or pinyin. "
        f"At most {Limits.max_text_chars} characters ({Limits.max_stream_chars} for /stream).",
        examples=["你好，世界。"],
    )
    pinyin: str | None = Field(
        None,
        min_length=1,
        max_length=Limits.max_stream_chars,
        description="Pinyin with tone digits instead of text, e.g. 'ni3 hao3'.",
    )
    engine: str = Field(
        pipeline.DEFAULT_ENGINE,
        pattern=r"^[a-z0-9_]{1,32}$",
        description="Speech engine: fastspeech2 (neural), espeak, silent (timing only, no audio).",
    )
    fps: float = Field(25.0, ge=1.0, le=60.0, description="Frames per second of the FAP track.")
    interp: str = Field(
        "quadratic",
        pattern=r"^[a-z0-9_]{1,32}$",
        description="Interpolation: quadratic, hermite or linear.",
    )
    beta0: float = Field(0.5, gt=0.0, lt=1.0, description="Quadratic split point, other moves.")
    beta0_if: float = Field(0.2, gt=0.0, lt=1.0, description="Split point initial -> final.")
    beta0_fi: float = Field(0.8, gt=0.0, lt=1.0, description="Split point final -> initial.")
    alpha: float = Field(0.3, ge=0.0, lt=0.5, description="Coarticulation strength.")
    rate: float = Field(1.0, ge=0.5, le=2.0, description="Speaking rate (> 1 is faster).")
    blink: bool = Field(True, description="Add natural eye blinks (FAPs 19-22).")
    seed: int = Field(0, ge=0, le=2**31 - 1, description="Blink timing seed.")
    profile: str | dict[str, Any] | None = Field(
        None,
        description="Viseme profile overriding any of the 26 vectors: inline TOML text, or the "
        "same as a JSON object. Never a server file path.",
    )

    @model_validator(mode="after")
    def _one_input(self) -> SpeakRequest:
        if (self.text is None) == (self.pinyin is None):
            raise ValueError("give exactly one of 'text' or 'pinyin'")
        src = self.text if self.text is not None else self.pinyin
        if not src.strip():
            raise ValueError("the text is empty")
        return self

    def key_body(self) -> dict:
        """The fields that determine the result (the cache key's content)."""
        body = self.model_dump(include=set(SpeakRequest.model_fields))
        if body["text"] is not None:
            body["text"] = body["text"].strip()
        if body["pinyin"] is not None:
            body["pinyin"] = " ".join(body["pinyin"].split())
        return body


class VideoRequest(SpeakRequest):
    """A :class:`SpeakRequest` plus the video's container, size and face."""

    format: Literal["mp4", "webm"] = Field(
        "mp4", description="Container: MP4 (H.264 + AAC) or WebM (VP9 + Opus)."
    )
    size: int = Field(512, ge=64, le=1024, multiple_of=2, description="Frame side in pixels.")
    face_id: str | None = Field(
        None, pattern=ID_RE.pattern, description="A face id from POST /api/v1/faces."
    )


class ErrorBody(BaseModel):
    error: str


Photo = Annotated[UploadFile, File(description="JPEG or PNG: frontal, neutral, lips closed")]


@dataclass(frozen=True)
class Models:
    """The request models of one app."""

    speak: type[SpeakRequest]
    video: type[VideoRequest]


def build_models(limits: Limits) -> Models:
    """The request models for an app with ``limits``."""
    return Models(speak=SpeakRequest, video=VideoRequest)
