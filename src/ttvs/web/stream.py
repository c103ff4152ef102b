"""Streaming: long texts cut into sentence chunks, one NDJSON line per chunk."""

from __future__ import annotations

import json
import re

#: Sentence ends for streaming chunks, kept with the sentence (a '.' only before a space: 3.5).
_SENTENCE_RE = re.compile(r".*?(?:[。！？!?；;…\n]+|\.+(?=\s|$)|$)", re.S)


def split_sentences(src: str, max_chars: int = 120) -> list[str]:
    """Cut a long text into sentence chunks for streaming (punctuation kept).

    >>> split_sentences("你好。今天天气很好！我们走吧")
    ['你好。', '今天天气很好！', '我们走吧']
    """
    parts = [m.group(0) for m in _SENTENCE_RE.finditer(src) if m.group(0).strip()]
    out: list[str] = []
    for p in parts:
        p = p.strip()
        while len(p) > max_chars:  # an over-long sentence: cut after a comma if there is one
            cut = max((p.rfind(c, 0, max_chars) for c in "，,、 "), default=-1)
            cut = cut + 1 if cut > 0 else max_chars
            out.append(p[:cut].strip())
            p = p[cut:].strip()
        if p:
            if out and len(out[-1]) < 3 and len(out[-1]) + len(p) <= max_chars:
                out[-1] += p  # glue a tiny fragment ("啊！") to the next one
            else:
                out.append(p)
    return out


def ndjson(obj: dict) -> bytes:
    return (json.dumps(obj, ensure_ascii=False, separators=(",", ":")) + "\n").encode("utf-8")
