"""``/visemes``, ``/face``, ``/face/photo`` and the photo upload ``/faces``."""

import asyncio

import numpy as np
from fastapi import APIRouter, Query
from fastapi.responses import FileResponse, JSONResponse, Response

from ttvs import pipeline
from ttvs.types import VISEME_FAPS
from ttvs.web.errors import ApiError
from ttvs.web.ids import ID_HEX, ID_RE
from ttvs.web.limits import API
from ttvs.web.routes import ERRORS
from ttvs.web.schemas import ErrorBody, Models, Photo
from ttvs.web.service import Service
from ttvs.web.uploads import receive, sniff_image


def router(svc: Service, models: Models) -> APIRouter:
    r = APIRouter()
    lim = svc.limits

    @r.get(f"{API}/visemes", summary="The 26 viseme vectors (28 FAPs each)")
    async def visemes() -> dict:
        table = await asyncio.to_thread(pipeline.viseme_table, None)
        return {
            "faps": list(VISEME_FAPS),
            "visemes": {k: [float(x) for x in np.asarray(v).ravel()] for k, v in table.items()},
        }

    @r.get(f"{API}/face", summary="Mesh, deformation matrix, feature points of a face")
    async def face_doc(face_id: str | None = Query(None, pattern=ID_RE.pattern)) -> Response:
        data = await asyncio.to_thread(svc.face_json, face_id)
        return Response(data, media_type="application/json")

    @r.get(
        f"{API}/face/photo",
        summary="The face's photo (JPEG)",
        response_class=Response,
        responses={200: {"content": {"image/jpeg": {}}}},
    )
    async def face_photo(face_id: str | None = Query(None, pattern=ID_RE.pattern)) -> Response:
        path = await asyncio.to_thread(svc.face_photo, face_id)
        return FileResponse(
            path, media_type="image/jpeg", headers={"Cache-Control": "max-age=3600"}
        )

    @r.post(
        f"{API}/faces",
        summary="Upload a frontal photo -> fitted face id ([fit] extra)",
        responses={**ERRORS, 501: {"model": ErrorBody}},
        status_code=201,
    )
    async def upload_face(photo: Photo) -> JSONResponse:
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
        # to disk in chunks (never the whole photo in memory), hashed for its id on the way
        tmp = svc.upload_path()
        hasher = svc.ids.hasher("face")
        owned = []  # set once the fitting job has taken the file over
        try:
            await receive(photo, tmp, hasher, lim.max_upload_bytes, "photo")
            ext, w, h = await asyncio.to_thread(sniff_image, tmp)
            if w * h > lim.max_upload_pixels:
                raise ApiError(
                    413,
                    f"the photo has {w}x{h} = {w * h} pixels; the limit is {lim.max_upload_pixels}",
                )
            face_id = hasher.hexdigest()[:ID_HEX]

            def fit() -> str:
                owned.append(True)
                return svc.fit(tmp, ext, face_id)

            face_id = await svc.run("face:" + face_id, fit, lim.timeout_s)
            try:
                _ext, stored_w, stored_h = await asyncio.to_thread(
                    sniff_image, svc.uploads / f"{face_id}.{ext}"
                )
            except (OSError, ApiError):  # trimmed meanwhile: report the upload's size
                stored_w, stored_h = w, h
        finally:
            if not owned:
                tmp.unlink(missing_ok=True)
        return JSONResponse(
            {
                "face_id": face_id,
                "face_url": f"{API}/face?face_id={face_id}",
                "photo_url": f"{API}/face/photo?face_id={face_id}",
                "width": stored_w,  # scaled down over max_face_pixels, turned upright
                "height": stored_h,
                "uploaded_width": w,
                "uploaded_height": h,
            },
            status_code=201,
        )

    return r
