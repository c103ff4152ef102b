"""Slow clients: uvicorn's HTTP/1.1 protocol with a deadline for the request head.

uvicorn closes idle keep-alive connections (``timeout_keep_alive``) but waits forever for the
head of a request on a new connection, so a client that opens connections and sends a byte now
and then holds them all (slowloris). :class:`HeadTimeoutProtocol` closes a connection whose
request line and headers are not complete within ``head_timeout_s``; a slow body is the app's
``body_timeout_s`` (408, see :mod:`ttvs.web.middleware`). Heads are limited in size by h11
(``h11_max_incomplete_event_size``, 16 KiB here).
"""

from __future__ import annotations

import asyncio
from typing import Any

from uvicorn.protocols.http.h11_impl import H11Protocol

#: Seconds a client has to send the request line and headers.
HEAD_TIMEOUT_S = 10.0
#: Largest request head h11 buffers (bytes); larger ones get 400.
MAX_HEAD_BYTES = 16 * 1024


class HeadTimeoutProtocol(H11Protocol):
    """H11Protocol that closes the connection when a request head takes too long."""

    head_timeout_s: float = HEAD_TIMEOUT_S

    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        self._head_timer: asyncio.TimerHandle | None = None
        self._arm()

    def _waiting_for_head(self) -> bool:
        return self.cycle is None or self.cycle.response_complete

    def _arm(self) -> None:
        if self._head_timer is None:
            self._head_timer = self.loop.call_later(self.head_timeout_s, self._on_head_timeout)

    def _disarm(self) -> None:
        if self._head_timer is not None:
            self._head_timer.cancel()
            self._head_timer = None

    def data_received(self, data: bytes) -> None:
        super().data_received(data)
        if self.transport.is_closing():
            self._disarm()
        elif self._waiting_for_head():
            self._arm()  # bytes of a head arrived, not all of it: the deadline keeps running
        else:
            self._disarm()

    def on_response_complete(self) -> None:
        super().on_response_complete()
        self._disarm()  # keep-alive: uvicorn's own idle timeout runs until the next bytes

    def connection_lost(self, exc: Exception | None) -> None:
        self._disarm()
        super().connection_lost(exc)

    def _on_head_timeout(self) -> None:
        self._head_timer = None
        if self._waiting_for_head() and not self.transport.is_closing():
            self.transport.close()


def protocol_with(head_timeout_s: float) -> type[HeadTimeoutProtocol]:
    """A :class:`HeadTimeoutProtocol` subclass with another deadline."""
    return type("HeadTimeoutProtocol", (HeadTimeoutProtocol,), {"head_timeout_s": head_timeout_s})


def uvicorn_options(head_timeout_s: float = HEAD_TIMEOUT_S, **extra: Any) -> dict[str, Any]:
    """The uvicorn settings for slow and idle clients (``uvicorn.run``/``Config`` keywords)."""
    return {
        "http": protocol_with(head_timeout_s),
        "timeout_keep_alive": 5,
        "h11_max_incomplete_event_size": MAX_HEAD_BYTES,
        "limit_concurrency": 256,
        "server_header": False,
        **extra,
    }
