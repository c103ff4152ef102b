"""Errors as JSON ``{"error": "one line"}``: the exception, its status codes and the handlers."""

from __future__ import annotations

import json
import logging
from typing import TYPE_CHECKING

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from ttvs.errors import (
    DataFileError,
    EngineError,
    FaceError,
    InputError,
    OutputError,
    TtvsError,
    UsageError,
)

if TYPE_CHECKING:
    from ttvs.web.service import Service

_LOGGER = logging.getLogger("ttvs.web")


class ApiError(Exception):
    """An error answered as ``{"error": message}`` with ``status``."""

    def __init__(self, status: int, message: str, headers: dict | None = None) -> None:
        super().__init__(message)
        self.status = status
        self.message = message
        self.headers = headers


def ttvs_status(exc: TtvsError) -> int:
    """The HTTP status of a pipeline error: 503 engine, 500 output, 422 everything else."""
    if isinstance(exc, EngineError):
        return 503
    if isinstance(exc, UsageError | InputError | DataFileError | FaceError):
        return 422
    if isinstance(exc, OutputError):
        return 500
    return 422


def error_response(status: int, message: str, headers: dict | None = None, **extra) -> JSONResponse:
    """``{"error": message, **extra}`` with ``status`` (also an ASGI app for middleware)."""
    return JSONResponse({"error": message, **extra}, status_code=status, headers=headers)


def one_line(msg: object) -> str:
    """``msg`` as one line (whitespace runs collapsed)."""
    return " ".join(str(msg).split())


def install_handlers(app: FastAPI, svc: Service, json_posts: frozenset[str]) -> None:
    """Map every exception to a JSON error (no traceback ever reaches the client)."""

    @app.exception_handler(ApiError)
    async def _api_error(_req: Request, exc: ApiError) -> JSONResponse:
        return error_response(exc.status, exc.message, exc.headers)

    @app.exception_handler(TtvsError)
    async def _ttvs_error(_req: Request, exc: TtvsError) -> JSONResponse:
        status = ttvs_status(exc)
        if status >= 500:
            _LOGGER.warning("pipeline error: %s", exc)
        return error_response(status, svc.message(exc))

    @app.exception_handler(StarletteHTTPException)
    async def _http_error(req: Request, exc: StarletteHTTPException) -> JSONResponse:
        msg = exc.detail if isinstance(exc.detail, str) else json.dumps(exc.detail)
        if exc.status_code == 404 and msg == "Not Found":
            msg = "not found"
        elif exc.status_code == 400 and msg == "There was an error parsing the body":
            msg = (
                "malformed JSON: the body cannot be parsed (is it UTF-8?)"
                if req.url.path in json_posts
                else "malformed request body"
            )
        return error_response(exc.status_code, msg, getattr(exc, "headers", None))

    @app.exception_handler(RequestValidationError)
    async def _validation_error(_req: Request, exc: RequestValidationError) -> JSONResponse:
        errs = exc.errors()
        if any(e.get("type") == "json_invalid" for e in errs):
            ctx = next(e for e in errs if e.get("type") == "json_invalid").get("ctx", {})
            return error_response(
                400, f"malformed JSON: {ctx.get('error', 'cannot parse the body')}"
            )
        details = []
        for e in errs:
            loc = ".".join(str(p) for p in e.get("loc", ()) if p not in ("body", "query"))
            details.append(
                {"field": loc, "message": one_line(e.get("msg", "")).removeprefix("Value error, ")}
            )
        msg = "; ".join(
            f"{d['field']}: {d['message']}" if d["field"] else d["message"] for d in details
        )
        return error_response(422, msg or "invalid request", details=details)

    @app.exception_handler(Exception)
    async def _unexpected(req: Request, exc: Exception) -> JSONResponse:
        # Starlette answers this one outside the app's middleware: add the security headers
        from ttvs.web.security import HEADERS, PAGE_CSP

        _LOGGER.exception("unexpected error")
        headers = {k.decode(): v.decode() for k, v in HEADERS}
        headers["content-security-policy"] = PAGE_CSP
        return error_response(
            500, f"internal error ({type(exc).__name__}); see the server log", headers
        )
