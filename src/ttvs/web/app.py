"""The app factory :func:`create_app` and :func:`serve` (``ttvs serve``)."""

from __future__ import annotations

import contextlib
import importlib
import logging
from collections.abc import AsyncIterator, Sequence
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

from fastapi import FastAPI
from fastapi.staticfiles import StaticFiles

from ttvs.errors import UsageError
from ttvs.web.errors import install_handlers
from ttvs.web.limits import STATIC_DIR, Limits
from ttvs.web.middleware import JSON_POSTS, BodyGuard
from ttvs.web.routes import faces, pages, recordings, results, speak
from ttvs.web.schemas import build_models
from ttvs.web.security import SecurityHeaders
from ttvs.web.service import Service
from ttvs.web.timeouts import HEAD_TIMEOUT_S, uvicorn_options

_LOGGER = logging.getLogger("ttvs.web")


def create_app(
    *,
    cache_dir: str | Path | None = None,
    fit_available: bool | None = None,
    secret: bytes | None = None,
    allowed_hosts: Sequence[str] | None = None,
    **limits: Any,
) -> FastAPI:
    """The FastAPI app; ``limits`` override fields of :class:`Limits` (e.g. ``max_jobs=1``).

    ``secret`` keys the result and face ids (random per app when None; give one only to share
    a ``cache_dir`` between processes). ``allowed_hosts``: Host header names accepted
    (``name``, ``*.domain``; others get 400); None or empty accepts any.

    >>> app = create_app(max_text_chars=100)
    >>> app.state.service.limits.max_text_chars
    100
    """
    unknown = set(limits) - set(Limits.__dataclass_fields__)
    if unknown:
        raise UsageError(f"unknown server limit(s): {', '.join(sorted(unknown))}")
    lim = replace(Limits(), **limits)
    svc = Service(
        lim,
        cache_dir=Path(cache_dir) if cache_dir else None,
        fit_available=fit_available,
        secret=secret,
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
    app.add_middleware(SecurityHeaders, allowed_hosts=allowed_hosts)  # outermost
    install_handlers(app, svc, JSON_POSTS)
    for module in (pages, speak, recordings, results, faces):
        app.include_router(module.router(svc, models))
    app.mount("/static", StaticFiles(directory=STATIC_DIR), name="static")
    return app


def serve(
    host: str = "127.0.0.1",
    port: int = 8000,
    *,
    allowed_hosts: Sequence[str] | None = None,
    head_timeout_s: float = HEAD_TIMEOUT_S,
    **limits: Any,
) -> None:
    """Run the app with uvicorn until interrupted (``ttvs serve``).

    Raises :class:`UsageError` for a port outside 0-65535 (0: any free port) before binding.
    """
    import uvicorn

    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise UsageError(f"--port {port}: a TCP port is a number from 0 to 65535")
    app = create_app(allowed_hosts=allowed_hosts, **limits)
    _LOGGER.info("serving on http://%s:%d/ (API docs at /docs)", host, port)
    uvicorn.run(
        app,
        host=host,
        port=port,
        log_level="info",
        timeout_graceful_shutdown=5,
        **uvicorn_options(head_timeout_s),
    )
