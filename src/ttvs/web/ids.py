"""Result and face ids, and the result file names a client may ask for.

Ids are keyed by a per-server secret: ``HMAC-SHA256(secret, request content)``, cut to 24 hex
digits (96 bits). The same request gets the same id (the cache works), but nobody without the
secret can compute the id of a text or photo offline, so an id reveals nothing and cannot be
guessed. The secret is random at start unless the app is given one (``create_app(secret=...)``:
several processes sharing a cache folder).
"""

from __future__ import annotations

import hashlib
import hmac
import json
import re
import secrets
from typing import Any

from ttvs import pipeline

#: Result and face ids: 24 lowercase hex digits.
ID_RE = re.compile(r"^[0-9a-f]{24}$")
#: The rendered videos (everything else is one of the exporter registry's formats).
VIDEO_MEDIA_TYPES = {"mp4": "video/mp4", "webm": "video/webm"}


def media_types() -> dict[str, str]:
    """Result URL extension -> media type: every registered download format, and the videos."""
    return {ext: m for ext, (m, _, _) in pipeline.download_formats().items()} | VIDEO_MEDIA_TYPES


def result_re() -> re.Pattern[str]:
    """Result file names a client may ask for: ``<id>.<ext>`` with a registered ``ext``."""
    exts = sorted(media_types(), key=len, reverse=True)
    alt = "|".join(re.escape(e) for e in exts)
    return re.compile(rf"^(?P<id>[0-9a-f]{{24}})\.(?P<ext>{alt})$")


#: Result file names a client may ask for (the formats registered at import; see result_re()).
RESULT_RE = result_re()
#: Media types of the result files (as registered at import; see media_types()).
MEDIA_TYPES = media_types()
#: Bumped when the result format changes (part of every id).
ID_VERSION = 2
#: Hex digits of an id.
ID_HEX = 24


class Ids:
    """Makes ids: HMAC-SHA256 under ``secret`` (32 random bytes when None).

    >>> ids = Ids(b"k" * 32)
    >>> a = ids.of("speak", {"text": "你好"})
    >>> a == ids.of("speak", {"text": "你好"}) != Ids().of("speak", {"text": "你好"})
    True
    >>> bool(ID_RE.fullmatch(a))
    True
    """

    def __init__(self, secret: bytes | None = None) -> None:
        if secret is not None and len(secret) < 16:
            raise ValueError("the id secret must have at least 16 bytes")
        self._secret = secret if secret is not None else secrets.token_bytes(32)

    def of(self, kind: str, content: Any) -> str:
        """The id of JSON-able ``content`` of ``kind`` (keys sorted: order does not matter)."""
        blob = json.dumps([ID_VERSION, kind, content], sort_keys=True, ensure_ascii=False)
        return self.of_bytes(kind, blob.encode("utf-8"))

    def of_bytes(self, kind: str, data: bytes) -> str:
        """The id of raw bytes (an uploaded photo) of ``kind``."""
        h = self.hasher(kind)
        h.update(data)
        return h.hexdigest()[:ID_HEX]

    def hasher(self, kind: str) -> hmac.HMAC:
        """An incremental HMAC for ``kind``: ``update()`` chunks, then ``hexdigest()[:24]``."""
        return hmac.new(self._secret, f"ttvs:{ID_VERSION}:{kind}:".encode(), hashlib.sha256)
