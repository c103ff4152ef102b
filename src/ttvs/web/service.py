"""The service: caches, job limiter and faces; everything the endpoints do, without FastAPI."""

from __future__ import annotations

import asyncio
import concurrent.futures
import ctypes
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

from ttvs import pipeline, resources
from ttvs.errors import TtvsError, UsageError
from ttvs.types import SpeechOptions
from ttvs.web.cache import LRU, FileCache, deep_nbytes
from ttvs.web.errors import ApiError, one_line
from ttvs.web.ids import Ids
from ttvs.web.jobs import JobLimiter
from ttvs.web.limits import API, NOT_OVER_HTTP, Limits
from ttvs.web.profiles import check_profile, dict_to_toml
from ttvs.web.results import Result, build_result, dumps

_LOGGER = logging.getLogger("ttvs.web")


#: After a job this large (bytes held by its result), freed heap is handed back to the OS.
_TRIM_AFTER_BYTES = 8 << 20


def _release_heap() -> None:
    """Return freed heap pages to the OS (glibc keeps them: 404 -> 355 MiB RSS measured after
    twelve 2,000-character texts); nothing elsewhere."""
    try:
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):  # not glibc
        pass


def shrink_photo(path: Path, max_pixels: int) -> bool:
    """Scale the photo at ``path`` down in place to at most ``max_pixels`` (True if it was).

    Videos are at most 1024 px, so the pixels of a 39 MP phone photo beyond that only cost
    memory (111 MiB held per face) and rendering time; 16 MP is 4,600 x 3,460 px. JPEGs are
    decoded at a reduced scale (``draft``); the EXIF orientation is applied, as the fitter
    applies it.
    """
    from PIL import Image, ImageOps

    with Image.open(path) as im:
        w, h = im.size
        if w * h <= max_pixels:
            return False
        fmt = im.format
        scale = (max_pixels / (w * h)) ** 0.5
        im.draft("RGB", (int(w * scale), int(h * scale)))  # JPEG: decode at 1/2, 1/4, 1/8
        out = ImageOps.exif_transpose(im).convert("RGB")
    tw, th = out.size  # after the draft scale and the orientation
    k = min(1.0, (max_pixels / (tw * th)) ** 0.5)
    out = out.resize((max(64, int(tw * k)), max(64, int(th * k))), Image.Resampling.LANCZOS)
    tmp = path.with_name(f".tmp-{threading.get_ident()}-{path.name}")
    if fmt == "JPEG":
        out.save(tmp, "JPEG", quality=95)
    else:
        out.save(tmp, "PNG")
    tmp.replace(path)
    return True


def web_engines() -> list[str]:
    """The speech engines a client may ask for."""
    return [e for e in pipeline.engine_names() if e not in NOT_OVER_HTTP]


class Space:
    """One kind of entry (``prefix``) in the shared memory :class:`LRU`."""

    def __init__(self, lru: LRU, prefix: str) -> None:
        self.lru = lru
        self.prefix = prefix

    def get(self, key: str) -> Any:
        return self.lru.get(self.prefix + key)

    def put(self, key: str, value: Any, nbytes: int) -> bool:
        return self.lru.put(self.prefix + key, value, nbytes)


class Service:
    """Caches, job limiter, faces; the endpoints are thin wrappers over its methods.

    Memory: results (animation + payload bytes), uploaded faces (their photo dominates) and
    face documents share one LRU of ``limits.memory_bytes`` (sizes measured by
    :func:`deep_nbytes`); the request bodies that let an evicted result be recomputed have a
    sixteenth of it. The default face is kept outside the budget. Everything else is on disk.
    """

    def __init__(
        self,
        limits: Limits,
        *,
        cache_dir: Path | None = None,
        fit_available: bool | None = None,
        secret: bytes | None = None,
    ) -> None:
        self.limits = limits
        self.ids = Ids(secret)
        self.jobs = JobLimiter(limits.max_jobs, limits.max_queue)
        self.memory = LRU(limits.cache_entries, limits.memory_bytes)
        self.results = Space(self.memory, "result:")
        self.faces = Space(self.memory, "face:")
        self._face_docs = Space(self.memory, "face.json:")
        # small: lets evicted results be redone from their id
        self.bodies = LRU(limits.cache_entries * 16, max(1 << 20, limits.memory_bytes // 16))
        self._own_dir = cache_dir is None
        self.dir = Path(cache_dir) if cache_dir else Path(tempfile.mkdtemp(prefix="ttvs-web-"))
        self.files = FileCache(self.dir / "results", limits.cache_bytes)
        self.profiles = self.dir / "profiles"
        self.uploads = self.dir / "uploads"
        # uploads (photo + fitted face JSON) and inline profiles are capped on disk as well
        self.upload_files = FileCache(
            self.uploads, limits.max_faces * (2 * limits.max_upload_bytes + (1 << 20))
        )
        self.profile_files = FileCache(self.profiles, 16 << 20)
        self._default_face: Any = None
        self._default_doc: bytes | None = None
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
        if not isinstance(profile, str):
            check_profile(profile)  # before dict_to_toml, which recurses
        src = profile if isinstance(profile, str) else dict_to_toml(profile)
        if len(src) > self.limits.max_profile_chars:
            raise ApiError(
                413,
                f"profile has {len(src)} characters; the limit is {self.limits.max_profile_chars}",
            )
        try:
            check_profile(tomllib.loads(src))
        except tomllib.TOMLDecodeError as exc:
            raise ApiError(422, f"profile is not valid TOML: {one_line(exc)}") from None
        except RecursionError:
            raise ApiError(422, "profile: nested too deeply") from None
        digest = self.ids.of("profile", src)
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
        recording = body.get("recording")
        if recording is not None:  # an uploaded recording, aligned to the text
            path = self.recording_path(recording)
            if not path.exists():
                raise ApiError(404, "the recording is no longer kept; upload it again")
            engine, options = "aligned", SpeechOptions(audio_path=str(path))
        else:
            engine, options = body["engine"], SpeechOptions(rate=body["rate"])
        sp = pipeline.speak(body["text"], pinyin=body["pinyin"], engine=engine, options=options)
        params = pipeline.AnimationParams.from_mapping(body, profile=profile)
        anim = pipeline.animate(sp, params)
        result = build_result(rid, body, anim, f"{API}/results")
        self.results.put(rid, result, result.nbytes)
        self.bodies.put(rid, body, len(dumps(body)) + 512)
        if result.nbytes > _TRIM_AFTER_BYTES:
            _release_heap()
        return result

    async def result(self, body: dict, timeout_s: float | None = None) -> Result:
        """The cached result of ``body`` or a new one."""
        rid = self.ids.of("speak", body)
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

    def _check_video_length(self, res: Result) -> None:
        """A 422 for a result longer than the app's video limit."""
        duration_s = res.anim.speech.timeline.duration_s
        if duration_s > self.limits.max_video_s:
            raise ApiError(
                422,
                f"the speech lasts {duration_s:.1f} s; videos are limited to"
                f" {self.limits.max_video_s:g} s",
            )

    def write_file(
        self,
        res: Result,
        ext: str,
        face_id: str | None = None,
        size: int = 512,
        framing: str = pipeline.DEFAULT_FRAMING,
        view: str = "front",
    ) -> Path:
        """Write one result file (runs in a worker for video)."""
        key = {"id": res.id, "face": face_id, "size": size}
        if framing != pipeline.DEFAULT_FRAMING:
            key["framing"] = framing
        if view != "front":
            key["view"] = view
        name = (
            f"{res.id}.{ext}"
            if face_id is None and size == 512 and key.keys() == {"id", "face", "size"}
            else f"{self.ids.of('video', key)}.{ext}"
        )
        final = self.files.path(name)
        if final.exists():
            return final
        tmp = self.files.tmp_path(name)
        anim = res.anim
        try:
            if ext == "wav" and anim.speech.audio is None:
                raise ApiError(404, f"result {res.id} has no audio (engine {res.body['engine']!r})")
            if ext == "json":  # the /speak document itself: the timeline JSON and the URLs
                doc = json.loads(res.doc)
                tmp.write_text(json.dumps(doc, ensure_ascii=False, indent=1), encoding="utf-8")
            elif ext in ("mp4", "webm"):
                self._check_video_length(res)
                pipeline.write_video(
                    anim,
                    self.face(face_id),
                    tmp,
                    size=size,
                    progress=False,
                    framing=framing,
                    view=view,
                )
            else:  # every other registered format, through its exporter
                try:
                    pipeline.write_download(anim, ext, tmp, name="ttvs")
                except UsageError as exc:  # unknown type, or data the result lacks
                    raise ApiError(404, f"result {res.id}: {exc}") from None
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
        view: str = "front",
    ) -> Path:
        if ext in ("mp4", "webm"):
            self._check_video_length(res)
            key = f"file:{res.id}:{ext}:{face_id}:{size}:{framing}:{view}"
            return await self.run(
                key,
                lambda: self.write_file(res, ext, face_id, size, framing, view),
                self.limits.video_timeout_s,
            )
        return await asyncio.to_thread(self.write_file, res, ext)

    # -- faces -------------------------------------------------------------------------------

    def face(self, face_id: str | None) -> Any:
        """The default face, or an uploaded one (from memory, else from its files on disk)."""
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
            self._keep_face(face_id, f)
            return f
        raise ApiError(404, f"no face {face_id}; upload the photo again (POST /api/v1/faces)")

    def check_face(self, face_id: str | None) -> None:
        """ApiError 404 unless ``face_id`` names a face (a file check: nothing is decoded, so
        it may run on the event loop)."""
        if face_id in (None, "default") or self.faces.get(face_id) is not None:
            return
        if not (self.uploads / f"{face_id}.json").exists():
            raise ApiError(404, f"no face {face_id}; upload the photo again (POST /api/v1/faces)")

    def face_json(self, face_id: str | None) -> bytes:
        """The face document for the page (mesh, deformation, feature points), JSON bytes."""
        key = face_id or "default"
        hit = self._default_doc if key == "default" else self._face_docs.get(key)
        if hit is not None:
            return hit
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
        data = dumps(doc)
        if key == "default":
            self._default_doc = data
        else:
            self._face_docs.put(key, data, len(data))
        return data

    def face_photo(self, face_id: str | None) -> Path:
        """The face's photo as a JPEG file (encoded once, kept on disk, not in memory)."""
        import cv2

        key = face_id or "default"
        folder = self.dir if key == "default" else self.uploads
        path = folder / f"{key}.photo.jpg"
        if path.exists():
            return path
        f = self.face(face_id)
        ok, buf = cv2.imencode(
            ".jpg", np.ascontiguousarray(f.image[:, :, ::-1]), [cv2.IMWRITE_JPEG_QUALITY, 92]
        )
        if not ok:  # pragma: no cover
            raise ApiError(500, "could not encode the face photo")
        tmp = folder / f".tmp-{threading.get_ident()}-{path.name}"
        tmp.write_bytes(buf.tobytes())
        tmp.replace(path)
        return path

    def fit(self, upload: Path, ext: str, face_id: str) -> str:
        """Fit the mesh to an upload already on disk (runs in a worker); returns ``face_id``.

        The upload is renamed to its generated name; a photo that does not fit is deleted.
        """
        saved = self.uploads / f"{face_id}.json"
        photo = self.uploads / f"{face_id}.{ext}"
        if saved.exists() and photo.exists():
            upload.unlink(missing_ok=True)
            return face_id
        upload.replace(photo)
        try:
            shrink_photo(photo, self.limits.max_face_pixels)
            fitted = pipeline.fit_face(str(photo), str(saved))
        except BaseException:
            photo.unlink(missing_ok=True)  # a photo that did not fit is not kept
            raise
        finally:
            self.upload_files.trim(keep=saved if saved.exists() else None)
        self._keep_face(face_id, fitted)
        _release_heap()  # fitting a large photo leaves a large freed heap
        return face_id

    def _keep_face(self, face_id: str, f: Any) -> None:
        """Keep an uploaded face in memory unless it would take over an eighth of the budget
        (a 39 MP photo is 111 MiB of pixels): those are read from disk each time they are
        used (a video, the photo), which costs a fraction of rendering."""
        n = deep_nbytes(f)
        if n <= self.limits.memory_bytes // 8:
            self.faces.put(face_id, f, n)

    def recording_path(self, rec_id: str) -> Path:
        """Where an uploaded recording is kept (named by its generated id, never the client's)."""
        return self.uploads / f"{rec_id}.recording"

    def keep_recording(self, upload: Path, rec_id: str) -> Path:
        """Move a received recording to its id's name (kept with the uploads' disk budget)."""
        final = self.recording_path(rec_id)
        if final.exists():
            upload.unlink(missing_ok=True)
        else:
            upload.replace(final)
            self.upload_files.trim(keep=final)
        return final

    def upload_path(self) -> Path:
        """A fresh temporary file name in the uploads folder (for a photo being received)."""
        return self.uploads / f".tmp-{threading.get_ident()}-{time.monotonic_ns()}.upload"
