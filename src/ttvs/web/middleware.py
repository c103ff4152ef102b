"""ASGI middleware: content types and body sizes, checked before any parsing."""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from typing import Any

from starlette.exceptions import HTTPException as StarletteHTTPException

from ttvs.web.errors import error_response as _error
from ttvs.web.limits import API, Limits

#: POST routes with a JSON body, and the photo upload (multipart).
JSON_POSTS = frozenset({f"{API}/speak", f"{API}/speak/stream", f"{API}/video"})
UPLOAD_POSTS = frozenset({f"{API}/faces"})
#: A recording and its request (multipart: ``audio`` file + ``request`` JSON field).
RECORDING_POSTS = frozenset({f"{API}/speak/recording"})


class _TooLarge(StarletteHTTPException):
    """Raised by the guarded ``receive``; FastAPI re-raises HTTP exceptions from body parsing."""

    def __init__(self, limit: int) -> None:
        super().__init__(413, f"the request body is over the limit of {limit} bytes")


class _SlowBody(StarletteHTTPException):
    """Raised by the guarded ``receive`` when the body does not arrive in time."""

    def __init__(self, timeout_s: float) -> None:
        super().__init__(408, f"the request body did not arrive within {timeout_s:g} s")


class BodyGuard:
    """ASGI middleware: 415 for a wrong Content-Type, 413 for a body over its limit, 408 for a
    body that does not arrive within ``body_timeout_s`` (slow clients hold no worker forever).
    """

    def __init__(self, app: Any, limits: Limits) -> None:
        self.app = app
        self.limits = limits

    async def __call__(self, scope: dict, receive: Callable, send: Callable) -> None:
        if scope["type"] != "http" or scope["method"] != "POST":
            await self.app(scope, receive, send)
            return
        path = scope["path"]
        headers = {
            k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers", [])
        }
        ctype = headers.get("content-type", "").split(";")[0].strip().lower()
        if path in JSON_POSTS:
            limit = self.limits.max_json_bytes
            if ctype != "application/json":
                await _error(
                    415, f"content type {ctype or 'none'!r} is not accepted; send application/json"
                )(scope, receive, send)
                return
        elif path in UPLOAD_POSTS:
            limit = self.limits.max_upload_bytes + 64 * 1024  # multipart framing
            if ctype != "multipart/form-data":
                await _error(
                    415,
                    f"content type {ctype or 'none'!r} is not accepted; send "
                    "multipart/form-data with a 'photo' file",
                )(scope, receive, send)
                return
        elif path in RECORDING_POSTS:
            limit = self.limits.max_recording_bytes + self.limits.max_json_bytes
            if ctype != "multipart/form-data":
                await _error(
                    415,
                    f"content type {ctype or 'none'!r} is not accepted; send "
                    "multipart/form-data with an 'audio' file and a 'request' JSON field",
                )(scope, receive, send)
                return
        else:
            limit = self.limits.max_json_bytes
        try:
            declared = int(headers.get("content-length", "0") or 0)
        except ValueError:
            declared = 0
        if declared > limit:
            await _error(413, f"the request body has {declared} bytes; the limit is {limit}")(
                scope, receive, send
            )
            return
        seen = 0
        started = False
        body_done = False
        timeout_s = self.limits.body_timeout_s
        deadline = time.monotonic() + timeout_s

        async def guarded_receive() -> dict:
            nonlocal seen, body_done
            if body_done:  # later calls wait for a disconnect (streams): no deadline then
                return await receive()
            try:
                msg = await asyncio.wait_for(receive(), max(0.0, deadline - time.monotonic()))
            except TimeoutError:
                raise _SlowBody(timeout_s) from None
            if msg["type"] == "http.request":
                seen += len(msg.get("body", b""))
                if seen > limit:
                    raise _TooLarge(limit)
                body_done = not msg.get("more_body", False)
            return msg

        async def tracking_send(msg: dict) -> None:
            nonlocal started
            if msg["type"] == "http.response.start":
                started = True
            await send(msg)

        try:
            await self.app(scope, guarded_receive, tracking_send)
        except _TooLarge:
            if not started:
                await _error(413, f"the request body is over the limit of {limit} bytes")(
                    scope, receive, send
                )
        except _SlowBody as exc:
            if not started:
                await _error(408, exc.detail, {"Connection": "close"})(scope, receive, send)
