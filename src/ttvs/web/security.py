"""Security middleware: allowed Host headers and the headers on every response.

The page is self-contained (its script, style and images come from this server; audio is
played from ``blob:`` URLs), so its Content-Security-Policy allows nothing else; ``/swagger``,
which loads Swagger UI from a CDN, gets a policy of its own. Nothing may frame the page.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from ttvs.web.errors import error_response

#: The page's policy: only this server, plus data:/blob: images and media the page makes.
PAGE_CSP = (
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data: blob:; "
    "media-src 'self' blob: data:; connect-src 'self'; font-src 'self'; base-uri 'none'; "
    "form-action 'self'; frame-ancestors 'none'"
)
#: FastAPI's Swagger UI: its script and style from jsDelivr and one inline start-up script.
SWAGGER_CSP = (
    "default-src 'none'; script-src https://cdn.jsdelivr.net 'unsafe-inline'; "
    "style-src https://cdn.jsdelivr.net; img-src 'self' data: https://fastapi.tiangolo.com; "
    "connect-src 'self'; base-uri 'none'; frame-ancestors 'none'"
)
#: Sent with every response (the CSP is added per path).
HEADERS = (
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
    (b"x-frame-options", b"DENY"),
    (b"cross-origin-opener-policy", b"same-origin"),
    (b"cross-origin-resource-policy", b"same-origin"),
    (b"permissions-policy", b"camera=(), microphone=(), geolocation=()"),
)


def host_of(value: str) -> str:
    """The host name of a Host header, lower case, without the port.

    >>> host_of("LocalHost:8000"), host_of("[::1]:8000"), host_of("example.org")
    ('localhost', '::1', 'example.org')
    """
    value = value.strip().lower()
    if value.startswith("["):  # an IPv6 literal
        return value[1:].split("]", 1)[0]
    return value.rsplit(":", 1)[0] if value.count(":") == 1 else value


def host_allowed(host: str, allowed: Iterable[str]) -> bool:
    """Whether ``host`` matches one of ``allowed``: a name, ``*.domain`` or ``*``.

    >>> host_allowed("a.example.org", ["*.example.org"]), host_allowed("evil.org", ["x.org"])
    (True, False)
    """
    for pattern in allowed:
        p = pattern.strip().lower()
        if p == "*" or p == host or (p.startswith("*.") and host.endswith(p[1:])):
            return True
    return False


class SecurityHeaders:
    """ASGI middleware: 400 for a Host not in ``allowed_hosts`` (when given); the security
    headers on every response, including errors and streams."""

    def __init__(self, app: Any, allowed_hosts: Iterable[str] | None = None) -> None:
        self.app = app
        self.allowed = tuple(h for h in (allowed_hosts or ()) if h.strip())

    async def __call__(self, scope: dict, receive: Callable, send: Callable) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        csp = (SWAGGER_CSP if scope.get("path") == "/swagger" else PAGE_CSP).encode()

        async def send_with_headers(msg: dict) -> None:
            if msg["type"] == "http.response.start":
                headers = [*msg.get("headers", []), *HEADERS, (b"content-security-policy", csp)]
                msg = {**msg, "headers": headers}
            await send(msg)

        if self.allowed:
            raw = dict(scope.get("headers", [])).get(b"host", b"").decode("latin-1")
            if not host_allowed(host_of(raw), self.allowed):
                shown = raw[:100] or "none"
                await error_response(
                    400, f"host {shown!r} is not allowed on this server (see --allowed-host)"
                )(scope, receive, send_with_headers)
                return
        await self.app(scope, receive, send_with_headers)
