"""The HTTP API and web page of ttvs: a FastAPI app on :mod:`ttvs.pipeline`.

The server has no speech or animation logic of its own: it validates requests, calls the
pipeline, caches results and enforces limits. ``ttvs serve`` runs :func:`serve`; tests and other
ASGI servers use :func:`create_app`. The API is documented at ``/docs``, an offline reader of the
framework's OpenAPI schema (``/openapi.json``; FastAPI's Swagger UI is at ``/swagger`` but loads
its script from a CDN), the page is at ``/``.

Endpoints
---------
- ``POST /api/v1/speak``: text or pinyin + animation parameters -> the timeline JSON of
  ``ttvs fap`` plus ``audio_url``, ``video_url``, ``fap_url``, ``textgrid_url``, ``json_url``,
  ``track`` (per-frame FAP values, base64 float32) and ``display`` (syllables, phones and
  keyframes with times, for the page).
- ``POST /api/v1/speak/stream``: the same body, longer texts: NDJSON, one line per sentence chunk
  (timeline piece, base64 WAV, FAP frames, time offset), then a ``{"done": true}`` line.
- ``POST /api/v1/video``: the same body (+ ``format``, ``size``) -> MP4 or WebM bytes.
- ``GET /api/v1/visemes``: the 26 viseme vectors (28 FAPs each).
- ``GET /api/v1/face``, ``GET /api/v1/face/photo``: mesh, deformation matrix, feature points of
  the default (or an uploaded) face, and its photo as JPEG.
- ``POST /api/v1/faces``: a photo upload (multipart field ``photo``) -> a fitted face id; needs
  the ``[fit]`` extra (mediapipe), else 501.
- ``GET /api/v1/results/{id}.{wav,fap,json,TextGrid,mp4,webm}``: result files under generated
  ids (a regex checks them; no client-supplied path ever reaches the file system).
- ``GET /api/v1/info``: engines, interpolators, defaults and the limits below.

Limits (defaults; every one is a keyword of :func:`create_app`)
--------------------------------------------------------------
- ``max_text_chars`` = 2000: characters of ``text``/``pinyin`` per ``/speak`` or ``/video``
  request (422 above); ``max_stream_chars`` = 20000 for ``/speak/stream``.
- ``max_json_bytes`` = 256 KiB: a JSON request body (413 above); ``max_profile_chars`` = 64 KiB.
- ``max_upload_bytes`` = 10 MiB: a photo upload (413 above, checked on Content-Length and while
  reading); ``max_upload_pixels`` = 40 MP, read from the image header before anything decodes it
  (image bombs: 413); content types: JSON endpoints need ``application/json``, the upload
  ``multipart/form-data`` with a JPEG or PNG file (415 otherwise, also when the bytes are not one).
- ``max_jobs`` = 2 pipeline jobs at once (the machine's cores), ``max_queue`` = 16 more waiting
  for a slot; beyond that 503 with ``Retry-After``. Identical requests in flight are computed
  once.
- ``timeout_s`` = 60 s per request (``video_timeout_s`` = 120 s for video): 504 after it (the
  job finishes in the background and is cached; its slot stays taken until then). 2,000
  characters take about 23 s with fastspeech2 here (412 s of speech), 3 s with silent.
- ``max_video_s`` = 60 s of speech for a video (422 above).
- ``cache_entries`` = 64 results in memory (LRU), ``cache_bytes`` = 256 MiB of result files in a
  temporary folder (oldest deleted first), ``max_faces`` = 16 uploaded faces.
- ``fps`` 1-60, ``rate`` 0.5-2, ``size`` 64-1024 (even), ``beta0*`` in (0, 1), ``alpha`` in
  [0, 0.5): schema constraints (422).

- engines: every registered one except ``aligned`` (it reads the user's files by path): 422.

Errors are always JSON ``{"error": "one line"}`` (validation errors add ``"details"``):
malformed JSON 400, unknown route or result 404, wrong method 405, body too large 413, wrong
content type 415, usage/input/profile/face errors 422 (an unknown engine, non-Chinese text, a
photo without a face), fitting without the extra 501, engine errors and a full queue 503, time
limit 504, anything unexpected 500 (logged, no traceback to the client). The server keeps
serving after each of them (tested).
"""

from __future__ import annotations

import asyncio
import base64
import concurrent.futures
import contextlib
import hashlib
import importlib.util
import io
import json
import logging
import math
import re
import shutil
import tempfile
import threading
import time
import tomllib
import weakref
from collections import OrderedDict, deque
from collections.abc import AsyncIterator, Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from fastapi import FastAPI, File, Query, Request, UploadFile
from fastapi.exceptions import RequestValidationError
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.responses import FileResponse, JSONResponse, Response, StreamingResponse
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, ConfigDict, Field, model_validator
from starlette.exceptions import HTTPException as StarletteHTTPException

from ttvs import export, pipeline, resources
from ttvs.errors import (
    DataFileError,
    EngineError,
    FaceError,
    InputError,
    OutputError,
    TtvsError,
    UsageError,
)
from ttvs.types import VISEME_FAPS, SpeechOptions

_LOGGER = logging.getLogger(__name__)

STATIC_DIR = Path(__file__).resolve().parent / "static"
API = "/api/v1"

#: Result and face ids: 24 lowercase hex digits (a prefix of a SHA-256).
ID_RE = re.compile(r"^[0-9a-f]{24}$")
#: Result file names a client may ask for.
RESULT_RE = re.compile(r"^(?P<id>[0-9a-f]{24})\.(?P<ext>wav|fap|json|TextGrid|mp4|webm)$")
_MEDIA_TYPES = {
    "wav": "audio/wav",
    "fap": "text/plain; charset=utf-8",
    "json": "application/json",
    "TextGrid": "text/plain; charset=utf-8",
    "mp4": "video/mp4",
    "webm": "video/webm",
}
#: Eyelid FAPs (19-22) sent to the page beside the 28 viseme FAPs.
EYELID_FAPS = (19, 20, 21, 22)
#: Sentence ends for streaming chunks, kept with the sentence (a '.' only before a space: 3.5).
_SENTENCE_RE = re.compile(r".*?(?:[。！？!?；;…\n]+|\.+(?=\s|$)|$)", re.S)
#: Engines not offered over HTTP: ``aligned`` reads the user's audio and alignment files by path.
NOT_OVER_HTTP = frozenset({"aligned"})
#: Bumped when the result format changes (part of the cache key).
_CACHE_VERSION = 1


# --------------------------------------------------------------------------------------------
# Limits


@dataclass(frozen=True)
class Limits:
    """Every limit of the server (see the module docstring)."""

    max_text_chars: int = 2000
    max_stream_chars: int = 20000
    max_json_bytes: int = 256 * 1024
    max_profile_chars: int = 64 * 1024
    max_upload_bytes: int = 10 * 1024 * 1024
    max_upload_pixels: int = 40_000_000
    max_jobs: int = 2
    max_queue: int = 16
    timeout_s: float = 60.0
    video_timeout_s: float = 120.0
    max_video_s: float = 60.0
    cache_entries: int = 64
    cache_bytes: int = 256 * 1024 * 1024
    max_faces: int = 16


# --------------------------------------------------------------------------------------------
# Request models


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


_Photo = Annotated[UploadFile, File(description="JPEG or PNG: frontal, neutral, lips closed")]


# --------------------------------------------------------------------------------------------
# Errors


class ApiError(Exception):
    """An error answered as ``{"error": message}`` with ``status``."""

    def __init__(self, status: int, message: str, headers: dict | None = None) -> None:
        super().__init__(message)
        self.status = status
        self.message = message
        self.headers = headers


def _ttvs_status(exc: TtvsError) -> int:
    if isinstance(exc, EngineError):
        return 503
    if isinstance(exc, UsageError | InputError | DataFileError | FaceError):
        return 422
    if isinstance(exc, OutputError):
        return 500
    return 422


def _error(status: int, message: str, headers: dict | None = None, **extra) -> JSONResponse:
    return JSONResponse({"error": message, **extra}, status_code=status, headers=headers)


def _one_line(msg: str) -> str:
    return " ".join(str(msg).split())


# --------------------------------------------------------------------------------------------
# Jobs: bounded concurrency, queue, timeouts (loop-agnostic: threading primitives only)


class JobLimiter:
    """At most ``max_jobs`` pipeline jobs run at once in worker threads; ``max_queue`` wait."""

    def __init__(self, max_jobs: int, max_queue: int) -> None:
        self.max_jobs = max_jobs
        self.max_queue = max_queue
        self._slots = threading.BoundedSemaphore(max_jobs)
        self._lock = threading.Lock()
        self._waiting = 0
        self._running = 0
        self._queue: deque[object] = deque()
        self._executor = concurrent.futures.ThreadPoolExecutor(
            max_workers=max_jobs, thread_name_prefix="ttvs-job"
        )

    @property
    def running(self) -> int:
        return self._running

    def _release(self, _fut: object = None) -> None:
        with self._lock:
            self._running -= 1
        self._slots.release()

    def submit(self, fn: Callable[[], Any]) -> concurrent.futures.Future:
        """Start ``fn`` in a worker once a slot is free (the caller holds the slot)."""
        fut = self._executor.submit(fn)
        fut.add_done_callback(self._release)
        return fut

    async def acquire(self, deadline: float) -> None:
        """Take a slot, waiting until ``deadline`` (monotonic); 503 if the queue is full."""
        with self._lock:
            if self._waiting >= self.max_queue and (
                self._running >= self.max_jobs or self._waiting > 0
            ):
                raise ApiError(
                    503, "server busy: too many jobs; retry shortly", {"Retry-After": "2"}
                )
            self._waiting += 1
            ticket = object()
            self._queue.append(ticket)
        try:
            # first come, first served: only the head of the queue may take a free slot
            while not (self._queue[0] is ticket and self._slots.acquire(blocking=False)):
                if time.monotonic() >= deadline:
                    raise ApiError(504, "timed out waiting for a free job slot")
                await asyncio.sleep(0.005)
            with self._lock:
                self._running += 1
        finally:
            with self._lock:
                self._waiting -= 1
                self._queue.remove(ticket)

    def give_back(self) -> None:
        """Return a slot taken by :meth:`acquire` without submitting a job."""
        with self._lock:
            self._running -= 1
        self._slots.release()

    def shutdown(self) -> None:
        self._executor.shutdown(wait=False, cancel_futures=True)


# --------------------------------------------------------------------------------------------
# Results and caches


@dataclass(eq=False)
class Result:
    """One computed utterance: the pipeline's animation and its JSON payload."""

    id: str
    body: dict
    anim: pipeline.Animation
    payload: dict
    files: dict[str, Path] = field(default_factory=dict)


class LRU:
    """A small thread-safe LRU mapping."""

    def __init__(self, capacity: int) -> None:
        self.capacity = max(1, capacity)
        self._d: OrderedDict[str, Any] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: str) -> Any:
        with self._lock:
            if key not in self._d:
                return None
            self._d.move_to_end(key)
            return self._d[key]

    def put(self, key: str, value: Any) -> None:
        with self._lock:
            self._d[key] = value
            self._d.move_to_end(key)
            while len(self._d) > self.capacity:
                self._d.popitem(last=False)

    def __len__(self) -> int:
        return len(self._d)


class FileCache:
    """Result files under generated names in one folder, at most ``cap_bytes`` in all."""

    def __init__(self, root: Path, cap_bytes: int) -> None:
        self.root = root
        self.cap_bytes = cap_bytes
        self._lock = threading.Lock()
        root.mkdir(parents=True, exist_ok=True)

    def path(self, name: str) -> Path:
        # Only generated names reach here (ids from hashes, fixed extensions).
        return self.root / name

    def tmp_path(self, name: str) -> Path:
        return self.root / f".tmp-{threading.get_ident()}-{time.monotonic_ns()}-{name}"

    def commit(self, tmp: Path, name: str) -> Path:
        final = self.path(name)
        tmp.replace(final)
        self.trim(keep=final)
        return final

    def trim(self, keep: Path | None = None) -> None:
        """Delete the least recently written files until the folder is under the cap."""
        with self._lock:
            files = [p for p in self.root.iterdir() if p.is_file() and not p.name.startswith(".")]
            sizes = {p: p.stat().st_size for p in files}
            total = sum(sizes.values())
            for p in sorted(files, key=lambda q: q.stat().st_mtime):
                if total <= self.cap_bytes:
                    break
                if p == keep:
                    continue
                total -= sizes[p]
                p.unlink(missing_ok=True)

    def total_bytes(self) -> int:
        return sum(p.stat().st_size for p in self.root.iterdir() if p.is_file())


def _cache_key(kind: str, body: dict) -> str:
    blob = json.dumps([_CACHE_VERSION, kind, body], sort_keys=True, ensure_ascii=False)
    return hashlib.sha256(blob.encode("utf-8")).hexdigest()[:24]


# --------------------------------------------------------------------------------------------
# Pure helpers: payload formatting


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        if isinstance(v, float) and not math.isfinite(v):
            raise ApiError(422, f"profile: non-finite number {v!r}")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise ApiError(422, f"profile: unsupported value {v!r} (numbers, strings, lists, tables)")


def dict_to_toml(d: dict[str, Any], prefix: str = "") -> str:
    """A JSON object of overrides as TOML text (tables of scalars and lists).

    >>> print(dict_to_toml({"F_a": {"3": 400, "5": -600}}).strip())
    [F_a]
    "3" = 400
    "5" = -600
    """
    lines: list[str] = []
    tables: list[tuple[str, dict]] = []
    for k, v in d.items():
        bare = re.fullmatch(r"[A-Za-z_][A-Za-z0-9_-]*", str(k))
        key = str(k) if bare else json.dumps(str(k), ensure_ascii=False)
        if isinstance(v, dict):
            tables.append((f"{prefix}.{key}" if prefix else key, v))
        else:
            lines.append(f"{key} = {_toml_value(v)}")
    out = ""
    if prefix and (lines or not tables):
        out += f"[{prefix}]\n"
    out += "".join(line + "\n" for line in lines)
    for name, sub in tables:
        out += dict_to_toml(sub, name)
    return out


def encode_track(track: Any, faps: tuple[int, ...] | None = None) -> dict:
    """The FAP track as the page needs it: chosen columns, base64 float32, row-major.

    >>> from ttvs.types import FapTrack
    >>> t = FapTrack(fps=25.0, values=np.zeros((3, 68)), mask=np.zeros(68, bool))
    >>> d = encode_track(t, (3, 5))
    >>> d["shape"], d["faps"], len(base64.b64decode(d["data"]))
    ([3, 2], [3, 5], 24)
    """
    if faps is None:  # the 28 viseme FAPs, the eyelids, and whatever else the track animates
        animated = (int(j) + 1 for j in np.flatnonzero(np.asarray(track.mask, dtype=bool)))
        faps = tuple(sorted(set(VISEME_FAPS) | set(EYELID_FAPS) | set(animated)))
    cols = np.asarray(faps, dtype=np.intp) - 1
    vals = np.ascontiguousarray(np.asarray(track.values, dtype=np.float64)[:, cols], dtype="<f4")
    return {
        "fps": float(track.fps),
        "n_frames": int(vals.shape[0]),
        "faps": [int(f) for f in faps],
        "encoding": "float32-le-base64",
        "shape": [int(vals.shape[0]), int(vals.shape[1])],
        "data": base64.b64encode(vals.tobytes()).decode("ascii"),
    }


def display_dict(anim: Any) -> dict:
    """Syllables, phones and keyframes with their times, as the page draws them."""
    tl = anim.speech.timeline
    by_syllable: dict[int, list[str]] = {}
    for k in anim.keyframes:  # one pass: per-syllable scans are quadratic on long texts
        if k.syllable is not None:
            by_syllable.setdefault(k.syllable, []).append(k.viseme)
    sylls = []
    for i, s in enumerate(tl.syllables):
        try:
            start_s, end_s = tl.syllable_span(i)
        except IndexError:
            continue
        visemes = by_syllable.get(i, [])
        sylls.append(
            {
                "index": i,
                "text": s.text,
                "pinyin": s.pinyin,
                "pinyin_marks": pipeline.tone_marks(s.pinyin),
                "initial": s.initial,
                "final": s.final,
                "tone": int(s.tone),
                "start_s": round(float(start_s), 4),
                "end_s": round(float(end_s), 4),
                "visemes": visemes,
            }
        )
    phones = [
        {
            "kind": p.kind,
            "label": p.label,
            "start_s": round(float(p.start_s), 4),
            "end_s": round(float(p.end_s), 4),
            "syllable": p.syllable,
        }
        for p in tl.phones
    ]
    kfs = [
        {"t_s": round(float(k.t_s), 4), "viseme": k.viseme, "part": k.part, "syllable": k.syllable}
        for k in anim.keyframes
    ]
    return {
        "duration_s": float(tl.duration_s),
        "engine": tl.engine,
        "syllables": sylls,
        "phones": phones,
        "keyframes": kfs,
    }


def split_sentences(src: str, max_chars: int = 120) -> list[str]:
    """Cut a long text into sentence chunks for streaming (punctuation kept).

    >>> split_sentences("你好。今天天气很好！我们走吧")
    ['你好。', '今天天气很好！', '我们走吧']
    """
    parts = [m.group(0) for m in _SENTENCE_RE.finditer(src) if m.group(0).strip()]
    out: list[str] = []
    for p in parts:
        p = p.strip()
        while len(p) > max_chars:  # an over-long sentence: cut after a comma if there is one
            cut = max((p.rfind(c, 0, max_chars) for c in "，,、 "), default=-1)
            cut = cut + 1 if cut > 0 else max_chars
            out.append(p[:cut].strip())
            p = p[cut:].strip()
        if p:
            if out and len(out[-1]) < 3 and len(out[-1]) + len(p) <= max_chars:
                out[-1] += p  # glue a tiny fragment ("啊！") to the next one
            else:
                out.append(p)
    return out


# --------------------------------------------------------------------------------------------
# The service: everything the endpoints do, independent of FastAPI


class Service:
    """Caches, job limiter, faces; the endpoints are thin wrappers over its methods."""

    def __init__(
        self, limits: Limits, *, cache_dir: Path | None = None, fit_available: bool | None = None
    ) -> None:
        self.limits = limits
        self.jobs = JobLimiter(limits.max_jobs, limits.max_queue)
        self.results = LRU(limits.cache_entries)
        self.bodies = LRU(limits.cache_entries * 64)  # small: lets evicted results be redone
        self._own_dir = cache_dir is None
        self.dir = Path(cache_dir) if cache_dir else Path(tempfile.mkdtemp(prefix="ttvs-web-"))
        self.files = FileCache(self.dir / "results", limits.cache_bytes)
        self.profiles = self.dir / "profiles"
        self.uploads = self.dir / "uploads"
        # uploads (photo + fitted face JSON) and inline profiles are capped on disk as well
        self.upload_files = FileCache(
            self.uploads, limits.max_faces * (limits.max_upload_bytes + (1 << 20))
        )
        self.profile_files = FileCache(self.profiles, 16 << 20)
        self._photos = LRU(4)
        self.faces = LRU(limits.max_faces)
        self._default_face: Any = None
        self._face_json: dict[str, dict] = {}
        self._inflight: dict[str, concurrent.futures.Future] = {}
        self._lock = threading.RLock()
        self.fit_available = (
            importlib.util.find_spec("mediapipe") is not None
            if fit_available is None
            else fit_available
        )
        self.started = time.time()
        if self._own_dir:
            self._finalizer = weakref.finalize(self, shutil.rmtree, str(self.dir), True)

    def message(self, exc: Exception) -> str:
        """A one-line error message; a profile's error names the upload, not our temp file."""
        msg = re.sub(
            re.escape(str(self.profiles)) + r"/[0-9a-f]{24}\.toml", "profile", _one_line(exc)
        )
        return msg.replace(str(self.dir), "<server>") or type(exc).__name__

    def close(self) -> None:
        self.jobs.shutdown()
        if self._own_dir:
            self._finalizer()

    # -- jobs --------------------------------------------------------------------------------

    async def run(self, key: str, fn: Callable[[], Any], timeout_s: float) -> Any:
        """Run ``fn`` as a job (deduplicated by ``key``), with the limits; returns its value."""
        deadline = time.monotonic() + timeout_s
        with self._lock:
            fut = self._inflight.get(key)
        if fut is None:
            await self.jobs.acquire(deadline)
            with self._lock:
                fut = self._inflight.get(key)
                if fut is None:
                    fut = self.jobs.submit(fn)  # the job owns the slot now
                    self._inflight[key] = fut
                    fut.add_done_callback(lambda _f, k=key: self._forget(k))
                else:  # the same request started while we waited: share it
                    self.jobs.give_back()
        remaining = max(0.0, deadline - time.monotonic())
        try:
            return await asyncio.wait_for(asyncio.shield(asyncio.wrap_future(fut)), remaining)
        except TimeoutError:
            raise ApiError(
                504,
                f"the request took longer than {timeout_s:g} s; "
                "try a shorter text (it may be cached when you retry)",
            ) from None

    def _forget(self, key: str) -> None:
        with self._lock:
            self._inflight.pop(key, None)

    # -- speak -------------------------------------------------------------------------------

    def _profile_path(self, profile: str | dict | None) -> str | None:
        if profile is None:
            return None
        src = profile if isinstance(profile, str) else dict_to_toml(profile)
        if len(src) > self.limits.max_profile_chars:
            raise ApiError(
                413,
                f"profile has {len(src)} characters; the limit is {self.limits.max_profile_chars}",
            )
        try:
            tomllib.loads(src)
        except tomllib.TOMLDecodeError as exc:
            raise ApiError(422, f"profile is not valid TOML: {_one_line(exc)}") from None
        digest = hashlib.sha256(src.encode("utf-8")).hexdigest()[:24]
        path = self.profiles / f"{digest}.toml"
        if not path.exists():
            tmp = self.profiles / f".tmp-{threading.get_ident()}-{digest}.toml"
            tmp.write_text(src, encoding="utf-8")
            self.profile_files.commit(tmp, path.name)
        return str(path)

    def check_length(self, req: SpeakRequest, limit: int) -> None:
        """Per-app checks beyond the schema: text length, engines not offered over HTTP."""
        if req.engine in NOT_OVER_HTTP:
            raise ApiError(
                422,
                f"engine {req.engine!r} reads files by path and is not offered "
                "over HTTP; choose one of: " + ", ".join(web_engines()),
            )
        src = req.text if req.text is not None else req.pinyin
        if len(src) > limit:
            raise ApiError(
                422,
                f"the text has {len(src)} characters; the limit is {limit} per "
                "request (use /api/v1/speak/stream for longer texts)",
            )

    def compute(self, rid: str, body: dict) -> Result:
        """Speech + animation + payload for one normalized body (runs in a worker)."""
        profile = self._profile_path(body.get("profile"))
        sp = pipeline.speak(
            body["text"],
            pinyin=body["pinyin"],
            engine=body["engine"],
            options=SpeechOptions(rate=body["rate"]),
        )
        params = pipeline.AnimationParams.from_mapping(body, profile=profile)
        anim = pipeline.animate(sp, params)
        doc = pipeline.timeline_dict(anim)
        if isinstance(doc.get("params"), dict) and doc["params"].get("profile"):
            doc["params"]["profile"] = "inline"  # never show the server's temp path
        base = f"{API}/results/{rid}"
        has_audio = sp.audio is not None and sp.sample_rate
        payload = {
            **doc,
            "id": rid,
            "audio_url": f"{base}.wav" if has_audio else None,
            "sample_rate": int(sp.sample_rate) if has_audio else None,
            "video_url": f"{base}.mp4",
            "webm_url": f"{base}.webm",
            "fap_url": f"{base}.fap",
            "textgrid_url": f"{base}.TextGrid",
            "json_url": f"{base}.json",
            "track": encode_track(anim.track),
            "display": display_dict(anim),
        }
        result = Result(id=rid, body=body, anim=anim, payload=payload)
        self.results.put(rid, result)
        self.bodies.put(rid, body)
        return result

    async def result(self, body: dict, timeout_s: float | None = None) -> Result:
        """The cached result of ``body`` or a new one."""
        rid = _cache_key("speak", body)
        hit = self.results.get(rid)
        if hit is not None:
            return hit
        return await self.run(
            rid, lambda: self.compute(rid, body), timeout_s or self.limits.timeout_s
        )

    async def result_by_id(self, rid: str) -> Result:
        hit = self.results.get(rid)
        if hit is not None:
            return hit
        body = self.bodies.get(rid)
        if body is None:
            raise ApiError(404, f"no result {rid}; POST /api/v1/speak again")
        return await self.run(rid, lambda: self.compute(rid, body), self.limits.timeout_s)

    # -- files -------------------------------------------------------------------------------

    def _write_file(
        self, res: Result, ext: str, face_id: str | None = None, size: int = 512
    ) -> Path:
        """Write one result file (runs in a worker for video)."""
        name = (
            f"{res.id}.{ext}"
            if face_id is None and size == 512
            else f"{_cache_key('video', {'id': res.id, 'face': face_id, 'size': size})}.{ext}"
        )
        final = self.files.path(name)
        if final.exists():
            return final
        tmp = self.files.tmp_path(name)
        anim = res.anim
        try:
            if ext == "wav":
                sp = anim.speech
                if sp.audio is None:
                    raise ApiError(
                        404, f"result {res.id} has no audio (engine {res.body['engine']!r})"
                    )
                export.write_wav(tmp, sp.audio, sp.sample_rate)
            elif ext == "fap":
                export.write_fap(anim.track, tmp, name="ttvs")
            elif ext == "json":
                tmp.write_text(
                    json.dumps(
                        {k: v for k, v in res.payload.items() if k not in ("track", "display")},
                        ensure_ascii=False,
                        indent=1,
                    ),
                    encoding="utf-8",
                )
            elif ext == "TextGrid":
                export.write_textgrid(tmp, anim.speech.timeline, anim.keyframes)
            elif ext in ("mp4", "webm"):
                if anim.speech.timeline.duration_s > self.limits.max_video_s:
                    raise ApiError(
                        422,
                        f"the speech lasts {anim.speech.timeline.duration_s:.1f}"
                        f" s; videos are limited to {self.limits.max_video_s:g} s",
                    )
                pipeline.write_video(anim, self.face(face_id), tmp, size=size, progress=False)
            else:  # pragma: no cover - RESULT_RE admits only the above
                raise ApiError(404, f"unknown result type {ext!r}")
            return self.files.commit(tmp, name)
        finally:
            tmp.unlink(missing_ok=True)

    async def result_file(
        self, res: Result, ext: str, face_id: str | None = None, size: int = 512
    ) -> Path:
        if ext in ("mp4", "webm"):
            if res.anim.speech.timeline.duration_s > self.limits.max_video_s:
                raise ApiError(
                    422,
                    f"the speech lasts {res.anim.speech.timeline.duration_s:.1f} "
                    f"s; videos are limited to {self.limits.max_video_s:g} s",
                )
            key = f"file:{res.id}:{ext}:{face_id}:{size}"
            return await self.run(
                key, lambda: self._write_file(res, ext, face_id, size), self.limits.video_timeout_s
            )
        return await asyncio.to_thread(self._write_file, res, ext)

    # -- faces -------------------------------------------------------------------------------

    def face(self, face_id: str | None) -> Any:
        if face_id in (None, "default"):
            if self._default_face is None:
                self._default_face = pipeline.load_face(None)
            return self._default_face
        hit = self.faces.get(face_id)
        if hit is not None:
            return hit
        saved = self.uploads / f"{face_id}.json"
        if saved.exists():
            f = pipeline.load_face(str(saved))
            self.faces.put(face_id, f)
            return f
        raise ApiError(404, f"no face {face_id}; upload the photo again (POST /api/v1/faces)")

    def face_json(self, face_id: str | None) -> dict:
        key = face_id or "default"
        if key in self._face_json:
            return self._face_json[key]
        f = self.face(face_id)
        doc = dict(pipeline.face_dict(f))
        h, w = f.image.shape[:2]
        doc.setdefault("width", int(w))
        doc.setdefault("height", int(h))
        doc["image_size"] = [int(w), int(h)]
        doc["id"] = key
        doc["name"] = getattr(f, "name", key)
        doc["photo_url"] = f"{API}/face/photo" + ("" if key == "default" else f"?face_id={key}")
        doc["feature_points"] = {str(k): int(v) for k, v in f.feature_points.items()}
        doc["fapu"] = {str(k): float(v) for k, v in f.fapu.items()}
        try:  # the renderer's mouth model (a data table), so the page draws the same interior
            doc.setdefault("mouth", resources.load_toml("render/mouth.toml"))
        except (OSError, ValueError, TtvsError):
            _LOGGER.info("no render/mouth.toml: the page uses its built-in mouth model")
        if len(self._face_json) < 4 * self.limits.max_faces:
            self._face_json[key] = doc
        return doc

    def face_photo(self, face_id: str | None) -> bytes:
        import cv2

        key = face_id or "default"
        hit = self._photos.get(key)
        if hit is not None:
            return hit
        f = self.face(face_id)
        ok, buf = cv2.imencode(
            ".jpg", np.ascontiguousarray(f.image[:, :, ::-1]), [cv2.IMWRITE_JPEG_QUALITY, 92]
        )
        if not ok:  # pragma: no cover
            raise ApiError(500, "could not encode the face photo")
        self._photos.put(key, buf.tobytes())
        return buf.tobytes()

    def fit(self, data: bytes, ext: str) -> str:
        """Store an upload under a generated name and fit the mesh to it (runs in a worker)."""
        face_id = hashlib.sha256(data).hexdigest()[:24]
        if self.faces.get(face_id) is not None:
            return face_id
        photo = self.uploads / f"{face_id}.{ext}"
        photo.write_bytes(data)
        saved = self.uploads / f"{face_id}.json"
        try:
            fitted = pipeline.fit_face(str(photo), str(saved))
        except BaseException:
            photo.unlink(missing_ok=True)  # a photo that did not fit is not kept
            raise
        finally:
            self.upload_files.trim(keep=saved if saved.exists() else None)
        self.faces.put(face_id, fitted)
        return face_id


# --------------------------------------------------------------------------------------------
# Upload checks: image type and pixel count from the header, before decoding


def sniff_image(data: bytes) -> tuple[str, int, int]:
    """``(ext, width, height)`` of a JPEG or PNG from its header; ApiError otherwise.

    Pillow's ``Image.open`` reads only the header, so a 100,000 x 100,000 "bomb" of a few
    kilobytes is measured, not decoded.
    """
    from PIL import Image

    if data[:3] == b"\xff\xd8\xff":
        ext = "jpg"
    elif data[:8] == b"\x89PNG\r\n\x1a\n":
        ext = "png"
    else:
        raise ApiError(415, "the upload is not a JPEG or PNG image")
    try:
        with Image.open(io.BytesIO(data)) as im:
            w, h = im.size
    except Image.DecompressionBombError:
        raise ApiError(413, "the image has too many pixels (decompression bomb)") from None
    except Exception as exc:  # noqa: BLE001 - any header Pillow cannot read is a bad upload
        raise ApiError(
            415, f"the upload is not a readable JPEG or PNG image: {_one_line(exc)}"
        ) from None
    return ext, int(w), int(h)


# --------------------------------------------------------------------------------------------
# Middleware: content types and body sizes, before any parsing


_JSON_POSTS = {f"{API}/speak", f"{API}/speak/stream", f"{API}/video"}
_UPLOAD_POSTS = {f"{API}/faces"}


class _TooLarge(StarletteHTTPException):
    """Raised by the guarded ``receive``; FastAPI re-raises HTTP exceptions from body parsing."""

    def __init__(self, limit: int) -> None:
        super().__init__(413, f"the request body is over the limit of {limit} bytes")


class BodyGuard:
    """ASGI middleware: 415 for a wrong Content-Type, 413 for a body over its limit."""

    def __init__(self, app: Any, limits: Limits) -> None:
        self.app = app
        self.limits = limits

    async def __call__(self, scope: dict, receive: Callable, send: Callable) -> None:
        if scope["type"] != "http" or scope["method"] != "POST":
            await self.app(scope, receive, send)
            return
        path = scope["path"]
        headers = {
            k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers", [])
        }
        ctype = headers.get("content-type", "").split(";")[0].strip().lower()
        if path in _JSON_POSTS:
            limit = self.limits.max_json_bytes
            if ctype != "application/json":
                await _error(
                    415, f"content type {ctype or 'none'!r} is not accepted; send application/json"
                )(scope, receive, send)
                return
        elif path in _UPLOAD_POSTS:
            limit = self.limits.max_upload_bytes + 64 * 1024  # multipart framing
            if ctype != "multipart/form-data":
                await _error(
                    415,
                    f"content type {ctype or 'none'!r} is not accepted; send "
                    "multipart/form-data with a 'photo' file",
                )(scope, receive, send)
                return
        else:
            limit = self.limits.max_json_bytes
        try:
            declared = int(headers.get("content-length", "0") or 0)
        except ValueError:
            declared = 0
        if declared > limit:
            await _error(413, f"the request body has {declared} bytes; the limit is {limit}")(
                scope, receive, send
            )
            return
        seen = 0
        started = False

        async def guarded_receive() -> dict:
            nonlocal seen
            msg = await receive()
            if msg["type"] == "http.request":
                seen += len(msg.get("body", b""))
                if seen > limit:
                    raise _TooLarge(limit)
            return msg

        async def tracking_send(msg: dict) -> None:
            nonlocal started
            if msg["type"] == "http.response.start":
                started = True
            await send(msg)

        try:
            await self.app(scope, guarded_receive, tracking_send)
        except _TooLarge:
            if not started:
                await _error(413, f"the request body is over the limit of {limit} bytes")(
                    scope, receive, send
                )


# --------------------------------------------------------------------------------------------
# The app


def create_app(
    *, cache_dir: str | Path | None = None, fit_available: bool | None = None, **limits: Any
) -> FastAPI:
    """The FastAPI app; ``limits`` override fields of :class:`Limits` (e.g. ``max_jobs=1``).

    >>> app = create_app(max_text_chars=100)
    >>> app.state.service.limits.max_text_chars
    100
    """
    unknown = set(limits) - set(Limits.__dataclass_fields__)
    if unknown:
        raise UsageError(f"unknown server limit(s): {', '.join(sorted(unknown))}")
    lim = replace(Limits(), **limits)
    svc = Service(
        lim, cache_dir=Path(cache_dir) if cache_dir else None, fit_available=fit_available
    )

    @contextlib.asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        yield
        svc.close()

    app = FastAPI(
        lifespan=lifespan,
        docs_url=None,  # /docs is our offline reader of /openapi.json; Swagger UI at /swagger
        redoc_url=None,
        title="ttvs",
        version="1",
        summary="Chinese text to a talking face: speech, MPEG-4 FAP track, video.",
        description=__doc__.split("Limits (defaults")[0].split("\n", 2)[-1]
        + "\nLimits: "
        + ", ".join(f"{k}={v}" for k, v in asdict(lim).items()),
    )
    app.state.service = svc
    app.add_middleware(BodyGuard, limits=lim)

    # -- errors ----------------------------------------------------------------------------

    @app.exception_handler(ApiError)
    async def _api_error(_req: Request, exc: ApiError) -> JSONResponse:
        return _error(exc.status, exc.message, exc.headers)

    @app.exception_handler(TtvsError)
    async def _ttvs_error(_req: Request, exc: TtvsError) -> JSONResponse:
        status = _ttvs_status(exc)
        if status >= 500:
            _LOGGER.warning("pipeline error: %s", exc)
        return _error(status, svc.message(exc))

    @app.exception_handler(StarletteHTTPException)
    async def _http_error(req: Request, exc: StarletteHTTPException) -> JSONResponse:
        msg = exc.detail if isinstance(exc.detail, str) else json.dumps(exc.detail)
        if exc.status_code == 404 and msg == "Not Found":
            msg = "not found"
        elif exc.status_code == 400 and msg == "There was an error parsing the body":
            msg = (
                "malformed JSON: the body cannot be parsed (is it UTF-8?)"
                if req.url.path in _JSON_POSTS
                else "malformed request body"
            )
        return _error(exc.status_code, msg, getattr(exc, "headers", None))

    @app.exception_handler(RequestValidationError)
    async def _validation_error(_req: Request, exc: RequestValidationError) -> JSONResponse:
        errs = exc.errors()
        if any(e.get("type") == "json_invalid" for e in errs):
            ctx = next(e for e in errs if e.get("type") == "json_invalid").get("ctx", {})
            return _error(400, f"malformed JSON: {ctx.get('error', 'cannot parse the body')}")
        details = []
        for e in errs:
            loc = ".".join(str(p) for p in e.get("loc", ()) if p not in ("body", "query"))
            details.append(
                {"field": loc, "message": _one_line(e.get("msg", "")).removeprefix("Value error, ")}
            )
        msg = "; ".join(
            f"{d['field']}: {d['message']}" if d["field"] else d["message"] for d in details
        )
        return _error(422, msg or "invalid request", details=details)

    @app.exception_handler(Exception)
    async def _unexpected(_req: Request, exc: Exception) -> JSONResponse:
        _LOGGER.exception("unexpected error")
        return _error(500, f"internal error ({type(exc).__name__}); see the server log")

    # -- endpoints -------------------------------------------------------------------------

    err = {c: {"model": ErrorBody} for c in (400, 413, 415, 422, 503, 504)}

    @app.get("/", include_in_schema=False)
    async def index() -> FileResponse:
        return FileResponse(STATIC_DIR / "index.html", media_type="text/html")

    @app.get("/docs", include_in_schema=False)
    async def docs() -> FileResponse:
        return FileResponse(STATIC_DIR / "docs.html", media_type="text/html")

    @app.get("/swagger", include_in_schema=False)
    async def swagger() -> Response:
        return get_swagger_ui_html(openapi_url=app.openapi_url, title="ttvs API (Swagger UI)")

    @app.get(f"{API}/info", summary="Engines, interpolators, defaults and limits")
    async def info() -> dict:
        return {
            "engines": web_engines(),
            "default_engine": pipeline.DEFAULT_ENGINE,
            "interpolators": list(pipeline.interpolator_names()),
            "defaults": SpeakRequest(text="x").model_dump(exclude={"text", "pinyin", "profile"}),
            "limits": asdict(lim),
            "fit_available": svc.fit_available,
            "viseme_faps": list(VISEME_FAPS),
        }

    @app.post(
        f"{API}/speak", summary="Text -> timeline JSON, FAP track and result URLs", responses=err
    )
    async def speak(req: SpeakRequest) -> JSONResponse:
        svc.check_length(req, lim.max_text_chars)
        res = await svc.result(req.key_body())
        return JSONResponse(res.payload)

    @app.post(
        f"{API}/speak/stream",
        summary="Long text -> NDJSON, one line per sentence chunk",
        responses=err,
        response_class=StreamingResponse,
    )
    async def speak_stream(req: SpeakRequest) -> StreamingResponse:
        svc.check_length(req, lim.max_stream_chars)
        body = req.key_body()
        src_key = "text" if body["text"] is not None else "pinyin"
        chunks = split_sentences(body[src_key])
        if not chunks:
            raise ApiError(422, "the text is empty")
        # the first chunk that reads (errors before streaming are a JSON 4xx); sentences with
        # nothing to read (no Chinese, only punctuation) are skipped, as /speak skips them
        first, start, skipped = None, 0, []
        for start, piece in enumerate(chunks):
            try:
                first = await _chunk(body, src_key, piece)
                break
            except InputError as exc:
                skipped.append({"index": start, "skipped": svc.message(exc)})
                if start == len(chunks) - 1:
                    raise

        async def lines() -> AsyncIterator[bytes]:
            offset = 0.0
            for line in skipped:
                yield _ndjson(line)
            for i in range(start, len(chunks)):
                piece = chunks[i]
                try:
                    res = first if i == start else await _chunk(body, src_key, piece)
                    yield _ndjson(await _stream_line(res, i, piece, offset))
                except InputError as exc:
                    yield _ndjson({"index": i, "skipped": svc.message(exc)})
                    continue
                except ApiError as exc:
                    yield _ndjson({"index": i, "error": exc.message, "status": exc.status})
                    return
                except TtvsError as exc:
                    yield _ndjson(
                        {"index": i, "error": svc.message(exc), "status": _ttvs_status(exc)}
                    )
                    return
                offset += float(res.anim.speech.timeline.duration_s)
            yield _ndjson({"done": True, "n_chunks": len(chunks), "duration_s": offset})

        return StreamingResponse(
            lines(), media_type="application/x-ndjson", headers={"Cache-Control": "no-store"}
        )

    async def _chunk(body: dict, src_key: str, piece: str) -> Result:
        return await svc.result({**body, src_key: piece})

    async def _stream_line(res: Result, i: int, piece: str, offset: float) -> dict:
        audio_b64 = None
        if res.payload.get("audio_url"):
            wav = await svc.result_file(res, "wav")
            audio_b64 = base64.b64encode(wav.read_bytes()).decode("ascii")
        return {
            "index": i,
            "text": piece,
            "offset_s": offset,
            "id": res.id,
            "duration_s": float(res.anim.speech.timeline.duration_s),
            "timeline": {k: v for k, v in res.payload.items() if k not in ("track", "display")},
            "display": res.payload["display"],
            "track": res.payload["track"],
            "audio_wav_base64": audio_b64,
            "sample_rate": res.payload.get("sample_rate"),
        }

    @app.post(
        f"{API}/video",
        summary="Text -> MP4 (or WebM) bytes",
        responses={**err, 200: {"content": {"video/mp4": {}, "video/webm": {}}}},
        response_class=FileResponse,
    )
    async def video(req: VideoRequest) -> FileResponse:
        svc.check_length(req, lim.max_text_chars)
        if req.face_id is not None:
            svc.face(req.face_id)  # 404 now rather than after synthesis
        res = await svc.result(req.key_body())
        path = await svc.result_file(res, req.format, req.face_id, req.size)
        return FileResponse(
            path, media_type=_MEDIA_TYPES[req.format], filename=f"ttvs-{res.id}.{req.format}"
        )

    @app.get(
        f"{API}/results/{{name}}",
        summary="A result file under its generated id",
        responses={404: {"model": ErrorBody}},
    )
    async def result_file(
        name: str,
        download: bool = False,
        face_id: str | None = Query(
            None,
            pattern=ID_RE.pattern,
            description="videos: an uploaded face instead of the default",
        ),
    ) -> FileResponse:
        m = RESULT_RE.fullmatch(name)
        if m is None:
            raise ApiError(
                404, "no such result (expected <24 hex digits>.<wav|fap|json|TextGrid|mp4|webm>)"
            )
        video = m["ext"] in ("mp4", "webm")
        if video and face_id is not None:
            await asyncio.to_thread(svc.face, face_id)  # 404 before any rendering
        res = await svc.result_by_id(m["id"])
        path = await svc.result_file(res, m["ext"], face_id if video else None)
        return FileResponse(
            path,
            media_type=_MEDIA_TYPES[m["ext"]],
            filename=f"ttvs-{m['id']}.{m['ext']}" if download else None,
            headers={"Cache-Control": "max-age=3600"},
        )

    @app.get(f"{API}/visemes", summary="The 26 viseme vectors (28 FAPs each)")
    async def visemes() -> dict:
        table = await asyncio.to_thread(pipeline.viseme_table, None)
        return {
            "faps": list(VISEME_FAPS),
            "visemes": {k: [float(x) for x in np.asarray(v).ravel()] for k, v in table.items()},
        }

    @app.get(f"{API}/face", summary="Mesh, deformation matrix, feature points of a face")
    async def face_doc(face_id: str | None = Query(None, pattern=ID_RE.pattern)) -> JSONResponse:
        return JSONResponse(await asyncio.to_thread(svc.face_json, face_id))

    @app.get(
        f"{API}/face/photo",
        summary="The face's photo (JPEG)",
        response_class=Response,
        responses={200: {"content": {"image/jpeg": {}}}},
    )
    async def face_photo(face_id: str | None = Query(None, pattern=ID_RE.pattern)) -> Response:
        data = await asyncio.to_thread(svc.face_photo, face_id)
        return Response(data, media_type="image/jpeg", headers={"Cache-Control": "max-age=3600"})

    @app.post(
        f"{API}/faces",
        summary="Upload a frontal photo -> fitted face id ([fit] extra)",
        responses={**err, 501: {"model": ErrorBody}},
        status_code=201,
    )
    async def upload_face(photo: _Photo) -> JSONResponse:
        if not svc.fit_available:
            raise ApiError(
                501, "fitting a new face needs the [fit] extra (mediapipe); install ttvs[fit]"
            )
        ctype = (photo.content_type or "").lower()
        if ctype not in ("image/jpeg", "image/png", "image/jpg"):
            raise ApiError(
                415,
                f"file content type {ctype or 'none'!r} is not accepted; "
                "upload image/jpeg or image/png",
            )
        data = await photo.read(lim.max_upload_bytes + 1)
        if len(data) > lim.max_upload_bytes:
            raise ApiError(413, f"the photo is over the limit of {lim.max_upload_bytes} bytes")
        ext, w, h = sniff_image(data)
        if w * h > lim.max_upload_pixels:
            raise ApiError(
                413, f"the photo has {w}x{h} = {w * h} pixels; the limit is {lim.max_upload_pixels}"
            )
        face_id = await svc.run(
            "face:" + hashlib.sha256(data).hexdigest(), lambda: svc.fit(data, ext), lim.timeout_s
        )
        return JSONResponse(
            {
                "face_id": face_id,
                "face_url": f"{API}/face?face_id={face_id}",
                "photo_url": f"{API}/face/photo?face_id={face_id}",
                "width": w,
                "height": h,
            },
            status_code=201,
        )

    app.mount("/static", StaticFiles(directory=STATIC_DIR), name="static")

    return app


def web_engines() -> list[str]:
    """The speech engines a client may ask for."""
    return [e for e in pipeline.engine_names() if e not in NOT_OVER_HTTP]


def _ndjson(obj: dict) -> bytes:
    return (json.dumps(obj, ensure_ascii=False, separators=(",", ":")) + "\n").encode("utf-8")


def serve(host: str = "127.0.0.1", port: int = 8000, **limits: Any) -> None:
    """Run the app with uvicorn until interrupted (``ttvs serve``)."""
    import uvicorn

    app = create_app(**limits)
    _LOGGER.info("serving on http://%s:%d/ (API docs at /docs)", host, port)
    uvicorn.run(app, host=host, port=port, log_level="info", timeout_graceful_shutdown=5)
