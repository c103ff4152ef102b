"""The app factory :func:`create_app` and :func:`serve` (``ttvs serve``)."""

from __future__ import annotations

import contextlib
import importlib
import logging
from collections.abc import AsyncIterator
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

from fastapi import FastAPI
from fastapi.staticfiles import StaticFiles

from ttvs.errors import UsageError
from ttvs.web.errors import install_handlers
from ttvs.web.limits import STATIC_DIR, Limits
from ttvs.web.middleware import JSON_POSTS, BodyGuard
from ttvs.web.routes import faces, pages, results, speak
from ttvs.web.schemas import build_models
from ttvs.web.service import Service

_LOGGER = logging.getLogger("ttvs.web")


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
    models = build_models(lim)

    @contextlib.asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        yield
        svc.close()

    doc = importlib.import_module("ttvs.web").__doc__ or ""
    app = FastAPI(
        lifespan=lifespan,
        docs_url=None,  # /docs is our offline reader of /openapi.json; Swagger UI at /swagger
        redoc_url=None,
        title="ttvs",
        version="1",
        summary="Chinese text to a talking face: speech, MPEG-4 FAP track, video.",
        description=doc.split("Limits (defaults")[0].split("\n", 2)[-1]
        + "\nLimits: "
        + ", ".join(f"{k}={v}" for k, v in asdict(lim).items()),
    )
    app.state.service = svc
    app.state.models = models
    app.add_middleware(BodyGuard, limits=lim)
    install_handlers(app, svc, JSON_POSTS)
    for module in (pages, speak, results, faces):
        app.include_router(module.router(svc, models))
    app.mount("/static", StaticFiles(directory=STATIC_DIR), name="static")
    return app


def serve(host: str = "127.0.0.1", port: int = 8000, **limits: Any) -> None:
    """Run the app with uvicorn until interrupted (``ttvs serve``)."""
    import uvicorn

    app = create_app(**limits)
    _LOGGER.info("serving on http://%s:%d/ (API docs at /docs)", host, port)
    uvicorn.run(app, host=host, port=port, log_level="info", timeout_graceful_shutdown=5)
