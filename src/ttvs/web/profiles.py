"""Inline viseme profiles: a JSON object of overrides as TOML text."""

from __future__ import annotations

import json
import math
import re
from typing import Any

from ttvs.web.errors import ApiError


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        if isinstance(v, float) and not math.isfinite(v):
            raise ApiError(422, f"profile: non-finite number {v!r}")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise ApiError(422, f"profile: unsupported value {v!r} (numbers, strings, lists, tables)")


def dict_to_toml(d: dict[str, Any], prefix: str = "") -> str:
    """A JSON object of overrides as TOML text (tables of scalars and lists).

    >>> print(dict_to_toml({"F_a": {"3": 400, "5": -600}}).strip())
    [F_a]
    "3" = 400
    "5" = -600
    """
    lines: list[str] = []
    tables: list[tuple[str, dict]] = []
    for k, v in d.items():
        bare = re.fullmatch(r"[A-Za-z_][A-Za-z0-9_-]*", str(k))
        key = str(k) if bare else json.dumps(str(k), ensure_ascii=False)
        if isinstance(v, dict):
            tables.append((f"{prefix}.{key}" if prefix else key, v))
        else:
            lines.append(f"{key} = {_toml_value(v)}")
    out = ""
    if prefix and (lines or not tables):
        out += f"[{prefix}]\n"
    out += "".join(line + "\n" for line in lines)
    for name, sub in tables:
        out += dict_to_toml(sub, name)
    return out
