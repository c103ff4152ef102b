"""Reading JSON the user gives: one place that turns every way ``json.loads`` can fail into
:class:`json.JSONDecodeError`, which each reader already reports as one line.

``json.loads`` recurses once per nesting level: ``[[[[...]]]]`` a few thousand deep raises
:class:`RecursionError`, which no reader expected.

>>> loads('{"a": [1, 2]}')
{'a': [1, 2]}
>>> loads("[" * 100_000 + "]" * 100_000)
Traceback (most recent call last):
...
json.decoder.JSONDecodeError: nested too deeply: line 1 column 1 (char 0)
"""

from __future__ import annotations

import json
from typing import Any


def loads(text: str | bytes) -> Any:
    """:func:`json.loads`, with nesting beyond Python's recursion limit a
    :class:`json.JSONDecodeError` (``"nested too deeply"``) instead of a :class:`RecursionError`.
    """
    try:
        return json.loads(text)
    except RecursionError:
        doc = text if isinstance(text, str) else ""
        raise json.JSONDecodeError("nested too deeply", doc, 0) from None
