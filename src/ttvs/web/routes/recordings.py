"""``/speak/recording``: the user's own recording and its text -> the face speaking it.

Multipart: an ``audio`` file (WAV, FLAC, OGG; any rate from 8 kHz) and a ``request`` field with
the JSON body of ``/speak`` (text or pinyin, animation options). The recording is aligned to the
text automatically (the ``aligned`` engine without an alignment file); the answer is the
``/speak`` answer, whose WAV is the recording itself. The file is received in chunks into the
server's own upload folder under a generated name: no client-named path is ever read.
"""

import asyncio
from typing import Annotated

import soundfile as sf
from fastapi import APIRouter, File, Form, UploadFile
from fastapi.responses import Response
from pydantic import ValidationError

from ttvs.web.errors import ApiError, one_line
from ttvs.web.ids import ID_HEX
from ttvs.web.limits import API
from ttvs.web.routes import ERRORS
from ttvs.web.schemas import Models
from ttvs.web.service import Service
from ttvs.web.uploads import receive

Audio = Annotated[UploadFile, File(description="the recording: WAV, FLAC or OGG, 8-48 kHz")]
RequestJson = Annotated[
    str, Form(description="the JSON body of /api/v1/speak: text (or pinyin) and options")
]


def router(svc: Service, models: Models) -> APIRouter:
    r = APIRouter()
    lim = svc.limits

    @r.post(
        f"{API}/speak/recording",
        summary="Your recording + its text -> timeline, FAP track and result URLs",
        responses=ERRORS,
    )
    async def speak_recording(audio: Audio, request: RequestJson) -> Response:
        try:
            req = models.speak.model_validate_json(request)
        except ValidationError as exc:
            err = exc.errors()[0]
            msg = str(err.get("msg", "invalid")).removeprefix("Value error, ")
            where = ".".join(str(x) for x in err.get("loc", ()))
            raise ApiError(422, f"request: {where + ': ' if where else ''}{msg}") from None
        svc.check_length(req, lim.max_text_chars)
        tmp = svc.upload_path()
        hasher = svc.ids.hasher("recording")
        try:
            n = await receive(audio, tmp, hasher, lim.max_recording_bytes, "recording")
            if n == 0:
                raise ApiError(422, "the recording is empty")
            try:
                info = await asyncio.to_thread(sf.info, str(tmp))
            except (RuntimeError, sf.LibsndfileError, TypeError, ValueError) as exc:
                raise ApiError(
                    415, f"not a readable audio file (WAV, FLAC or OGG): {one_line(exc)}"
                ) from None
            if info.duration > lim.max_recording_s:
                raise ApiError(
                    413,
                    f"the recording lasts {info.duration:.1f} s; the limit is "
                    f"{lim.max_recording_s:g} s",
                )
            rec_id = hasher.hexdigest()[:ID_HEX]
            await asyncio.to_thread(svc.keep_recording, tmp, rec_id)
        finally:
            tmp.unlink(missing_ok=True)
        body = {**req.key_body(), "engine": "aligned", "recording": rec_id}
        res = await svc.result(body)
        return Response(res.payload(), media_type="application/json")

    return r
