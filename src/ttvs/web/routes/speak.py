"""``/speak``, ``/speak/stream`` and ``/video``: text in, a result (or its video) out."""

import asyncio
import base64
import logging
from collections.abc import AsyncIterator

from fastapi import APIRouter
from fastapi.responses import FileResponse, Response, StreamingResponse

from ttvs.errors import InputError, TtvsError
from ttvs.web.errors import ApiError, ttvs_status
from ttvs.web.ids import MEDIA_TYPES
from ttvs.web.limits import API
from ttvs.web.results import Result
from ttvs.web.routes import ERRORS
from ttvs.web.schemas import Models
from ttvs.web.service import Service
from ttvs.web.stream import ndjson, split_sentences

_LOGGER = logging.getLogger("ttvs.web")


def router(svc: Service, models: Models) -> APIRouter:
    r = APIRouter()
    lim = svc.limits
    SpeakRequest = models.speak  # noqa: N806 - a class, built per app
    VideoRequest = models.video  # noqa: N806

    @r.post(
        f"{API}/speak", summary="Text -> timeline JSON, FAP track and result URLs", responses=ERRORS
    )
    async def speak(req: SpeakRequest) -> Response:
        svc.check_length(req, lim.max_text_chars)
        res = await svc.result(req.key_body())
        return Response(res.payload(), media_type="application/json")

    @r.post(
        f"{API}/speak/stream",
        summary="Long text -> NDJSON, one line per sentence chunk",
        responses=ERRORS,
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
            # Every line is built in a worker thread: the event loop only passes bytes on, so
            # long streams of cached results never hold up other requests.
            offset = 0.0
            for line in skipped:
                yield ndjson(line)
            for i in range(start, len(chunks)):
                piece = chunks[i]
                try:
                    res = first if i == start else await _chunk(body, src_key, piece)
                    line = await asyncio.to_thread(_stream_line, res, i, piece, offset)
                except InputError as exc:
                    yield ndjson({"index": i, "skipped": svc.message(exc)})
                    continue
                except ApiError as exc:
                    yield ndjson({"index": i, "error": exc.message, "status": exc.status})
                    return
                except TtvsError as exc:
                    status = ttvs_status(exc)
                    yield ndjson({"index": i, "error": svc.message(exc), "status": status})
                    return
                except Exception as exc:  # noqa: BLE001 - a JSON line, never a cut stream
                    _LOGGER.exception("unexpected error in a stream")
                    yield ndjson(
                        {
                            "index": i,
                            "error": f"internal error ({type(exc).__name__}); see the server log",
                            "status": 500,
                        }
                    )
                    return
                yield line
                offset += res.duration_s
            yield ndjson({"done": True, "n_chunks": len(chunks), "duration_s": offset})

        return StreamingResponse(
            lines(), media_type="application/x-ndjson", headers={"Cache-Control": "no-store"}
        )

    async def _chunk(body: dict, src_key: str, piece: str) -> Result:
        return await svc.result({**body, src_key: piece})

    def _stream_line(res: Result, i: int, piece: str, offset: float) -> bytes:
        audio_b64 = None
        if res.has_audio:
            wav = svc.write_file(res, "wav")
            audio_b64 = base64.b64encode(wav.read_bytes()).decode("ascii")
        return res.stream_line(i, piece, offset, audio_b64)

    @r.post(
        f"{API}/video",
        summary="Text -> MP4 (or WebM) bytes",
        responses={**ERRORS, 200: {"content": {"video/mp4": {}, "video/webm": {}}}},
        response_class=FileResponse,
    )
    async def video(req: VideoRequest) -> FileResponse:
        svc.check_length(req, lim.max_text_chars)
        if req.face_id is not None:
            svc.check_face(req.face_id)  # 404 now rather than after synthesis
        res = await svc.result(req.key_body())
        path = await svc.result_file(res, req.format, req.face_id, req.size, req.framing, req.view)
        return FileResponse(
            path, media_type=MEDIA_TYPES[req.format], filename=f"ttvs-{res.id}.{req.format}"
        )

    return r
