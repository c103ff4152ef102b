"""Result and face ids, and the result file names a client may ask for."""

from __future__ import annotations

import re

#: Result and face ids: 24 lowercase hex digits.
ID_RE = re.compile(r"^[0-9a-f]{24}$")
#: Result file names a client may ask for.
RESULT_RE = re.compile(r"^(?P<id>[0-9a-f]{24})\.(?P<ext>wav|fap|json|TextGrid|mp4|webm)$")
#: Media types of the result files.
MEDIA_TYPES = {
    "wav": "audio/wav",
    "fap": "text/plain; charset=utf-8",
    "json": "application/json",
    "TextGrid": "text/plain; charset=utf-8",
    "mp4": "video/mp4",
    "webm": "video/webm",
}
