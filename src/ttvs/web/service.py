"""The service: caches, job limiter and faces; everything the endpoints do, without FastAPI."""

from __future__ import annotations

import asyncio
import concurrent.futures
import hashlib
import importlib.util
import json
import logging
import re
import shutil
import tempfile
import threading
import time
import tomllib
import weakref
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ttvs import export, pipeline, resources
from ttvs.errors import TtvsError
from ttvs.types import SpeechOptions
from ttvs.web.cache import LRU, FileCache, cache_key
from ttvs.web.errors import ApiError, one_line
from ttvs.web.jobs import JobLimiter
from ttvs.web.limits import API, NOT_OVER_HTTP, Limits
from ttvs.web.profiles import dict_to_toml
from ttvs.web.results import Result, display_dict, encode_track

_LOGGER = logging.getLogger("ttvs.web")


def web_engines() -> list[str]:
    """The speech engines a client may ask for."""
    return [e for e in pipeline.engine_names() if e not in NOT_OVER_HTTP]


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
            re.escape(str(self.profiles)) + r"/[0-9a-f]{24}\.toml", "profile", one_line(exc)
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
            raise ApiError(422, f"profile is not valid TOML: {one_line(exc)}") from None
        digest = hashlib.sha256(src.encode("utf-8")).hexdigest()[:24]
        path = self.profiles / f"{digest}.toml"
        if not path.exists():
            tmp = self.profiles / f".tmp-{threading.get_ident()}-{digest}.toml"
            tmp.write_text(src, encoding="utf-8")
            self.profile_files.commit(tmp, path.name)
        return str(path)

    def check_length(self, req: Any, limit: int) -> None:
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
        rid = cache_key("speak", body)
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
        self,
        res: Result,
        ext: str,
        face_id: str | None = None,
        size: int = 512,
        framing: str = pipeline.DEFAULT_FRAMING,
    ) -> Path:
        """Write one result file (runs in a worker for video)."""
        key = {"id": res.id, "face": face_id, "size": size}
        if framing != pipeline.DEFAULT_FRAMING:
            key["framing"] = framing
        name = (
            f"{res.id}.{ext}"
            if face_id is None and size == 512 and framing == pipeline.DEFAULT_FRAMING
            else f"{cache_key('video', key)}.{ext}"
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
                pipeline.write_video(
                    anim, self.face(face_id), tmp, size=size, progress=False, framing=framing
                )
            else:  # pragma: no cover - RESULT_RE admits only the above
                raise ApiError(404, f"unknown result type {ext!r}")
            return self.files.commit(tmp, name)
        finally:
            tmp.unlink(missing_ok=True)

    async def result_file(
        self,
        res: Result,
        ext: str,
        face_id: str | None = None,
        size: int = 512,
        framing: str = pipeline.DEFAULT_FRAMING,
    ) -> Path:
        if ext in ("mp4", "webm"):
            if res.anim.speech.timeline.duration_s > self.limits.max_video_s:
                raise ApiError(
                    422,
                    f"the speech lasts {res.anim.speech.timeline.duration_s:.1f} "
                    f"s; videos are limited to {self.limits.max_video_s:g} s",
                )
            key = f"file:{res.id}:{ext}:{face_id}:{size}:{framing}"
            return await self.run(
                key,
                lambda: self._write_file(res, ext, face_id, size, framing),
                self.limits.video_timeout_s,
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
            doc["mouth"] = resources.load_toml("render/mouth.toml")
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
