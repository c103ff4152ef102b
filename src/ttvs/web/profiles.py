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


#: Deepest nesting of tables and lists in a profile (a real one has 2: ``[F_a]``, ``"3" = 1``).
MAX_PROFILE_DEPTH = 8
#: Largest magnitude of a number in a profile (FAP values are thousands at most).
MAX_PROFILE_NUMBER = 1e9


def check_profile(obj: Any) -> None:
    """ApiError 422 for a profile nested over :data:`MAX_PROFILE_DEPTH` or with a number that
    is not finite or over :data:`MAX_PROFILE_NUMBER` (a 400-digit integer); checked without
    recursion, before anything converts the numbers.

    >>> check_profile({"F_a": {"3": 10**400}})
    Traceback (most recent call last):
    ...
    ttvs.web.errors.ApiError: profile: the number at F_a.3 is out of range (|x| <= 1e+09)
    """
    stack: list[tuple[Any, int, str]] = [(obj, 0, "")]
    while stack:
        o, depth, where = stack.pop()
        if isinstance(o, dict | list):
            if depth >= MAX_PROFILE_DEPTH:
                raise ApiError(
                    422, f"profile: nested deeper than {MAX_PROFILE_DEPTH} levels at {where or '.'}"
                )
            items = o.items() if isinstance(o, dict) else enumerate(o)
            for k, v in items:
                stack.append((v, depth + 1, f"{where}.{k}" if where else str(k)))
        elif isinstance(o, bool):
            continue
        elif isinstance(o, int | float):
            if not (isinstance(o, int) or math.isfinite(o)) or abs(o) > MAX_PROFILE_NUMBER:
                raise ApiError(
                    422,
                    f"profile: the number at {where} is out of range "
                    f"(|x| <= {MAX_PROFILE_NUMBER:g})",
                )
