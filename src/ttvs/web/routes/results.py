"""``/results/{id}.{ext}``: the files of a result under its generated id."""

from typing import Literal

from fastapi import APIRouter, Query
from fastapi.responses import FileResponse

from ttvs import pipeline
from ttvs.web.errors import ApiError
from ttvs.web.ids import ID_RE, media_types, result_re
from ttvs.web.limits import API
from ttvs.web.schemas import ErrorBody, Models
from ttvs.web.service import Service


def router(svc: Service, models: Models) -> APIRouter:
    r = APIRouter()

    @r.get(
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
        framing: Literal[pipeline.FRAMINGS] = Query(  # type: ignore[valid-type]
            pipeline.DEFAULT_FRAMING,
            description="videos: portrait (head and shoulders), photo or mouth (lower face)",
        ),
        view: Literal[pipeline.VIEWS] = Query(  # type: ignore[valid-type]
            "front",
            description="videos: front (the face), side (the midsagittal drawing) or both "
            "side by side (twice as wide)",
        ),
    ) -> FileResponse:
        media = media_types()  # the registry's formats now, incl. any registered after import
        m = result_re().fullmatch(name)
        if m is None:
            raise ApiError(404, f"no such result (expected <24 hex digits>.<{'|'.join(media)}>)")
        video = m["ext"] in ("mp4", "webm")
        if video and face_id is not None:
            svc.check_face(face_id)  # 404 before any rendering
        res = await svc.result_by_id(m["id"])
        path = await svc.result_file(
            res,
            m["ext"],
            face_id if video else None,
            framing=framing if video else pipeline.DEFAULT_FRAMING,
            view=view if video else "front",
        )
        return FileResponse(
            path,
            media_type=media[m["ext"]],
            filename=f"ttvs-{m['id']}.{m['ext']}" if download else None,
            headers={"Cache-Control": "max-age=3600"},
        )

    return r
