"""The page, the offline API reader, Swagger UI and ``/info``."""

from dataclasses import asdict

from fastapi import APIRouter
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.responses import FileResponse, Response

from ttvs import pipeline
from ttvs.types import VISEME_FAPS
from ttvs.web.limits import API, STATIC_DIR
from ttvs.web.schemas import Models
from ttvs.web.service import Service, web_engines


def router(svc: Service, models: Models) -> APIRouter:
    r = APIRouter()

    @r.get("/", include_in_schema=False)
    async def index() -> FileResponse:
        return FileResponse(STATIC_DIR / "index.html", media_type="text/html")

    @r.get("/docs", include_in_schema=False)
    async def docs() -> FileResponse:
        return FileResponse(STATIC_DIR / "docs.html", media_type="text/html")

    @r.get("/swagger", include_in_schema=False)
    async def swagger() -> Response:
        return get_swagger_ui_html(openapi_url="/openapi.json", title="ttvs API (Swagger UI)")

    @r.get(f"{API}/info", summary="Engines, interpolators, defaults and limits")
    async def info() -> dict:
        return {
            "engines": web_engines(),
            "default_engine": pipeline.DEFAULT_ENGINE,
            "interpolators": list(pipeline.interpolator_names()),
            "defaults": models.speak(text="x").model_dump(exclude={"text", "pinyin", "profile"}),
            "limits": asdict(svc.limits),
            "fit_available": svc.fit_available,
            "viseme_faps": list(VISEME_FAPS),
        }

    return r
