"""``/speak``, ``/speak/stream`` and ``/video``: text in, a result (or its video) out."""

import base64
from collections.abc import AsyncIterator

from fastapi import APIRouter
from fastapi.responses import FileResponse, JSONResponse, StreamingResponse

from ttvs.errors import InputError, TtvsError
from ttvs.web.errors import ApiError, ttvs_status
from ttvs.web.ids import MEDIA_TYPES
from ttvs.web.limits import API
from ttvs.web.results import Result
from ttvs.web.routes import ERRORS
from ttvs.web.schemas import Models
from ttvs.web.service import Service
from ttvs.web.stream import ndjson, split_sentences


def router(svc: Service, models: Models) -> APIRouter:
    r = APIRouter()
    lim = svc.limits
    SpeakRequest = models.speak  # noqa: N806 - a class, built per app
    VideoRequest = models.video  # noqa: N806

    @r.post(
        f"{API}/speak", summary="Text -> timeline JSON, FAP track and result URLs", responses=ERRORS
    )
    async def speak(req: SpeakRequest) -> JSONResponse:
        svc.check_length(req, lim.max_text_chars)
        res = await svc.result(req.key_body())
        return JSONResponse(res.payload)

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
            offset = 0.0
            for line in skipped:
                yield ndjson(line)
            for i in range(start, len(chunks)):
                piece = chunks[i]
                try:
                    res = first if i == start else await _chunk(body, src_key, piece)
                    yield ndjson(await _stream_line(res, i, piece, offset))
                except InputError as exc:
                    yield ndjson({"index": i, "skipped": svc.message(exc)})
                    continue
                except ApiError as exc:
                    yield ndjson({"index": i, "error": exc.message, "status": exc.status})
                    return
                except TtvsError as exc:
                    yield ndjson(
                        {"index": i, "error": svc.message(exc), "status": ttvs_status(exc)}
                    )
                    return
                offset += float(res.anim.speech.timeline.duration_s)
            yield ndjson({"done": True, "n_chunks": len(chunks), "duration_s": offset})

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

    @r.post(
        f"{API}/video",
        summary="Text -> MP4 (or WebM) bytes",
        responses={**ERRORS, 200: {"content": {"video/mp4": {}, "video/webm": {}}}},
        response_class=FileResponse,
    )
    async def video(req: VideoRequest) -> FileResponse:
        svc.check_length(req, lim.max_text_chars)
        if req.face_id is not None:
            svc.face(req.face_id)  # 404 now rather than after synthesis
        res = await svc.result(req.key_body())
        path = await svc.result_file(res, req.format, req.face_id, req.size, req.framing)
        return FileResponse(
            path, media_type=MEDIA_TYPES[req.format], filename=f"ttvs-{res.id}.{req.format}"
        )

    return r
